#!/usr/bin/env bash
# End-to-end (issue 7): a metering run restarted from a checkpoint taken
# after seeds began to leave the plate continues the uninterrupted run:
#  - the release records and refill counters travel in the checkpoint: the
#    restarted run counts the seeds released before the checkpoint (the
#    checkpoint holds them) and reports the same releases, spacings and
#    indices as the uninterrupted run;
#  - the bed continues: its mean height equals the uninterrupted run's
#    within 0.1 %.
# Not bitwise, unlike the tray (tests/mpi/test_tray_restart.cpp, 1e-9): the
# restart rebuilds the neighbour lists at the checkpoint's step, so pair
# forces are summed in another order; a 1e-19 N round-off difference grows
# to a 6e-6 m/s velocity difference within 20 steps (measured), through the
# scene's thresholds (the constant directional rolling torque flips with
# the sign of a resting seed's relative spin; the suction picks the nearest
# seed of a hole), and the bed's flow then diverges as any chaotic flow
# does (docs/metering.md, "Restart").
# On 2 ranks, then on 1 rank from the 2-rank checkpoint. The demo's plate
# turns at 10 rad/s instead of 2.5 so that the measured holes reach the
# cut-off from t = 0.49 s (0.25 s + 135 deg / AV); 4 spacings, 0.55 s.
#   bash metering_restart.sh <path-to-seeddem> <source-dir>
set -u
source "$(dirname "$0")/lib.bash"
e2e_init "$@"
PY=/usr/bin/python3
IN=$SRC/inputs/metering_demo.yaml
SET=(--set metering.plate.angular_velocity=10 --set metering.measurement.spacings=4
  --set output.vtk.enabled=false --set output.snapshot_interval=0.05
  --set output.checkpoint.interval=0.25 --set output.checkpoint.keep=5)

# continues FULL RESTARTED BEFORE NP LOST: the restarted run's releases,
# spacings and indices are the uninterrupted run's, it counts the BEFORE
# releases and the LOST particles of the checkpoint, and its bed height is
# within 0.1 %. On another rank count
# the refill's count may differ: one rank checks a site's overlaps exactly,
# several use the collective busy mask (docs/metering.md, 2-rank run).
continues() {
  $PY - "$1" "$2" "$3" "$4" "$5" <<'EOF2'
import json, sys
a, b = (json.load(open(p))["metrics"] for p in sys.argv[1:3])
before = int(sys.argv[3])
keys = ["seeds_released"] + (["seeds_refilled_released"] if sys.argv[4] == "2" else []) + [
    "row_%s_%s" % (r, k) for r in ("OC", "IC")
    for k in ("seeds_measured", "spacings", "QI_percent", "MI_percent", "multiple_index_percent")]
# A row that measured no spacing has no indices (at 10 rad/s the outer row
# may catch nothing); at least one row must have them.
bad = [(k, a.get(k), b.get(k)) for k in keys if a.get(k) != b.get(k)]
if not any(a.get("row_%s_QI_percent" % r) is not None for r in ("OC", "IC")):
    bad.append(("spacings of either row", 0, 0))
dz = abs(b["mean_height_m"] / a["mean_height_m"] - 1)
# lost_particles covers the whole run: at least the checkpoint's, and near
# the uninterrupted run's (the flows part after the restart).
la, lb, lc = a["lost_particles"], b["lost_particles"], int(sys.argv[5])
# (On another rank count the refill parks other seeds: only the first.)
if not (lb >= lc and (sys.argv[4] != "2" or abs(lb - la) <= max(3, 0.2 * la))):
    bad.append(("lost_particles (checkpoint %d)" % lc, la, lb))
print("%g seeds released (%d before the checkpoint), QI OC %s IC %s, lost %g (%d before), "
      "mean height %.2e off%s" % (
    b["seeds_released"], before, b.get("row_OC_QI_percent"), b.get("row_IC_QI_percent"), lb, lc, dz,
    "; differ: %s = %r vs %r" % bad[0] if bad else ""))
sys.exit(0 if not bad and before > 0 and dz < 1e-3 else 1)
EOF2
}

# --- the uninterrupted run (2 ranks) ------------------------------------------
if timeout 300 mpirun -np 2 "$SEEDDEM" run "$IN" "${SET[@]}" --quiet --out "$WORK/full" \
  >"$WORK/full.out" 2>&1; then
  e2e_pass "uninterrupted 2-rank metering run"
else
  e2e_fail "uninterrupted 2-rank metering run" "$(tail -20 "$WORK/full.out")"
fi
# results.h5 /metering (issue 7 item 5): every release, the indices per row
# and the spacings, the same as summary.json's metrics.
if $PY - "$WORK/full" >"$WORK/h5.out" 2>&1 <<'EOF3'; then
import h5py, json, math, sys
m = json.load(open(sys.argv[1] + "/summary.json"))["metrics"]
g = h5py.File(sys.argv[1] + "/results.h5", "r")["metering"]
assert len(g["releases"]["time"]) == m["seeds_released"] > 0, "releases"
assert g["releases"]["x"].shape == (m["seeds_released"], 3)
assert g["releases"]["mass"].attrs["unit"] in (b"kg", "kg")
for k, r in enumerate(("OC", "IC")):
    for col, key in (("QI", "QI_percent"), ("MI", "MI_percent"), ("spacings", "spacings"),
                     ("seed_mass", "seed_mass_g"), ("seeds_measured", "seeds_measured")):
        a, b = g["indices"][col][k], m.get("row_%s_%s" % (r, key), float("nan"))
        assert (math.isnan(a) and math.isnan(b)) or a == b, (r, col, a, b)
    assert len(g["spacings"][r]) == m["row_%s_spacings" % r], r
    assert sum(g["releases"]["measured"][i] for i in range(len(g["releases"]["row"]))
               if g["releases"]["row"][i] == k) == m["row_%s_seeds_measured" % r], r
print("%d releases, indices and spacings as summary.json" % m["seeds_released"])
EOF3
  e2e_pass "results.h5 /metering: $(tail -1 "$WORK/h5.out")"
else
  e2e_fail "results.h5 /metering" "$(tail -5 "$WORK/h5.out")"
fi
# The second checkpoint (t = 0.50 s): after the first measured hole's cut-off.
MID=$(ls "$WORK/full/checkpoints" 2>/dev/null | grep '\.h5$' | sort | sed -n 2p)
if [ -z "$MID" ]; then
  e2e_fail "the uninterrupted run wrote two checkpoints" "$(ls "$WORK/full/checkpoints" 2>&1)"
  e2e_finish
fi
# Releases (11 values each, MeteringScene::save_state) and lost particles
# (inserted minus present) in the checkpoint: one read of the file.
read -r BEFORE LOST < <($PY -c "
import h5py, sys
f = h5py.File(sys.argv[1], 'r')
print(f['state/scene/metering.releases'].shape[0] // 11,
      int(f.attrs['inserted_particles']) - int(f.attrs['particles']))" \
  "$WORK/full/checkpoints/$MID" 2>/dev/null || echo 0 -1)

# --- same rank count, then 1 rank from the 2-rank checkpoint ------------------
for np in 2 1; do
  mkdir -p "$WORK/np$np/checkpoints"
  cp "$WORK/full/checkpoints/$MID" "$WORK/np$np/checkpoints/"
  if timeout 300 mpirun -np "$np" "$SEEDDEM" run "$IN" "${SET[@]}" --quiet --out "$WORK/np$np" \
    --restart "$WORK/np$np/results.h5" >"$WORK/np$np.out" 2>&1; then
    if msg=$(continues "$WORK/full/summary.json" "$WORK/np$np/summary.json" "$BEFORE" "$np" "$LOST"); then
      e2e_pass "metering restart on $np rank(s) from $MID: $msg"
    else
      e2e_fail "metering restart on $np rank(s) from $MID: $msg"
    fi
  else
    e2e_fail "metering restart on $np rank(s) exits 0" "$(tail -20 "$WORK/np$np.out")"
  fi
done

e2e_finish
