#!/usr/bin/env bash
# Where a step's time goes: perf (Debian linux-perf) samples the timed window
# only (perf --control fifo, enabled by seeddem_peer_bench --perf-ctl around
# the window, so settling and setup are not in the profile) of the vibrated
# bed on one rank, and prints the flat profile by function (self time).
# cpu-clock sampling, because virtual machines often lack hardware counters;
# DWARF call graphs, because the Release build omits frame pointers.
#
#   scaling/profile_step.sh --build BUILD [--n 5000] [--E 375e6] [--cycles 1] [--out DIR]
set -euo pipefail
BUILD=build N=5000 E=375e6 CYCLES=1 OUT=profile-out
source "$(dirname "$0")/common/profile_args.bash"
profile_args profile_step --cycles CYCLES "$@"
command -v perf >/dev/null || { echo "profile_step: perf missing (apt-get install linux-perf)" >&2; exit 1; }
mkdir -p "$OUT"
OUT=$(realpath "$OUT")
CTL=$OUT/perf.ctl
rm -f "$CTL"
mkfifo "$CTL"
echo "profile_step: N=$N E=$E cycles=$CYCLES, load $(cut -d' ' -f1 /proc/loadavg)"
# -D -1: start with sampling disabled; the benchmark enables it for the window.
perf record -e cpu-clock -F 1000 --call-graph=dwarf -D -1 --control "fifo:$CTL" \
  -o "$OUT/perf.data" -- "$EXE" --n "$N" --E "$E" --cycles "$CYCLES" \
  --json "$OUT/run.json" --perf-ctl "$CTL" 2>&1 | grep -v "^\[ perf record"
rm -f "$CTL"
echo
echo "Self time by function (window only):"
perf report -i "$OUT/perf.data" --no-children --sort symbol --stdio --percent-limit 0.5 \
  2>/dev/null | grep -E '^ +[0-9]' | sed 's/\[\.\] //' | tee "$OUT/profile_self.txt"
echo
echo "Inclusive time (children) of the step's phases:"
perf report -i "$OUT/perf.data" --children --sort symbol --stdio --percent-limit 2 \
  -g none 2>/dev/null | grep -E '^ +[0-9]' | sed 's/\[\.\] //' | tee "$OUT/profile_children.txt"
