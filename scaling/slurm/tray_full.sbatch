#!/usr/bin/env bash
# SLURM batch template: the full vibrating tray of paper 000 (700 x 420 mm,
# E = 375 MPa) at one of the paper's loadings, inputs/tray_k{0.9,1.2,1.5}.yaml
# (about 98k, 131k, 163k seeds; 0.5 s settling + 10 s vibration).
#
# Sizing: kappa_0 = 1.2 is 130770 seeds x 3.15e6 steps = 4.1e11
# particle-steps. One core ran the vibrated bed at 375 MPa at ~1e7
# particle-steps/s (scaling/peer, 5k spheres, one rank, shared machine at load
# ~5), i.e. ~11 core-hours if a rank keeps that rate; the tray scene itself
# ran 8.0e6 per CPU-second (full tray at 5 MPa, session 4): ~14 core-hours. It adds the
# sensors and ground truth on top. The decomposition is in slabs along the
# tray's length (0.7 m); a slab must be at least one ghost layer
# (2 r_max + skin) thick, so at most ~190 ranks, and thin slabs make the halo
# (2 x ~4.5 mm of the slab) a large share of each rank's particles: 16-64
# ranks is the useful range (at 32 ranks each slab is 22 mm, ghosts ~40 % of
# owned). seeddem refuses a rank count that cannot tile the tray and names the
# largest usable one, before any work. With --set simulation.decomposition=rcb
# (boxes instead of slabs) any rank count tiles it and the halo is smaller;
# tray_loadings_array.sbatch runs all three loadings that way.
#
#   sbatch scaling/slurm/tray_full.sbatch                       # kappa_0 1.2, 32 ranks
#   KAPPA0=1.5 sbatch --ntasks=64 scaling/slurm/tray_full.sbatch
#   DURATION=1.5 sbatch scaling/slurm/tray_full.sbatch          # a short trial
#
#SBATCH --job-name=seeddem-tray-full
#SBATCH --ntasks=32
#SBATCH --cpus-per-task=1
#SBATCH --time=04:00:00
#SBATCH --mem-per-cpu=1G
#SBATCH --output=seeddem-tray-full-%j.log
# SIGTERM to the ranks 120 s before the time limit: they stop at the same
# step and write a final checkpoint (continue with --restart "$OUT").
#SBATCH --signal=TERM@120
set -euo pipefail

SEEDDEM_ROOT=${SEEDDEM_ROOT:-$SLURM_SUBMIT_DIR}     # the repository
SEEDDEM_BIN=${SEEDDEM_BIN:-$SEEDDEM_ROOT/build/seeddem}
KAPPA0=${KAPPA0:-1.2}          # g/cm2: 0.9, 1.2, 1.5 (paper 000)
SCENE=$SEEDDEM_ROOT/inputs/tray_k${KAPPA0}.yaml
OUT=${OUT:-$SLURM_SUBMIT_DIR/out/tray_k${KAPPA0}_${SLURM_JOB_ID}}
extra=()
[ -n "${DURATION:-}" ] && extra+=(--set "simulation.duration=$DURATION")

module load openmpi 2>/dev/null || true   # site-specific; Debian needs none
echo "tray_full: ${SLURM_NTASKS} ranks on ${SLURM_JOB_NUM_NODES} node(s), $SCENE -> $OUT"
"$SEEDDEM_BIN" check "$SCENE" "${extra[@]}"

# One rank per core, bound: an oversubscribed or unbound Open MPI rank yields
# or migrates and loses up to half its speed.
# (Launching with mpirun instead: export OMPI_MCA_odls_base_sigkill_timeout=30,
# since Open MPI gives its ranks 1 s from SIGTERM to SIGKILL by default.)
srun --cpu-bind=cores "$SEEDDEM_BIN" run "$SCENE" "${extra[@]}" --out "$OUT"

echo "tray_full: summary in $OUT/summary.json; with all three loadings done:"
echo "  $SEEDDEM_BIN analyze out/tray_k0.9_* out/tray_k1.2_* out/tray_k1.5_*"
