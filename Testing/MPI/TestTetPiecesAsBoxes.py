"""When the Phase Space Volume representation draws tets as Lagrangian boxes (issue 11).

On several ranks the representation draws the reader's own tet pieces (BuildMesh on) as
Lagrangian boxes from the particles their points start with: the same tets, without
ParaView's redistributed copy of them and with the box path's level of detail. That is
right only while the tets are the reader's and the density drawn is their Density: this
script shows the real 32^3 z = 0 snapshot's tets on P ranks and checks, after each render,
which path rank 0's representation took:
  1. coloured by Density: the box path;
  2. coloured by StreamParity (another cell array): ParaView's tet path;
  3. back to Density: the box path again;
  4. behind a Transform (the points moved, the counts kept): the tet path;
  5. TetPiecesAsBoxes off: the tet path.
Each image of the density must be drawn (not empty), and 1 and 5 must agree (the same
tets, two paths).
Environment: DARKSHEET_PLUGIN, DARKSHEET_DATA, DARKSHEET_OUTPUT.
"""
import os
import sys

from paraview.simple import *  # noqa: F401,F403
from vtkmodules.vtkParallelCore import vtkMultiProcessController

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from distributed_scene import (compare, covered, make_view, oblique_camera,  # noqa: E402
                               read_png, representation_state, show_volume)

WIDTH, HEIGHT = 120, 100
ranks = vtkMultiProcessController.GetGlobalController().GetNumberOfProcesses()
output = os.environ["DARKSHEET_OUTPUT"]
os.makedirs(output, exist_ok=True)
LoadPlugin(os.environ["DARKSHEET_PLUGIN"], remote=False, ns=globals())

snapshot = OpenDataFile(os.path.join(os.environ["DARKSHEET_DATA"], "gadget4-n32", "hdf5",
                                     "snapshot_003.hdf5"))
snapshot.BuildMesh = 1
box = 50000.0
view = make_view(WIDTH, HEIGHT)
view.RemoteRenderThreshold = 0
failed = []


def shot(display, name, expect_boxes, drawn=True):
    path = os.path.join(output, name + ".png")
    Render(view)
    SaveScreenshot(path, view, ImageResolution=[WIDTH, HEIGHT])
    took = bool(representation_state(display)["BoxMode"])
    image = read_png(path)
    print(f"{name}: the {'box' if took else 'tet'} path, {covered(image):.3f} of the frame drawn")
    if took != expect_boxes:
        failed.append(f"{name}: expected the {'box' if expect_boxes else 'tet'} path")
    if drawn and covered(image) < 0.05:
        failed.append(f"{name}: nothing drawn")
    return image


display, lut, pwf = show_volume(snapshot, view, box)
oblique_camera(view, box)
density = shot(display, "density", ranks > 1)
ColorBy(display, ("CELLS", "StreamParity"))
shot(display, "stream-parity", False, drawn=False)  # the density's colour map: not drawn
ColorBy(display, ("CELLS", "Density"))
shot(display, "density-again", ranks > 1)
Hide(snapshot, view)

moved = Transform(Input=snapshot)
moved.Transform.Translate = [0.0, 0.0, 0.0]  # moves nothing, but is not the reader
moved_display, _, _ = show_volume(moved, view, box)
shot(moved_display, "transformed", False)
Hide(moved, view)

Show(snapshot, view)
display.TetPiecesAsBoxes = 0
redistributed = shot(display, "tets-redistributed", False)
within, psnr = compare(density, redistributed)
print(f"boxes vs redistributed tets: {within:.4f} within 2/255, {psnr:.1f} dB")
if not (within >= 0.99 and psnr >= 45.0):
    failed.append("the tet pieces drawn as boxes differ from the redistributed tets")
for f in failed:
    print("FAIL:", f, flush=True)
if failed:
    sys.exit(1)
print(f"tet pieces as boxes on {ranks} ranks: only the reader's tets coloured by Density")
