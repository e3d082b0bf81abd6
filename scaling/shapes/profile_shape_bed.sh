#!/usr/bin/env bash
# Where a shaped-seed step goes (issue 19 item 1): perf (cpu-clock sampling)
# of a window of the 5000-seed bed of scaling/shapes/run_shape_bench.py,
# continued from its settled checkpoint, then the self time grouped by phase
# (scaling/shapes/profile_phases.py). Needs linux-perf.
#
#   scaling/shapes/profile_shape_bed.sh EXE BENCH_OUT VARIANT [T_END] [OUT]
#   e.g. scaling/shapes/profile_shape_bed.sh build/seeddem out/shape_bench ellipsoid 0.3455
# (BENCH_OUT: the --out of run_shape_bench.py (default --seed 1), which holds settle_VARIANT_s1/
# and inputs/bed_VARIANT.yaml; T_END 0.3455 = half a vibration cycle.)
set -euo pipefail
EXE=$(realpath "$1"); B=$(realpath "$2"); V=$3; TEND=${4:-0.3455}
OUT=${5:-$B/profile_${V}}
command -v perf >/dev/null || { echo "profile_shape_bed: perf missing (apt-get install linux-perf)" >&2; exit 1; }
rm -rf "$OUT"
cp -r "$B/settle_${V}_s1" "$OUT"
echo "profile_shape_bed: $V to t = $TEND s, load $(cut -d' ' -f1 /proc/loadavg)"
perf record -q -e cpu-clock -F 999 -o "$OUT/perf.data" -- "$EXE" run "$B/inputs/bed_${V}.yaml" \
  --out "$OUT" --quiet --restart "$OUT" --set simulation.duration="$TEND" --set simulation.seed=1 \
  --set output.snapshot_interval=1 --set output.checkpoint.interval=0 >"$OUT/run.log" 2>&1
perf report -i "$OUT/perf.data" --no-children --sort symbol --stdio --percent-limit 0.05 2>/dev/null |
  grep -E '^ +[0-9]' | sed 's/\[\.\] //; s/\[k\] //' >"$OUT/self.txt"
/usr/bin/python3 "$(dirname "$0")/profile_phases.py" "$OUT/self.txt" "$OUT/summary.json"
