#!/usr/bin/env bash
# End-to-end: hostile input (issue 23). Each case was accepted, wrapped,
# looped, exhausted memory or ended as an internal error (exit 1) before;
# now each ends with exit 2 (input) or 3 (output) and a message naming the
# file and key, within a time bound (a hang fails: `timeout`) and, for the
# memory families, under a 4 GB address-space limit. Positive controls show
# that the limits do not refuse ordinary scenes.
#   bash hostile_input.sh <path-to-seeddem> <source-dir>
set -u
source "$(dirname "$0")/lib.bash"
e2e_init "$@"
TINY=$WORK/tiny.yaml
write_tiny_scene "$TINY"
RANDOM_SCENE=$WORK/random.yaml
grep -v 'spacing:' "$TINY" | sed -e 's/method: lattice/method: random/' >"$RANDOM_SCENE"

# refused LABEL CODE REGEX -- SEEDDEM-ARGS...: seeddem exits with CODE within
# 30 s and stderr matches REGEX. For `run`, add --out yourself.
refused() {
  local label=$1 want=$2 re=$3
  shift 4
  local err=$WORK/$label.err rc
  (ulimit -v 4000000; timeout 30 "$SEEDDEM" "$@" >"$WORK/$label.out" 2>"$err")
  rc=$?
  if [ "$rc" -eq "$want" ] && grep -qE -- "$re" "$err"; then
    e2e_pass "$label: exit $rc: $(grep -m1 error "$err" | cut -c1-220)"
  else
    e2e_fail "$label: exit $rc (want $want, 124 = timeout) or no /$re/" "$(head -c 400 "$err")"
  fi
}
# accepted LABEL -- SEEDDEM-ARGS...: exit 0 within 30 s.
accepted() {
  local label=$1
  shift 2
  if (ulimit -v 4000000; timeout 30 "$SEEDDEM" "$@" >"$WORK/$label.out" 2>&1); then
    e2e_pass "$label: accepted"
  else
    e2e_fail "$label: exit $?" "$(tail -3 "$WORK/$label.out")"
  fi
}

# --- integer overflow: step counts, intervals, counts -------------------------
e2e_bg refused duration_1e300 2 "simulation.duration.*more than the 1e\+12" -- \
  run "$TINY" --out "$WORK/o_dur" --set simulation.duration=1e300
e2e_bg refused dt_1e-300 2 "simulation.duration.*more than the 1e\+12" -- \
  check "$TINY" --set 'simulation.timestep={dt: 1.0e-300}'
e2e_bg refused youngs_1e-300 2 "simulation.duration.*shorter than one time step" -- \
  run "$TINY" --out "$WORK/o_E" --set materials.0.youngs_modulus=1e-300
e2e_bg refused keep_2_32 2 "checkpoint.keep.*outside \[1, 1000000\]" -- \
  check "$TINY" --set output.checkpoint.keep=4294967296
e2e_bg refused set_index_huge 2 "not an index of the list" -- \
  check "$TINY" --set insertion.99999999999999999999999.count=3
e2e_bg refused guards_interval_huge 2 "guards.interval.*outside" -- \
  check "$TINY" --set guards.interval=9223372036854775807
# An interval beyond the run: first and last snapshot only (1e29 s wrapped
# to "every step": 351 snapshots of a 350-step run).
snap() {
  if timeout 30 "$SEEDDEM" run "$TINY" --quiet --out "$WORK/o_snap" \
    --set output.snapshot_interval=1e29 >"$WORK/snap.out" 2>&1; then
    n=$(/usr/bin/python3 -c "import h5py,sys; print(len(h5py.File(sys.argv[1])['snapshots']))" \
      "$WORK/o_snap/results.h5")
    if [ "$n" = 2 ]; then e2e_pass "snapshot_interval 1e29: $n snapshots (first and last)"
    else e2e_fail "snapshot_interval 1e29: $n snapshots, want 2"; fi
  else e2e_fail "snapshot_interval 1e29: exit $?" "$(tail -3 "$WORK/snap.out")"; fi
}
e2e_bg snap

# --- unbounded work or memory ---------------------------------------------------
e2e_bg refused truncated_normal_tiny_acceptance 2 "insertion.0.radius.*of the normal distribution" -- \
  check "$TINY" --set 'insertion.0.radius={mean: 0.0018, std: 1.0e8, min: 0.001, max: 0.002}'
e2e_bg refused random_1e9 2 "insertion.0.region.*packs at most" -- \
  check "$RANDOM_SCENE" --set insertion.0.count=1000000000
e2e_bg refused lattice_1e12 2 "insertion.0.count.*GiB.*more than this machine" -- \
  check "$TINY" --set insertion.0.count=1000000000000 --set insertion.0.spacing=0.1 \
  --set 'insertion.0.region={min: [-9000, -9000, 0], max: [9000, 9000, 9000]}' \
  --set 'simulation.domain={min: [-9000, -9000, -1], max: [9000, 9000, 9001]}'
# SEEDDEM_MEMORY_LIMIT lowers the bound (a shared node): 40 particles need
# ~24 kB by the estimate, more than 10 kB.
memory_limit() {
  SEEDDEM_MEMORY_LIMIT=10000 refused memory_limit_env 2 \
    "insertion.0.count.*more than this machine's" -- check "$TINY" --set insertion.0.count=40
}
e2e_bg memory_limit
e2e_bg refused domain_beyond_10km 2 "simulation.domain.max.*within 10 km" -- \
  check "$TINY" --set 'simulation.domain.max=[1.0e300, 1, 1]'
e2e_bg refused yaml_alias_bomb 2 "expands to more than 1000000 YAML nodes" -- check "$TINY" --set \
  'scene.name=[&a [1,1,1,1,1,1,1,1,1,1],&b [*a,*a,*a,*a,*a,*a,*a,*a,*a,*a],&c [*b,*b,*b,*b,*b,*b,*b,*b,*b,*b],&d [*c,*c,*c,*c,*c,*c,*c,*c,*c,*c],&e [*d,*d,*d,*d,*d,*d,*d,*d,*d,*d],&f [*e,*e,*e,*e,*e,*e,*e,*e,*e,*e],&g [*f,*f,*f,*f,*f,*f,*f,*f,*f,*f],[*g,*g,*g,*g,*g,*g,*g,*g,*g,*g]]'
{ cat "$TINY"; echo "padding:"; for i in $(seq 1 90000); do echo "  - 1234567890123456789012345678901234567890123456789"; done; } >"$WORK/huge.yaml"
e2e_bg refused scene_file_over_4MiB 2 "huge.yaml: [0-9]+ bytes, more than the 4194304" -- check "$WORK/huge.yaml"
e2e_bg refused metering_segments_1e9 2 "metering.plate.segments.*outside \[12, 100000\]" -- \
  check "$SRC/inputs/metering_demo.yaml" --set metering.plate.segments=1000000000
e2e_bg refused tray_areas_1e5 2 "tray.ground_truth.areas_x.*outside \[2, 1000\]" -- \
  check "$SRC/tests/data/tray_tiny.yaml" --set tray.ground_truth.areas_x=100000
# A 10-particle lattice in a 2 km region listed 2 TB of lattice sites.
e2e_bg accepted lattice_10_in_2km -- check "$TINY" --set insertion.0.count=10 \
  --set 'insertion.0.region={min: [-1000, -1000, 0], max: [1000, 1000, 1000]}' \
  --set 'simulation.domain={min: [-1001, -1001, -1], max: [1001, 1001, 1001]}'

# --- internal errors for input problems -------------------------------------------
{ printf '? [a, b]\n: 1\n'; cat "$TINY"; } >"$WORK/nonscalar.yaml"
e2e_bg refused nonscalar_key 2 "nonscalar.yaml:1: a mapping key must be a plain name" -- \
  check "$WORK/nonscalar.yaml"
mkdir -p "$WORK/a_folder.yaml"
e2e_bg refused directory_as_scene 2 "a_folder.yaml: is a directory" -- check "$WORK/a_folder.yaml"
e2e_bg refused dev_zero_as_scene 2 "/dev/zero: not a regular file" -- check /dev/zero
doe_huge() {
  sed -e '0,/^1,-1,-1,-1,85.56/s//1,-1,-1,-1,1.0e308/' "$SRC/tests/data/paper001_table3.csv" \
    >"$WORK/table_huge.csv"
  refused doe_fit_1e308 2 "QI_O.*beyond 1e150" -- doe fit "$WORK/table_huge.csv" --response QI_O
}
e2e_bg doe_huge
# summary.json not writable when the run ends: exit 3 (docs/output.md), not 1.
summary_unwritable() {
  mkdir -p "$WORK/o_sum/summary.json.tmp"
  refused summary_not_writable 3 "results could not be written.*summary.json.tmp" -- \
    run "$TINY" --quiet --out "$WORK/o_sum"
}
e2e_bg summary_unwritable

# --- accepted where it must be refused -------------------------------------------
nan_stl() {
  printf 'solid t\nfacet normal 0 0 1\n outer loop\n  vertex 0 0 nan\n  vertex 0.01 0 0\n  vertex 0 0.01 0\n endloop\nendfacet\nfacet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 0.01 0 0\n  vertex 0 0.01 0\n endloop\nendfacet\nendsolid t\n' \
    >"$WORK/nan.stl"
  refused stl_nan_vertex 2 "walls.0.file.*nan.stl: triangle 1 has a vertex that is not finite" -- \
    check "$TINY" --set "walls.0={name: m, type: mesh, material: aluminium, file: $WORK/nan.stl}"
}
e2e_bg nan_stl
e2e_bg refused scene_name_dotdot 2 "scene.name.*is not a plain name" -- \
  run "$TINY" --out "$WORK/o_n1" --set 'scene.name=../escape'
e2e_bg refused scene_name_absolute 2 "scene.name.*is not a plain name" -- \
  run "$TINY" --out "$WORK/o_n2" --set "scene.name=$WORK/escape"

# --- signals: seen within a bounded time whatever guards.interval is -------------
# With guards.interval 10^8 the SIGTERM used to wait for the end of the run.
# Now the ranks look for it about every 0.1 s of estimated wall time.
late_signal() {  # late_signal LABEL WANT-EXIT LAUNCHER...
  local label=$1 want=$2
  shift 2
  local dir=$WORK/o_sig_$label
  sed -e 's/duration: 0.01/duration: 60/' "$TINY" >"$WORK/sig_$label.yaml"
  printf 'guards: {interval: 100000000}\noutput: {vtk: {enabled: false}}\n' >>"$WORK/sig_$label.yaml"
  OMPI_MCA_odls_base_sigkill_timeout=5 "$@" "$SEEDDEM" run "$WORK/sig_$label.yaml" --out "$dir" \
    >"$WORK/sig_$label.out" 2>&1 &
  local pid=$!
  for _ in $(seq 1 300); do [ -e "$dir/results.h5" ] && break; sleep 0.1; done
  sleep 1
  local t0
  t0=$(date +%s%N)
  kill -TERM "$pid"
  wait "$pid"
  local rc=$? took
  took=$((($(date +%s%N) - t0) / 1000000))  # ms
  # Under mpirun: Open MPI forwards SIGTERM after its grace (5 s here) and
  # exits 1 itself, printing the ranks' "exit code 143" (docs/output.md).
  if [ "$rc" -eq "$want" ] && grep -q "stopped by signal 15" "$WORK/sig_$label.out" &&
    { [ "$want" = 143 ] || grep -q "exit code 143" "$WORK/sig_$label.out"; } &&
    grep -q "final checkpoint: " "$WORK/sig_$label.out" && [ "$took" -lt 10000 ]; then
    e2e_pass "SIGTERM with guards.interval 1e8 ($label): exit $rc after $took ms, $(grep -o 'final checkpoint: .*' "$WORK/sig_$label.out")"
  else
    e2e_fail "SIGTERM with guards.interval 1e8 ($label): exit $rc (want $want) after $took ms" \
      "$(tail -4 "$WORK/sig_$label.out")"
  fi
}
late_signal singleton 143
late_signal mpirun_2_ranks 1 mpirun -np 2

# --- positive controls: the limits leave ordinary scenes alone -------------------
e2e_bg accepted truncated_normal_ordinary -- check "$TINY" \
  --set 'insertion.0.radius={mean: 0.0018, std: 0.0002, min: 0.0015, max: 0.002}'
e2e_bg accepted random_ordinary -- check "$RANDOM_SCENE"
e2e_bg accepted scene_name_with_dots -- check "$TINY" --set scene.name=tray_k0.9-run_2
e2e_collect
[ -e "$WORK/escape" ] && e2e_fail "a scene name wrote outside the output folder: $WORK/escape"
e2e_finish
