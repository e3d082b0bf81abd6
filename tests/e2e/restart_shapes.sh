#!/usr/bin/env bash
# End-to-end: shaped particles (multi-sphere rice clumps) in results.h5 and
# across a restart, with the real binary on inputs/rice_box_multisphere.yaml
# (500 clumps, k = 5), shortened to 0.0606 s:
#  - results.h5 snapshots hold orientation (N, 4), angular_momentum (N, 3)
#    and shape (N), /shapes holds the shape table (5 sub-spheres);
#  - a 2-rank restart from the t = 0.06 s checkpoint (the lower layers have
#    landed: ~70 clump contacts, their sub-sphere springs to carry over)
#    ends, 46 steps later, where the uninterrupted 2-rank run ends
#    (positions and orientations; measured bitwise, bound 1e-12 m / 1e-9).
#    Not longer: ~120 steps after this checkpoint the two runs part at a
#    contact between two clumps that the uninterrupted run's older
#    neighbour list treats differently (an engine matter, not the
#    checkpoint's: the restarted run agrees there with an uninterrupted run
#    of smaller skin; docs/output.md);
#  - a 1-rank restart of the 2-rank checkpoint keeps every body;
#  - an input with other clumps (7 sub-spheres) is refused (exit 2, naming it).
#   bash restart_shapes.sh <path-to-seeddem> <source-dir>
set -u
source "$(dirname "$0")/lib.bash"
e2e_init "$@"
PY=/usr/bin/python3
RICE=$SRC/inputs/rice_box_multisphere.yaml
N=500
SET=(--set simulation.duration=0.0606 --set output.snapshot_interval=0.015
  --set "output.checkpoint={interval: 0.06, keep: 10}" --set "output.vtk={enabled: false}")

# gaps A.h5 B.h5: "<max position gap m> <max |q_a - q_b| (sign-aligned)>" at
# B's last snapshot, or "ids differ".
gaps() {
  $PY - "$1" "$2" <<'EOF2'
import sys, h5py, numpy as np
a, b = h5py.File(sys.argv[1], "r"), h5py.File(sys.argv[2], "r")
last = sorted(b["snapshots"])[-1]
ga, gb = a["snapshots"][last], b["snapshots"][last]
if not np.array_equal(ga["id"][:], gb["id"][:]):
    print("ids differ"); sys.exit(1)
qa, qb = ga["orientation"][:], gb["orientation"][:]
sign = np.where(np.sum(qa * qb, axis=1) < 0, -1.0, 1.0)[:, None]
print("%.3e %.3e" % (np.abs(ga["position"][:] - gb["position"][:]).max(),
                     np.abs(qa - sign * qb).max()))
EOF2
}

# --- the uninterrupted run (2 ranks) ------------------------------------------
if timeout 300 mpirun -np 2 "$SEEDDEM" run "$RICE" "${SET[@]}" --quiet --out "$WORK/full" \
  >"$WORK/full.out" 2>&1; then
  e2e_pass "uninterrupted 2-rank run of rice_box_multisphere.yaml"
else
  e2e_fail "uninterrupted 2-rank run" "$(tail -20 "$WORK/full.out")"
  e2e_finish
  exit 1
fi

# --- the layout of results.h5 for shaped particles ------------------------------
if out=$($PY - "$WORK/full/results.h5" "$N" <<'EOF2'
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "r"); n = int(sys.argv[2])
snaps = sorted(f["snapshots"])
g = f["snapshots"][snaps[-1]]
q, L, s = g["orientation"][:], g["angular_momentum"][:], g["shape"][:]
assert q.shape == (n, 4) and L.shape == (n, 3) and s.shape == (n,), (q.shape, L.shape, s.shape)
assert np.abs(np.linalg.norm(q, axis=1) - 1).max() < 1e-12, "orientations not unit"
assert (s == 0).all(), "shape index"
assert g["angular_momentum"].attrs["unit"] == b"kg m^2/s" or g["angular_momentum"].attrs["unit"] == "kg m^2/s"
sh = f["shapes"]
assert list(sh["sphere_start"][:]) == [0, 5], sh["sphere_start"][:]
assert np.allclose(sh["semi_axes"][0], [0.00285, 0.00155, 0.00135], rtol=0, atol=1e-15)
assert abs(sh["bounding_radius"][0] - 0.00285) < 1e-12
assert sh["sphere_offset"].shape == (5, 3) and sh["sphere_radius"].shape == (5,)
assert "multisphere" in str(sh.attrs["kinds"])
# The bodies turned: orientations changed between the first and last snapshot.
q0 = f["snapshots"][snaps[0]]["orientation"][:]
turned = np.degrees(2 * np.arccos(np.minimum(1, np.abs(np.sum(q0 * q, axis=1)))))
# (at 0.06 s the upper layers still fall unturned)
print("%d snapshots, %d bodies turned by more than 1 deg since t = 0 (max %.0f deg)"
      % (len(snaps), (turned > 1).sum(), turned.max()))
assert (turned > 1).sum() >= 10, "the bodies did not turn"
EOF2
); then
  e2e_pass "results.h5: orientation, angular_momentum, shape and /shapes ($out)"
else
  e2e_fail "results.h5 shaped layout" "$out"
fi

MID=$(ls "$WORK/full/checkpoints" | sort | sed -n 1p)  # the first (t = 0.06 s)
if out=$($PY - "$WORK/full/checkpoints/$MID" "$N" <<'EOF2'
import sys, h5py
f = h5py.File(sys.argv[1], "r"); n = int(sys.argv[2])
p = f["particles"]
for k, w in (("q", 4), ("angmom", 3), ("inv_inertia_body", 3)):
    assert p[k].shape == (n, w), (k, p[k].shape)
assert p["shape"].shape == (n,)
assert f["shapes/sphere_radius"].shape == (5,)
pairs, walls = f["history/pair/keys"].shape[0], f["history/wall/keys"].shape[0]
print("%d pair and %d wall springs (sub-sphere keys)" % (pairs, walls))
assert pairs > 20, "too few contacts at the checkpoint for a meaningful restart check"
EOF2
); then e2e_pass "checkpoint $MID holds shape, q, angmom, inv_inertia_body, /shapes and $out"
else e2e_fail "checkpoint $MID lacks the body state" "$out"; fi

# --- same rank count: equal to the uninterrupted run ----------------------------
mkdir -p "$WORK/same/checkpoints"
cp "$WORK/full/checkpoints/$MID" "$WORK/same/checkpoints/"
if timeout 300 mpirun -np 2 "$SEEDDEM" run "$RICE" "${SET[@]}" --quiet --out "$WORK/same" \
  --restart "$WORK/same/results.h5" >"$WORK/same.out" 2>&1; then
  g=$(gaps "$WORK/full/results.h5" "$WORK/same/results.h5")
  if $PY -c "import sys; x, q = map(float, '$g'.split()); sys.exit(0 if x < 1e-12 and q < 1e-9 else 1)" 2>/dev/null
  then e2e_pass "clump restart on 2 ranks: last snapshot within (position, quaternion) $g of the uninterrupted run"
  else e2e_fail "clump restart on 2 ranks: gaps '$g' (bounds 1e-12 m, 1e-9)"; fi
else
  e2e_fail "clump restart on 2 ranks exits 0" "$(tail -20 "$WORK/same.out")"
fi

# --- another rank count: runs and keeps every body ------------------------------
mkdir -p "$WORK/np1"
if timeout 300 mpirun -np 1 "$SEEDDEM" run "$RICE" "${SET[@]}" --quiet --out "$WORK/np1" \
  --restart "$WORK/full/checkpoints/$MID" >"$WORK/np1.out" 2>&1; then
  p=$(json_get "$WORK/np1/summary.json" metrics.particles)
  g=$(gaps "$WORK/full/results.h5" "$WORK/np1/results.h5")
  if $PY -c "import sys; sys.exit(0 if float('$p') == $N else 1)"
  then e2e_pass "clump restart of a 2-rank checkpoint on 1 rank: $p bodies, gaps $g"
  else e2e_fail "clump restart on 1 rank: bodies $p"; fi
else
  e2e_fail "clump restart on 1 rank exits 0" "$(tail -20 "$WORK/np1.out")"
fi

# --- other clumps: refused ---------------------------------------------------------
"$SEEDDEM" run "$RICE" "${SET[@]}" --set insertion.0.shape.spheres=7 --quiet --out "$WORK/refused" \
  --restart "$WORK/full/checkpoints/$MID" >"$WORK/ref.out" 2>&1
code=$?
if [ "$code" -eq 2 ] && grep -qF "spheres 5 vs 7" "$WORK/ref.out"; then
  e2e_pass "refused: other clumps ($(grep -o 'shape 0:[^;]*' "$WORK/ref.out" | head -1))"
else
  e2e_fail "refused: other clumps (exit $code, want 2 and 'spheres 5 vs 7')" "$(cat "$WORK/ref.out")"
fi

e2e_finish
