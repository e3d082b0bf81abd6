#!/usr/bin/env bash
# End-to-end (issue 25): thermo.csv is written as the run goes, so a long
# run can be watched and a stopped run keeps its rows; after a restart it
# covers the whole run (no gap, no repeated row); the progress line shows
# kinetic energy, contacts and the largest overlap.
#   bash thermo_live.sh <path-to-seeddem> <source-dir>
set -u
source "$(dirname "$0")/lib.bash"
e2e_init "$@"
PY=/usr/bin/python3
SCENE=$WORK/tiny.yaml
write_tiny_scene "$SCENE"
# 4 s of scene time (~140k steps, a few seconds of wall time), sampled
# every 175 steps (0.005 s rounded to whole steps): 799 rows in all.
sed -i -e 's/duration: 0.01/duration: 4.0/' "$SCENE"
printf 'output: {vtk: {enabled: false}, checkpoint: {interval: 0.5}}\n' >>"$SCENE"
OUT=$WORK/run

nrows() { if [ -f "$1" ]; then echo $(($(wc -l <"$1") - 1)); else echo 0; fi; }

"$SEEDDEM" run "$SCENE" --out "$OUT" >"$WORK/run.out" 2>&1 &
pid=$!
for _ in $(seq 1 300); do [ "$(nrows "$OUT/thermo.csv")" -ge 20 ] && break; sleep 0.1; done
n1=$(nrows "$OUT/thermo.csv")
# Until it has grown (not a fixed sleep: a fast machine runs the whole
# scene in about 1.5 s, and a stop after the end tests nothing).
for _ in $(seq 1 200); do [ "$(nrows "$OUT/thermo.csv")" -gt "$n1" ] && break; sleep 0.02; done
n2=$(nrows "$OUT/thermo.csv")
kill -TERM "$pid"
wait "$pid"
code=$?
n3=$(nrows "$OUT/thermo.csv")
if [ "$n1" -ge 20 ] && [ "$n2" -gt "$n1" ] && [ "$code" -eq 143 ] && [ "$n3" -ge "$n2" ] &&
  [ "$n3" -lt 799 ]; then
  e2e_pass "thermo.csv grows during the run ($n1 -> $n2 rows) and keeps $n3 rows after SIGTERM"
else
  e2e_fail "thermo.csv during the run: rows $n1, $n2, after the stop $n3 (exit $code, want 143)" \
    "$(tail -3 "$WORK/run.out")"
fi
if "$SEEDDEM" run "$SCENE" --out "$OUT" --restart "$OUT" >"$WORK/restart.out" 2>&1; then
  e2e_pass "the restart runs to the end"
else
  e2e_fail "restart: exit $?" "$(tail -3 "$WORK/restart.out")"
fi
# The last step always prints a progress line.
if grep -qE "KE [0-9.e+-]+ J  contacts [0-9]+  max overlap [0-9.]+ %" "$WORK/restart.out"; then
  e2e_pass "the progress line: $(grep -oE 'KE .* %' "$WORK/restart.out" | tail -1)"
else
  e2e_fail "the progress line lacks KE / contacts / max overlap" "$(grep 'steps/s' "$WORK/restart.out" | tail -1)"
fi
# The whole run's rows, as an uninterrupted run writes them.
"$SEEDDEM" run "$SCENE" --quiet --out "$WORK/straight" >"$WORK/straight.out" 2>&1 ||
  e2e_fail "the uninterrupted run: exit $?" "$(tail -3 "$WORK/straight.out")"
if out=$($PY - "$OUT/thermo.csv" "$WORK/straight/thermo.csv" <<'EOF2'
import sys
import numpy as np
a = np.loadtxt(sys.argv[1], delimiter=",", skiprows=1)
b = np.loadtxt(sys.argv[2], delimiter=",", skiprows=1)
assert a.shape == b.shape, f"{a.shape} against the uninterrupted run's {b.shape}"
assert np.array_equal(a[:, 0], b[:, 0]), "sample times differ"
assert np.diff(a[:, 0]).min() > 0, "times not increasing (a repeated row)"
err = np.max(np.abs(a - b) / (np.abs(b) + 1e-12))
assert err < 1e-6, f"values differ by {err:.2e} (relative)"
print(f"{a.shape[0]} rows, the uninterrupted run's times, values within {err:.1e}")
EOF2
); then e2e_pass "after the restart thermo.csv covers the whole run: $out"
else e2e_fail "thermo.csv after the restart" "$out"; fi
e2e_finish
