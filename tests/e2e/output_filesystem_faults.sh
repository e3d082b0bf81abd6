#!/usr/bin/env bash
# End-to-end: the output file system fails mid-run (issue 10), on small
# tmpfs mounts. Without permission to mount (not root, or a container that
# forbids it) the test reports SKIPPED to ctest (exit 77) instead of
# passing without having run.
#  - a disk that fills: the run stops with exit 3 and a message, and its
#    last checkpoint restarts elsewhere (was in restart.sh);
#  - the file system turns read-only: exit 3 naming the failure and the last
#    complete checkpoint, which is intact (was in signal_checkpoint.sh).
#   bash output_filesystem_faults.sh <path-to-seeddem> <source-dir>
set -u
source "$(dirname "$0")/lib.bash"
e2e_init "$@"
PY=/usr/bin/python3
MPI=(mpirun -np 2 --bind-to core)

mkdir -p "$WORK/probe"
if ! mount -t tmpfs -o size=1m tmpfs "$WORK/probe" 2>/dev/null; then
  echo "skip  mounting a tmpfs is not allowed here (needs root outside a restricted container)"
  exit 77
fi
umount "$WORK/probe"

TINY=$WORK/tiny.yaml
write_tiny_scene "$TINY"
cat >>"$TINY" <<'EOF2'
output:
  snapshot_interval: 0.005
  vtk: {enabled: false}
  checkpoint: {interval: 0.01, keep: 10}
EOF2
sed -e 's/duration: 0.01/duration: 1.5/' "$TINY" >"$WORK/long.yaml"
sed -i -e 's/interval: 0.01, keep: 10/interval: 0.002, keep: 3/' "$WORK/long.yaml"


# --- a disk that fills ----------------------------------------------------------
mkdir -p "$WORK/small"
mount -t tmpfs -o size=1500k tmpfs "$WORK/small"
sed -e 's/interval: 0.002, keep: 3/interval: 0.002, keep: 50/' "$WORK/long.yaml" >"$WORK/fill.yaml"
timeout 120 mpirun -np 2 "$SEEDDEM" run "$WORK/fill.yaml" --quiet --out "$WORK/small/out" \
  --set simulation.duration=0.05 >"$WORK/fill.out" 2>&1
code=$?
last=$(ls "$WORK/small/out/checkpoints" | grep '\.h5$' | sort | tail -1)
mkdir -p "$WORK/roomy/checkpoints"
cp "$WORK/small/out/checkpoints/$last" "$WORK/roomy/checkpoints/" 2>/dev/null
umount "$WORK/small"
if [ "$code" -eq 3 ] && grep -Eq "nearly full|No space left" "$WORK/fill.out"; then
  e2e_pass "full disk: exit 3: $(grep -Eo '(nearly full|No space left)[^;]*' "$WORK/fill.out" | head -1)"
else
  e2e_fail "full disk: exit $code, want 3 and a message" "$(tail -5 "$WORK/fill.out")"
fi
if timeout 120 mpirun -np 2 "$SEEDDEM" run "$WORK/fill.yaml" --quiet --out "$WORK/roomy" \
  --set simulation.duration=0.05 --restart "$WORK/roomy/checkpoints/$last" >"$WORK/roomy.out" 2>&1
then e2e_pass "full disk: the last checkpoint ($last) continues elsewhere"
else e2e_fail "full disk: restart from $last" "$(tail -5 "$WORK/roomy.out")"; fi

# --- the output file system turns read-only mid-run -------------------------------
SCENE=$WORK/ro.yaml
write_tiny_scene "$SCENE"
# Long enough that no machine finishes it before the remount below (a
# 1.2 s run ended first on a fast CI machine); the run stops itself with
# exit 3 at its first write after the remount.
sed -i -e 's/duration: 0.01/duration: 60/' "$SCENE"
cat >>"$SCENE" <<'EOF2'
output:
  snapshot_interval: 0.01
  vtk: {enabled: false}
  checkpoint: {interval: 0.1, keep: 3}
EOF2
mkdir -p "$WORK/ro"
mount -t tmpfs -o size=64m tmpfs "$WORK/ro"
"${MPI[@]}" "$SEEDDEM" run "$SCENE" --quiet --out "$WORK/ro/out" >"$WORK/ro.out" 2>&1 &
MPID=$!
wait_for_checkpoints "$WORK/ro/out" 1
sleep 0.3
# A remount to read-only fails (EBUSY) while a file is open for writing:
# retry until it hits a moment between two writes.
remounted=no
for _ in $(seq 1 1000); do
  mount -o remount,ro "$WORK/ro" 2>/dev/null && { remounted=yes; break; }
  sleep 0.01
done
if [ "$remounted" = no ]; then
  kill "$MPID" 2>/dev/null
  e2e_fail "read-only output mid-run: the tmpfs never remounted read-only (busy for 1000 tries)"
fi
timeout 120 tail --pid="$MPID" -f /dev/null
wait "$MPID"
code=$?
last=$(ls "$WORK/ro/out/checkpoints" | grep '\.h5$' | sort | tail -1)
mkdir -p "$WORK/ro2/checkpoints"
cp "$WORK/ro/out/checkpoints/$last" "$WORK/ro2/checkpoints/"
umount "$WORK/ro"
if [ "$code" -eq 3 ] && grep -Eqi "read-only|read only" "$WORK/ro.out" &&
  grep -q "the last complete checkpoint is" "$WORK/ro.out" &&
  checkpoint_ok "$WORK/ro2/checkpoints/$last" >/dev/null; then
  e2e_pass "read-only output mid-run: exit 3: $(grep -o 'error: writing output: [^;]*' "$WORK/ro.out" | head -1); $last intact"
else
  e2e_fail "read-only output mid-run: exit $code" "$(grep -i 'error\|read-only' "$WORK/ro.out" | head -8)"
fi

e2e_finish
