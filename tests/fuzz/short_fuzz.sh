#!/usr/bin/env bash
# A short libFuzzer run of one harness (ctest: fuzz_short_scene,
# fuzz_short_stl, fuzz_short_doe_table, fuzz_short_checkpoint), from the
# seed corpus plus the kept regressions. Fails on any crash, sanitizer
# report (ASan, UBSan: -fno-sanitize-recover), abort (the harnesses abort
# on any exception that is not an input error: the CLI would exit 1 for a
# user's mistake), out-of-memory (> 2 GB RSS: the STL reader's old bug
# class) and timeout (an input that runs > 10 s is a hang: every count that
# sizes work is bounded by the input check, issue 23; the scene harness
# sets the check's memory bound, SEEDDEM_MEMORY_LIMIT, to 256 MB). Leaks
# are not checked (MPI, VTK and yaml-cpp keep allocations to exit).
# Fixed -seed: the same machine explores the same inputs first.
#   bash short_fuzz.sh scene|stl|doe_table|checkpoint FUZZ-BUILD-DIR SOURCE-DIR SECONDS
set -u
h=$1
bin=$2
src=$3
secs=$4
exe=$bin/fuzz_$h
[ -x "$exe" ] || { echo "FAIL: $exe not built (ctest fixture fuzz_build)"; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/corpus" "$work/artifacts" "$work/.ompi"
case $h in
  scene)
    # Every input file except the full-scale trays (130k-166k particles,
    # ~3 s per execution under ASan against milliseconds for the others,
    # which reach the same parser and validator: a 60-s run would spend
    # itself on their mutants).
    for f in "$src"/inputs/*.yaml; do
      case $(basename "$f") in tray_k*) ;; *) cp "$f" "$work/corpus/" ;; esac
    done
    source "$src/tests/e2e/lib.bash"
    write_tiny_scene "$work/corpus/tiny.yaml"
    ;;
  stl) cp "$src"/tests/fuzz/corpus/stl/*.stl "$work/corpus/" ;;
  doe_table) cp "$src"/tests/data/*.csv "$work/corpus/" ;;
  # Edit scripts for the harness's own valid checkpoints (fuzz_checkpoint.cpp).
  checkpoint) cp "$src"/tests/fuzz/corpus/checkpoint/* "$work/corpus/" ;;
  *) echo "unknown harness $h"; exit 1 ;;
esac
cp "$src"/tests/fuzz/regressions/"${h}"_* "$work/corpus/" 2>/dev/null
seeds=$(ls "$work/corpus" | wc -l)  # (fork mode adds what it finds to this folder)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_ess_singleton_isolated=1
export OMPI_MCA_orte_tmpdir_base=$work/.ompi
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1
"$exe" -seed=1 -fork=1 -ignore_timeouts=0 -ignore_ooms=0 -ignore_crashes=0 \
  -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -max_len=16384 -print_final_stats=1 \
  -artifact_prefix="$work/artifacts/" "$work/corpus" >"$work/log" 2>&1
code=$?
grep -E '^#[0-9]+: cov: ' "$work/log" | tail -1
grep -E 'stat::number_of_executed_units|stat::peak_rss' "$work/log"
found=$(ls "$work/artifacts" | grep -Ev '^slow-unit-' || true)
report=$(grep -E 'ERROR: AddressSanitizer|ERROR: LeakSanitizer|runtime error|deadly signal|out-of-memory|ALARM: working on the last Unit|not an input error|not an STL error|not a DoeInputError' "$work/log" | head -5)
if [ "$code" -ne 0 ] || [ -n "$found" ] || [ -n "$report" ]; then
  keep=$bin/short_fuzz_$h
  rm -rf "$keep" && mkdir -p "$keep" && cp -r "$work/artifacts" "$work/log" "$keep/"
  echo "FAIL: fuzz_$h found a bug in $secs s (libFuzzer exit $code)"
  grep -E -A25 '^==[0-9]+== ?ERROR|runtime error' "$work/log" | head -40
  echo "inputs: $keep/artifacts/ (${found:-none}); log: $keep/log"
  echo "reproduce: $exe $keep/artifacts/<file>; once fixed, keep the input as"
  echo "tests/fuzz/regressions/${h}_<what> (replayed by ctest -R fuzz_regressions)"
  exit 1
fi
echo "ok: fuzz_$h ran $secs s from $seeds seeds: no crash, sanitizer report, non-input exception, timeout or out-of-memory"
