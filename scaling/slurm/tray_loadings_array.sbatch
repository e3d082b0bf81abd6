#!/usr/bin/env bash
# SLURM job array: paper 000's full tray at its three loadings
# (inputs/tray_k{0.9,1.2,1.5}.yaml: 98077 / 130770 / 163462 seeds; 700 x 420
# mm; E = 375 MPa; 0.5 s settling + 10 s vibration), one array task each,
# resubmittable: a task whose output folder holds a checkpoint continues it
# (--restart), so a run cut by the time limit is finished by submitting the
# same array again.
#
# Sizing (scaling/projection/projection.md, from measured phase profiles):
# with rcb boxes (simulation.decomposition: rcb, set below) 64 ranks are the
# sweet spot for spheres at 375 MPa; slabs stop at 700 mm / (2 r + skin) =
# 154 ranks for spheres. See that table for the wall time per simulated
# second at 16, 64 and 256 ranks and set --time from it (with a margin: the
# model is fitted on one 2-core machine).
#
#   sbatch scaling/slurm/tray_loadings_array.sbatch            # all three, 64 ranks each
#   sbatch --array=1 scaling/slurm/tray_loadings_array.sbatch  # kappa_0 1.2 only
#   sbatch --ntasks=128 scaling/slurm/tray_loadings_array.sbatch
#   SHAPE=ellipsoid sbatch --time=24:00:00 scaling/slurm/tray_loadings_array.sbatch
#   DURATION=1.5 sbatch scaling/slurm/tray_loadings_array.sbatch   # a short trial
#
# When all three are done:
#   build/seeddem analyze out/tray_array/k0.9 out/tray_array/k1.2 out/tray_array/k1.5
#
#SBATCH --job-name=seeddem-tray
#SBATCH --array=0-2
#SBATCH --ntasks=64
#SBATCH --cpus-per-task=1
#SBATCH --time=08:00:00
#SBATCH --mem-per-cpu=1G
#SBATCH --output=seeddem-tray-%A_%a.log
# SIGTERM to the ranks 120 s before the time limit: they stop at the same
# step and write a final checkpoint (the next submission continues it).
#SBATCH --signal=TERM@120
set -euo pipefail

SEEDDEM_ROOT=${SEEDDEM_ROOT:-$SLURM_SUBMIT_DIR}     # the repository
SEEDDEM_BIN=${SEEDDEM_BIN:-$SEEDDEM_ROOT/build/seeddem}
LOADINGS=(0.9 1.2 1.5)                              # kappa_0, g/cm2 (paper 000)
KAPPA0=${LOADINGS[${SLURM_ARRAY_TASK_ID:-1}]}
SCENE=${SCENE:-$SEEDDEM_ROOT/inputs/tray_k${KAPPA0}.yaml}   # or your own tray input
OUT=${OUT_ROOT:-$SLURM_SUBMIT_DIR/out/tray_array}/k${KAPPA0}${SHAPE:+_$SHAPE}
overrides=(--set simulation.decomposition=rcb)
[ -n "${DURATION:-}" ] && overrides+=(--set "simulation.duration=$DURATION")
# The ellipsoid is taller than the sphere of its volume: the walls of the
# shape study (scaling/tray_factors) are 125 mm.
[ "${SHAPE:-sphere}" = ellipsoid ] && overrides+=(--set tray.seed.shape=ellipsoid \
  --set tray.wall_height=0.125)

module load openmpi 2>/dev/null || true   # site-specific; Debian needs none
echo "tray k${KAPPA0}: ${SLURM_NTASKS} ranks on ${SLURM_JOB_NUM_NODES:-1} node(s), $SCENE -> $OUT"
"$SEEDDEM_BIN" check "$SCENE" "${overrides[@]}"

restart=()
if compgen -G "$OUT/checkpoints/*.h5" >/dev/null; then
  if [ -f "$OUT/summary.json" ]; then
    echo "tray k${KAPPA0}: already finished ($OUT/summary.json)"
    exit 0
  fi
  restart=(--restart "$OUT")
  echo "tray k${KAPPA0}: continuing the newest checkpoint in $OUT/checkpoints"
fi

# One rank per core, bound (an unbound or oversubscribed Open MPI rank
# yields or migrates and loses up to half its speed). With --restart the
# checkpoint's own --set overrides are applied again.
if [ ${#restart[@]} -gt 0 ]; then
  srun --cpu-bind=cores "$SEEDDEM_BIN" run "$SCENE" "${restart[@]}" --out "$OUT"
else
  srun --cpu-bind=cores "$SEEDDEM_BIN" run "$SCENE" "${overrides[@]}" --out "$OUT"
fi
echo "tray k${KAPPA0}: summary in $OUT/summary.json"
