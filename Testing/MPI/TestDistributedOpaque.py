"""Opaque geometry and tiles across ranks: the Phase Space Volume with an opaque sphere in
the middle of the box, on P ranks, must be the one-process image.

Why it can go wrong: IceT composites the ranks' images front to back by their bricks and
reads no depth, so a rank's rays must stop at the opaque surface inside its own brick and
nowhere else. ParaView moves the sphere's polygons to the view's cuts (its geometry
representation is redistributable); on the box path those cuts are the representation's
bricks (USE_BOUNDS_FOR_REDISTRIBUTION). Each rank's mapper reads the depth of the opaque
geometry it drew. With --engine GPU and --budget-mib, the k-buffer does not fit and every
rank renders its view tile by tile.

The comparison is the distributed volume tests': at least 99 % of pixels within 2/255 per
channel and at least 45 dB against the one-process image. Its negative control, every rank
drawing its tets whole (ClipToBrick off), must fail it.

Usage (pvbatch under mpiexec, the script on rank 0):
  TestDistributedOpaque.py --write-baseline                         (1 rank, tets, CPU)
  TestDistributedOpaque.py [--build-mesh off | --tets redistributed] [--engine GPU --budget-mib M]
                                                                    (P ranks)
Environment: DARKSHEET_PLUGIN, DARKSHEET_DATA, DARKSHEET_OUTPUT.
"""
import argparse
import os
import sys

from paraview.simple import *  # noqa: F401,F403
from vtkmodules.vtkParallelCore import vtkMultiProcessController

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from distributed_scene import (compare, make_view, oblique_camera, read_png,  # noqa: E402
                               representation_state,
                               show_volume)

WIDTH, HEIGHT = 160, 136

parser = argparse.ArgumentParser()
parser.add_argument("--write-baseline", action="store_true")
parser.add_argument("--baseline-dir", help="where the 1-rank run wrote its image")
parser.add_argument("--build-mesh", choices=["on", "off"], default="on")
parser.add_argument("--tets", choices=["boxes", "redistributed"], default="boxes",
                    help="with the tets on P ranks: drawn as Lagrangian boxes (the default) "
                         "or redistributed by ParaView (TetPiecesAsBoxes off)")
parser.add_argument("--engine", default="Automatic", choices=["Automatic", "GPU", "CPU Exact"])
parser.add_argument("--budget-mib", type=int, default=0, help="GPU memory budget (tiles)")
args = parser.parse_args()

ranks = vtkMultiProcessController.GetGlobalController().GetNumberOfProcesses()
output = os.environ["DARKSHEET_OUTPUT"]
baseline_dir = args.baseline_dir or output
if args.write_baseline:
    output = baseline_dir
os.makedirs(output, exist_ok=True)
LoadPlugin(os.environ["DARKSHEET_PLUGIN"], remote=False, ns=globals())

snapshot = OpenDataFile(os.path.join(os.environ["DARKSHEET_DATA"], "gadget4-n32", "hdf5",
                                     "snapshot_003.hdf5"))
snapshot.BuildMesh = 1 if args.build_mesh == "on" else 0
box = 50000.0
view = make_view(WIDTH, HEIGHT)
display, lut, pwf = show_volume(snapshot, view, box)
sphere = Sphere(Center=[0.5 * box] * 3, Radius=0.28 * box, ThetaResolution=48, PhiResolution=48)
surface = Show(sphere, view)
surface.SetRepresentationType("Surface")
surface.ColorArrayName = ["POINTS", ""]
surface.AmbientColor = surface.DiffuseColor = [0.3, 0.8, 0.35]
oblique_camera(view, box)
if args.engine == "GPU":
    display.Engine = "GPU"
    display.KBufferSize = 512  # above the depth complexity of this snapshot: exact
if args.budget_mib:
    display.MemoryBudgetMiB = args.budget_mib
display.TetPiecesAsBoxes = 1 if args.tets == "boxes" else 0


def screenshot(name):
    path = os.path.join(output, name)
    Render(view)
    SaveScreenshot(path, view, ImageResolution=[WIDTH, HEIGHT])
    return read_png(path)




if args.write_baseline:
    assert ranks == 1, "the baseline is the one-process image"
    image = screenshot("opaque-1rank.png")
    green = (image[..., 1] > image[..., 0] + 40).mean()
    print(f"1 rank: the sphere covers {green:.3f} of the frame")
    if green < 0.03:
        print("FAIL: the opaque sphere is not in the baseline image")
    sys.exit(0)

view.RemoteRenderThreshold = 0
image = screenshot(f"opaque-{ranks}ranks.png")
display.ClipToBrick = 0
unclipped = screenshot(f"opaque-{ranks}ranks-unclipped.png")
display.ClipToBrick = 1
one = read_png(os.path.join(baseline_dir, "opaque-1rank.png"))
within, psnr = compare(image, one)
c_within, c_psnr = compare(unclipped, one)
display.UpdatePropertyInformation()
path = "box" if representation_state(display)["BoxMode"] else "tet"
label = (f"{ranks} ranks, BuildMesh {args.build_mesh}, the {path} path, engine "
         f"{display.GetPropertyValue('EngineInUse')}"
         + (f", budget {args.budget_mib} MiB" if args.budget_mib else ""))
print(f"{label}: vs 1 rank {within:.4f} within 2/255, {psnr:.1f} dB; "
      f"negative control (no brick clip) {c_within:.4f}, {c_psnr:.1f} dB")
failures = []
expected_path = "box" if args.build_mesh == "off" or args.tets == "boxes" else "tet"
if path != expected_path:
    failures.append(f"the representation took the {path} path, not the {expected_path} path")
if within < 0.99 or psnr < 45.0:
    failures.append("the opaque scene differs from the one-process image")
if c_within >= 0.99 and c_psnr >= 45.0:
    failures.append("the negative control passes: the comparison cannot fail")
for failure in failures:
    print("FAIL:", failure)
if not failures:
    print(f"opaque geometry on {ranks} ranks matches one process")
