#!/usr/bin/env bash
# The layering check can fail: on a small tree with one of each violation it
# exits 1 and names each (a folder including one above it, a header
# including HDF5, two modules including each other); a missing folder is
# exit 2.
#   bash check_layering_detects.sh <source-dir>
set -u
SRC=$1
CHECK=$SRC/tests/layering/check_layering.py
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
mkdir -p "$T/src/core" "$T/src/engine" "$T/src/io"
printf '#pragma once\n#include "engine/simulation.hpp"\n' >"$T/src/core/vec.hpp"
printf '#pragma once\n#include <hdf5.h>\n' >"$T/src/io/hdf5_output.hpp"
printf '#pragma once\n#include "engine/b.hpp"\n' >"$T/src/engine/a.hpp"
printf '#pragma once\n#include "engine/a.hpp"\n' >"$T/src/engine/b.hpp"
printf '#pragma once\n' >"$T/src/engine/simulation.hpp"
fails=0
out=$(/usr/bin/python3 "$CHECK" "$T/src")
rc=$?
[ "$rc" -eq 1 ] || { echo "FAIL: exit $rc on a tree with violations, expected 1"; fails=1; }
for re in "core/vec.hpp:2: core/ may not include engine/" "io/hdf5_output.hpp:2: a header includes hdf5.h" \
  "engine/a and engine/b include each other" "3 problem"; do
  grep -qF -- "$re" <<<"$out" || { echo "FAIL: output lacks '$re'"; fails=1; }
done
/usr/bin/python3 "$CHECK" "$T/nowhere" >/dev/null 2>&1
rc=$?
[ "$rc" -eq 2 ] || { echo "FAIL: exit $rc for a missing folder, expected 2"; fails=1; }
[ "$fails" -eq 0 ] && echo "ok: the layering check names all three violations and refuses a bad argument"
echo "$out"
exit "$fails"
