#!/usr/bin/env bash
# End-to-end: the output file system fails mid-run, on any machine (issue
# 23): an LD_PRELOAD shim (shim/faulty_fs.c, compiled here with cc) makes
# the output folder behave like a disk that fills (ENOSPC after N bytes)
# or one that turns read-only (EROFS after N bytes: writes, opens for
# writing, renames, unlinks). output_filesystem_faults.sh does the same on
# real tmpfs mounts where mounting is allowed and reports SKIPPED where it
# is not; this one needs no privilege, so the paths are always tested.
#  - full disk: exit 3 with the error, the last checkpoint restarts elsewhere;
#  - read-only: exit 3 naming the failure and the last complete checkpoint,
#    which is intact;
#  - a control: the same run with an unlimited budget passes (the shim
#    alone changes nothing), so the failures above come from the faults.
#   bash output_faults_preload.sh <path-to-seeddem> <source-dir>
set -u
source "$(dirname "$0")/lib.bash"
e2e_init "$@"
CC=$(command -v cc || command -v gcc || true)
if [ -z "$CC" ]; then echo "skip  no C compiler for the shim"; exit 77; fi
SHIM=$WORK/faulty_fs.so
if ! "$CC" -shared -fPIC -O1 -o "$SHIM" "$SRC/tests/e2e/shim/faulty_fs.c" -ldl 2>"$WORK/cc.log"; then
  e2e_fail "the shim compiles" "$(tail -5 "$WORK/cc.log")"
  e2e_finish
  exit 1
fi

TINY=$WORK/tiny.yaml
write_tiny_scene "$TINY"
sed -i -e 's/duration: 0.01/duration: 0.3/' "$TINY"
cat >>"$TINY" <<'EOF2'
output:
  snapshot_interval: 0.005
  vtk: {enabled: false}
  checkpoint: {interval: 0.01, keep: 50}
EOF2

# faulty_run DIR BYTES ERRNO: the tiny run on 2 ranks into DIR/out, the
# ranks preloaded with the shim; prints the exit code.
faulty_run() {
  mkdir -p "$1"
  FAULTY_FS_DIR=$1 FAULTY_FS_AFTER_BYTES=$2 FAULTY_FS_ERRNO=$3 \
    timeout 120 mpirun -np 2 -x LD_PRELOAD="$SHIM" -x FAULTY_FS_DIR -x FAULTY_FS_AFTER_BYTES \
    -x FAULTY_FS_ERRNO "$SEEDDEM" run "$TINY" --quiet --out "$1/out" >"$1.out" 2>&1
  echo $?
}

code=$(faulty_run "$WORK/control" 1000000000000 ENOSPC)
if [ "$code" -eq 0 ]; then e2e_pass "control: the shim with an unlimited budget: exit 0"
else e2e_fail "control: exit $code" "$(tail -5 "$WORK/control.out")"; fi
# The control's output size sets the budgets: a fault about half-way.
total=$(du -sb "$WORK/control/out" | cut -f1)
half=$((total / 4))  # per rank: two ranks write, about half of it each

# --- a disk that fills -----------------------------------------------------------
code=$(faulty_run "$WORK/full" "$half" ENOSPC)
last=$(ls "$WORK/full/out/checkpoints" 2>/dev/null | grep '\.h5$' | sort | tail -1)
if [ "$code" -eq 3 ] && grep -q "No space left" "$WORK/full.out"; then
  e2e_pass "full disk after $half bytes a rank: exit 3: $(grep -o 'No space left[^;]*' "$WORK/full.out" | head -1)"
else
  e2e_fail "full disk: exit $code, want 3 and 'No space left'" "$(tail -5 "$WORK/full.out")"
fi
if [ -n "$last" ]; then
  mkdir -p "$WORK/roomy/checkpoints"
  cp "$WORK/full/out/checkpoints/$last" "$WORK/roomy/checkpoints/"
  if timeout 120 mpirun -np 2 "$SEEDDEM" run "$TINY" --quiet --out "$WORK/roomy" \
    --restart "$WORK/roomy/checkpoints/$last" >"$WORK/roomy.out" 2>&1; then
    e2e_pass "full disk: the last checkpoint ($last) continues elsewhere to the end"
  else e2e_fail "full disk: restart from $last" "$(tail -5 "$WORK/roomy.out")"; fi
else
  e2e_fail "full disk: no complete checkpoint was left" "$(ls "$WORK/full/out/checkpoints" 2>&1)"
fi

# --- the output turns read-only --------------------------------------------------
code=$(faulty_run "$WORK/ro" "$half" EROFS)
last=$(ls "$WORK/ro/out/checkpoints" 2>/dev/null | grep '\.h5$' | sort | tail -1)
if [ "$code" -eq 3 ] && grep -qi "read-only" "$WORK/ro.out" &&
  grep -q "the last complete checkpoint is" "$WORK/ro.out" && [ -n "$last" ] &&
  checkpoint_ok "$WORK/ro/out/checkpoints/$last" >/dev/null; then
  e2e_pass "read-only output: exit 3: $(grep -o 'error: writing output: [^;]*' "$WORK/ro.out" | head -1); $last intact"
else
  e2e_fail "read-only output: exit $code, want 3, 'read-only' and an intact last checkpoint" \
    "$(grep -i 'error\|read-only\|checkpoint' "$WORK/ro.out" | head -8)"
fi

e2e_finish
