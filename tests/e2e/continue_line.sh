#!/usr/bin/env bash
# The "continue with:" line a stopped run prints reproduces the run (issue
# 25 item 5): a run with --set overrides is stopped by SIGTERM at a known
# step (SEEDDEM_FAULT=term:STEP raises it inside every rank, so no race
# with an outside kill), the printed command is run as printed, with this
# build's binary for `seeddem`, and the run it finishes ends bit for bit as
# the same command run without a stop: the last snapshot's ids, positions
# and velocities, and summary.json's steps and particles. On 1 and 2 ranks.
#   bash continue_line.sh <path-to-seeddem> <source-dir>
set -u
source "$(dirname "$0")/lib.bash"
e2e_init "$@"
PY=/usr/bin/python3

TINY=$WORK/tiny.yaml
write_tiny_scene "$TINY"
cat >>"$TINY" <<'EOF2'
output:
  snapshot_interval: 0.01
  vtk: {enabled: false}
  checkpoint: {interval: 0.02, keep: 3}
EOF2
# Overrides the printed line must carry: another duration, count and seed.
SET=(--set simulation.duration=0.06 --set insertion.0.count=120 --set simulation.seed=11)

final_state() {  # final_state DIR: hash of the last snapshot (ids, positions, velocities)
  $PY - "$1/results.h5" <<'EOF2'
import sys, h5py, hashlib, numpy as np
h = h5py.File(sys.argv[1], "r")
s = sorted(h["snapshots"])[-1]
g = h["snapshots"][s]
o = np.argsort(g["id"][()])
m = hashlib.sha1()
for k in ("id", "position", "velocity"):
    m.update(np.ascontiguousarray(g[k][()][o]).tobytes())
print(s, len(o), m.hexdigest()[:16])
EOF2
}

check_ranks() {  # check_ranks LABEL LAUNCHER...
  local label=$1
  shift
  local full=$WORK/full_$label stop=$WORK/stop_$label
  "$@" "$SEEDDEM" run "$TINY" "${SET[@]}" --quiet --out "$full" >"$full.out" 2>&1 ||
    { e2e_fail "$label: the uninterrupted run" "$(tail -5 "$full.out")"; return; }
  SEEDDEM_FAULT=term:800 "$@" "$SEEDDEM" run "$TINY" "${SET[@]}" --quiet --out "$stop" \
    >"$stop.out" 2>&1
  local code=$?
  local cont
  cont=$(grep -o 'continue with: seeddem run .*' "$stop.out" | head -1 | sed 's/^continue with: seeddem run //')
  if [ "$code" -eq 0 ] || [ -z "$cont" ] || [ -e "$stop/summary.json" ]; then
    e2e_fail "$label: the stop at step 800" "exit $code" "$(tail -5 "$stop.out")"
    return
  fi
  local at
  at=$(grep -o 'stopped by signal 15 (SIGTERM) at step [0-9]*' "$stop.out" | grep -o '[0-9]*$')
  # As printed (shell-quoted by the run), with this build's binary.
  if ! eval "$* \"\$SEEDDEM\" run $cont --quiet" >"$stop.cont.out" 2>&1; then
    e2e_fail "$label: the printed line runs" "seeddem run $cont" "$(tail -5 "$stop.cont.out")"
    return
  fi
  local a b
  a=$(final_state "$full")
  b=$(final_state "$stop")
  if [ "$a" = "$b" ] &&
    [ "$(json_get "$full/summary.json" cost.steps)" = "$(json_get "$stop/summary.json" cost.steps)" ] &&
    [ "$(json_get "$full/summary.json" metrics.particles)" = "$(json_get "$stop/summary.json" metrics.particles)" ]; then
    e2e_pass "$label: stopped at step $at, 'seeddem run $cont' ends bit for bit as the run without a stop ($a)"
  else
    e2e_fail "$label: the continued run differs" "without a stop: $a" "continued:     $b" "line: $cont"
  fi
}

check_ranks "1 rank" env
check_ranks "2 ranks" mpirun -np 2

e2e_finish
