#!/usr/bin/env bash
# End-to-end: every kind of bad input stops seeddem before any work with
# exit code 2 and a message naming the file, the line and the key (issue 2,
# item 5 and "Bad input"). Each case is a one-line edit of a tiny valid scene.
#   bash bad_input.sh <path-to-seeddem> <source-dir>
set -u
source "$(dirname "$0")/lib.bash"
e2e_init "$@"

TINY=$WORK/tiny.yaml
write_tiny_scene "$TINY"

# mutate NAME SED-SCRIPT: writes $WORK/NAME.yaml (tiny scene edited by sed)
# and prints its path.
mutate() {
  sed -e "$2" "$TINY" >"$WORK/$1.yaml"
  cmp -s "$TINY" "$WORK/$1.yaml" && { echo "test bug: '$2' changed nothing" >&2; exit 1; }
  echo "$WORK/$1.yaml"
}

# expect_bad LABEL FILE KEY LINE [REGEX ...] [-- SEEDDEM-ARGS ...]
# LINE is a line number, or "set" for a key that exists only through --set.
# With MODE=run the scene is run (into a fresh --out folder, which must not
# be created) instead of checked.
expect_bad() {
  local label=$1 file=$2 key=$3 line=$4
  shift 4
  local regexes=()
  while [ $# -gt 0 ] && [ "$1" != "--" ]; do regexes+=("$1"); shift; done
  [ "${1:-}" = "--" ] && shift
  local out=$WORK/$label.stdout err=$WORK/$label.stderr dir=$WORK/out_$label rc
  if [ "${MODE:-check}" = run ]; then
    "$SEEDDEM" run "$file" --out "$dir" "$@" >"$out" 2>"$err"
  else
    "$SEEDDEM" check "$file" "$@" >"$out" 2>"$err"
  fi
  rc=$?
  local problems=() loc
  [ "$rc" -eq 2 ] || problems+=("exit code $rc, expected 2")
  if [ -z "$line" ]; then
    problems+=("test bug: no line number to expect")
  elif [ "$line" = set ]; then
    loc="$file (from --set)"
  else
    loc="$file:$line:"
  fi
  [ -n "${loc:-}" ] && ! grep -qF -- "$loc" "$err" && problems+=("stderr does not name '$loc'")
  grep -qF -- "key '$key'" "$err" || problems+=("stderr does not name key '$key'")
  local re
  for re in "${regexes[@]}"; do
    grep -qE -- "$re" "$err" || problems+=("stderr does not match /$re/")
  done
  grep -q "valid scene" "$out" && problems+=("stdout claims a valid scene")
  [ -e "$dir" ] && problems+=("the output folder $dir was created")
  if [ ${#problems[@]} -eq 0 ]; then
    e2e_pass "$label: $(head -c 200 "$err")"
  else
    e2e_fail "$label" "${problems[@]}" "stderr: $(head -c 400 "$err")"
  fi
}

# The base scene itself must be valid, or every case below proves nothing.
if "$SEEDDEM" check "$TINY" >"$WORK/tiny.out" 2>&1; then
  e2e_pass "tiny scene is valid"
else
  e2e_fail "tiny scene is valid" "$(cat "$WORK/tiny.out")"
fi

# --- unknown (misspelt) keys: named, with the right key suggested ---------
f=$(mutate misspelt_required 's/youngs_modulus: 5.0e6/youngs_modulu: 5.0e6/')
e2e_bg expect_bad misspelt_required "$f" materials.0.youngs_modulu "$(line_of "$f" youngs_modulu:)" \
  "unknown key" "did you mean 'youngs_modulus'"
f=$(mutate misspelt_optional 's/thermo_interval:/thermo_intervall:/')
MODE=run e2e_bg expect_bad misspelt_optional "$f" scene.thermo_intervall \
  "$(line_of "$f" thermo_intervall:)" "did you mean 'thermo_interval'"
f=$(mutate misspelt_in_list 's/^    spacing: 0.004/    spacing: 0.004\n    jiter: 0.0001/')
e2e_bg expect_bad misspelt_in_list "$f" insertion.0.jiter "$(line_of "$f" jiter:)" \
  "did you mean 'jitter'"
f=$(mutate duplicate_key 's/^  seed: 7/  seed: 7\n  duration: 5/')
e2e_bg expect_bad duplicate_key "$f" simulation.duration "$(line_of "$f" "duration: 5")" \
  "given twice"

# --- wrong types and missing keys ------------------------------------------
f=$(mutate wrong_type_number '0,/density: 1080/s//density: heavy/')
e2e_bg expect_bad wrong_type_number "$f" materials.0.density "$(line_of "$f" "density: heavy")" \
  "expected a number"
f=$(mutate wrong_type_integer 's/count: 50/count: 50.5/')
e2e_bg expect_bad wrong_type_integer "$f" insertion.0.count "$(line_of "$f" "count: 50.5")" \
  "expected an integer"
f=$(mutate wrong_type_vector 's/gravity: \[0, 0, -9.81\]/gravity: down/')
e2e_bg expect_bad wrong_type_vector "$f" simulation.gravity "$(line_of "$f" "gravity: down")" \
  "three numbers"
f=$(mutate missing_required '/density: 1080/d')
e2e_bg expect_bad missing_required "$f" materials.0.density "$(line_of "$f" "- name: seed")" \
  "required key is missing"
f=$(mutate unknown_choice 's/method: lattice/method: hexagonal/')
e2e_bg expect_bad unknown_choice "$f" insertion.0.method "$(line_of "$f" "method: hexagonal")" \
  "not one of: lattice, random"

# --- non-physical values -----------------------------------------------------
for v in 0 -0.0018; do
  f=$(mutate "radius_$v" "s/radius: 0.0018/radius: $v/")
  MODE=run e2e_bg expect_bad "radius_$v" "$f" insertion.0.radius "$(line_of "$f" "radius: $v")" \
    "must be > 0"
done
f=$(mutate density_0 '0,/density: 1080/s//density: 0/')
e2e_bg expect_bad density_0 "$f" materials.0.density "$(line_of "$f" "density: 0")" "must be > 0"
for v in 0 1.5; do
  f=$(mutate "restitution_$v" "s/restitution: 0.42/restitution: $v/")
  e2e_bg expect_bad "restitution_$v" "$f" interactions.0.restitution \
    "$(line_of "$f" "restitution: $v")" 'outside \(0, 1\]'
done
f=$(mutate friction_negative 's/friction: 0.48/friction: -0.1/')
e2e_bg expect_bad friction_negative "$f" interactions.0.friction "$(line_of "$f" "friction: -0.1")" \
  'outside \[0,'
for v in 0.5 -1; do
  f=$(mutate "poisson_$v" "s/poisson: 0.25/poisson: $v/")
  e2e_bg expect_bad "poisson_$v" "$f" materials.0.poisson "$(line_of "$f" "poisson: $v")" \
    'outside \(-1, 0.5\)'
done

# --- the time step: refused above max_rayleigh_factor (0.5) unless forced ---
f=$(mutate dt_factor 's/rayleigh_factor: 0.2/rayleigh_factor: 0.6/')
MODE=run e2e_bg expect_bad dt_factor "$f" simulation.timestep.rayleigh_factor \
  "$(line_of "$f" "rayleigh_factor: 0.6")" "Rayleigh step" "force: true"
f=$(mutate dt_explicit 's/rayleigh_factor: 0.2/dt: 1.0e-4/')  # 0.70 x Rayleigh
e2e_bg expect_bad dt_explicit "$f" simulation.timestep.dt "$(line_of "$f" "dt: 1.0e-4")" "Rayleigh step"
f=$(mutate dt_both 's/rayleigh_factor: 0.2/rayleigh_factor: 0.2\n    dt: 1.0e-6/')
e2e_bg expect_bad dt_both "$f" simulation.timestep.dt "$(line_of "$f" "dt: 1.0e-6")" "not both"
f=$(mutate dt_forced 's/rayleigh_factor: 0.2/rayleigh_factor: 0.6\n    force: true/')
if "$SEEDDEM" check "$f" >"$WORK/dt_forced.out" 2>&1 && grep -q "0.6 x Rayleigh" "$WORK/dt_forced.out"
then
  e2e_pass "dt_forced: force: true accepts 0.6 x Rayleigh"
else
  e2e_fail "dt_forced: force: true accepts 0.6 x Rayleigh" "$(cat "$WORK/dt_forced.out")"
fi

# --- periodic axes: known names, at least two ghost layers long ------------
f=$(mutate periodic_axis 's/^    max: \[0.03, 0.03, 0.06\]/    max: [0.03, 0.03, 0.06]\n    periodic: [x, w]/')
e2e_bg expect_bad periodic_axis "$f" simulation.domain.periodic "$(line_of "$f" "periodic: [x, w]")" \
  "unknown axis 'w'"
# (a skin of 30 mm makes the ghost layer 33.6 mm: two exceed the 60 mm box)
f=$(mutate periodic_short 's/^  seed: 7/  seed: 7\n  skin: 0.03/; s/^    max: \[0.03, 0.03, 0.06\]/&\n    periodic: [x]/')
e2e_bg expect_bad periodic_short "$f" simulation.domain.periodic "$(line_of "$f" "periodic: [x]")" \
  "shorter than two ghost layers"

# --- the decomposition: slab or rcb ------------------------------------------
f=$(mutate decomposition_kind 's/^  seed: 7/  seed: 7\n  decomposition: brick/')
e2e_bg expect_bad decomposition_kind "$f" simulation.decomposition \
  "$(line_of "$f" "decomposition: brick")" "brick"

# --- unknown material names -----------------------------------------------
f=$(mutate unknown_material_insertion 's/  - material: seed/  - material: sed/')
e2e_bg expect_bad unknown_material_insertion "$f" insertion.0.material \
  "$(line_of "$f" "material: sed")" "unknown material 'sed'"
f=$(mutate unknown_material_wall 's/material: aluminium/material: steel/')
e2e_bg expect_bad unknown_material_wall "$f" walls.0.material "$(line_of "$f" "material: steel")" \
  "unknown material 'steel'"
f=$(mutate unknown_material_pair 's/materials: \[seed, seed\]/materials: [seed, sead]/')
e2e_bg expect_bad unknown_material_pair "$f" interactions.0.materials \
  "$(line_of "$f" "[seed, sead]")" "unknown material 'sead'"

# --- --set: misspelt keys and bad values ------------------------------------
e2e_bg expect_bad set_misspelt "$TINY" simulation.durration set "did you mean 'duration'" \
  -- --set simulation.durration=0.02
MODE=run e2e_bg expect_bad set_misspelt_list "$TINY" insertion.0.radiuss set "did you mean 'radius'" \
  -- --set insertion.0.radiuss=0.002
e2e_bg expect_bad set_bad_value "$TINY" insertion.0.radius "$(line_of "$TINY" "radius: 0.0018")" \
  "value from --set" "must be > 0" -- --set insertion.0.radius=-1
# Tabulated wall motion (issue 25): the CSV's line is named with the key.
printf 't,dx,dy,dz\n0,0,0,0\n0.01,0,0,0.001\n0.01,0,0,0.002\n' >"$WORK/motion_back.csv"
printf '0,0,0,0\n' >"$WORK/motion_one.csv"
printf '0,0,0,0\n0.01,0,zero,0\n' >"$WORK/motion_word.csv"
e2e_bg expect_bad motion_table_time "$TINY" walls.0.motion.table.file set \
  "motion_back.csv:4: time 0.010000 s does not follow" \
  -- --set "walls.0.motion={table: {file: $WORK/motion_back.csv}}"
e2e_bg expect_bad motion_table_rows "$TINY" walls.0.motion.table.file set "1 rows" \
  -- --set "walls.0.motion={table: {file: $WORK/motion_one.csv}}"
e2e_bg expect_bad motion_table_word "$TINY" walls.0.motion.table.file set "motion_word.csv:2: expected 4 numbers" \
  -- --set "walls.0.motion={table: {file: $WORK/motion_word.csv}}"
e2e_bg expect_bad motion_table_missing "$TINY" walls.0.motion.table.file set "cannot open" \
  -- --set "walls.0.motion={table: {file: $WORK/nowhere.csv}}"
e2e_bg expect_bad motion_table_and_sine "$TINY" walls.0.motion.table set "one of 'sine', 'linear' or 'table'" \
  -- --set "walls.0.motion={sine: {direction: [0, 0, 1], amplitude: 0.001, frequency: 10}, table: {file: $WORK/motion_one.csv}}"
# A size distribution from a table (issue 25): fractions that do not sum to
# 1, a fraction above 1, a row without its radius.
e2e_bg expect_bad psd_table_sum "$TINY" insertion.0.radius.table set "sum to 0.9" \
  -- --set 'insertion.0.radius={table: [{radius: 0.0015, mass_fraction: 0.5}, {radius: 0.002, mass_fraction: 0.4}]}'
e2e_bg expect_bad psd_table_fraction "$TINY" insertion.0.radius.table.1.mass_fraction set "1.5" \
  -- --set 'insertion.0.radius={table: [{radius: 0.0015, mass_fraction: 0.5}, {radius: 0.002, mass_fraction: 1.5}]}'
e2e_bg expect_bad psd_table_radius "$TINY" insertion.0.radius.table.0.radius set "" \
  -- --set 'insertion.0.radius={table: [{mass_fraction: 1.0}]}' 
# Factories (issue 25): insertion.1 inserts at a rate into a box, or
# through a face (FACE); what a factory refuses, by key.
FAC=$WORK/factory.yaml
write_tiny_scene "$FAC"
cat >>"$FAC" <<'EOF2'
  - material: seed
    radius: 0.0015
    region: {min: [-0.02, -0.02, 0.041], max: [0.02, 0.02, 0.049]}
    rate: {count_per_s: 500}
EOF2
FACE=$WORK/factory_face.yaml
write_tiny_scene "$FACE"
cat >>"$FACE" <<'EOF2'
  - material: seed
    radius: 0.0015
    face: {origin: [-0.02, -0.02, 0.049], edge_a: [0.04, 0, 0], edge_b: [0, 0.04, 0]}
    velocity: [0.3, 0, 0]
    rate: {count_per_s: 500}
EOF2
FL=$(line_of "$FAC" "rate: {count_per_s: 500}")
RL=$(line_of "$FAC" "region: {min: [-0.02, -0.02, 0.041]")
e2e_bg expect_bad factory_two_rates "$FAC" insertion.1.rate.count_per_s "$FL" \
  "exactly one of 'count_per_s' and 'mass_per_s'" -- --set insertion.1.rate.mass_per_s=0.01
e2e_bg expect_bad factory_end_before_start "$FAC" insertion.1.rate.end set "later than start" \
  -- --set insertion.1.rate.start=0.02 --set insertion.1.rate.end=0.015
e2e_bg expect_bad factory_region_and_face "$FAC" insertion.1.region "$RL" "either 'region'" \
  -- --set 'insertion.1.face={origin: [0, 0, 0.045], edge_a: [0.01, 0, 0], edge_b: [0, 0.01, 0]}'
e2e_bg expect_bad factory_after_the_run "$FAC" insertion.1.rate.start set "would insert nothing" \
  -- --set insertion.1.rate.start=0.5 --set insertion.1.rate.end=1.0
e2e_bg expect_bad factory_batch_too_full "$FAC" insertion.1.rate.count_per_s "$FL" "would fill" \
  -- --set insertion.1.rate.count_per_s=1e6
e2e_bg expect_bad factory_lattice_key "$FAC" insertion.1.method set "one-off insertion only" \
  -- --set insertion.1.method=random
e2e_bg expect_bad factory_no_interval "$FAC" insertion.1.rate.interval "$FL" "no default" \
  -- --set 'simulation.gravity=[0, 0, 0]'
e2e_bg expect_bad factory_outside_domain "$FAC" insertion.1.region "$RL" "outside simulation.domain" \
  -- --set 'insertion.1.region={min: [-0.02, -0.02, 0.05], max: [0.02, 0.02, 0.07]}'
e2e_bg expect_bad factory_face_along "$FACE" insertion.1.velocity "$(line_of "$FACE" "velocity: [0.3, 0, 0]")" \
  "velocity through its face"
e2e_bg expect_bad set_wrong_type "$TINY" simulation.duration "$(line_of "$TINY" "duration: 0.01")" \
  "value from --set" "expected a number" -- --set simulation.duration=abc
e2e_bg expect_bad set_malformed "$TINY" insertion.0.count set "malformed value" \
  -- --set "insertion.0.count=[1,"
e2e_bg expect_bad set_bad_index "$TINY" insertion.3.count set "not an index" \
  -- --set insertion.3.count=1
e2e_bg expect_bad set_empty "$TINY" simulation.duration set "empty" -- --set simulation.duration=

# --- malformed YAML ----------------------------------------------------------
f=$(mutate malformed_yaml 's/duration: 0.01/duration: 0.01: 3/')
"$SEEDDEM" check "$f" >"$WORK/malformed.out" 2>"$WORK/malformed.err"
rc=$?
if [ $rc -eq 2 ] && grep -qF "$f:$(line_of "$f" "duration: 0.01: 3"): malformed YAML" \
  "$WORK/malformed.err"; then
  e2e_pass "malformed_yaml: $(cat "$WORK/malformed.err")"
else
  e2e_fail "malformed_yaml (exit $rc, want 2 and file:line)" "$(cat "$WORK/malformed.err")"
fi

# --- STL meshes: missing, garbage, truncated, broken ASCII ------------------
mesh_scene() {  # mesh_scene NAME STL-FILE: the tiny scene plus a mesh floor
  sed -e "s|^walls:|walls:\n  - name: floor\n    type: mesh\n    material: aluminium\n    file: $2|" \
    "$TINY" >"$WORK/$1.yaml"
  echo "$WORK/$1.yaml"
}
f=$(mesh_scene stl_missing nothere.stl)
e2e_bg expect_bad stl_missing "$f" walls.0.file "$(line_of "$f" "file: nothere.stl")" "not found"
/usr/bin/python3 -c '
import random, sys
random.seed(1)
open(sys.argv[1], "wb").write(bytes(random.randrange(256) for _ in range(300)))' \
  "$WORK/garbage.stl"
f=$(mesh_scene stl_garbage garbage.stl)
MODE=run e2e_bg expect_bad stl_garbage "$f" walls.0.file "$(line_of "$f" "file: garbage.stl")" \
  "malformed STL"
/usr/bin/python3 -c '
import struct, sys
tri = struct.pack("<12fH", 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0)
open(sys.argv[1], "wb").write(b"\0" * 80 + struct.pack("<I", 2) + tri)' "$WORK/truncated.stl"
f=$(mesh_scene stl_truncated truncated.stl)
e2e_bg expect_bad stl_truncated "$f" walls.0.file "$(line_of "$f" "file: truncated.stl")" "malformed STL"
printf 'solid broken\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 oops\n' >"$WORK/broken.stl"
f=$(mesh_scene stl_broken_ascii broken.stl)
e2e_bg expect_bad stl_broken_ascii "$f" walls.0.file "$(line_of "$f" "file: broken.stl")" "malformed STL"

# --- insertion: zero particles, cannot fit, outside the domain, overlaps ----
f=$(mutate count_0 's/count: 50/count: 0/')
e2e_bg expect_bad count_0 "$f" insertion.0.count "$(line_of "$f" "count: 0")" "must be > 0"
sed -e '/^insertion:/,$d' "$TINY" >"$WORK/no_insertion.yaml"
echo "insertion: []" >>"$WORK/no_insertion.yaml"
f=$WORK/no_insertion.yaml
MODE=run e2e_bg expect_bad no_insertion "$f" insertion "$(line_of "$f" "insertion: []")" \
  "zero particles"
f=$(mutate cannot_fit 's/count: 50/count: 100000/')
MODE=run e2e_bg expect_bad cannot_fit "$f" insertion.0.region "$(line_of "$f" "    region:")" \
  "holds only [0-9]+ particles"
f=$(mutate region_too_small 's/max: \[0.02, 0.02, 0.04\]/max: [0.02, 0.02, 0.002]/')
e2e_bg expect_bad region_too_small "$f" insertion.0.region "$(line_of "$f" "    region:")" \
  "smaller than one particle"
f=$(mutate region_outside 's/max: \[0.02, 0.02, 0.04\]/max: [0.02, 0.02, 0.2]/')
e2e_bg expect_bad region_outside "$f" insertion.0.region "$(line_of "$f" "    region:")" \
  "outside simulation.domain"
f=$(mutate lattice_overlap 's/spacing: 0.004/spacing: 0.003/')
e2e_bg expect_bad lattice_overlap "$f" insertion.0.spacing "$(line_of "$f" "spacing: 0.003")" \
  "largest diameter"
f=$(mutate random_with_spacing 's/method: lattice/method: random/')
e2e_bg expect_bad random_with_spacing "$f" insertion.0.spacing "$(line_of "$f" "spacing: 0.004")" \
  "lattice only"

# --- shapes: the ellipsoid's aspect bound, clumps that cannot be fitted ----
# shape_scene NAME SHAPE: the tiny scene with `shape: SHAPE` for its radius
# (and a lattice pitch for bodies up to 3.3 mm long).
shape_scene() {
  mutate "$1" "s/^    radius: 0.0018/    shape: $2/; s/spacing: 0.004/spacing: 0.007/"
}
f=$(shape_scene ellipsoid_aspect '{type: ellipsoid, semi_axes: [0.0033, 0.0003, 0.0003]}')
e2e_bg expect_bad ellipsoid_aspect "$f" insertion.0.shape.semi_axes "$(line_of "$f" "shape:")" \
  "aspect ratio largest / smallest semi-axis 11 is above 10"
f=$(shape_scene ellipsoid_aspect_bound '{type: ellipsoid, semi_axes: [0.003, 0.0003, 0.0003]}')
if "$SEEDDEM" check "$f" >"$WORK/aspect_bound.out" 2>&1; then
  e2e_pass "ellipsoid_aspect_bound: an aspect ratio of exactly 10 is accepted"
else
  e2e_fail "ellipsoid_aspect_bound: an aspect ratio of exactly 10 is accepted" \
    "$(cat "$WORK/aspect_bound.out")"
fi
# A 10:1:1 needle as 1 sphere (10 % of its volume), or 2 (the chain takes odd counts).
f=$(shape_scene clump_needle_1 '{type: multisphere, semi_axes: [0.003, 0.0003, 0.0003], spheres: 1}')
e2e_bg expect_bad clump_needle_1 "$f" insertion.0.shape.spheres "$(line_of "$f" "shape:")" \
  "fills only 9.9 % of the ellipsoid's volume" "spheres: 51"
f=$(shape_scene clump_needle_2 '{type: multisphere, semi_axes: [0.003, 0.0003, 0.0003], spheres: 2}')
e2e_bg expect_bad clump_needle_2 "$f" insertion.0.shape.spheres "$(line_of "$f" "shape:")" \
  "odd number of spheres"
# 3:1:1 with 3 spheres: the tip spheres do not reach the middle one.
f=$(shape_scene clump_apart '{type: multisphere, semi_axes: [0.003, 0.001, 0.001], spheres: 3}')
e2e_bg expect_bad clump_apart "$f" insertion.0.shape.spheres "$(line_of "$f" "shape:")" \
  "fall apart into 3 pieces" "spheres: 7"
# Equal semi-axes: a chain of 5 is 5 spheres in one place.
f=$(shape_scene clump_sphere '{type: multisphere, semi_axes: [0.0015, 0.0015, 0.0015], spheres: 5}')
e2e_bg expect_bad clump_sphere "$f" insertion.0.shape.spheres "$(line_of "$f" "shape:")" \
  "5 of the 5 sub-spheres coincide" "spheres: 1"
# Triaxial fill: a spheroid (the rows coincide), a flat body (the rows never touch).
f=$(shape_scene clump_triaxial_spheroid \
  '{type: multisphere, semi_axes: [0.00285, 0.0014, 0.0014], spheres: 18, fill: triaxial}')
e2e_bg expect_bad clump_triaxial_spheroid "$f" insertion.0.shape.fill "$(line_of "$f" "shape:")" \
  "three distinct semi-axes" "use the chain"
f=$(shape_scene clump_triaxial_flat \
  '{type: multisphere, semi_axes: [0.003, 0.002, 0.0005], spheres: 18, fill: triaxial}')
e2e_bg expect_bad clump_triaxial_flat "$f" insertion.0.shape.fill "$(line_of "$f" "shape:")" \
  "fall apart" "fill: chain with spheres: 7"
# 100:1:1: no clump of either fill, and too long for the true ellipsoid.
f=$(shape_scene clump_no_fit '{type: multisphere, semi_axes: [0.003, 0.00003, 0.00003], spheres: 5}')
e2e_bg expect_bad clump_no_fit "$f" insertion.0.shape.semi_axes "$(line_of "$f" "shape:")" \
  "no clump of up to 51 sub-spheres" "aspect ratio 100" "at most 10"

# --- an output folder that cannot be written: exit 2, nothing left behind ---
: >"$WORK/a_file"
"$SEEDDEM" run "$TINY" --out "$WORK/a_file/out" >"$WORK/unwritable.out" 2>"$WORK/unwritable.err"
rc=$?
problems=()
[ $rc -eq 2 ] || problems+=("exit code $rc, expected 2")
grep -qF "$WORK/a_file/out" "$WORK/unwritable.err" || problems+=("stderr does not name the folder")
grep -q "cannot be written" "$WORK/unwritable.err" || problems+=("stderr does not say why")
[ -f "$WORK/a_file" ] && [ ! -s "$WORK/a_file" ] || problems+=("a_file was changed")
left=$(find "$WORK" \( -name 'summary.json*' -o -name 'thermo.csv*' -o -name '.seeddem*' \) | head -3)
[ -z "$left" ] || problems+=("left behind: $left")
grep -q "steps/s" "$WORK/unwritable.out" && problems+=("the run started")
if [ ${#problems[@]} -eq 0 ]; then
  e2e_pass "unwritable_out: $(cat "$WORK/unwritable.err")"
else
  e2e_fail "unwritable_out" "${problems[@]}" "stderr: $(cat "$WORK/unwritable.err")"
fi

# ... and a good motion table passes check, with a header and a comment.
printf '# the shake, mm\nt,dx,dy,dz\n0,0,0,0\n0.01,0,0,0.001\n0.02,0,0,0\n' >"$WORK/motion_ok.csv"
if "$SEEDDEM" check "$TINY" --set "walls.0.motion={table: {file: $WORK/motion_ok.csv}}" \
  >"$WORK/motion_ok.out" 2>&1; then
  e2e_pass "a motion table of 3 rows with a header and a comment passes check"
else
  e2e_fail "a good motion table" "$(tail -3 "$WORK/motion_ok.out")"
fi
e2e_finish
