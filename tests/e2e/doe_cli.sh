#!/bin/bash
# seeddem doe design|run|fit|optimize end to end (issue 8). `doe run` drives
# a stand-in simulator (--exe) that writes summary.json with metrics computed
# from the overrides, so the campaign logic (maps, seeds, resume, MPI split,
# SLURM script, collection) is checked without a DEM run.
source "$(dirname "$0")/lib.bash"
e2e_init "$@"
cd "$WORK"

check() {  # check NAME COMMAND...: passes if the command succeeds
  local name=$1; shift
  if "$@" >"$WORK/out.txt" 2>&1; then e2e_pass "$name"; else e2e_fail "$name" "$(tail -5 "$WORK/out.txt")"; fi
}
exit_code_is() {  # exit_code_is NAME CODE COMMAND...
  local name=$1 want=$2; shift 2
  "$@" >"$WORK/out.txt" 2>&1
  local got=$?
  if [ "$got" -eq "$want" ]; then e2e_pass "$name"; else e2e_fail "$name" "exit $got, want $want" "$(tail -3 "$WORK/out.txt")"; fi
}

# 1. the paper's design
check "design ccf" "$SEEDDEM" doe design --factor NP=0.5:2.5:kPa --factor AV=1.5:3.5:rad/s \
  --factor CA=45:75:deg --center 6 --out design.csv
[ "$(grep -vc '^#' design.csv)" -eq 21 ] && e2e_pass "20 runs + header" || e2e_fail "20 runs + header"

# 2. fit the paper's Table 3 and check Table 4's Q_O model line
check "fit json" "$SEEDDEM" doe fit "$SRC/tests/data/paper001_table3.csv" --response QI_O \
  --response MI_O --response QI_I --response MI_I --format json --out-dir fits
/usr/bin/python3 - <<'PY' && e2e_pass "fit json: Table 4 Q_O model SS 538.09, F 30.60" || e2e_fail "fit json values"
import json
f = json.load(open("fits/fit_QI_O.json"))
assert abs(f["model"]["ss"] - 538.09) < 0.005 and abs(f["model"]["F"] - 30.60) < 0.005, f["model"]
assert [t["name"] for t in f["terms"]][3:5] == ["NP*AV", "NP*CA"]
PY
check "optimize" "$SEEDDEM" doe optimize fits/fit_QI_O.json fits/fit_MI_O.json fits/fit_QI_I.json \
  fits/fit_MI_I.json --constraint "QI_O>=94" --constraint "QI_I>=94" --constraint "MI_O<=2.5" \
  --constraint "MI_I<=2.5" --fix CA=60 --format json --out opt.json
/usr/bin/python3 -c "
import json; r = json.load(open('opt.json'))['region']['bounds']
assert 1.55 < r['NP'][0] < 1.58 and 1.72 < r['NP'][1] < 1.74 and r['AV'][0] == 1.5, r" \
  && e2e_pass "optimize region NP 1.57-1.73" || e2e_fail "optimize region"

# 3. bad input: exit code 2
exit_code_is "missing response -> 2" 2 "$SEEDDEM" doe fit "$SRC/tests/data/paper001_table3.csv" --response XX
exit_code_is "min >= max -> 2" 2 "$SEEDDEM" doe design --factor NP=2:1 --factor AV=1:2
printf '# factor A 0 1\n# factor B 0 1\nA,B,y\n0,0,1\n1,0,oops\n0,1,2\n1,1,3\n' > bad.csv
exit_code_is "non-numeric cell -> 2" 2 "$SEEDDEM" doe fit bad.csv --response y --model linear
grep -q "row 2 (line 5), column 'y'" out.txt && e2e_pass "error names row and column" || e2e_fail "error names row and column" "$(cat out.txt)"

# 4. campaign with a stand-in simulator
cat > fake_sim.sh <<'SIM'
#!/bin/bash
# fake_sim.sh run SCENE --set k=v ... --out DIR: QI = 90 + NP_Pa/1000 - AV
out=""; np=0; av=0; seed=""
shift 2
while [ $# -gt 0 ]; do
  case $1 in
    --set) case $2 in materials.0.density=*) np=${2#*=};; scene.thermo_interval=*) av=${2#*=};; simulation.seed=*) seed=${2#*=};; esac; shift 2;;
    --out) out=$2; shift 2;;
    *) shift;;
  esac
done
echo "$seed" >> "$(dirname "$out")/seeds.txt"
python3 -c "import json,sys; json.dump({'metrics': {'QI': 90 + $np/1000 - $av, 'MI': $av}}, open('$out/summary.json', 'w'))"
SIM
chmod +x fake_sim.sh
"$SEEDDEM" doe design --factor NP=0.5:2.5 --factor AV=1.5:3.5 --center 3 --out d2.csv 2>/dev/null
# A real scene (doe run validates every point as `seeddem check` does before
# launching any); the fake simulator reads the two mapped keys back.
write_tiny_scene scene.yaml
run_args=(doe run d2.csv --scene scene.yaml --map NP=materials.0.density*1000
          --map AV=scene.thermo_interval --exe "$WORK/fake_sim.sh" --out camp)
check "run campaign" "$SEEDDEM" "${run_args[@]}"
[ "$(grep -vc '^#' camp/results.csv)" -eq 12 ] && e2e_pass "results: 11 points" || e2e_fail "results: 11 points"
[ "$(sort -u camp/seeds.txt | wc -l)" -eq 11 ] && e2e_pass "each point its own seed" || e2e_fail "seeds"
check "fit campaign results" "$SEEDDEM" doe fit camp/results.csv --response QI --model linear --format csv --out qi.csv
grep -q '^NP,.*,1,' qi.csv && e2e_pass "fit of collected responses" || e2e_fail "fit of collected responses" "$(cat qi.csv)"
rm camp/point_004/summary.json
check "resume" "$SEEDDEM" "${run_args[@]}"
grep -q "10 already done, 1 to run" out.txt && e2e_pass "resume runs only the missing point" || e2e_fail "resume" "$(cat out.txt)"
rm -rf camp
check "run on 2 ranks" mpiexec -n 2 "$SEEDDEM" "${run_args[@]}"
[ "$(grep -vc '^#' camp/results.csv)" -eq 12 ] && [ "$(wc -l < camp/seeds.txt)" -eq 11 ] \
  && e2e_pass "2 ranks ran every point once" || e2e_fail "2 ranks"
rm camp/point_002/summary.json camp/point_007/summary.json
check "slurm script" "$SEEDDEM" "${run_args[@]}" --slurm job.sh --slurm-option=--time=01:00:00
grep -q '^#SBATCH --array=2,7$' job.sh && grep -q -- '--point "${SLURM_ARRAY_TASK_ID}"' job.sh \
  && e2e_pass "slurm array of pending points" || e2e_fail "slurm script" "$(cat job.sh)"
SLURM_ARRAY_TASK_ID=7 bash job.sh >/dev/null 2>&1 && [ -f camp/point_007/summary.json ] \
  && e2e_pass "slurm task runs its point" || e2e_fail "slurm task"
exit_code_is "unmapped factor -> 2" 2 "$SEEDDEM" doe run d2.csv --scene s.yaml --map NP=a.b --exe "$WORK/fake_sim.sh"
# A --map to a key the scene does not have: exit 2 naming the point and the
# key, nothing launched, no SLURM array written (issue 25: all points used
# to launch and fail, and --slurm wrote the array with exit 0).
bad_map=(doe run d2.csv --scene scene.yaml --map NP=suction.pressure*1000
         --map AV=scene.thermo_interval --exe "$WORK/fake_sim.sh" --out camp_bad)
exit_code_is "a --map to a missing key -> 2" 2 "$SEEDDEM" "${bad_map[@]}"
grep -q "design point 1 is not a valid scene.*suction" out.txt && [ ! -e camp_bad/seeds.txt ] &&
  e2e_pass "the missing key is named, no point ran" || e2e_fail "missing key" "$(tail -3 out.txt)"
exit_code_is "the same with --slurm -> 2" 2 "$SEEDDEM" "${bad_map[@]}" --slurm bad_job.sh
[ ! -e bad_job.sh ] && e2e_pass "no SLURM array written for an invalid campaign" ||
  e2e_fail "a SLURM array was written"
# A value out of range at a corner of the design (density -500 kg/m3).
exit_code_is "a design corner out of range -> 2" 2 "$SEEDDEM" doe run d2.csv --scene scene.yaml \
  --map NP=materials.0.density*-1000 --map AV=scene.thermo_interval --exe "$WORK/fake_sim.sh" --out camp_neg

e2e_finish
