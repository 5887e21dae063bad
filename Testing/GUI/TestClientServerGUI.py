"""The ParaView GUI connected to `mpiexec -np P pvserver` (run_gui_client_server.sh): open
the real snapshot on the server, Show it as Phase Space Volume with nothing else set, save
a screenshot, then the GPU mass map, as a cluster user does from the GUI.

Both mesh paths: BuildMesh on (ParaView redistributes the tets across the server's ranks)
and off (the representation moves Lagrangian boxes to its bricks). The volume must cover
part of the frame (a view that drew nothing fails), the box image must be the tet image
(at least 99 % of pixels within 2/255 and 45 dB, as the distributed volume tests ask), and
the mass map of the particle pieces must hold all the particles' mass (N m, to 1e-6).
With DarkSheet's GUI part loaded on the client, the particle pieces' display must start
with the Lagrangian spacing of all ranks' pieces as its opacity unit distance.
Environment: DARKSHEET_PLUGIN, DARKSHEET_GUI_PLUGIN, DARKSHEET_DATA, DARKSHEET_GUI_TESTS,
DARKSHEET_OUTPUT, DARKSHEET_SERVER_RANKS.
"""
import os
import sys

from paraview import servermanager
from paraview.simple import *  # noqa: F401,F403

sys.path.insert(0, os.environ["DARKSHEET_GUI_TESTS"])
sys.path.insert(0, os.path.join(os.environ["DARKSHEET_GUI_TESTS"], "..", "MPI"))
from darksheet_gui import process_events  # noqa: E402
from distributed_scene import compare, covered, read_png  # noqa: E402

SIZE = [320, 240]
output = os.environ["DARKSHEET_OUTPUT"]
os.makedirs(output, exist_ok=True)
ranks = int(os.environ["DARKSHEET_SERVER_RANKS"])
failures = []


def fail(what):
    failures.append(what)
    print("FAIL:", what, flush=True)


connection = servermanager.ActiveConnection
served = connection.GetNumberOfDataPartitions() if connection else 0
print(f"GUI connected to a server of {served} rank(s), remote: "
      f"{bool(connection and connection.IsRemote())}", flush=True)
if served != ranks or not connection.IsRemote():
    fail(f"the GUI is not a client of the {ranks}-rank pvserver")
LoadPlugin(os.environ["DARKSHEET_PLUGIN"], remote=True, ns=globals())
LoadPlugin(os.environ["DARKSHEET_PLUGIN"], remote=False, ns=globals())
# DarkSheet's GUI part, client-only, as a GUI user loads it beside DarkSheet.
LoadPlugin(os.environ["DARKSHEET_GUI_PLUGIN"], remote=False, ns=globals())
SNAPSHOT = os.path.join(os.environ["DARKSHEET_DATA"], "gadget4-n32", "hdf5", "snapshot_003.hdf5")






def check_particle_piece_unit_distance(pieces, display):
    """The GUI part's default for the server's particle pieces: the Lagrangian spacing from
    all ranks' pieces together (bounds and the grid's particle count)."""
    b = pieces.GetDataInformation().GetBounds()
    particles = pieces.FieldData["NumberOfLagrangianPoints"].GetRange()[0]
    spacing = ((b[1] - b[0]) * (b[3] - b[2]) * (b[5] - b[4]) / particles) ** (1.0 / 3.0)
    print(f"GUI, {ranks} server ranks: the particle pieces' unit distance "
          f"{display.ScalarOpacityUnitDistance:.6g}, the Lagrangian spacing {spacing:.6g}",
          flush=True)
    if abs(display.ScalarOpacityUnitDistance - spacing) > 1e-9 * spacing:
        fail("the server's particle pieces did not get the Lagrangian spacing as unit distance")


def show_and_screenshot(build_mesh):
    snapshot = OpenDataFile(SNAPSHOT)
    snapshot.BuildMesh = build_mesh
    view = GetActiveViewOrCreate("RenderView")
    display = Show(snapshot, view)
    if build_mesh == 0:
        check_particle_piece_unit_distance(snapshot, display)
    display.SetRepresentationType("Phase Space Volume")
    ResetCamera(view)
    Render(view)
    process_events(0.5)
    path = os.path.join(output, f"gui-{ranks}ranks-mesh{build_mesh}.png")
    SaveScreenshot(path, view, ImageResolution=SIZE)
    return snapshot, display, read_png(path)


def mass_map(source):
    column = PhaseSpaceColumnDensity(Input=source, Resolution=[128, 128])
    column.UpdatePipeline()
    image = servermanager.Fetch(column, 0)
    mass = float(image.GetFieldData().GetArray("MassInView").GetValue(0))
    fields = source.FieldData
    expected = (fields["ParticleMass"].GetRange()[0] *
                fields["NumberOfLagrangianPoints"].GetRange()[0])
    Delete(column)
    return mass, expected


tets, tet_display, tet_image = show_and_screenshot(1)
Hide(tets)
boxes, box_display, box_image = show_and_screenshot(0)
within, psnr = compare(box_image, tet_image)
print(f"GUI, {ranks} server ranks: tets cover {covered(tet_image):.3f}, boxes cover "
      f"{covered(box_image):.3f} of the frame; boxes vs tets {within:.4f} within 2/255, "
      f"{psnr:.1f} dB", flush=True)
if covered(tet_image) < 0.05 or covered(box_image) < 0.05:
    fail("a volume is missing from the GUI's screenshot")
if within < 0.99 or psnr < 45.0:
    fail("the box path's image differs from the tets' in the GUI")
mass, expected = mass_map(boxes)
print(f"GUI mass map of the particle pieces: {mass:.9g}, particles {expected:.9g}", flush=True)
if not abs(mass / expected - 1.0) < 1e-6:
    fail("the GUI's mass map lost mass")
if not failures:
    print(f"GUI client of a {ranks}-rank pvserver: volume and mass map as on one process",
          flush=True)
