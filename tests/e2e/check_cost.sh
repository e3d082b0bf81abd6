#!/usr/bin/env bash
# End-to-end: `seeddem check` prints the expected cost of the scene (issue
# 19 item 6): body-steps = bodies x steps, and core-hours at the measured
# rate of each insertion's shape from the one table
# src/core/measured_rates.hpp (read here, so re-measured numbers need no
# edit of this test); --ranks N adds the wall time at the assumed efficiency.
#   bash check_cost.sh <path-to-seeddem> <source-dir>
set -u
source "$(dirname "$0")/lib.bash"
e2e_init "$@"

TINY=$WORK/tiny.yaml
write_tiny_scene "$TINY"
RATES=$SRC/src/core/measured_rates.hpp

# table_rate SHAPE K: the us/body-step of that row of the table.
table_rate() {
  sed -nE "s/.*BodyStepRate\{RateShape::$1, $2, ([0-9.eE+-]+),.*/\1/p" "$RATES" | head -1
}
# value KEY FILE: what follows the key column of a check line.
value() { sed -nE "s/^  $1 +//p" "$2" | head -1; }

# check_cost LABEL FILE SHAPE K [CHECK-ARGS...]: one insertion of SHAPE (k
# sub-spheres): body-steps = particles x steps exactly, the table's rate for
# the shape, core-hours = body-steps x rate.
check_cost() {
  local label=$1 file=$2 shape=$3 k=$4
  shift 4
  local out=$WORK/$label.out problems=()
  if ! "$SEEDDEM" check "$file" "$@" >"$out" 2>&1; then
    e2e_fail "$label: check exits 0" "$(cat "$out")"
    return
  fi
  local n steps cost want_rate
  n=$(value particles "$out")
  steps=$(value steps "$out")
  cost=$(value "expected cost" "$out")
  want_rate=$(table_rate "$shape" "$k")
  [ -n "$want_rate" ] || problems+=("test bug: no $shape k = $k row in $RATES")
  /usr/bin/python3 - "$n" "$steps" "$cost" "$want_rate" "$shape" <<'EOF' >"$WORK/$label.py" 2>&1 ||
import re, sys
n, steps, cost, rate, shape = sys.argv[1:]
m = re.match(r"(\d+) body-steps, ~([0-9.e+-]+) core-hours at ([0-9.e+-]+) us/body-step "
             r"\((\w+)[^,]*, measured: scaling/shapes/README.md\)", cost)
assert m, "no cost line in the expected form: %r" % cost
body_steps, core_hours, used = int(m.group(1)), float(m.group(2)), float(m.group(3))
assert body_steps == int(n) * int(steps), "body-steps %d != %s x %s" % (body_steps, n, steps)
assert m.group(4) == shape, "shape %s, expected %s" % (m.group(4), shape)
assert abs(used - float(rate)) <= 1e-12, "rate %g, the table's %s" % (used, rate)
want = body_steps * float(rate) * 1e-6 / 3600
assert abs(core_hours - want) <= 0.05 * want, "core-hours %g, expected %g" % (core_hours, want)
print("%d bodies x %s steps = %d body-steps at %g us" % (int(n), steps, body_steps, used))
EOF
    problems+=("$(cat "$WORK/$label.py")")
  if [ ${#problems[@]} -eq 0 ]; then e2e_pass "$label: $cost"
  else e2e_fail "$label" "${problems[@]}" "$(cat "$out")"; fi
}

# --- spheres: the tiny scene, 50 x 350 = 17500 body-steps --------------------
check_cost spheres "$TINY" sphere 0
grep -qE "^  expected cost +17500 body-steps" "$WORK/spheres.out" &&
  e2e_pass "spheres: 50 bodies x 350 steps = 17500 body-steps" ||
  e2e_fail "spheres: 17500 body-steps" "$(cat "$WORK/spheres.out")"

# --- a true ellipsoid: the ellipsoid's rate ---------------------------------
sed -e 's/^    radius: 0.0018/    shape: {type: ellipsoid, semi_axes: [0.00285, 0.00155, 0.00135]}/' \
  -e 's/spacing: 0.004/spacing: 0.006/' "$TINY" >"$WORK/ellipsoid.yaml"
check_cost ellipsoid "$WORK/ellipsoid.yaml" ellipsoid 0
# and a measured clump, k = 9
sed -e 's/^    radius: 0.0018/    shape: {type: multisphere, semi_axes: [0.00285, 0.00155, 0.00135], spheres: 9}/' \
  -e 's/spacing: 0.004/spacing: 0.006/' "$TINY" >"$WORK/clump9.yaml"
check_cost clump9 "$WORK/clump9.yaml" multisphere 9

# --- --ranks N: wall hours = core-hours / (N x efficiency) --------------------
out=$WORK/ranks.out
if "$SEEDDEM" check "$WORK/ellipsoid.yaml" --ranks 4 >"$out" 2>&1 &&
  /usr/bin/python3 - "$(value "expected cost" "$out")" "$RATES" <<'EOF' >"$WORK/ranks.py" 2>&1
import re, sys
cost, rates = sys.argv[1], open(sys.argv[2]).read()
eff = float(re.search(r"kAssumedParallelEfficiency = ([0-9.]+);", rates).group(1))
m = re.search(r"~([0-9.e+-]+) core-hours .*; ~([0-9.e+-]+) wall hours on 4 ranks at ([0-9.]+) "
              r"efficiency$", cost)
assert m, "no wall hours on 4 ranks: %r" % cost
core, wall = float(m.group(1)), float(m.group(2))
assert float(m.group(3)) == eff, "efficiency %s, the table's %g" % (m.group(3), eff)
assert abs(wall - core / (4 * eff)) <= 0.06 * wall, "wall %g != %g / (4 x %g)" % (wall, core, eff)
EOF
then
  e2e_pass "--ranks 4: $(sed -nE 's/.*; (~.*)$/\1/p' "$out")"
else
  e2e_fail "--ranks 4" "$(cat "$WORK/ranks.py" 2>/dev/null)" "$(cat "$out")"
fi
"$SEEDDEM" check "$TINY" --ranks 0 >"$WORK/ranks0.out" 2>&1
rc=$?
[ $rc -eq 2 ] && e2e_pass "--ranks 0 refused (exit 2)" ||
  e2e_fail "--ranks 0 refused (exit $rc, want 2)" "$(cat "$WORK/ranks0.out")"

# --- mixed shapes: the sum over the insertions, an interpolated clump --------
# The tiny scene's insertion, plus 20 clumps of k = 7 above it (not in the
# table: interpolated between k = 5 and 9).
cp "$TINY" "$WORK/mixed.yaml"
sed -i -e 's/max: \[0.02, 0.02, 0.04\]/max: [0.02, 0.02, 0.02]/' "$WORK/mixed.yaml"
cat >>"$WORK/mixed.yaml" <<'EOF'
  - material: seed
    count: 20
    shape: {type: multisphere, semi_axes: [0.00285, 0.00155, 0.00135], spheres: 7}
    spacing: 0.006
    region:
      min: [-0.02, -0.02, 0.021]
      max: [0.02, 0.02, 0.04]
EOF
out=$WORK/mixed.out
if "$SEEDDEM" check "$WORK/mixed.yaml" >"$out" 2>&1 &&
  /usr/bin/python3 - "$out" "$(table_rate multisphere 5)" "$(table_rate multisphere 9)" \
    <<'EOF' >"$WORK/mixed.py" 2>&1
import re, sys
text = open(sys.argv[1]).read()
r5, r9 = float(sys.argv[2]), float(sys.argv[3])
steps = int(re.search(r"^  steps +(\d+)$", text, re.M).group(1))
total = re.search(r"^  expected cost +(\d+) body-steps, ~([0-9.e+-]+) core-hours \(the sum over "
                  r"the 2 insertions below\)$", text, re.M)
assert total, "no summed cost line"
parts = re.findall(r"^    insertion (\d) +(\d+) bodies x (\d+) steps = (\d+) body-steps, "
                   r"~([0-9.e+-]+) core-hours at ([0-9.e+-]+) us/body-step \((.*)\)$", text, re.M)
assert len(parts) == 2, "expected 2 insertion lines, got %r" % parts
assert [int(p[1]) for p in parts] == [50, 20], parts
for p in parts:
    assert int(p[2]) == steps and int(p[3]) == int(p[1]) * steps, p
assert int(total.group(1)) == (50 + 20) * steps, total.group(0)
want7 = r5 + (r9 - r5) * (7 - 5) / (9 - 5)
assert abs(float(parts[1][5]) - want7) <= 0.002 * want7, (parts[1][5], want7)
assert "multisphere k = 7, interpolated linearly in k between the measured k = 5 and 9" in parts[1][6]
assert parts[0][6].startswith("sphere, measured"), parts[0][6]
print("sum over 2 insertions, k = 7 at %s us" % parts[1][5])
EOF
then
  e2e_pass "mixed shapes: $(cat "$WORK/mixed.py")"
else
  e2e_fail "mixed shapes" "$(cat "$WORK/mixed.py" 2>/dev/null)" "$(cat "$out")"
fi

# --- the output volume and each STL's bounding box (issue 25) ---------------------
# The tiny scene: 50 particles, 350 steps; snapshots every 0.05 s (default)
# are first and last only (0.01 s run): 2 x 50 x 120 B; plus a mesh wall of
# the plate STL at scale 0.001 (an STL in mm shows as a 0.1 mm plate).
sed -e 's|^insertion:|  - name: plate\n    type: mesh\n    material: aluminium\n    file: '"$(cd "$SRC" && pwd)"'/tests/fuzz/corpus/stl/plate_ascii.stl\n    scale: 0.001\ninsertion:|' \
  "$TINY" >"$WORK/stl.yaml"
out=$WORK/stl.out
"$SEEDDEM" check "$WORK/stl.yaml" >"$out" 2>&1
if grep -qE '^  wall plate +.*plate_ascii.stl: 2 triangles, x -5e-05\.\.5e-05, y -5e-05\.\.5e-05, z 0\.\.0 m \(scale 0\.001; extent 0\.0001 m\)$' "$out"; then
  e2e_pass "check prints the STL's triangles and bounding box: $(grep 'wall plate' "$out" | sed 's/^ *//')"
else
  e2e_fail "check: the STL's bounding box" "$(cat "$out")"
fi
if grep -qE '^  expected output +about [0-9.e+-]+ MB: results\.h5 0\.012 MB \(2 snapshots, before compression\), VTK [0-9.e+-]+ MB \(2 frames\), checkpoints [0-9.e+-]+ MB \(1 kept of 1\)$' "$out"; then
  e2e_pass "check prints the output volume: $(grep 'expected output' "$out" | sed 's/^ *//')"
else
  e2e_fail "check: the expected output line" "$(grep 'expected output' "$out")"
fi
e2e_finish
