"""What a new user does: open the snapshot, Show it, pick Phase Space Volume, nothing more
(no ColorBy, no transfer function), and save a screenshot larger than the view, on P ranks.

The reader with BuildMesh on gives tets and ParaView colours them by their active Density;
with BuildMesh off it gives a particle piece without cells, whose cell arrays ParaView's
data information leaves out (no cells), so nothing is coloured. The representation must
draw the volume in both cases (the mapper draws the density whatever is coloured; the
default transfer function is DarkSheet's own), and both images must agree: the box path
against the tets, at least 99 % of pixels within 2/255 and 45 dB, as the distributed
volume tests ask. A blank image (a volume the view never draws) fails: the volume must
cover part of the frame. Sizes: the view is 160x120; screenshots at 320x240 (twice the
view: ParaView magnifies, rendering tiles) and 200x150 (the view resized).

Usage: mpiexec -np P pvbatch TestDefaultDisplay.py (the script on rank 0).
Environment: DARKSHEET_PLUGIN, DARKSHEET_DATA, DARKSHEET_OUTPUT.
"""
import os
import sys

from paraview.simple import *  # noqa: F401,F403
from vtkmodules.vtkParallelCore import vtkMultiProcessController

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from distributed_scene import compare, covered, read_png  # noqa: E402

LoadPlugin(os.environ["DARKSHEET_PLUGIN"], remote=False, ns=globals())
ranks = vtkMultiProcessController.GetGlobalController().GetNumberOfProcesses()
output = os.environ["DARKSHEET_OUTPUT"]
os.makedirs(output, exist_ok=True)
SNAPSHOT = os.path.join(os.environ["DARKSHEET_DATA"], "gadget4-n32", "hdf5", "snapshot_003.hdf5")
VIEW_SIZE = [160, 120]
SCREENSHOTS = [[320, 240], [200, 150]]




def default_screenshots(build_mesh):
    """The new user's screenshots of the snapshot with BuildMesh `build_mesh`."""
    snapshot = OpenDataFile(SNAPSHOT)
    snapshot.BuildMesh = build_mesh
    view = CreateRenderView(ViewSize=VIEW_SIZE)
    display = Show(snapshot, view)
    display.SetRepresentationType("Phase Space Volume")
    ResetCamera(view)
    images = []
    for size in SCREENSHOTS:
        path = os.path.join(output, "default-mesh%d-%dx%d.png" % (build_mesh, size[0], size[1]))
        SaveScreenshot(path, view, ImageResolution=size)
        images.append(read_png(path))
    coloured = display.ColorArrayName[1] or "nothing"
    Delete(display)
    Delete(view)
    Delete(snapshot)
    return images, coloured






tets, tets_colour = default_screenshots(1)
boxes, boxes_colour = default_screenshots(0)
failures = []
for size, tet_image, box_image in zip(SCREENSHOTS, tets, boxes):
    label = "%dx%d" % tuple(size)
    within, psnr = compare(box_image, tet_image)
    print(f"{ranks} ranks, {label}: tets coloured by {tets_colour}, covering "
          f"{covered(tet_image):.3f}; boxes coloured by {boxes_colour}, covering "
          f"{covered(box_image):.3f}; boxes vs tets {within:.4f} within 2/255, {psnr:.1f} dB")
    if covered(tet_image) < 0.05 or covered(box_image) < 0.05:
        failures.append(f"{label}: a volume missing from the default display")
    if box_image.shape != (size[1], size[0], 3):
        failures.append(f"{label}: the screenshot is {box_image.shape[1]}x{box_image.shape[0]}")
    if within < 0.99 or psnr < 45.0:
        failures.append(f"{label}: the box path's default image differs from the tets'")
for failure in failures:
    print("FAIL:", failure)
if not failures:
    print(f"default display on {ranks} ranks: the volume is drawn, boxes == tets")
