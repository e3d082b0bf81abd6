#!/usr/bin/env bash
# Factories (issue 25: insertion.N.rate) through the command line:
#  - `check` states each factory (rate, times, interval, the most it inserts);
#  - a run inserts what the rate asks for (summary.json factory_0_*), the
#    same particles on 1 and 2 ranks;
#  - a run stopped half way and continued with --restart ends bit for bit
#    as the run without a stop (1 and 2 ranks): the factory's batch counter
#    and totals travel in the checkpoint;
#  - a face factory and a factory of ellipsoids run.
#   bash factory.sh <path-to-seeddem> <source-dir>
set -u
source "$(dirname "$0")/lib.bash"
e2e_init "$@"
PY=/usr/bin/python3

SCENE=$WORK/factory.yaml
cat >"$SCENE" <<'EOF'
scene:
  name: factory
  thermo_interval: 0.01
simulation:
  duration: 0.2
  domain: {min: [-0.03, -0.03, -0.005], max: [0.03, 0.03, 0.1]}
  seed: 3
materials:
  - {name: seed, density: 1080, youngs_modulus: 5.0e6, poisson: 0.25}
  - {name: steel, density: 7800, youngs_modulus: 2.0e11, poisson: 0.3}
interactions:
  - {materials: [seed, seed], friction: 0.5, restitution: 0.4}
  - {materials: [seed, steel], friction: 0.4, restitution: 0.5}
walls:
  - {name: box, material: steel, type: box, min: [-0.025, -0.025, 0.0], max: [0.025, 0.025, 0.1]}
insertion:
  - material: seed
    count: 20
    radius: 1.5e-3
    region: {min: [-0.02, -0.02, 0.002], max: [0.02, 0.02, 0.02]}
  - material: seed
    radius: 1.5e-3
    region: {min: [-0.02, -0.02, 0.06], max: [0.02, 0.02, 0.09]}
    rate: {count_per_s: 2000, start: 0.02, end: 0.15}
output:
  snapshot_interval: 0.05
  vtk: {enabled: false}
  checkpoint: {interval: 0.05, keep: 5}
EOF

if "$SEEDDEM" check "$SCENE" >"$WORK/check.out" 2>&1 &&
  grep -Eq "factory insertion.1 +2000 particles/s from 0.02 s to 0.15 s, a batch every 0.0247[0-9]* s into its region, at most 261 particles" "$WORK/check.out"; then
  e2e_pass "check: $(grep 'factory insertion.1' "$WORK/check.out" | sed 's/  */ /g')"
else
  e2e_fail "check states the factory" "$(cat "$WORK/check.out")"
fi

# final_state DIR: the last snapshot's ids and positions, sorted by id, one line.
final_state() {
  $PY - "$1/results.h5" <<'EOF2'
import sys, h5py, numpy as np
h = h5py.File(sys.argv[1], "r")
g = h["snapshots"][sorted(h["snapshots"])[-1]]
ids = g["id"][()]
o = np.argsort(ids)
print(ids[o].tobytes().hex()[:64], len(ids), g["position"][()][o].tobytes().hex())
EOF2
}
inserted() { json_get "$1/summary.json" metrics.factory_0_inserted; }

"$SEEDDEM" run "$SCENE" --quiet --out "$WORK/one" >"$WORK/one.out" 2>&1 || e2e_fail "1-rank run" "$(tail -5 "$WORK/one.out")"
n1=$(inserted "$WORK/one")
missed=$(json_get "$WORK/one/summary.json" metrics.factory_0_missed)
if [ "$n1" = "260.0" ] || [ "$n1" = "260" ]; then
  e2e_pass "1 rank: the factory inserted $n1 particles (2000/s for 0.13 s), missed $missed"
else
  e2e_fail "1 rank: factory_0_inserted $n1, expected 260"
fi

# Stopped at 0.1 s (a checkpoint), continued to 0.2 s: bit for bit.
"$SEEDDEM" run "$SCENE" --quiet --out "$WORK/half" --set simulation.duration=0.1 >"$WORK/half.out" 2>&1
"$SEEDDEM" run "$SCENE" --quiet --out "$WORK/half" --restart "$WORK/half" \
  --set simulation.duration=0.2 >"$WORK/half2.out" 2>&1
if [ "$(final_state "$WORK/half")" = "$(final_state "$WORK/one")" ] && [ "$(inserted "$WORK/half")" = "$n1" ]; then
  e2e_pass "1 rank: stopped at 0.1 s and restarted, the final snapshot is bit for bit the uninterrupted run's"
else
  e2e_fail "1 rank: the restarted factory run differs" "$(tail -3 "$WORK/half2.out")"
fi

mpirun -np 2 "$SEEDDEM" run "$SCENE" --quiet --out "$WORK/two" >"$WORK/two.out" 2>&1 || e2e_fail "2-rank run" "$(tail -5 "$WORK/two.out")"
mpirun -np 2 "$SEEDDEM" run "$SCENE" --quiet --out "$WORK/two_half" --set simulation.duration=0.1 \
  >"$WORK/two_half.out" 2>&1
mpirun -np 2 "$SEEDDEM" run "$SCENE" --quiet --out "$WORK/two_half" --restart "$WORK/two_half" \
  --set simulation.duration=0.2 >"$WORK/two_half2.out" 2>&1
if [ "$(final_state "$WORK/two_half")" = "$(final_state "$WORK/two")" ]; then
  e2e_pass "2 ranks: stopped and restarted, bit for bit the uninterrupted 2-rank run"
else
  e2e_fail "2 ranks: the restarted factory run differs" "$(tail -3 "$WORK/two_half2.out")"
fi
# 1 against 2 ranks: the same particles (ids), positions to round-off.
if $PY - "$WORK/one/results.h5" "$WORK/two/results.h5" <<'EOF2'
import sys, h5py, numpy as np
def last(f):
    h = h5py.File(f, "r"); g = h["snapshots"][sorted(h["snapshots"])[-1]]
    ids = g["id"][()]; o = np.argsort(ids); return ids[o], g["position"][()][o]
a, b = last(sys.argv[1]), last(sys.argv[2])
assert (a[0] == b[0]).all() if len(a[0]) == len(b[0]) else False, "other particles"
d = np.abs(a[1] - b[1]).max()
print(f"{len(a[0])} particles, max |dx| {d:.2e} m")
assert d < 1e-6, d
EOF2
then e2e_pass "1 and 2 ranks insert the same particles (ids; positions to round-off)"
else e2e_fail "1 and 2 ranks differ"; fi

# A face factory of ellipsoids, thrown down through a face.
cp "$SCENE" "$WORK/face.yaml"
$PY - "$WORK/face.yaml" <<'EOF2'
import sys
p = sys.argv[1]; s = open(p).read()
s = s.replace("""    radius: 1.5e-3
    region: {min: [-0.02, -0.02, 0.06], max: [0.02, 0.02, 0.09]}""",
"""    shape: {type: ellipsoid, semi_axes: [1.425e-3, 0.775e-3, 0.675e-3]}
    face: {origin: [-0.02, -0.02, 0.09], edge_a: [0.04, 0, 0], edge_b: [0, 0.04, 0]}
    velocity: [0, 0, -0.5]""")
open(p, "w").write(s)
EOF2
if mpirun -np 2 "$SEEDDEM" run "$WORK/face.yaml" --quiet --out "$WORK/face" \
  --set simulation.duration=0.1 >"$WORK/face.out" 2>&1; then
  # 2000/s from 0.02 s: 160 by 0.1 s, plus at most the batch under way
  # (its interval's worth: 2000 x 2 x 1.425 mm / 0.5 m/s = 11.4).
  nf=$(inserted "$WORK/face")
  if $PY -c "import sys; sys.exit(not 160 <= float('$nf') <= 172)"; then
    e2e_pass "face factory of ellipsoids (2 ranks): $nf inserted by 0.1 s (160 + the batch under way)"
  else
    e2e_fail "face factory: factory_0_inserted $nf, expected 160 .. 172"
  fi
else
  e2e_fail "face factory run" "$(tail -5 "$WORK/face.out")"
fi

e2e_finish
