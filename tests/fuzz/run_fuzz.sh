#!/usr/bin/env bash
# Runs the libFuzzer harnesses for SECONDS each, one after the other, on
# one core at nice 10, from the seed corpus (inputs/*.yaml, the tiny e2e
# scene, tests/fuzz/corpus/stl, tests/data/*.csv, tests/fuzz/corpus/checkpoint).
# New crashers go to tests/fuzz/regressions/.
#   bash tests/fuzz/run_fuzz.sh BUILD-FUZZ-DIR [SECONDS] ["scene stl doe_table checkpoint"]   (default 600, all)
set -u
build=$1
secs=${2:-600}
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
work=${FUZZ_WORK:-$build/fuzz-work}
mkdir -p "$work/corpus_scene" "$work/corpus_stl" "$work/corpus_doe_table" "$work/corpus_checkpoint" \
  "$here/regressions"
cp "$root"/inputs/*.yaml "$work/corpus_scene/"
source "$root/tests/e2e/lib.bash"
write_tiny_scene "$work/corpus_scene/tiny.yaml"
cp "$here"/corpus/stl/*.stl "$work/corpus_stl/"
cp "$root"/tests/data/*.csv "$work/corpus_doe_table/"
cp "$here"/corpus/checkpoint/* "$work/corpus_checkpoint/"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_ess_singleton_isolated=1
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1
for h in ${3:-scene stl doe_table checkpoint}; do
  echo "== fuzz_$h for $secs s"
  # -fork=1 with -ignore_*: one worker at a time (one core) that is
  # restarted after a crash, so one run collects every finding.
  nice -n 10 "$build/fuzz_$h" -fork=1 -ignore_crashes=1 -ignore_ooms=1 -ignore_timeouts=1 \
    -max_total_time="$secs" -timeout=20 -rss_limit_mb=2048 \
    -max_len=16384 -print_final_stats=1 -artifact_prefix="$here/regressions/${h}_" \
    "$work/corpus_$h" >"$work/fuzz_$h.log" 2>&1
  echo "   exit $?"
  grep -E '^#[0-9]+: cov: |^#[0-9]+ +(DONE|pulse|INITED)' "$work/fuzz_$h.log" | tail -2
  grep -E 'stat::number_of_executed_units|stat::peak_rss' "$work/fuzz_$h.log"
  grep -E 'ERROR: (AddressSanitizer|libFuzzer)|runtime error|deadly signal' "$work/fuzz_$h.log" | head -5
done
ls -la "$here/regressions/"
# Timeouts and slow units are not crashes: under ASan a full-scale scene
# (inputs/tray_k*.yaml: 130k-160k particles inserted) takes > 20 s to build
# while `seeddem check` does it in 1.3 s. They are moved to the work folder;
# only crashes and out-of-memory inputs stay as regressions.
mkdir -p "$work/not_crashes"
mv "$here"/regressions/scene_*timeout-* "$here"/regressions/*slow-unit-* "$work/not_crashes/" 2>/dev/null
ls "$here/regressions/"
