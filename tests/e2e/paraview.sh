#!/usr/bin/env bash
# End-to-end: ParaView itself (pvbatch) opens the VTK series of a 2-rank
# run in one step (series.pvd) and finds, at the last time step, every
# particle with the radius, velocity, id and rank arrays, and the walls.
# Then the rice scene (inputs/rice_box_multisphere.yaml, 500 clumps):
# pvbatch applies Tensor Glyph (sphere source, scale factor 2) to the
# particles block of its series, checks that every glyph is its body's
# ellipsoid (semi-axes along the body axes from `orientation`), and
# renders a PNG (under xvfb-run when there is no X display; the render
# check is skipped without either) that must not be blank. Any VTK reader
# error in pvbatch's output fails the test.
#
# python3-paraview conflicts with python3-vtk9 at the package level, so its
# files are unpacked (apt-get download + dpkg -x) into the build tree and
# given to pvbatch through PYTHONPATH; scripts/install-deps.sh installs
# paraview and caches the .deb. Without pvbatch (or offline without the
# .deb) the test is skipped (exit 77, ctest SKIP_RETURN_CODE).
#   bash paraview.sh <path-to-seeddem> <source-dir>
set -u
source "$(dirname "$0")/lib.bash"
e2e_init "$@"
PY=/usr/bin/python3

if ! command -v pvbatch >/dev/null; then
  echo "skip  no pvbatch (Debian package paraview; scripts/install-deps.sh installs it)"
  exit 77
fi
PVPY=$(cd "$(dirname "$SEEDDEM")" && pwd)/python3-paraview
SITE=$PVPY/usr/lib/python3/dist-packages
if [ ! -d "$SITE/paraview" ]; then
  mkdir -p "$PVPY"
  deb=$(ls /var/cache/seeddem/python3-paraview_*.deb 2>/dev/null | head -1)
  if [ -z "$deb" ]; then
    (cd "$PVPY" && apt-get download python3-paraview >/dev/null 2>&1)
    deb=$(ls "$PVPY"/python3-paraview_*.deb 2>/dev/null | head -1)
  fi
  if [ -z "$deb" ] || ! dpkg -x "$deb" "$PVPY"; then
    echo "skip  cannot get python3-paraview (offline and not cached by install-deps.sh)"
    exit 77
  fi
fi

TINY=$WORK/tiny.yaml
write_tiny_scene "$TINY"
cat >>"$TINY" <<'EOF2'
output:
  vtk: {interval: 0.0025}
EOF2
if ! timeout 120 mpirun -np 2 "$SEEDDEM" run "$TINY" --quiet --out "$WORK/run" \
  >"$WORK/run.out" 2>&1; then
  e2e_fail "2-rank run" "$(tail -20 "$WORK/run.out")"
  e2e_finish
  exit 1
fi

cat >"$WORK/check.py" <<'EOF2'
import sys
from paraview.simple import OpenDataFile, UpdatePipeline
from paraview import servermanager as sm
from vtkmodules.vtkCommonDataModel import vtkMultiBlockDataSet

series = OpenDataFile(sys.argv[1])
times = list(series.TimestepValues)
last = times[-1]
UpdatePipeline(time=last, proxy=series)
data = sm.Fetch(series)
blocks = [data.GetBlock(i) for i in range(data.GetNumberOfBlocks())]
# A .pvd with parts gives one block per part; a .pvtu part is itself a
# multi-piece dataset in some ParaView versions: count the leaves.
def leaves(b):
    if b is None:
        return []
    if b.IsA("vtkMultiBlockDataSet") or b.IsA("vtkMultiPieceDataSet"):
        out = []
        for i in range(b.GetNumberOfBlocks() if b.IsA("vtkMultiBlockDataSet") else b.GetNumberOfPieces()):
            out += leaves(b.GetBlock(i) if b.IsA("vtkMultiBlockDataSet") else b.GetPiece(i))
        return out
    return [b]
particles, walls = leaves(blocks[0]), leaves(blocks[1])
npts = sum(p.GetNumberOfPoints() for p in particles)
arrays = set(particles[0].GetPointData().GetArrayName(i)
             for i in range(particles[0].GetPointData().GetNumberOfArrays()))
ranks = set()
for p in particles:
    r = p.GetPointData().GetArray("rank")
    ranks |= {int(r.GetTuple1(i)) for i in range(r.GetNumberOfTuples())}
print("times", len(times), "last", last, "points", npts, "arrays", sorted(arrays),
      "ranks", sorted(ranks), "wall cells", sum(w.GetNumberOfCells() for w in walls))
# What a user does first: Glyph the whole series, spheres scaled by radius.
# The walls carry radius 0, so their vertices get no glyphs (issue 25:
# without it they got unit-scale glyphs, metres across, hiding the scene).
from paraview.simple import Glyph
g = Glyph(Input=series, GlyphType="Sphere")
g.OrientationArray = ["POINTS", "No orientation array"]
g.ScaleArray = ["POINTS", "radius"]
g.ScaleFactor = 2.0  # the sphere source has radius 0.5
g.GlyphMode = "All Points"
g.UpdatePipeline(last)
b = g.GetDataInformation().GetBounds()
print("glyph extent %.4f m" % max(b[1] - b[0], b[3] - b[2], b[5] - b[4]))
EOF2
if PYTHONPATH=$SITE timeout 300 pvbatch "$WORK/check.py" "$WORK/run/series.pvd" \
  >"$WORK/pv.out" 2>&1; then
  line=$(grep '^times' "$WORK/pv.out")
  problems=()
  echo "$line" | grep -q "points 50 " || problems+=("not 50 points at the last step")
  for a in id radius velocity rank; do
    echo "$line" | grep -q "'$a'" || problems+=("no array $a")
  done
  echo "$line" | grep -q "ranks \[0, 1\]" || problems+=("not both ranks' pieces")
  echo "$line" | grep -q "last 0.01" || problems+=("last time is not 0.01 s")
  echo "$line" | grep -Eq "wall cells [1-9]" || problems+=("no wall facets")
  echo "$line" | grep -Eq "times [5-9]" || problems+=("fewer than 5 time steps")
  # The tiny scene's box is 50 x 50 x 50 mm: the glyphs stay inside ~0.06 m.
  ext=$(grep -o 'glyph extent [0-9.]*' "$WORK/pv.out" | awk '{print $3}')
  $PY -c "import sys; sys.exit(0 if 0 < float('${ext:-0}') < 0.07 else 1)" ||
    problems+=("Glyph of the whole series by radius spans ${ext:-?} m (walls glyphed?)")
  if [ ${#problems[@]} -eq 0 ]; then e2e_pass "pvbatch: $line; Glyph by radius of the whole series spans $ext m"
  else e2e_fail "pvbatch" "${problems[@]}" "$line"; fi
else
  e2e_fail "pvbatch runs" "$(tail -20 "$WORK/pv.out")"
fi
# --- results.h5 directly: results.xdmf (issue 25) -------------------------------
# ParaView's XDMF reader on the index gives every snapshot with its time,
# and the last one's positions equal those h5py reads from results.h5.
cat >"$WORK/xdmf.py" <<'EOF2'
import sys
import numpy as np
from paraview.simple import XDMFReader, UpdatePipeline
from paraview import servermanager as sm
from vtkmodules.util.numpy_support import vtk_to_numpy
r = XDMFReader(FileNames=[sys.argv[1]])
times = list(r.TimestepValues)
UpdatePipeline(time=times[-1], proxy=r)
d = sm.Fetch(r)
b = d if d.IsA("vtkDataSet") else d.GetBlock(0)
pd = b.GetPointData()
names = sorted(pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays()))
np.save(sys.argv[2], vtk_to_numpy(b.GetPoints().GetData()))
print("xdmf times", len(times), "last %.6g" % times[-1], "points", b.GetNumberOfPoints(), "arrays", names)
EOF2
if PYTHONPATH=$SITE timeout 300 pvbatch "$WORK/xdmf.py" "$WORK/run/results.xdmf" "$WORK/xdmf_x.npy" \
  >"$WORK/pv_xdmf.out" 2>&1 && line=$(grep '^xdmf times' "$WORK/pv_xdmf.out") &&
  cmp=$($PY - "$WORK/run/results.h5" "$WORK/xdmf_x.npy" "$line" <<'EOF2'
import sys, h5py, numpy as np
with h5py.File(sys.argv[1], "r") as f:
    snaps = sorted(f["snapshots"])
    want = f["snapshots"][snaps[-1]]["position"][()]
    t_last = f["snapshots"][snaps[-1]].attrs["time"]
got = np.load(sys.argv[2])
line = sys.argv[3]
assert f"xdmf times {len(snaps)} " in line, f"{line}: want {len(snaps)} snapshots"
assert f"last {t_last:.6g} " in line, f"{line}: want last time {t_last:.6g}"
assert "points 50 " in line and "'velocity'" in line and "'radius'" in line, line
assert np.array_equal(got, want), "positions differ from results.h5's"
print(f"{len(snaps)} snapshots, last t = {t_last:.6g} s, positions identical to results.h5")
EOF2
); then
  e2e_pass "pvbatch opens results.xdmf: $cmp"
else
  e2e_fail "pvbatch on results.xdmf" "${cmp:-}" "$(grep -v '^ *[0-9]* *0x' "$WORK/pv_xdmf.out" | tail -8)"
fi

# --- shaped particles: ellipsoids through Tensor Glyph -------------------------
RICE=$SRC/inputs/rice_box_multisphere.yaml
if ! timeout 300 mpirun -np 2 "$SEEDDEM" run "$RICE" --quiet --out "$WORK/rice" \
  --set simulation.duration=0.02 --set "output.vtk={interval: 0.01}" \
  --set "output.checkpoint={interval: 0}" >"$WORK/rice.out" 2>&1; then
  e2e_fail "2-rank rice run" "$(tail -20 "$WORK/rice.out")"
  e2e_finish
  exit 1
fi
RENDER=()
if [ -n "${DISPLAY:-}" ]; then RENDER=(env)
elif command -v Xvfb >/dev/null; then
  # One X server for every render of the script: a fresh xvfb-run per
  # render raced the last one's shutdown ("bad X server connection", the
  # fresh-Debian check of session 13). A display number of its own, the
  # server killed on exit.
  for XN in $(seq $((100 + $$ % 400)) $((140 + $$ % 400))); do
    [ -e "/tmp/.X11-unix/X$XN" ] || [ -e "/tmp/.X$XN-lock" ] || break
  done
  Xvfb ":$XN" -screen 0 1024x768x24 -nolisten tcp >"$WORK/xvfb.log" 2>&1 &
  XVFB_PID=$!
  disown "$XVFB_PID"  # e2e_collect waits for every job: not for the server
  trap 'kill "$XVFB_PID" 2>/dev/null; rm -rf "$WORK"' EXIT
  for _ in $(seq 1 100); do [ -e "/tmp/.X11-unix/X$XN" ] && break; sleep 0.1; done
  RENDER=(env "DISPLAY=:$XN")
elif command -v xvfb-run >/dev/null; then RENDER=(xvfb-run -a -s "-screen 0 1024x768x24")
else
  echo "skip  rendering the ellipsoids: no X display and no xvfb-run (Debian package xvfb)"
  RENDER_SKIPPED=1
fi
PNG=$WORK/rice.png
[ ${#RENDER[@]} -eq 0 ] && PNG=""

cat >"$WORK/ellipsoids.py" <<'EOF2'
import sys
import numpy as np
from paraview.simple import (OpenDataFile, UpdatePipeline, ExtractBlock, TensorGlyph, Show,
                             GetActiveViewOrCreate, ResetCamera, SaveScreenshot, ColorBy)
from paraview import servermanager as sm
from vtkmodules.util.numpy_support import vtk_to_numpy

series = OpenDataFile(sys.argv[1])
png = sys.argv[2] if len(sys.argv) > 2 else ""
last = list(series.TimestepValues)[-1]
UpdatePipeline(time=last, proxy=series)
# Block "particles" (part 0) of the series; "sub_spheres" is part 2.
particles = ExtractBlock(Input=series, Selectors=["/Root/particles"])
glyphs = TensorGlyph(Input=particles, GlyphType="Sphere")
glyphs.Tensors = ["POINTS", "shape_tensor"]
glyphs.ScaleFactor = 2.0          # the sphere source has radius 0.5
glyphs.GlyphType.ThetaResolution = 24
glyphs.GlyphType.PhiResolution = 24
glyphs.UpdatePipeline(last)

def leaves(b):
    if b is None:
        return []
    if b.IsA("vtkMultiBlockDataSet"):
        return sum((leaves(b.GetBlock(i)) for i in range(b.GetNumberOfBlocks())), [])
    if b.IsA("vtkMultiPieceDataSet"):
        return sum((leaves(b.GetPiece(i)) for i in range(b.GetNumberOfPieces())), [])
    return [b]
src = [d for d in leaves(sm.Fetch(particles)) if d.GetNumberOfPoints() > 0]
out = [d for d in leaves(sm.Fetch(glyphs)) if d.GetNumberOfPoints() > 0]
centres = np.vstack([vtk_to_numpy(d.GetPoints().GetData()) for d in src])
q = np.vstack([vtk_to_numpy(d.GetPointData().GetArray("orientation")) for d in src])
axes = np.vstack([vtk_to_numpy(d.GetPointData().GetArray("semi_axes")) for d in src])
pts = np.vstack([vtk_to_numpy(d.GetPoints().GetData()) for d in out])
n = len(centres)
per = len(pts) // n
assert per * n == len(pts), (len(pts), n)
def rot(w, x, y, z):
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
# Glyphs come out in input point order within each piece (pieces in order):
# body k's glyph points are rows [k per, (k + 1) per).
worst = 0.0
for k in range(n):
    g = pts[k * per:(k + 1) * per] - centres[k]
    body = g @ rot(*q[k])                     # glyph points in the body frame
    ext = np.abs(body).max(axis=0)            # half-extents along the body axes
    worst = max(worst, np.abs(ext / axes[k] - 1).max())
    # every glyph point on the ellipsoid (x/a)^2 + (y/b)^2 + (z/c)^2 = 1
    worst = max(worst, np.abs(np.sum((body / axes[k]) ** 2, axis=1) - 1).max())
print("ellipsoids", n, "points per glyph", per, "worst relative deviation %.2e" % worst)
if png:
    view = GetActiveViewOrCreate("RenderView")
    view.ViewSize = [800, 600]
    view.Background = [1, 1, 1]
    try:
        view.UseColorPaletteForBackground = 0
    except AttributeError:
        pass
    d = Show(glyphs, view)
    ColorBy(d, ("POINTS", "velocity", "Magnitude"))
    view.CameraPosition = [0.09, -0.12, 0.09]
    view.CameraFocalPoint = [0, 0, 0.01]
    view.CameraViewUp = [0, 0, 1]
    ResetCamera(view)
    SaveScreenshot(png, view, ImageResolution=[800, 600])
    from vtkmodules.vtkIOImage import vtkPNGReader
    r = vtkPNGReader()
    r.SetFileName(png)
    r.Update()
    img = vtk_to_numpy(r.GetOutput().GetPointData().GetScalars()).astype(int)[:, :3]
    drawn = (np.abs(img - 255).sum(axis=1) > 30).mean()
    print("png", png, "drawn fraction %.3f" % drawn)
EOF2
# Under load pvbatch can reach the fresh Xvfb before it accepts clients
# ("bad X server connection", seen once under ctest -j2): try up to 3 times.
render_rice() {
  local k
  for k in 1 2 3; do
    PYTHONPATH=$SITE timeout 300 "${RENDER[@]}" pvbatch "$WORK/ellipsoids.py" \
      "$WORK/rice/series.pvd" $PNG >"$WORK/pv_rice.out" 2>&1 && return 0
    grep -q "bad X server connection" "$WORK/pv_rice.out" || return 1
    sleep 2
  done
  return 1
}
# A reader error is a failure even when the counts come out right: with
# Debian 12's current expat, raw appended data made VTK's reader print
# "Error parsing XML" for every piece (issue 27).
reader_errors() {  # reader_errors LABEL LOG
  local n
  n=$(grep -c 'vtkXML[A-Za-z]*\(Parser\|Reader\).*ERR\|ERR|.*vtkXML' "$2")
  if [ "$n" -eq 0 ]; then e2e_pass "$1: no VTK reader errors"
  else e2e_fail "$1: $n VTK reader error lines" "$(grep -m3 'ERR|' "$2")"; fi
}
reader_errors "pvbatch series.pvd (spheres, 2 ranks)" "$WORK/pv.out"
if render_rice; then
  reader_errors "pvbatch series.pvd (clumps)" "$WORK/pv_rice.out"
  line=$(grep '^ellipsoids' "$WORK/pv_rice.out")
  if echo "$line" | grep -q "^ellipsoids 500 " &&
    $PY -c "import sys; sys.exit(0 if float('$(echo "$line" | awk '{print $NF}')') < 0.02 else 1)" 2>/dev/null
  then e2e_pass "pvbatch Tensor Glyph: $line"
  else e2e_fail "pvbatch Tensor Glyph: want 500 ellipsoids within 2 % of the semi-axes" "$line"; fi
  if [ -n "$PNG" ]; then
    pl=$(grep '^png' "$WORK/pv_rice.out")
    frac=$(echo "$pl" | awk '{print $NF}')
    if [ -s "$PNG" ] && $PY -c "import sys; sys.exit(0 if 0.01 < float('$frac') < 0.95 else 1)" 2>/dev/null
    then e2e_pass "pvbatch renders the ellipsoids: $(basename "$PNG") $(stat -c %s "$PNG") bytes, drawn fraction $frac"
    else e2e_fail "pvbatch render: blank or missing image" "$pl"; fi
    [ -n "${SEEDDEM_KEEP_PNG:-}" ] && cp "$PNG" "$SEEDDEM_KEEP_PNG"
  fi
else
  e2e_fail "pvbatch Tensor Glyph runs" "$(grep -v '^ *[0-9]* *0x' "$WORK/pv_rice.out" | tail -20)"
fi
# --- force chains: contacts.xdmf through postprocess/force_chains.py (issue 25)
# The tiny scene with 300 particles (3 layers) settled (0.3 s) with
# output.contacts: ParaView's XDMF reader
# finds the last snapshot's contacts (count and largest normal force as
# results.h5 has them), and the script's Tube view renders.
CHAINS_PNG=""
[ ${#RENDER[@]} -gt 0 ] && CHAINS_PNG=$WORK/chains.png
render_chains() {  # as render_rice: up to 3 tries on a fresh Xvfb's refusal
  local k
  for k in 1 2 3; do
    PYTHONPATH=$SITE timeout 300 "${RENDER[@]:-env}" pvbatch "$SRC/postprocess/force_chains.py" \
      "$WORK/chains" ${CHAINS_PNG:+--png "$CHAINS_PNG"} >"$WORK/pv_chains.out" 2>&1 && return 0
    grep -q "bad X server connection" "$WORK/pv_chains.out" || return 1
    sleep 2
  done
  return 1
}
if timeout 120 "$SEEDDEM" run "$TINY" --quiet --out "$WORK/chains" --set simulation.duration=0.3 \
  --set insertion.0.count=300 --set insertion.0.jitter=0.0001 \
  --set output.contacts=true --set 'output.vtk={enabled: false}' >"$WORK/chains.out" 2>&1 &&
  render_chains &&
  line=$(grep '^contacts ' "$WORK/pv_chains.out") && ! grep -q 'ERR|' "$WORK/pv_chains.out" &&
  chains=$($PY - "$WORK/chains/results.h5" "$line" "$CHAINS_PNG" <<'EOF2'
import sys, h5py, numpy as np
with h5py.File(sys.argv[1], "r") as f:
    s = [k for k in sorted(f["snapshots"]) if f["snapshots"][k]["contacts"].attrs["contacts"] > 0][-1]
    c = f["snapshots"][s]["contacts"]
    m, fmax = int(c.attrs["contacts"]), c["normal_force"][()].max()
words = sys.argv[2].split()
assert int(words[1]) == m, f"{sys.argv[2]}: want {m} contacts"
assert abs(float(words[10]) - fmax) <= 1e-5 * fmax, f"{sys.argv[2]}: want max {fmax:.6g} N"
msg = f"{m} contacts, max normal force {fmax:.3g} N as in results.h5"
if sys.argv[3]:
    import matplotlib.image as mpimg
    img = mpimg.imread(sys.argv[3])[:, :, :3]
    drawn = (np.abs(img - 1).sum(axis=2) > 0.1).mean()
    assert 0.005 < drawn < 0.95, f"blank or full image: drawn fraction {drawn:.3f}"
    msg += f"; rendered, drawn fraction {drawn:.3f}"
print(msg)
EOF2
); then
  e2e_pass "pvbatch force_chains.py on contacts.xdmf: $chains"
else
  e2e_fail "pvbatch force_chains.py" "${chains:-}" "$(grep -v '^ *[0-9]* *0x' "$WORK/pv_chains.out" | tail -8)"
fi
e2e_finish || exit 1
# Everything else passed, but one check could not run: SKIPPED, not a pass
# (issue 23: a check that cannot run must not look like one that did).
if [ "${RENDER_SKIPPED:-0}" = 1 ]; then
  echo "skipped: the rendering check (install xvfb: scripts/install-deps.sh)"
  exit 77
fi
