#!/usr/bin/env bash
# Quick start 2: set up, build, and run the whole test suite (unit, MPI on 2
# and 3 ranks, end-to-end) through ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# The skipped tests are counted and named at the end (a check that cannot
# run on this machine reports SKIPPED, exit 77, and must be visible).
log=$(mktemp)
status=0
ctest --preset release --timeout 900 -j2 2>&1 | tee "$log" || status=$?
skipped=$(grep -E '^[[:space:]]+[0-9]+ - .* \(Skipped\)$' "$log" |
  sed -E 's/^[[:space:]]+[0-9]+ - //; s/ \(Skipped\)$//' | paste -sd, - || true)
echo "skipped tests: $(printf '%s' "$skipped" | awk -F, 'NF {print NF; exit} END {if (!NR) print 0}')${skipped:+ ($skipped)}"
rm -f "$log"
exit "$status"
