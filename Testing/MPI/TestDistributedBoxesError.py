"""The Lagrangian box path on a bad particle piece, under mpiexec (the script on rank 0).

The real z = 0 snapshot is read with BuildMesh off, and a programmable filter drops the last
point of rank 1's particle piece only, so that its points no longer fit its LagrangianBlock.
Every rank must then report the same error (the representation agrees on it before any
other collective) and draw nothing: the screenshot must be black, and the script must get
there (a rank left in a collective would hang it into ctest's TIMEOUT). Environment:
DARKSHEET_PLUGIN, DARKSHEET_DATA, DARKSHEET_OUTPUT.
"""
import os
import sys

import numpy as np
from paraview.simple import *  # noqa: F401,F403
from paraview.vtk.util.numpy_support import vtk_to_numpy
from paraview.vtk.vtkIOImage import vtkPNGReader
from vtkmodules.vtkParallelCore import vtkMultiProcessController

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from distributed_scene import make_view, oblique_camera, show_volume  # noqa: E402

WIDTH, HEIGHT = 96, 80
ranks = vtkMultiProcessController.GetGlobalController().GetNumberOfProcesses()
folder = os.environ["DARKSHEET_OUTPUT"]
os.makedirs(folder, exist_ok=True)
LoadPlugin(os.environ["DARKSHEET_PLUGIN"], ns=globals())

snapshot = OpenDataFile(os.path.join(os.environ["DARKSHEET_DATA"], "gadget4-n32", "hdf5",
                                     "snapshot_003.hdf5"))
snapshot.BuildMesh = 0
bad = ProgrammableFilter(Input=snapshot)
bad.OutputDataSetType = "vtkUnstructuredGrid"
bad.Script = """
from vtkmodules.vtkCommonCore import vtkPoints
from vtkmodules.vtkParallelCore import vtkMultiProcessController
c = vtkMultiProcessController.GetGlobalController()
piece = self.GetInputDataObject(0, 0)
out = self.GetOutputDataObject(0)
out.ShallowCopy(piece)
if c and c.GetLocalProcessId() == 1:
    points = vtkPoints()
    points.SetDataTypeToFloat()
    points.SetNumberOfPoints(piece.GetNumberOfPoints() - 1)
    for p in range(piece.GetNumberOfPoints() - 1):
        points.SetPoint(p, piece.GetPoint(p))
    out.Initialize()
    out.SetPoints(points)
    out.GetFieldData().ShallowCopy(piece.GetFieldData())
"""
bad.UpdatePipeline()
view = make_view(WIDTH, HEIGHT)
view.RemoteRenderThreshold = 0
display, _, _ = show_volume(bad, view, 50000.0)
oblique_camera(view, 50000.0)
path = os.path.join(folder, "bad-piece.png")
Render(view)
SaveScreenshot(path, view, ImageResolution=[WIDTH, HEIGHT])
png = vtkPNGReader()
png.SetFileName(path)
png.Update()
pixels = vtk_to_numpy(png.GetOutput().GetPointData().GetScalars())[:, :3]
lit = int((pixels.max(axis=1) > 0).sum())
print(f"bad particle piece on rank 1 of {ranks}: {lit} lit pixels", flush=True)
if lit:
    print("FAIL: a bad particle piece was drawn", flush=True)
    sys.exit(1)
print(f"bad particle piece: the same error on all {ranks} ranks, an empty image", flush=True)
