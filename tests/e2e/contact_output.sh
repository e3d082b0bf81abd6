#!/usr/bin/env bash
# Contact output (issue 25, output.contacts; LIGGGHTS' compute
# pair/gran/local): a 2-rank run of a settling bed writes every snapshot's
# touching pairs into results.h5 (/snapshots/step_*/contacts: id, points,
# lines, force, normal_force, overlap) and contacts.xdmf beside it.
#  - each pair once, lower id first, every id a particle of the snapshot,
#    each contact's points the two particles' centres;
#  - the forces are the ones the engine applied: for every particle clear
#    of the walls, the sum of its contact forces plus m g equals its force
#    in the snapshot (to round-off);
#  - contacts.xdmf names every snapshot with contacts, with its count;
#  - without output.contacts nothing of it is written.
#   bash contact_output.sh <path-to-seeddem> <source-dir>
set -u
source "$(dirname "$0")/lib.bash"
e2e_init "$@"
PY=/usr/bin/python3

SCENE=$WORK/bed.yaml
cat >"$SCENE" <<'EOF'
scene: {name: bed, thermo_interval: 0.01}
simulation:
  duration: 0.25
  domain: {min: [-0.03, -0.03, -0.005], max: [0.03, 0.03, 0.06]}
  seed: 4
materials:
  - {name: seed, density: 1080, youngs_modulus: 5.0e6, poisson: 0.25}
  - {name: steel, density: 7800, youngs_modulus: 2.0e11, poisson: 0.3}
interactions:
  - {materials: [seed, seed], friction: 0.5, restitution: 0.4}
  - {materials: [seed, steel], friction: 0.4, restitution: 0.5}
walls:
  - {name: box, material: steel, type: box, min: [-0.02, -0.02, 0.0], max: [0.02, 0.02, 0.06]}
insertion:
  - {material: seed, count: 300, radius: 1.5e-3, jitter: 1.0e-4, region: {min: [-0.019, -0.019, 0.001], max: [0.019, 0.019, 0.05]}}
output:
  snapshot_interval: 0.05
  contacts: true
  vtk: {enabled: false}
  checkpoint: {interval: 0}
EOF

if ! mpirun -np 2 "$SEEDDEM" run "$SCENE" --quiet --out "$WORK/run" >"$WORK/run.out" 2>&1; then
  e2e_fail "2-rank run with output.contacts" "$(tail -8 "$WORK/run.out")"
  e2e_finish
  exit 1
fi
if out=$($PY - "$WORK/run" <<'EOF2'
import sys, os, h5py, numpy as np
import xml.etree.ElementTree as ET
run = sys.argv[1]
h = h5py.File(os.path.join(run, "results.h5"), "r")
snaps = sorted(h["snapshots"])
counts = {}
for s in snaps:
    g = h["snapshots"][s]
    assert "contacts" in g, f"{s}: no contacts group"
    c = g["contacts"]
    m = int(c.attrs["contacts"])
    counts[s] = m
    for name, width in [("id", 2), ("lines", 2), ("force", 3)]:
        assert c[name].shape == ((m, width) if m else (0, width)), (s, name, c[name].shape)
    assert c["points"].shape == (2 * m, 3), (s, c["points"].shape)
    assert c["normal_force"].shape == (m,) and c["overlap"].shape == (m,)
    if m == 0:
        continue
    ids = c["id"][()]
    assert (ids[:, 0] < ids[:, 1]).all(), f"{s}: a pair not lower id first"
    assert len({tuple(r) for r in ids}) == m, f"{s}: a pair twice"
    assert (c["lines"][()].ravel() == np.arange(2 * m)).all(), f"{s}: lines"
    assert (c["overlap"][()] > 0).all(), f"{s}: a contact without overlap"
    pid = g["id"][()]
    x = dict(zip(pid.tolist(), g["position"][()]))
    pts = c["points"][()]
    for k in range(m):
        assert np.array_equal(pts[2 * k], x[ids[k, 0]]) and np.array_equal(pts[2 * k + 1], x[ids[k, 1]])
last = h["snapshots"][snaps[-1]]
c = last["contacts"]
m = counts[snaps[-1]]
assert m > 300, f"only {m} contacts in the bed of 300"
# Force balance of every particle clear of the walls (one radius + margin).
pid = last["id"][()]
x = last["position"][()]
f = last["force"][()]
r = last["radius"][()]
mass = 1080 * 4 / 3 * np.pi * r**3
row = {g: i for i, g in enumerate(pid.tolist())}
total = np.zeros_like(f)
ids, fc = c["id"][()], c["force"][()]
for k in range(m):
    a, b = row[ids[k, 0]], row[ids[k, 1]]
    total[a] += fc[k]
    total[b] -= fc[k]
total[:, 2] -= 9.81 * mass
clear = (np.abs(x[:, 0]) < 0.02 - r - 1e-4) & (np.abs(x[:, 1]) < 0.02 - r - 1e-4) & (x[:, 2] > r + 1e-4)
# (relative to the weight: a bed at rest has a net force near zero)
err = np.abs(total[clear] - f[clear]).max() / (9.81 * mass.max())
assert clear.sum() > 50, clear.sum()
assert err < 1e-9, f"force balance off by {err:.2e} (relative)"
# contacts.xdmf: one grid per snapshot with contacts, with its count.
grids = ET.parse(os.path.join(run, "contacts.xdmf")).getroot().findall(".//Grid[@GridType='Uniform']")
listed = {gr.get("Name"): int(gr.find("Topology").get("NumberOfElements")) for gr in grids}
want = {s: n for s, n in counts.items() if n > 0}
assert listed == want, (listed, want)
fn = c["normal_force"][()]
print(f"{len(snaps)} snapshots, contacts {list(counts.values())}; last: median normal force "
      f"{np.median(fn):.3g} N; force balance of {clear.sum()} inner particles to {err:.1e}; "
      f"contacts.xdmf lists {len(listed)}")
EOF2
); then
  e2e_pass "contacts in results.h5 and contacts.xdmf: $out"
else
  e2e_fail "contact output" "$out"
fi

# Without output.contacts: no contacts group, no contacts.xdmf.
if "$SEEDDEM" run "$SCENE" --quiet --out "$WORK/plain" --set output.contacts=false \
  --set simulation.duration=0.05 >"$WORK/plain.out" 2>&1 && [ ! -e "$WORK/plain/contacts.xdmf" ] &&
  $PY -c "
import h5py, sys
h = h5py.File('$WORK/plain/results.h5', 'r')
sys.exit(any('contacts' in h['snapshots'][s] for s in h['snapshots']))"; then
  e2e_pass "without output.contacts: no contacts group, no contacts.xdmf"
else
  e2e_fail "output.contacts false still writes contacts"
fi

e2e_finish
