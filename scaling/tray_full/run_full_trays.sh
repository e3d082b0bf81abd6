#!/usr/bin/env bash
# The paper's full-size tray (700 x 420 mm, 60 mm sensors, the three loadings of
# inputs/tray_k{0.9,1.2,1.5}.yaml) with the seeds softened to E = 5 MPa so that
# it runs on a workstation: 0.3 s settling + 2.7 s vibration (30 cycles),
# statistics from 0.8 s. One rank per loading (each run keeps one core busy
# for 20-40 min on this machine); then Table 1 pooled over the loadings and the
# sensors' bias against the seed mass above them.
#
#   bash scaling/tray_full/run_full_trays.sh BUILD OUT [KAPPAS]
#   e.g. bash scaling/tray_full/run_full_trays.sh build out/tray_full "0.9 1.2 1.5"
set -euo pipefail
BUILD=${1:-build}
OUT=${2:-out/tray_full}
KAPPAS=${3:-0.9 1.2 1.5}
SRC=$(cd "$(dirname "$0")/../.." && pwd)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mkdir -p "$OUT"
for k in $KAPPAS; do
  [ -f "$OUT/k$k/summary.json" ] && continue
  "$BUILD/seeddem" run "$SRC/inputs/tray_k$k.yaml" --quiet \
    --set materials.0.youngs_modulus=5e6 --set simulation.duration=3.0 --set tray.settle_time=0.3 \
    --set tray.interference.interval=0.3 --set tray.pipeline.warmup=0.5 \
    --set tray.pipeline.cycle_memory=0.3 --set output.vtk.enabled=false \
    --set output.snapshot_interval=0.25 --set output.checkpoint.interval=0.5 \
    --set tray.output_dir="$OUT/k$k/tray" --out "$OUT/k$k" >"$OUT/k$k.log" 2>&1 &
done
wait
dirs=()
for k in $KAPPAS; do
  dirs+=("$OUT/k$k")
  /usr/bin/python3 "$SRC/postprocess/tray_sensor_bias.py" "$OUT/k$k/results.h5" | tee "$OUT/k$k/sensor_bias.md"
done
"$BUILD/seeddem" analyze "${dirs[@]}" | tee "$OUT/table1_pooled.txt"
