#!/usr/bin/env bash
# docs/input.md's "Complete example" is inputs/complete_example.yaml (issue
# 25 item 7: the documented example needed a funnel.stl that was not in the
# repository): the YAML block in the docs and the file are the same text,
# `seeddem check` accepts it (and names the STL's bounding box), and a
# short run of it (with the rotating funnel mesh) finishes.
#   bash complete_example.sh <path-to-seeddem> <source-dir>
set -u
source "$(dirname "$0")/lib.bash"
e2e_init "$@"
PY=/usr/bin/python3
EX=$SRC/inputs/complete_example.yaml

if $PY - "$SRC/docs/input.md" "$EX" <<'EOF2'
import sys
doc = open(sys.argv[1]).read()
a = doc.index("## Complete example")
a = doc.index("```yaml\n", a) + len("```yaml\n")
b = doc.index("```", a)
assert doc[a:b] == open(sys.argv[2]).read(), "docs/input.md's complete example and the file differ"
EOF2
then e2e_pass "docs/input.md's complete example is inputs/complete_example.yaml"
else e2e_fail "the complete example in the docs and inputs/complete_example.yaml differ"; fi

if "$SEEDDEM" check "$EX" >"$WORK/check.out" 2>&1 &&
  grep -q "wall funnel  *funnel.stl: 96 triangles, x -0.025..0.025, y -0.025..0.025, z 0.095..0.14 m" "$WORK/check.out"; then
  e2e_pass "check: $(grep 'wall funnel' "$WORK/check.out" | sed 's/  */ /g')"
else
  e2e_fail "check of the complete example" "$(tail -5 "$WORK/check.out")"
fi

if "$SEEDDEM" run "$EX" --quiet --out "$WORK/run" --set simulation.duration=0.02 >"$WORK/run.out" 2>&1 &&
  [ "$(json_get "$WORK/run/summary.json" metrics.particles)" = "1000.0" ]; then
  e2e_pass "the complete example runs (0.02 s, 1000 particles)"
else
  e2e_fail "run of the complete example" "$(tail -5 "$WORK/run.out")"
fi

e2e_finish
