"""Emission-absorption across ranks: the Phase Space Volume representation under mpiexec.

ParaView redistributes the tets for ordered compositing (every rank holds every tet that
meets its brick of the view's kd-tree cuts), each rank's mapper integrates only its brick's
part of the rays, and IceT composites the ranks' images front to back. The result must be
the one-process image: at least 99 % of pixels within 2/255 per channel and at least 45 dB
(IceT reads 8 bits per rank back), and as close to DarkSheet's exact reference as the
one-process image is. The negative control, every rank drawing its tets whole
(ClipToBrick off), must fail that comparison, so the test can fail.

Usage (pvbatch under mpiexec, the script on rank 0):
  TestDistributedVolume.py --scene snapshot|zeldovich|tiny --write-baseline   (1 rank)
  TestDistributedVolume.py --scene snapshot|zeldovich|tiny [--build-mesh off]  (P ranks)
The first writes the one-process screenshot and the exact reference image (ctest fixture);
the second compares.

--tets redistributed (with the tets, on P ranks) makes ParaView redistribute the tets (the
general path, TetPiecesAsBoxes off); the default, boxes, lets the representation draw the
reader's tet pieces as Lagrangian boxes from the particles they start with, like
--build-mesh off but with the tets held by the source; the script checks which path rank
0's representation took.

--build-mesh off takes the Lagrangian box path instead: the reader or source makes a
particle piece without cells, the representation cuts it into Lagrangian boxes, moves
them to its own kd bricks and reports those to the view (nothing else moves). Its images
must pass the same comparisons with the one-process image of the explicit tets (the tet
path cannot draw a piece without cells: a black image fails them), also on 1 rank, where
the script says whether the box and the tet images are bit-identical. Scene "tiny" is a
Zel'dovich 2^3 grid: on 3 ranks rank 0 owns no Lagrangian cell (the empty-rank case). On
the box path the represented Density range (the representation's stand-in for its tets,
gathered from every rank) must be the BuildMesh On source's Density range, exactly. As a pvpython client of `mpiexec -np P pvserver -rc`
(run_client_server.sh starts both): --reverse-connect PORT --server-ranks P, the same
comparisons through the client, then the GPU mass map of the same data, whose mass must
be the particles' (N m). --client-renders (with --reverse-connect, the server started
without an X display: run_client_server.sh with DARKSHEET_SERVER_WITHOUT_DISPLAY=1):
ParaView then renders on the client from the data delivered to it, which must be the
case (the view says remote rendering is unavailable). The reader's tets must give the
one-process image there (the representation leaves them to the view instead of drawing
them as boxes on the server); a particle piece cannot be delivered, so the server reports
an error and the image must be empty; the mass map must run on the display-less server
(headless EGL). Environment: DARKSHEET_PLUGIN, DARKSHEET_DATA, DARKSHEET_OUTPUT.
"""
import argparse
import os
import sys

import numpy as np
from paraview import servermanager
from paraview.simple import *  # noqa: F401,F403
from vtkmodules.vtkParallelCore import vtkMultiProcessController

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from distributed_scene import (compare, covered, exact_reference, make_view,  # noqa: E402
                               oblique_camera, read_png, represented_cell_range,
                               representation_state, show_volume)

WIDTH, HEIGHT = 160, 136

parser = argparse.ArgumentParser()
parser.add_argument("--scene", choices=["snapshot", "zeldovich", "tiny"], required=True)
parser.add_argument("--build-mesh", choices=["on", "off"], default="on",
                    help="off: the P-rank run shows the particle piece (Lagrangian box path)")
parser.add_argument("--tets", choices=["boxes", "redistributed"], default="boxes",
                    help="with --build-mesh on, on P ranks: the representation draws the tet "
                         "pieces as Lagrangian boxes from their particles (TetPiecesAsBoxes, "
                         "the default) or lets ParaView redistribute the tets")
parser.add_argument("--write-baseline", action="store_true")
parser.add_argument("--baseline-dir", help="where the 1-rank run wrote its images")
parser.add_argument("--reverse-connect", type=int, help="pvpython client: listen on PORT")
parser.add_argument("--server-ranks", type=int, default=1, help="pvserver's rank count")
parser.add_argument("--client-renders", action="store_true",
                    help="the server has no X display: the client renders (see above)")
parser.add_argument("--engine", default="Automatic", choices=["Automatic", "GPU", "CPU Exact"],
                    help="the P-rank run's engine (Automatic takes CPU Exact on llvmpipe); the "
                         "GPU's k-buffer is made deep enough to be exact here")
args = parser.parse_args()

controller = vtkMultiProcessController.GetGlobalController()
rank = controller.GetLocalProcessId()
ranks = controller.GetNumberOfProcesses()
output = os.environ["DARKSHEET_OUTPUT"]
baseline_dir = args.baseline_dir or output
if args.write_baseline:
    output = baseline_dir
os.makedirs(output, exist_ok=True)
if args.reverse_connect:
    ReverseConnect(str(args.reverse_connect))  # the server's ranks connect back here
    rank, ranks = 0, args.server_ranks
    LoadPlugin(os.environ["DARKSHEET_PLUGIN"], remote=True, ns=globals())
LoadPlugin(os.environ["DARKSHEET_PLUGIN"], remote=False, ns=globals())


def log(*what):
    if rank == 0:
        print(*what, flush=True)


def open_scene(build_mesh=args.build_mesh):
    if args.scene == "snapshot":  # real GADGET-4 run, 32^3, z = 0
        source = OpenDataFile(os.path.join(os.environ["DARKSHEET_DATA"], "gadget4-n32", "hdf5",
                                           "snapshot_003.hdf5"))
        box = 50000.0
    else:
        source = ZeldovichSource()
        source.GridSize = 2 if args.scene == "tiny" else 64
        source.Seed = 7
        source.Redshift = 1.0
        box = source.BoxSize[0] if hasattr(source.BoxSize, "__len__") else source.BoxSize
    # Explicit both ways: ParaView's default, Automatic, would choose by the consumers.
    source.BuildMesh = 0 if build_mesh == "off" else 1
    source.UpdatePipeline()
    return source, float(box)


source, box = open_scene()


def particles_per_rank():
    """The particle piece's points on every rank (a pass-through filter on every rank writes
    its count), to show that the empty-rank scene has a rank holding no particle. (The
    filter's script runs in this interpreter on rank 0, whose globals ParaView changes
    around it, `output` and `min` among them: they are put back.)"""
    folder = output
    saved = dict(globals())
    counter = ProgrammableFilter(Input=source)
    counter.OutputDataSetType = "Same as Input"
    counter.Script = f"""
from vtkmodules.vtkParallelCore import vtkMultiProcessController
c = vtkMultiProcessController.GetGlobalController()
data = self.GetInputDataObject(0, 0)
self.GetOutputDataObject(0).ShallowCopy(data)
with open({folder!r} + "/particles.%d" % (c.GetLocalProcessId() if c else 0), "w") as f:
    f.write("%d %d" % (data.GetNumberOfPoints(), data.GetNumberOfCells()))
"""
    counter.UpdatePipeline()
    Delete(counter)
    for name in [n for n in globals() if n not in saved]:  # e.g. numpy_interface's min
        del globals()[name]
    globals().update(saved)
    counts = []
    for r in range(ranks):
        with open(os.path.join(folder, f"particles.{r}")) as f:
            counts.append(tuple(int(v) for v in f.read().split()))
    return counts


view = make_view(WIDTH, HEIGHT)
display, lut, pwf = show_volume(source, view, box)
camera = oblique_camera(view, box)


def screenshot(name):
    path = os.path.join(output, name)
    Render(view)
    SaveScreenshot(path, view, ImageResolution=[WIDTH, HEIGHT])
    return path






def check_density_range():
    """Box path: the representation's stand-in for its tets (GetRenderedDataObject) makes
    the represented data information, gathered from every rank (an empty rank's included),
    hold the Density range of the tets: the BuildMesh On source's array range, exactly."""
    tets, _ = open_scene("on")
    expected = tets.CellData["Density"].GetRange()
    Delete(tets)
    shown = represented_cell_range(display, "Density")
    print(f"represented Density range {shown}, the tets' {expected}")
    if shown != expected:
        return ["the represented Density range is not the tets' range"]
    return []


def check_mass_map():
    """The GPU mass map of the whole box down -z, through the client: all the mass (the
    source's tets, or its particle pieces with --build-mesh off)."""
    column = PhaseSpaceColumnDensity(Input=source, Resolution=[128, 128])
    column.UpdatePipeline()
    image = servermanager.Fetch(column, 0)  # the image lives on rank 0
    mass = float(image.GetFieldData().GetArray("MassInView").GetValue(0))
    fields = source.FieldData
    expected = fields["ParticleMass"].GetRange()[0] * fields["NumberOfLagrangianPoints"].GetRange()[0]
    print(f"mass map through the client: mass in view {mass:.9g}, particles {expected:.9g}, "
          f"image {image.GetDimensions()}")
    if not abs(mass / expected - 1.0) < 1e-6:
        return ["the mass map through the client lost mass"]
    return []


def check_client_rendering(image, one):
    """--client-renders: the view renders on the client; tets give the one-process image,
    a particle piece an empty one (the server's error says why); the mass map works.
    Exits."""
    failed = []
    if view.GetClientSideObject().GetRemoteRenderingAvailable():
        failed.append("remote rendering is available: the server has a display")
    within, psnr = compare(image, one)
    print(f"client renders: {within:.4f} of pixels within 2/255 of 1 rank, {psnr:.1f} dB, "
          f"{covered(image):.4f} of the frame covered")
    if args.build_mesh == "off":
        if covered(image) > 0.0:
            failed.append("a particle piece drew something where the client renders")
    elif not (within >= 0.99 and psnr >= 45.0):
        failed.append("the client's image differs from the one-process image")
    failed += check_mass_map()
    for f in failed:
        print("FAIL:", f, flush=True)
    if not failed:
        print("the client renders: checked (" +
              ("a particle piece drew nothing" if args.build_mesh == "off"
               else "the tets give the one-process image") + ")", flush=True)
    sys.exit(1 if failed else 0)


if args.write_baseline:
    assert ranks == 1, "the baseline is the one-process image"
    shot = screenshot(f"{args.scene}-1rank.png")
    exact = exact_reference(PhaseSpaceReferenceRender, source, camera, WIDTH, HEIGHT, lut, pwf, display)
    np.save(os.path.join(output, f"{args.scene}-reference.npy"), exact)
    within, psnr = compare(read_png(shot), exact)
    print(f"1 rank vs exact reference: {within:.4f} of pixels within 2/255, {psnr:.1f} dB")
    sys.exit(0)

# P ranks.
view.RemoteRenderThreshold = 0  # a client renders on the server (IceT), never locally
display.Engine = args.engine
if args.engine == "GPU":
    display.KBufferSize = 512  # above the depth complexity (392 on these snapshots)
    log("engine: GPU, K = 512")
display.TetPiecesAsBoxes = 1 if args.tets == "boxes" else 0
shot = screenshot(f"{args.scene}-{ranks}ranks.png")
# Which path this rank's representation took (on a client, the client's: not checked).
box_path = None if args.reverse_connect else representation_state(display)["BoxMode"]
display.ClipToBrick = 0
unclipped = screenshot(f"{args.scene}-{ranks}ranks-unclipped.png")
display.ClipToBrick = 1
pieces = (particles_per_rank()
          if (args.build_mesh == "off" or args.scene == "tiny") and not args.reverse_connect
          else None)
if rank == 0:
    one = read_png(os.path.join(baseline_dir, f"{args.scene}-1rank.png"))
    exact = np.load(os.path.join(baseline_dir, f"{args.scene}-reference.npy"))
    image = read_png(shot)
    control = read_png(unclipped)
    if args.client_renders:
        check_client_rendering(image, one)
    within, psnr = compare(image, one)
    print(f"{ranks} ranks vs 1 rank: {within:.4f} of pixels within 2/255, {psnr:.1f} dB")
    one_within, one_psnr = compare(one, exact)
    p_within, p_psnr = compare(image, exact)
    print(f"vs exact reference: 1 rank {one_within:.4f} / {one_psnr:.1f} dB, "
          f"{ranks} ranks {p_within:.4f} / {p_psnr:.1f} dB")
    c_within, c_psnr = compare(control, one)
    print(f"negative control (no brick clip) vs 1 rank: {c_within:.4f} within 2/255, "
          f"{c_psnr:.1f} dB")
    failed = []
    expect_boxes = args.build_mesh == "off" or (args.tets == "boxes" and ranks > 1)
    if box_path is not None:
        print(f"rank 0's representation took the {'box' if box_path else 'tet'} path")
        if bool(box_path) != expect_boxes:
            failed.append(f"expected the {'box' if expect_boxes else 'tet'} path")
    if not (within >= 0.99 and psnr >= 45.0):
        failed.append("the distributed image differs from the one-process image")
    # As close to the reference as one process, up to what the 8-bit readback per rank
    # allows (the same bar as against the one-process image).
    if p_within < min(one_within, 0.99) or p_psnr < min(one_psnr, 45.0):
        failed.append("the distributed image is further from the reference than one process")
    if ranks > 1 and within >= 0.99 and c_within >= 0.99 and c_psnr >= 45.0:
        failed.append("the negative control passes: the comparison cannot fail")
    if pieces is not None:
        print("pieces (points, cells) per rank:", pieces)
        if args.build_mesh == "off" and any(cells for _, cells in pieces):
            failed.append("BuildMesh off gave cells: the box path was not taken")
        if args.scene == "tiny" and ranks > 2 and min(points for points, _ in pieces) > 0:
            failed.append("the empty-rank scene has no rank without particles")
    if args.build_mesh == "off":
        differing = int((np.abs(image - one).max(axis=2) > 0).sum())
        print(f"Lagrangian boxes on {ranks} rank(s) vs the one-process tet image: "
              f"{'bit-identical' if differing == 0 else f'{differing} pixels differ'}, "
              f"largest difference {int(np.abs(image - one).max())}/255")
    if args.build_mesh == "off":
        failed += check_density_range()
    if args.reverse_connect:
        # From tets, or (BuildMesh off) from the particle pieces, each server rank's slab
        # cut into Lagrangian boxes.
        failed += check_mass_map()
    for f in failed:
        print("FAIL:", f, flush=True)
    if failed:
        sys.exit(1)
    print(f"distributed volume on {ranks} ranks matches one process"
          + (" (Lagrangian boxes)" if args.build_mesh == "off" else
             " (tet pieces as Lagrangian boxes)" if expect_boxes else " (tets redistributed)"))
