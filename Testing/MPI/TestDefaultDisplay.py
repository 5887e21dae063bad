"""What a new user does: open the snapshot, Show it, pick Phase Space Volume, nothing more
(no ColorBy, no transfer function), and save a screenshot larger than the view, on P ranks;
and the same with nothing set at all (BuildMesh Automatic and the display type its hint
gives).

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
    """The new user's screenshots of the snapshot with BuildMesh `build_mesh` (None: the
    reader's default, Automatic, and the display's default type, which its XML hint makes
    Phase Space Volume), and what the display colours by, its type and the piece's cells."""
    snapshot = OpenDataFile(SNAPSHOT)
    if build_mesh is not None:
        snapshot.BuildMesh = build_mesh
    view = CreateRenderView(ViewSize=VIEW_SIZE)
    display = Show(snapshot, view)
    if build_mesh is not None:
        display.SetRepresentationType("Phase Space Volume")
    ResetCamera(view)
    images = []
    name = "default" if build_mesh is None else "mesh%d" % build_mesh
    for size in SCREENSHOTS:
        path = os.path.join(output, "default-%s-%dx%d.png" % (name, size[0], size[1]))
        SaveScreenshot(path, view, ImageResolution=size)
        images.append(read_png(path))
    shown = (display.ColorArrayName[1] or "nothing", display.Representation,
             snapshot.GetDataInformation().GetNumberOfCells())
    Delete(display)
    Delete(view)
    Delete(snapshot)
    return images, shown


tets, tets_shown = default_screenshots(1)
failures = []
for build_mesh in (0, None):
    boxes, shown = default_screenshots(build_mesh)
    what = "BuildMesh off" if build_mesh == 0 else "defaults"
    print(f"{ranks} ranks, {what}: {shown[1]} display coloured by {shown[0]}, the reader's "
          f"output {shown[2]} cells; with BuildMesh on: coloured by {tets_shown[0]}")
    if build_mesh is None and (shown[1] != "Phase Space Volume" or shown[2] != 0):
        failures.append("defaults: not a Phase Space Volume display of the particle piece")
    for size, tet_image, box_image in zip(SCREENSHOTS, tets, boxes):
        label = "%s, %dx%d" % (what, size[0], size[1])
        within, psnr = compare(box_image, tet_image)
        print(f"  {label}: tets cover {covered(tet_image):.3f}, boxes {covered(box_image):.3f}"
              f" of the frame; boxes vs tets {within:.4f} within 2/255, {psnr:.1f} dB")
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
