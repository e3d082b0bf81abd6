#!/usr/bin/env bash
# End-to-end: a checkpoint is validated before a restart uses it, and it
# must belong to the run the command describes (issue 23, checkpoint half).
#  - a good checkpoint of the tiny scene, written with a --set override;
#  - positive controls (1 and 2 ranks): the untouched checkpoint continues
#    with exit 0, with the checkpoint's overrides applied again when the
#    command gives none; a file of any name is used as given;
#  - broken variants crafted with h5py (truncated history dataset, 1-D x,
#    material 99, duplicate and negative gid, inconsistent particles
#    attribute, negative step, NaN position, time/step mismatch, wrong
#    attribute type) and another scene (name, gravity, input text,
#    overrides): exit 2 on 1 and 2 ranks, naming the checkpoint and the
#    dataset or key, within a time limit (no hang);
#  - --restart-anyway continues another scene with a warning; particle
#    count still refused;
#  - --restart DIR:STEP with STEP beyond 64 bits, negative or not a number:
#    exit 2 (was "fatal: stoll", exit 1).
#   bash checkpoint_validation.sh <path-to-seeddem> <source-dir>
set -u
source "$(dirname "$0")/lib.bash"
e2e_init "$@"
PY=/usr/bin/python3

TINY=$WORK/tiny.yaml
write_tiny_scene "$TINY"
# 150 particles in layers (the tiny scene's 50 are one layer, never touching
# each other): at the t = 0.04 s checkpoint they rest on the floor and on
# each other (50 pair and 100 wall springs).
sed -i -e 's/duration: 0.01/duration: 0.05/' -e 's/count: 50/count: 150/' "$TINY"
cat >>"$TINY" <<'EOF2'
output:
  snapshot_interval: 0.05
  vtk: {enabled: false}
  checkpoint: {interval: 0.04, keep: 10}
EOF2
N=150
# An override of the physics (not one a restart may change): the restart
# must apply it again (issue 23: --restart dropped --set).
OV=(--set interactions.0.friction=0.4)

if timeout 120 "$SEEDDEM" run "$TINY" "${OV[@]}" --quiet --out "$WORK/base" >"$WORK/base.out" 2>&1; then
  e2e_pass "the base run (1 rank, ${OV[*]})"
else
  e2e_fail "the base run exits 0" "$(tail -20 "$WORK/base.out")"
  e2e_finish
  exit 1
fi
CK=$(ls "$WORK/base/checkpoints" | grep '\.h5$' | sort | head -1)  # t = 0.04 s
CK=$WORK/base/checkpoints/$CK
# The variants need contacts in the checkpoint (a history to truncate).
read -r NPAIR NWALL < <($PY -c "
import h5py, sys
f = h5py.File(sys.argv[1], 'r')
print(f['history/pair/keys'].shape[0], f['history/wall/keys'].shape[0])" "$CK")
if [ "${NPAIR:-0}" -gt 1 ] && [ "${NWALL:-0}" -gt 1 ]; then
  e2e_pass "the checkpoint $(basename "$CK") holds $NPAIR pair and $NWALL wall springs"
else
  e2e_fail "the checkpoint has too few springs to truncate (pair ${NPAIR:-?}, wall ${NWALL:-?})"
fi

# run_restart NP OUTDIR ARGS...: seeddem run of the tiny scene on NP ranks
# (1: a singleton), 90 s at most (a hang is exit 124).
run_restart() {
  local np=$1 out=$2
  shift 2
  if [ "$np" -eq 1 ]; then
    timeout 90 "$SEEDDEM" run "$TINY" --out "$out" "$@"
  else
    timeout 90 mpirun -np "$np" "$SEEDDEM" run "$TINY" --out "$out" "$@"
  fi
}

# slug TEXT: TEXT as a file name.
slug() { printf '%s' "$1" | tr -c 'A-Za-z0-9' '_'; }

# refused LABEL NP WANT CHECKPOINT [ARGS...]: exit 2, the message names the
# checkpoint file and WANT (a dataset or key).
refused() {
  local label=$1 np=$2 want=$3 ck=$4
  shift 4
  local out=$WORK/refused_$(slug "$label")_$np
  run_restart "$np" "$out" --quiet --restart "$ck" "$@" >"$out.log" 2>&1
  local code=$?
  if [ "$code" -eq 2 ] && grep -qF -- "$want" "$out.log" && grep -qF -- "$ck" "$out.log" &&
    ! grep -q "fatal" "$out.log"; then
    e2e_pass "np $np: $label: exit 2: $(grep -F -- "$want" "$out.log" | head -1 | cut -c1-200)"
  else
    e2e_fail "np $np: $label: exit $code, want 2 naming '$want' and $ck" "$(head -c 2000 "$out.log")"
  fi
}

# accepted LABEL NP WANT ARGS...: exit 0, WANT in the output ("" for none).
accepted() {
  local label=$1 np=$2 want=$3
  shift 3
  local out=$WORK/accepted_$(slug "$label")_$np
  rm -rf "$out"
  run_restart "$np" "$out" "$@" >"$out.log" 2>&1
  local code=$?
  if [ "$code" -eq 0 ] && { [ -z "$want" ] || grep -qF -- "$want" "$out.log"; } &&
    [ -f "$out/summary.json" ]; then
    e2e_pass "np $np: $label: exit 0${want:+, says '$want'}"
  else
    e2e_fail "np $np: $label: exit $code, want 0${want:+ and '$want'}" "$(tail -c 2000 "$out.log")"
  fi
}

# --- the broken variants ------------------------------------------------------
V=$WORK/variants
mkdir -p "$V"
if $PY - "$CK" "$V" <<'EOF2'
import shutil, sys
import h5py, numpy as np
src, out = sys.argv[1], sys.argv[2]

def variant(name, edit):
    path = "%s/checkpoint_%s.h5" % (out, name)
    shutil.copy(src, path)
    with h5py.File(path, "r+") as f:
        edit(f)

def replace(f, name, data):
    del f[name]
    f[name] = data

def truncate_xi(f):  # the history read past its end: garbage springs
    replace(f, "history/pair/xi", f["history/pair/xi"][:-1])
variant("truncated_xi", truncate_xi)
def truncate_wall_xi(f):
    replace(f, "history/wall/xi", f["history/wall/xi"][:1])
variant("truncated_wall_xi", truncate_wall_xi)
variant("x_1d", lambda f: replace(f, "particles/x", f["particles/x"][:, 0].copy()))
def material99(f):
    m = f["particles/material"][:]; m[7] = 99; replace(f, "particles/material", m)
variant("material99", material99)
def dup_gid(f):
    g = f["particles/gid"][:]; g[1] = g[0]; replace(f, "particles/gid", g)
variant("duplicate_gid", dup_gid)
def neg_gid(f):
    g = f["particles/gid"][:]; g[2] = -4; replace(f, "particles/gid", g)
variant("negative_gid", neg_gid)
def big_gid(f):
    g = f["particles/gid"][:]; g[3] = 150; replace(f, "particles/gid", g)
variant("gid_beyond_inserted", big_gid)
def particles_attr(f):  # lost_particles = inserted - particles became -1e12
    f.attrs["particles"] = np.int64(10**12)
variant("particles_attr", particles_attr)
variant("particles_attr_149", lambda f: f.attrs.__setitem__("particles", np.int64(149)))
def neg_step(f):  # tripped the fault hook: "injected fault at step -1", exit 1
    f.attrs["step"] = np.int64(-1)
variant("negative_step", neg_step)
variant("step_time_mismatch", lambda f: f.attrs.__setitem__("step", np.int64(f.attrs["step"] + 40)))
variant("float_step", lambda f: f.attrs.__setitem__("step", np.float64(f.attrs["step"])))
def nan_x(f):
    x = f["particles/x"][:]; x[5, 2] = np.nan; replace(f, "particles/x", x)
variant("nan_position", nan_x)
def nan_v(f):
    v = f["particles/v"][:]; v[4, 0] = np.inf; replace(f, "particles/v", v)
variant("inf_velocity", nan_v)
variant("zero_dt", lambda f: f.attrs.__setitem__("dt", 0.0))
def pair_key(f):
    k = f["history/pair/keys"][:]; k[0, 1] = 10**9; replace(f, "history/pair/keys", k)
variant("pair_key_range", pair_key)
def thermo_short(f):
    replace(f, "series/thermo/wall_force", f["series/thermo/wall_force"][:-1])
variant("thermo_short", thermo_short)
def wall_pose(f):
    p = f["walls/pose"][:]; p[0, 0] = 2.0; replace(f, "walls/pose", p)
variant("wall_pose", wall_pose)
# Another scene: h5py writes these strings variable-length (read as well).
variant("other_scene_name", lambda f: f.attrs.__setitem__("scene_name", "hopper"))
variant("other_gravity", lambda f: f.attrs.__setitem__("gravity", np.array([0.0, 0.0, -1.62])))
def other_domain(f):
    d = f.attrs["domain"].copy(); d[5] = 0.08; f.attrs["domain"] = d
variant("other_domain", other_domain)
def other_overrides(f):
    f.attrs["input_overrides"] = np.bytes_(b"interactions.0.friction=0.3\n")
variant("other_overrides", other_overrides)
def other_text(f):
    t = f.attrs["input_scene"]
    t = t.decode() if isinstance(t, bytes) else str(t)
    f.attrs["input_scene"] = np.bytes_(t.replace("seed: 7", "seed: 8").encode())
variant("other_input_text", other_text)
print("variants written")
EOF2
then e2e_pass "h5py wrote the broken variants"
else e2e_fail "h5py could not write the variants"; fi

# --- positive controls ----------------------------------------------------------
# The untouched checkpoint, no --set: the checkpoint's override applies again
# (summary.json records it) and the run continues to the end.
for np in 1 2; do
  accepted "untouched" "$np" \
    "applying the --set overrides of the checkpoint's run: --set interactions.0.friction=0.4" \
    --restart "$CK"
  ov=$(json_get "$WORK/accepted_untouched_$np/summary.json" overrides 2>/dev/null)
  case $ov in
    *interactions.0.friction=0.4*) e2e_pass "np $np: summary.json records the re-applied override ($ov)" ;;
    *) e2e_fail "np $np: summary.json overrides: '$ov'" ;;
  esac
done
accepted "untouched checkpoint, the same --set" 2 "" --quiet --restart "$CK" "${OV[@]}"
# What a restart may change: the duration (extends the run), guards, output.
accepted "a longer duration" 1 "simulation.duration" --restart "$CK" "${OV[@]}" \
  --set simulation.duration=0.03
# A file the user names is the checkpoint, whatever its name: it is used,
# not replaced by the newest checkpoint of the folder it lies in (the older
# binary took base/checkpoints' newest for base/mine.h5).
cp "$CK" "$WORK/base/mine.h5"
accepted "a checkpoint named mine.h5" 1 "continuing from $WORK/base/mine.h5 at step" \
  --restart "$WORK/base/mine.h5"
from=$(json_get "$WORK/accepted_$(slug "a checkpoint named mine.h5")_1/summary.json" restarted_from 2>/dev/null)
if [ "$from" = "$WORK/base/mine.h5" ]; then e2e_pass "restarted_from is the named file"
else e2e_fail "restarted_from is '$from', want $WORK/base/mine.h5"; fi
# The folder: its newest complete checkpoint, said so.
accepted "the output folder" 1 "(the newest complete checkpoint of $WORK/base)" \
  --restart "$WORK/base"

# --- broken checkpoints: exit 2 naming the dataset, on 1 and 2 ranks -----------
check_variant() {  # NAME WANT
  for np in 1 2; do refused "$1" "$np" "$2" "$V/checkpoint_$1.h5"; done
}
check_variant truncated_xi "/history/pair/xi"
check_variant truncated_wall_xi "/history/wall/xi"
check_variant x_1d "/particles/x: has shape ($N,), expected ($N, 3)"
check_variant material99 "/particles/material: row 7 is material 99 of 2"
check_variant duplicate_gid "/particles/gid: global id"
check_variant negative_gid "/particles/gid: row 2 is -4"
check_variant gid_beyond_inserted "/particles/gid: row 3 is $N"
check_variant particles_attr "attribute particles"
check_variant particles_attr_149 "/particles/gid: has 150 rows, expected 149"
check_variant negative_step "attribute step: -1 is negative"
check_variant step_time_mismatch "attribute time"
check_variant float_step "attribute step: is not an integer"
check_variant nan_position "/particles/x: row 5 column 2 is nan"
check_variant inf_velocity "/particles/v: row 4 column 0 is inf"
check_variant zero_dt "attribute dt"
check_variant pair_key_range "/history/pair/keys: row 0"
check_variant thermo_short "/series/thermo/wall_force"
check_variant wall_pose "/walls/pose: row 0"
# Another scene or other overrides: exit 2 listing the difference.
check_variant other_scene_name "scene name 'hopper' in the checkpoint, 'tiny' in the input"
check_variant other_gravity "gravity (0, 0, -1.62)"
check_variant other_domain "domain (-0.03, -0.03, -0.005) - (0.03, 0.03, 0.08) m in the checkpoint"
check_variant other_input_text "simulation.seed: '8' in the checkpoint's run, '7' now"
for np in 1 2; do
  refused "the command's overrides differ" "$np" \
    "--set interactions.0.friction: '0.4' in the checkpoint's run, '0.3' in this command" \
    "$CK" --set interactions.0.friction=0.3
done
refused "the checkpoint's overrides differ (edited)" 1 \
  "--set interactions.0.friction: '0.3' in the checkpoint's run, '0.4' in this command" \
  "$V/checkpoint_other_overrides.h5" "${OV[@]}"
refused "the input file differs" 2 "simulation.gravity: [0, 0, -9.81] in the checkpoint's run" \
  "$CK" --set "simulation.gravity=[0, 0, -3]"
# --restart-anyway: continues with a warning listing the differences...
accepted "--restart-anyway with another gravity" 2 \
  "warning: --restart-anyway: continuing" --quiet --restart "$CK" --restart-anyway \
  --set "simulation.gravity=[0, 0, -3]"
accepted "--restart-anyway with another scene name" 1 "scene name 'hopper'" --quiet \
  --restart "$V/checkpoint_other_scene_name.h5" --restart-anyway
# ... but not what cannot work (particle count).
refused "--restart-anyway, other particle count" 2 \
  "150 particles inserted in the checkpoint's run, 27 by the input" "$CK" --restart-anyway \
  --set insertion.0.count=27

# --- --restart arguments --------------------------------------------------------
for np in 1 2; do
  refused "STEP beyond 64 bits" "$np" "'99999999999999999999' is not a step number" \
    "$WORK/base:99999999999999999999"
done
refused "negative STEP" 1 "'-3' is not a step number" "$WORK/base:-3"
refused "STEP not a number" 1 "'abc' is not a step number" "$WORK/base:abc"
refused "STEP with a checkpoint file" 1 "STEP goes with results.h5 or an output folder" \
  "$CK:100"
refused "no checkpoint of that STEP" 1 "no checkpoint of step 5" "$WORK/base:5"
# A file that is not a checkpoint: refused, never replaced by another.
cp "$WORK/base/results.h5" "$WORK/base/copy_of_results.h5"
refused "an HDF5 file that is no checkpoint" 2 "not a SeedDEM checkpoint" \
  "$WORK/base/copy_of_results.h5"
echo "not HDF5" >"$WORK/base/notes.txt"
refused "a text file" 1 "not an HDF5 file" "$WORK/base/notes.txt"

"$SEEDDEM" run "$TINY" --quiet --out "$WORK/anyway_alone" --restart-anyway >"$WORK/anyway.log" 2>&1
code=$?
if [ "$code" -eq 2 ] && grep -q -- "--restart-anyway requires --restart" "$WORK/anyway.log"; then
  e2e_pass "--restart-anyway without --restart: exit 2"
else e2e_fail "--restart-anyway without --restart: exit $code" "$(cat "$WORK/anyway.log")"; fi

e2e_finish
