#!/usr/bin/env bash
# End-to-end: a tiny valid scene runs on 1 and on 2 MPI ranks and writes a
# valid summary.json with the inserted particle count and the rank count;
# `check`, `--version` and `run --help` work.
#   bash run_smoke.sh <path-to-seeddem> <source-dir>
set -u
source "$(dirname "$0")/lib.bash"
e2e_init "$@"

TINY=$WORK/tiny.yaml
write_tiny_scene "$TINY"
N=50  # insertion.0.count of the tiny scene

# --- seeddem check: particle count, Rayleigh step, steps ---------------------
if "$SEEDDEM" check "$TINY" >"$WORK/check.out" 2>&1; then
  problems=()
  grep -Eq "^ +particles +$N\$" "$WORK/check.out" || problems+=("no 'particles $N' line")
  grep -Eq "^ +Rayleigh time step +[0-9.e+-]+ s" "$WORK/check.out" ||
    problems+=("no Rayleigh time step")
  grep -Eq "^ +steps +[1-9][0-9]*\$" "$WORK/check.out" || problems+=("no step count")
  # The tiny scene: R = 1.8 mm, rho = 1080, E = 5 MPa, nu = 0.25 gives
  # T_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766) = 1.4324e-4 s; dt = 0.2 T_R,
  # steps = ceil(0.01 / dt) = 350.
  grep -Eq "Rayleigh time step +0.00014324" "$WORK/check.out" ||
    problems+=("Rayleigh step is not 1.4324e-4 s")
  grep -Eq "^ +steps +350\$" "$WORK/check.out" || problems+=("steps is not 350")
  if [ ${#problems[@]} -eq 0 ]; then e2e_pass "check prints count, Rayleigh step and steps"
  else e2e_fail "check output" "${problems[@]}" "$(cat "$WORK/check.out")"; fi
else
  e2e_fail "check exits 0" "$(cat "$WORK/check.out")"
fi

# --- --version and run --help ----------------------------------------------
if "$SEEDDEM" --version >"$WORK/version.out" 2>&1 && grep -Eq '^seeddem [0-9]+\.[0-9]+' "$WORK/version.out"
then e2e_pass "--version: $(cat "$WORK/version.out")"
else e2e_fail "--version" "$(cat "$WORK/version.out")"; fi
if "$SEEDDEM" run --help >"$WORK/help.out" 2>&1 && grep -q -- "--set" "$WORK/help.out" &&
  grep -q -- "--out" "$WORK/help.out"
then e2e_pass "run --help lists --set and --out"
else e2e_fail "run --help" "$(cat "$WORK/help.out")"; fi
if "$SEEDDEM" check --help >"$WORK/chelp.out" 2>&1 && grep -q -- "--set" "$WORK/chelp.out"
then e2e_pass "check --help"
else e2e_fail "check --help" "$(cat "$WORK/chelp.out")"; fi

# --- runs on 1 and 2 ranks ---------------------------------------------------
# check_summary LABEL DIR RANKS
check_summary() {
  local s=$2/summary.json problems=()
  [ -f "$s" ] || { e2e_fail "$1: no $s"; return; }
  /usr/bin/python3 -c 'import json, sys; json.load(open(sys.argv[1]))' "$s" 2>"$WORK/json.err" ||
    { e2e_fail "$1: summary.json is not valid JSON" "$(cat "$WORK/json.err")"; return; }
  local p r lost
  p=$(json_get "$s" metrics.particles)
  r=$(json_get "$s" cost.ranks)
  lost=$(json_get "$s" metrics.lost_particles)
  /usr/bin/python3 -c "import sys; sys.exit(0 if float('$p') == $N else 1)" ||
    problems+=("metrics.particles = $p, expected $N")
  [ "$r" = "$3" ] || problems+=("cost.ranks = $r, expected $3")
  /usr/bin/python3 -c "import sys; sys.exit(0 if float('$lost') == 0 else 1)" ||
    problems+=("metrics.lost_particles = $lost")
  [ -f "$2/thermo.csv" ] || problems+=("no thermo.csv")
  local stray
  stray=$(find "$2" -name '*.tmp' -o -name '.seeddem_write_test' | head -1)
  [ -z "$stray" ] || problems+=("stray file $stray")
  if [ ${#problems[@]} -eq 0 ]; then e2e_pass "$1: summary.json: particles $p, ranks $r"
  else e2e_fail "$1" "${problems[@]}"; fi
}

if "$SEEDDEM" run "$TINY" --out "$WORK/np1" >"$WORK/np1.out" 2>&1; then
  check_summary "1 rank" "$WORK/np1" 1
else
  e2e_fail "1 rank: run exits 0" "$(tail -20 "$WORK/np1.out")"
fi
if timeout 120 mpirun -np 2 --oversubscribe "$SEEDDEM" run "$TINY" --out "$WORK/np2" \
  >"$WORK/np2.out" 2>&1; then
  check_summary "2 ranks" "$WORK/np2" 2
else
  e2e_fail "2 ranks: run exits 0" "$(tail -20 "$WORK/np2.out")"
fi

# The recursive bisection from the input (simulation.decomposition), on 3
# ranks (an uneven split): the run says so and keeps every particle.
if timeout 180 mpirun -np 3 --oversubscribe "$SEEDDEM" run "$TINY" --out "$WORK/rcb3" \
  --set simulation.decomposition=rcb >"$WORK/rcb3.out" 2>&1; then
  check_summary "3 ranks, rcb" "$WORK/rcb3" 3
  if grep -q "decomposition: rcb over 3 ranks" "$WORK/rcb3.out"; then
    e2e_pass "3 ranks, rcb: the run reports the decomposition it uses"
  else
    e2e_fail "3 ranks, rcb: the run reports 'decomposition: rcb over 3 ranks'" \
      "$(grep decomposition "$WORK/rcb3.out")"
  fi
else
  e2e_fail "3 ranks, rcb: run exits 0" "$(tail -20 "$WORK/rcb3.out")"
fi

# --- every shipped input is a valid scene -----------------------------------
for f in "$SRC"/inputs/*.yaml; do
  name=$(basename "$f")
  if "$SEEDDEM" check "$f" >"$WORK/check_$name.out" 2>&1; then
    e2e_pass "inputs/$name passes seeddem check"
  else
    e2e_fail "inputs/$name passes seeddem check" "$(tail -5 "$WORK/check_$name.out")"
  fi
done

# --- a periodic scene on 2 ranks: nothing lost through the seams -------------
if timeout 300 mpirun -np 2 --oversubscribe "$SEEDDEM" run "$SRC/inputs/periodic_slice.yaml" \
  --out "$WORK/slice" --set simulation.duration=0.45 >"$WORK/slice.out" 2>&1; then
  lost=$(json_get "$WORK/slice/summary.json" metrics.lost_particles)
  n=$(json_get "$WORK/slice/summary.json" metrics.particles)
  if [ "${lost%.*}" = 0 ] && [ "${n%.*}" = 730 ]; then e2e_pass "periodic slice on 2 ranks: 730 particles, 0 lost"
  else e2e_fail "periodic slice on 2 ranks" "particles $n, lost $lost"; fi
else
  e2e_fail "periodic slice on 2 ranks: run exits 0" "$(tail -20 "$WORK/slice.out")"
fi

e2e_finish
