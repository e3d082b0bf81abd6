#!/usr/bin/env bash
# End-to-end: the SLURM array of the three tray loadings
# (scaling/slurm/tray_loadings_array.sbatch) runs as submitted, with a
# stand-in `srun` (mpirun on 2 ranks) and the tiny tray scene instead of
# the full one (SCENE=...): each array task writes its own loading's folder
# with the rcb decomposition; a task stopped by the time limit (SIGTERM,
# here SEEDDEM_FAULT=term:STEP) is continued from its checkpoint by the next
# submission, and a finished task is not run again.
#   bash slurm_array.sh <path-to-seeddem> <source-dir>
set -u
source "$(dirname "$0")/lib.bash"
e2e_init "$@"
SRC=$(realpath "$SRC")
SEEDDEM=$(realpath "$SEEDDEM")
SBATCH=$SRC/scaling/slurm/tray_loadings_array.sbatch

mkdir -p "$WORK/bin"
cat >"$WORK/bin/srun" <<'EOF2'
#!/usr/bin/env bash
# Stand-in for srun: drop srun's own options, run on 2 ranks.
while [[ "${1:-}" == --* ]]; do shift; done
exec mpirun -np 2 --oversubscribe "$@"
EOF2
chmod +x "$WORK/bin/srun"

submit() {  # submit TASK LOG [ENV=VALUE ...]
  local task=$1 log=$2
  shift 2
  (cd "$WORK" && env PATH="$WORK/bin:$PATH" SLURM_SUBMIT_DIR="$WORK" SLURM_ARRAY_TASK_ID="$task" \
    SLURM_NTASKS=2 SEEDDEM_ROOT="$SRC" SEEDDEM_BIN="$SEEDDEM" SCENE="$SRC/tests/data/tray_tiny.yaml" \
    "$@" timeout 300 bash "$SBATCH") >"$log" 2>&1
}

# Task 0 (kappa_0 0.9) runs to the end, on rcb.
if submit 0 "$WORK/t0.log"; then
  if [ -f "$WORK/out/tray_array/k0.9/summary.json" ] && grep -q "rcb over 2 ranks" "$WORK/t0.log"; then
    e2e_pass "array task 0: out/tray_array/k0.9/summary.json, decomposition rcb over 2 ranks"
  else
    e2e_fail "array task 0 writes k0.9/summary.json on rcb" "$(tail -5 "$WORK/t0.log")"
  fi
else
  e2e_fail "array task 0 exits 0" "$(tail -20 "$WORK/t0.log")"
fi

# Task 2 (kappa_0 1.5) is stopped as by the time limit, then resubmitted.
submit 2 "$WORK/t2a.log" SEEDDEM_FAULT=term:200
rc=$?
if [ "$rc" -ne 0 ] && compgen -G "$WORK/out/tray_array/k1.5/checkpoints/*.h5" >/dev/null &&
  [ ! -f "$WORK/out/tray_array/k1.5/summary.json" ]; then
  e2e_pass "array task 2 stopped at step 200: exit $rc, a checkpoint, no summary"
else
  e2e_fail "array task 2 stopped at step 200 leaves a checkpoint and no summary" \
    "exit $rc" "$(tail -5 "$WORK/t2a.log")"
fi
if submit 2 "$WORK/t2b.log" && grep -q "continuing the newest checkpoint" "$WORK/t2b.log" &&
  [ -f "$WORK/out/tray_array/k1.5/summary.json" ]; then
  e2e_pass "array task 2 resubmitted: continued from its checkpoint to summary.json"
else
  e2e_fail "array task 2 resubmitted continues from its checkpoint" "$(tail -8 "$WORK/t2b.log")"
fi
if submit 2 "$WORK/t2c.log" && grep -q "already finished" "$WORK/t2c.log"; then
  e2e_pass "array task 2 submitted again after it finished: not run again"
else
  e2e_fail "a finished array task is not run again" "$(tail -5 "$WORK/t2c.log")"
fi

e2e_finish
