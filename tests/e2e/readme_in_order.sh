#!/usr/bin/env bash
# End-to-end (issue 25): the README's "Using it" commands, read from
# README.md and run in order, as written, in a fresh folder, and the outcome
# a user expects from each checked:
#   - the demo run writes its results; the second run into the same folder
#     (out/demo) sets the first one aside in out/demo/earlier_run_1, never
#     mixing the two;
#   - check, doe design and doe fit answer;
#   - the restart continues the folder's own (second) run: results.h5 and
#     summary.json describe one run of 500 particles throughout;
#   - the tray run and `seeddem analyze` work, and so does
#     postprocess/tray_figures.py on the run folder;
#   - plot_run.py writes its figures; --help answers.
# The one change to the commands: the tray run is shortened
# (--set simulation.duration=$TRAY_T, appended) to keep CI short; the same
# line otherwise. A README whose block changes shape fails here (the
# expected command count), so the test follows the README.
#   bash readme_in_order.sh <path-to-seeddem> <source-dir>
set -u
source "$(dirname "$0")/lib.bash"
e2e_init "$@"
TRAY_T=1.0
SEEDDEM=$(realpath "$SEEDDEM")
SRC=$(realpath "$SRC")

cd "$WORK" || exit 1
mkdir -p build
ln -s "$SEEDDEM" build/seeddem
for d in inputs postprocess tests; do ln -s "$SRC/$d" "$d"; done

# The fenced sh block under "## Using it", one command per line.
mapfile -t CMDS < <(awk '/^## Using it/{f=1} f&&/^```sh/{b=1;next} b&&/^```/{exit} b' "$SRC/README.md" |
  sed 's/[[:space:]]*#.*$//' | grep -v '^[[:space:]]*$')
if [ "${#CMDS[@]}" -ne 9 ]; then
  e2e_fail "README 'Using it' block has 9 commands" "found ${#CMDS[@]}: ${CMDS[*]:-}"
  e2e_finish
  exit 1
fi
e2e_pass "README 'Using it' block read: ${#CMDS[@]} commands"

# run N: the N-th command (1-based), with its output in cmd_N.log.
run() {
  local n=$1 extra=${2:-} line=${CMDS[$(($1 - 1))]}
  # `a && b`: the extra arguments go to the first command (the run).
  if [ -n "$extra" ]; then
    if [[ $line == *"&&"* ]]; then line="${line%%&&*} $extra && ${line#*&&}"; else line="$line $extra"; fi
  fi
  echo "\$ $line" >"cmd_$n.log"
  bash -c "$line" >>"cmd_$n.log" 2>&1 </dev/null
}
json() { /usr/bin/python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }

# 1. the demo on 2 ranks
if run 1 && [ -f out/demo/summary.json ] && [ -f out/demo/results.h5 ] && [ -f out/demo/series.pvd ] &&
  [ -f out/demo/results.xdmf ]; then
  e2e_pass "1: demo run writes summary.json, results.h5, series.pvd, results.xdmf"
else
  e2e_fail "1: demo run" "$(tail -5 cmd_1.log)"
fi
n_first=$(json out/demo/summary.json 'd["cost"]["particles"]' 2>/dev/null)

# 2. the short 500-particle run: same scene name, so the same folder
if run 2 && [ -f out/demo/earlier_run_1/summary.json ] &&
  [ "$(json out/demo/summary.json 'd["cost"]["particles"]')" = 500 ] &&
  [ "$(json out/demo/earlier_run_1/summary.json 'd["cost"]["particles"]')" = "$n_first" ]; then
  e2e_pass "2: a second run into out/demo sets the first ($n_first particles) aside in earlier_run_1"
else
  e2e_fail "2: second run into the same folder" "$(tail -5 cmd_2.log)" "$(ls out/demo)"
fi

# 3. check
if run 3 && grep -q "expected cost" cmd_3.log; then
  e2e_pass "3: check prints the expected cost"
else
  e2e_fail "3: check" "$(tail -5 cmd_3.log)"
fi

# 4.-5. DOE: the CCD of three factors with six centre points (8 + 6 + 6 runs)
if run 4 && [ "$(grep -cE '^ *[0-9]+[ ,]' cmd_4.log)" -ge 20 ]; then
  e2e_pass "4: doe design lists the 20 runs"
else
  e2e_fail "4: doe design" "$(head -12 cmd_4.log)"
fi
if run 5 && grep -q "ANOVA" cmd_5.log && grep -q "R-Squared *0.9650" cmd_5.log; then
  e2e_pass "5: doe fit of paper 001's Table 3: ANOVA and R2 0.9650 (the paper's QI_O model)"
else
  e2e_fail "5: doe fit" "$(tail -5 cmd_5.log)"
fi

# 6. restart: continues the folder's own run (500 particles), one run in the file
steps_before=$(json out/demo/summary.json 'd["cost"]["steps"]' 2>/dev/null)
if run 6; then
  counts=$(/usr/bin/python3 - <<'PY'
import h5py
with h5py.File("out/demo/results.h5", "r") as f:
    snaps = f["snapshots"]
    print(sorted({snaps[k]["id"].shape[0] for k in snaps}))
PY
)
  if [ "$counts" = "[500]" ] && [ "$(json out/demo/summary.json 'd["cost"]["particles"]')" = 500 ] &&
    [ "$(json out/demo/summary.json 'd["cost"]["segments"]')" = 2 ] &&
    [ "$(json out/demo/summary.json 'd["cost"]["steps"]')" = "$steps_before" ]; then
    e2e_pass "6: restart of the finished run keeps one run of 500 particles (snapshot sizes $counts, 2 segments)"
  else
    e2e_fail "6: restart consistency" "snapshot particle counts $counts" "$(tail -3 cmd_6.log)"
  fi
else
  e2e_fail "6: restart" "$(tail -5 cmd_6.log)"
fi

# 7. the tray (shortened) and analyze; the tray figures from the run folder
if run 7 "--set simulation.duration=$TRAY_T" && grep -qi "table 1\|E_delta\|kappa" cmd_7.log; then
  e2e_pass "7: tray_small run (to t = $TRAY_T s) and analyze"
else
  e2e_fail "7: tray run and analyze" "$(tail -8 cmd_7.log)"
fi
if /usr/bin/python3 postprocess/tray_figures.py out/tray_small >tray_figures.log 2>&1 &&
  ls out/tray_small/figures/table1.png >/dev/null 2>&1; then
  e2e_pass "7: postprocess/tray_figures.py out/tray_small writes its figures"
else
  e2e_fail "7: tray_figures.py RUNDIR" "$(tail -5 tray_figures.log)" "$(ls out/tray_small)"
fi

# 8. figures of the demo
if run 8 && [ -f out/demo/figures/timeseries.png ]; then
  e2e_pass "8: plot_run.py writes PNG figures"
else
  e2e_fail "8: plot_run.py" "$(tail -5 cmd_8.log)" "$(ls out/demo)"
fi

# 9. help
if run 9 && grep -q "run" cmd_9.log; then
  e2e_pass "9: --help"
else
  e2e_fail "9: --help" "$(tail -5 cmd_9.log)"
fi
e2e_finish
