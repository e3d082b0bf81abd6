#!/usr/bin/env bash
# The factor study's plane statistics (scaling/tray_factors/run_factor_study.py,
# issue 20 item 1) on synthetic ground-truth areas: an exact plane gives R2 = 1
# and its slope; a plane plus a known checkerboard gives the R2 computed by
# hand; a flat bed gives slope 0 (R2 0 by convention when nothing varies).
#   bash tray_factor_driver.sh <path-to-seeddem> <source-dir>
set -u
source "$(dirname "$0")/lib.bash"
e2e_init "$@"
DRIVER=$(cd "$SRC" && pwd)/scaling/tray_factors/run_factor_study.py
if out=$(cd "$WORK" && /usr/bin/python3 - "$DRIVER" <<'EOF2'
import importlib.util, sys, numpy as np
spec = importlib.util.spec_from_file_location("rfs", sys.argv[1])
m = importlib.util.module_from_spec(spec); spec.loader.exec_module(m)
nx, ny, L, W = 10, 6, 0.35, 0.21
k = np.arange(nx * ny)
x = -0.5 * L + (k % nx + 0.5) * L / nx
y = -0.5 * W + (k // nx + 0.5) * W / ny
plane = 1.2 + 0.8 * x - 0.5 * y                 # g/cm2, slope hypot(0.8, 0.5)
check = 0.01 * np.where((k % nx + k // nx) % 2 == 0, 1.0, -1.0)
rows = [np.r_[0.6, plane], np.r_[0.7, plane + check], np.r_[0.8, np.full(nx * ny, 1.2)]]
np.savetxt("areas.csv", rows, delimiter=",", header="time_s," + ",".join(f"a{i}" for i in k), comments="")
t, r2, slope = m.plane_stats("areas.csv")
assert abs(r2[0] - 1) < 1e-12 and abs(slope[0] - np.hypot(0.8, 0.5)) < 1e-12, (r2[0], slope[0])
# The exact R2 of plane + checkerboard, by hand.
a = np.column_stack([np.ones_like(x), x, y])
z = plane + check
res = z - a @ np.linalg.lstsq(a, z, rcond=None)[0]
want = 1 - (res ** 2).sum() / ((z - z.mean()) ** 2).sum()
assert abs(r2[1] - want) < 1e-12 and want < 1, (r2[1], want)
assert slope[2] < 1e-12 and r2[2] == 0.0, (slope[2], r2[2])
print(f"exact plane R2 {r2[0]:.12f}, slope {slope[0]:.6f}; with a checkerboard R2 {r2[1]:.6f}; flat: slope {slope[2]:.1e}")
EOF2
); then e2e_pass "plane statistics: $out"
else e2e_fail "plane statistics of the factor study" "$out"; fi
e2e_finish
