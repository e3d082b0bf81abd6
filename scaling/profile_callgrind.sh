#!/usr/bin/env bash
# Where a step's instructions go: callgrind (Debian valgrind) counts the
# instructions of Simulation::step() only (--toggle-collect), on one rank,
# starting from a settled state saved once by seeddem_peer_bench
# --save-settled (so valgrind does not pay for the 0.35 s of settling).
# Instruction counts do not depend on the machine's load, unlike perf's
# cpu-clock samples (scaling/profile_step.sh), so a before/after delta can be
# measured on a busy shared machine. Prints the inclusive share of every
# function above 0.5 % of the window, and the total instructions.
#
#   scaling/profile_callgrind.sh --build BUILD [--n 40000] [--E 5e6] [--steps 800] [--out DIR]
# The state file DIR/settled_N_E.bin is reused when present (delete it after
# a change to the physics of settling).
set -euo pipefail
BUILD=build N=40000 E=5e6 STEPS=800 OUT=callgrind-out
source "$(dirname "$0")/common/profile_args.bash"
profile_args profile_callgrind --steps STEPS "$@"
command -v valgrind >/dev/null || { echo "profile_callgrind: valgrind missing (apt-get install valgrind)" >&2; exit 1; }
mkdir -p "$OUT"
OUT=$(realpath "$OUT")
STATE=$OUT/settled_${N}_${E}.bin
[ -f "$STATE" ] || "$EXE" --n "$N" --E "$E" --save-settled "$STATE"
TAG=${N}_${E}_${STEPS}
valgrind --tool=callgrind --collect-atstart=no --toggle-collect='seeddem::Simulation::step()' \
  --callgrind-out-file="$OUT/callgrind.$TAG" -- \
  "$EXE" --n "$N" --E "$E" --load-settled "$STATE" --window-steps "$STEPS" \
  --json "$OUT/run_$TAG.json" 2>"$OUT/valgrind_$TAG.log"
callgrind_annotate --inclusive=yes --threshold=99.5 "$OUT/callgrind.$TAG" 2>/dev/null |
  sed -n '/^Ir/,$p' | grep -E '^ *[0-9,]+ \(' | head -40 | tee "$OUT/profile_$TAG.txt"
