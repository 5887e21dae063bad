"""In the ParaView GUI, a Lagrangian particle piece's display starts with the opacity unit
distance of the Lagrangian spacing, as a tet mesh does (Plugin/GUI/
pqDarkSheetParticlePieceDefaults.h).

Run by `paraview --script=... --exit`. ParaView gives a new display the input's approximate
cell length, diagonal / cbrt(cells); a particle piece (the reader's BuildMesh Automatic,
its default) has no cells, so without DarkSheet's GUI part it gets the whole diagonal and
the Phase Space Volume in Color Map Editor mode is a faint fog. Checked, in one GUI:
 - negative control, before the GUI part is loaded: the piece's display gets the diagonal;
 - with it: the piece gets the mean Lagrangian spacing cbrt(bounds' volume / N), within 25 %
   of what ParaView itself gives the tet mesh of the same snapshot (BuildMesh on: its
   approximate cell length, 1.16 times the spacing here, the tets' periodic copies
   reaching past the box);
 - the pictures: in Color Map Editor mode, with the same log colour and opacity maps, the
   piece's screenshot at its default must look like the tet mesh's at its default (40 dB),
   and the piece at the control's diagonal must not (the faint picture the default
   replaces: at least 10 dB further);
 - the Zel'dovich source's particle piece gets its spacing too;
 - a value set after Show stays.
Environment: DARKSHEET_PLUGIN, DARKSHEET_GUI_PLUGIN, DARKSHEET_DATA, DARKSHEET_OUTPUT,
DARKSHEET_GUI_TESTS (this directory).
"""
import math
import os
import sys

from paraview.simple import *  # noqa: F401,F403

sys.path.insert(0, os.environ["DARKSHEET_GUI_TESTS"])
sys.path.insert(0, os.path.join(os.environ["DARKSHEET_GUI_TESTS"], "..", "MPI"))
from darksheet_gui import process_events  # noqa: E402
from distributed_scene import compare, covered, read_png  # noqa: E402

SIZE = [240, 180]
SNAPSHOT = os.path.join(os.environ["DARKSHEET_DATA"], "gadget4-n32", "hdf5", "snapshot_003.hdf5")
output = os.environ["DARKSHEET_OUTPUT"]
os.makedirs(output, exist_ok=True)
failures = []


def fail(what):
    failures.append(what)
    print("FAIL:", what, flush=True)


def open_snapshot(build_mesh):
    source = OpenDataFile(SNAPSHOT)
    source.BuildMesh = build_mesh
    source.UpdatePipeline()
    return source


def diagonal(info):
    b = info.GetBounds()
    return math.sqrt((b[1] - b[0]) ** 2 + (b[3] - b[2]) ** 2 + (b[5] - b[4]) ** 2)


LoadPlugin(os.environ["DARKSHEET_PLUGIN"], ns=globals())
view = GetActiveViewOrCreate("RenderView")
view.OrientationAxesVisibility = 0

# Negative control: ParaView's own default for a particle piece.
control = open_snapshot(0)
control_display = Show(control, view)
control_info = control.GetDataInformation()
control_default = control_display.ScalarOpacityUnitDistance
print(f"without DarkSheet's GUI part: the particle piece ({control_info.GetNumberOfCells()} "
      f"cells) gets {control_default:.6g}, its diagonal is {diagonal(control_info):.6g}",
      flush=True)
if abs(control_default - diagonal(control_info)) > 1e-9 * diagonal(control_info):
    fail("the control did not get ParaView's cell-free default (the diagonal)")
Hide(control, view)

LoadPlugin(os.environ["DARKSHEET_GUI_PLUGIN"], remote=False, ns=globals())
pieces = open_snapshot(2)  # Automatic, the reader's default: the particle piece here
piece_display = Show(pieces, view)
info = pieces.GetDataInformation()
particles = pieces.FieldData["NumberOfLagrangianPoints"].GetRange()[0]
b = info.GetBounds()
expected = ((b[1] - b[0]) * (b[3] - b[2]) * (b[5] - b[4]) / particles) ** (1.0 / 3.0)
piece_default = piece_display.ScalarOpacityUnitDistance
Hide(pieces, view)
tets = open_snapshot(1)
tet_display = Show(tets, view)
tet_default = tet_display.ScalarOpacityUnitDistance
print(f"with it: the particle piece ({info.GetNumberOfCells()} cells, {particles:.0f} "
      f"particles) gets {piece_default:.6g} (the Lagrangian spacing: {expected:.6g}); "
      f"ParaView gives the tet mesh ({tets.GetDataInformation().GetNumberOfCells()} cells) "
      f"{tet_default:.6g}", flush=True)
if info.GetNumberOfCells() != 0:
    fail("the reader's default output is not the particle piece")
if abs(piece_default - expected) > 1e-9 * expected:
    fail("the particle piece's display did not get the Lagrangian spacing")
if abs(piece_default / tet_default - 1.0) > 0.25:
    fail("the particle piece's unit distance is far from ParaView's for the tet mesh")


def color_map_editor(display):
    display.SetRepresentationType("Phase Space Volume")
    Render(view)  # a particle piece offers Density once its display has updated
    display.TransferFunctionMode = "Color Map Editor"
    ColorBy(display, ("CELLS", "Density"))


def screenshot(source, name):
    for other in (pieces, tets):
        if other is not source:
            Hide(other, view)
    Show(source, view)
    view.CameraPosition = [25000 + 2.1 * 50000 * math.cos(0.4),
                           25000 + 1.3 * 50000 * math.sin(0.4), 25000 + 1.1 * 50000]
    view.CameraFocalPoint = [25000, 25000, 25000]
    view.CameraViewUp = [0, 0, 1]
    view.CameraViewAngle = 30
    Render(view)
    process_events(0.2)
    path = os.path.join(output, name)
    SaveScreenshot(path, view, ImageResolution=SIZE)
    return read_png(path)


color_map_editor(tet_display)
Show(pieces, view)
color_map_editor(piece_display)
mean = float(tets.FieldData["MeanDensity"].GetRange()[0])
lut = GetColorTransferFunction("Density")
lut.UseLogScale = 1
nodes = [(-0.5, 0.05, 0.0, 0.15, 0.0), (0.3, 0.45, 0.1, 0.65, 0.03),
         (1.2, 0.95, 0.35, 0.4, 0.15), (2.2, 1.0, 0.75, 0.2, 0.5), (3.5, 1.0, 1.0, 0.95, 0.9)]
lut.RGBPoints = [v for n in nodes for v in (mean * 10 ** n[0], n[1], n[2], n[3])]
pwf = GetOpacityTransferFunction("Density")
pwf.UseLogScale = 1
pwf.Points = [v for n in nodes for v in (mean * 10 ** n[0], n[4], 0.5, 0.0)]
tet_image = screenshot(tets, "ParticlePieceDefaultsGUI-tets.png")
piece_image = screenshot(pieces, "ParticlePieceDefaultsGUI-pieces.png")
piece_display.ScalarOpacityUnitDistance = control_default
faint_image = screenshot(pieces, "ParticlePieceDefaultsGUI-pieces-diagonal.png")
within, psnr = compare(piece_image, tet_image)
faint_within, faint_psnr = compare(faint_image, tet_image)
print(f"Color Map Editor, both at their defaults: the piece covers {covered(piece_image):.3f} "
      f"of the frame, the tets {covered(tet_image):.3f}; piece vs tets {within:.4f} within "
      f"2/255, {psnr:.1f} dB; the piece at the diagonal vs tets {faint_within:.4f}, "
      f"{faint_psnr:.1f} dB", flush=True)
if covered(tet_image) < 0.05:
    fail("the tet mesh's volume is missing from its screenshot")
if psnr < 40.0:
    fail("the particle piece at its default does not look like the tet mesh at its default")
if not faint_psnr < psnr - 10.0:
    fail("the diagonal's picture is as close to the tets' as the default's: the check "
         "cannot tell them apart")

# The Zel'dovich source's particle piece (BuildMesh Automatic, its default) too.
source = ZeldovichSource(GridSize=16, BoxSize=100000.0)
source.UpdatePipeline()
source_display = Show(source, view)
sb = source.GetDataInformation().GetBounds()
source_spacing = ((sb[1] - sb[0]) * (sb[3] - sb[2]) * (sb[5] - sb[4]) / 16 ** 3) ** (1.0 / 3.0)
print(f"the Zel'dovich source's particle piece gets {source_display.ScalarOpacityUnitDistance:.6g}"
      f" (the Lagrangian spacing: {source_spacing:.6g})", flush=True)
if abs(source_display.ScalarOpacityUnitDistance - source_spacing) > 1e-9 * source_spacing:
    fail("the Zel'dovich source's particle piece did not get the Lagrangian spacing")
Hide(source, view)

piece_display.ScalarOpacityUnitDistance = 777.0
Render(view)
process_events(0.2)
if piece_display.ScalarOpacityUnitDistance != 777.0:
    fail("a unit distance set after Show was changed")
if not failures:
    print("GUI particle piece starts with the Lagrangian spacing as its opacity unit distance",
          flush=True)
