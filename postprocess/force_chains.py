"""The force network of a run in ParaView (issue 25): contact segments as tubes
whose radius and colour follow the normal force, over the particles.

Needs a run with `output: {contacts: true}`, which writes each snapshot's
contacts into results.h5 (/snapshots/step_*/contacts) and contacts.xdmf
beside it. Run with ParaView's Python (pvbatch), not /usr/bin/python3:

    pvbatch postprocess/force_chains.py out/RUN [--time T] [--png chains.png]

Without --time the last snapshot with contacts. Prints one line:
    contacts N at t = T s, normal force max F1 N, mean F2 N
and, with --png, renders the view (800 x 600; needs an X display or
xvfb-run). In the ParaView GUI the same view is: File > Open contacts.xdmf
(XDMF Reader), Cell Data to Point Data, Extract Surface, Tube (Vary Radius: By Scalar,
normal_force), colour by
normal_force; open results.xdmf beside it for the particles (Point Gaussian,
Scale Array radius).
"""
import argparse
import os
import sys

import numpy as np
from paraview import servermanager as sm
from paraview.simple import (CellDatatoPointData, ColorBy, ExtractSurface, GetActiveViewOrCreate,
                             ResetCamera, SaveScreenshot, Show, Tube, UpdatePipeline, XDMFReader)
from vtkmodules.util.numpy_support import vtk_to_numpy


def leaves(b):
    if b is None:
        return []
    if b.IsA("vtkMultiBlockDataSet"):
        return sum((leaves(b.GetBlock(i)) for i in range(b.GetNumberOfBlocks())), [])
    return [b]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run", help="the run's output folder (results.h5, contacts.xdmf)")
    ap.add_argument("--time", type=float, default=None, help="snapshot time (s); default: the last")
    ap.add_argument("--png", default="", help="render the view to this PNG")
    a = ap.parse_args()
    path = os.path.join(a.run, "contacts.xdmf")
    if not os.path.exists(path):
        sys.exit(f"force_chains: no {path}: run with output: {{contacts: true}} "
                 "(and at least one snapshot with contacts)")
    contacts = XDMFReader(FileNames=[path])
    times = list(contacts.TimestepValues) or [0.0]
    t = times[-1] if a.time is None else min(times, key=lambda x: abs(x - a.time))
    UpdatePipeline(time=t, proxy=contacts)
    data = [d for d in leaves(sm.Fetch(contacts)) if d.GetNumberOfCells() > 0]
    fn = np.concatenate([vtk_to_numpy(d.GetCellData().GetArray("normal_force")) for d in data])
    print(f"contacts {len(fn)} at t = {t:.6g} s, normal force max {fn.max():.6g} N, "
          f"mean {fn.mean():.6g} N")
    if not a.png:
        return
    view = GetActiveViewOrCreate("RenderView")
    view.ViewSize = [800, 600]
    view.Background = [1, 1, 1]
    try:
        view.UseColorPaletteForBackground = 0
    except AttributeError:
        pass
    view.ViewTime = t
    # Tubes: radius from 0.05 to 0.5 of the mean contact length by force.
    pts = np.vstack([vtk_to_numpy(d.GetPoints().GetData()) for d in data])
    length = np.linalg.norm(pts[1::2] - pts[0::2], axis=1).mean()
    # Every segment has its own two points, so point data = cell data; Tube
    # needs polydata (the reader gives an unstructured grid).
    tubes = Tube(Input=ExtractSurface(Input=CellDatatoPointData(Input=contacts)))
    tubes.Scalars = ["POINTS", "normal_force"]
    tubes.Radius = 0.05 * length
    tubes.VaryRadius = "By Scalar"
    tubes.RadiusFactor = 10.0
    tubes.NumberofSides = 8
    d = Show(tubes, view)
    ColorBy(d, ("POINTS", "normal_force"))
    d.RescaleTransferFunctionToDataRange(True, False)
    results = os.path.join(a.run, "results.xdmf")
    if os.path.exists(results):
        particles = XDMFReader(FileNames=[results])
        p = Show(particles, view)
        p.SetRepresentationType("Point Gaussian")
        p.ScaleByArray = 1
        p.SetScaleArray = ["POINTS", "radius"]
        p.GaussianRadius = 1.0
        p.Opacity = 0.25
        ColorBy(p, None)
    view.CameraPosition = [1, -1.3, 0.8]
    view.CameraFocalPoint = [0, 0, 0]
    view.CameraViewUp = [0, 0, 1]
    ResetCamera(view)
    SaveScreenshot(a.png, view, ImageResolution=[800, 600])
    print(f"png {a.png}")


if __name__ == "__main__":
    main()
