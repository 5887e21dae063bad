"""Level of detail of the Lagrangian box path across ranks (issue 11 section 2: "level of
detail ... keep working per rank").

With BuildMesh off the Phase Space Volume representation cuts each rank's slab into
Lagrangian boxes of LagrangianBoxEdge cells and sends each box to every rank whose brick it
meets; with LodPixelError > 0 the exact CPU engine draws each box's octree blocks at the
coarsest levels whose cells project to at most that many pixels (Core/Mesh/BoxLod.h). The
choice depends on the box and the camera only, so when the box edge divides the slabs
(the same boxes on any number of ranks) the P-rank LOD image must be the one-rank LOD image:
at least 99 % of pixels within 2/255 and at least 45 dB (IceT reads 8 bits per rank back).
It must also differ from the full-resolution image (the LOD is used: the test can fail),
and it is no further from it than the one-rank LOD image is. The mapper logs, on every
rank, how many blocks of its boxes it drew at each level; rank 0's counts are printed here,
with the frame times of full resolution and LOD on the same run.

--build-mesh on: the P-rank run's source makes tets; the representation draws its tet
pieces as the same Lagrangian boxes from the particles they start with (TetPiecesAsBoxes),
so ParaView's redistribution of tets, which has no level of detail, is not used.

--engine GPU: the P-rank run draws with the GPU engine (the same boxes' octrees and tets,
Engine/shaders/tetsetup.glsl's draw list 3), compared with the CPU engine's one-rank images.

Usage (pvbatch under mpiexec, the script on rank 0):
  TestDistributedBoxLod.py --scene snapshot|zeldovich --write-baseline --baseline-dir D (1 rank)
  TestDistributedBoxLod.py --scene snapshot|zeldovich --baseline-dir D [--build-mesh on] (P ranks)
Environment: DARKSHEET_PLUGIN, DARKSHEET_DATA, DARKSHEET_OUTPUT.
"""
import argparse
import math
import os
import sys
import time

import numpy as np
from paraview.simple import *  # noqa: F401,F403
from paraview.vtk.util.numpy_support import vtk_to_numpy
from paraview.vtk.vtkIOImage import vtkPNGReader
from vtkmodules.vtkParallelCore import vtkMultiProcessController

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from distributed_scene import (make_view, oblique_camera,  # noqa: E402
                               representation_state, show_volume)

WIDTH, HEIGHT = 160, 136
PIXEL_ERROR = 16.0
BOX_EDGE = 8  # divides the slabs of 32^3 on 1 and 2 ranks and of 64^3 on 1, 2 and 4

parser = argparse.ArgumentParser()
parser.add_argument("--scene", choices=["snapshot", "zeldovich"], required=True)
parser.add_argument("--write-baseline", action="store_true")
parser.add_argument("--baseline-dir", required=True)
parser.add_argument("--box-edge", type=int, default=BOX_EDGE,
                    help="LagrangianBoxEdge (0: the representation's choice; for measuring "
                         "only: the comparison needs the same boxes on every rank count)")
parser.add_argument("--build-mesh", choices=["on", "off"], default="off",
                    help="on (P ranks only): the source makes tets, which the representation "
                         "draws as Lagrangian boxes from their particles (TetPiecesAsBoxes): "
                         "the same boxes, so the same LOD images as BuildMesh off")
parser.add_argument("--engine", default="CPU Exact", choices=["CPU Exact", "GPU"],
                    help="the P-rank run's engine (the baseline is CPU Exact); the GPU's "
                         "k-buffer is made deep enough to be exact here")
args = parser.parse_args()

controller = vtkMultiProcessController.GetGlobalController()
ranks = controller.GetNumberOfProcesses()
output = args.baseline_dir if args.write_baseline else os.environ["DARKSHEET_OUTPUT"]
os.makedirs(output, exist_ok=True)
LoadPlugin(os.environ["DARKSHEET_PLUGIN"], remote=False, ns=globals())

if args.scene == "snapshot":  # real GADGET-4 run, 32^3, z = 0
    source = OpenDataFile(os.path.join(os.environ["DARKSHEET_DATA"], "gadget4-n32", "hdf5",
                                       "snapshot_003.hdf5"))
    box, grid = 50000.0, 32
else:
    source = ZeldovichSource()
    source.GridSize = grid = 64
    source.Seed = 7
    source.Redshift = 1.0
    box = source.BoxSize[0] if hasattr(source.BoxSize, "__len__") else source.BoxSize
box = float(box)
if args.box_edge and ((grid // ranks) % args.box_edge or grid % ranks):
    print(f"FAIL: box edge {args.box_edge} does not divide the {grid}^3 grid's slabs on "
          f"{ranks} ranks")
    sys.exit(1)
if args.build_mesh == "on" and (args.write_baseline or ranks < 2):
    print("FAIL: --build-mesh on is a P-rank run against the BuildMesh off baseline")
    sys.exit(1)
source.BuildMesh = 1 if args.build_mesh == "on" else 0
source.UpdatePipeline()

view = make_view(WIDTH, HEIGHT)
view.RemoteRenderThreshold = 0
display, lut, pwf = show_volume(source, view, box)
display.LagrangianBoxEdge = args.box_edge
display.Engine = "CPU Exact" if args.write_baseline else args.engine
if display.Engine == "GPU":
    display.KBufferSize = 512  # above the depth complexity (392 on these snapshots)
camera = oblique_camera(view, box)


def levels():
    """Rank 0's blocks per level of its boxes in the CPU engine's last LOD frame (None with
    the GPU engine). (Python sees the mapper as its VTK base only; its PrintSelf says
    them.)"""
    if display.Engine == "GPU":
        return None
    mapper = display.GetClientSideObject().GetActiveRepresentation().GetActiveVolumeMapper()
    for line in str(mapper).splitlines():
        if "LastLodLevelCounts:" in line:
            return [int(v) for v in line.split(":")[1].split()]
    print("FAIL: the mapper does not print LastLodLevelCounts (not DarkSheet's mapper?)")
    sys.exit(1)


def screenshot(name):
    path = os.path.join(output, name)
    Render(view)
    SaveScreenshot(path, view, ImageResolution=[WIDTH, HEIGHT])
    return path


def read_png(path):
    png = vtkPNGReader()
    png.SetFileName(path)
    png.Update()
    pixels = vtk_to_numpy(png.GetOutput().GetPointData().GetScalars())
    return pixels.reshape(HEIGHT, WIDTH, -1)[::-1, :, :3].astype(np.int32)


def compare(a, b):
    worst = np.abs(a - b).max(axis=2)
    mse = float(((a - b) ** 2).mean())
    psnr = 10 * math.log10(255.0 ** 2 / mse) if mse > 0 else math.inf
    return float((worst <= 2).mean()), psnr


def timed_render(pixel_error):
    """Wall time of one render of a new view (so that no rank reuses its cached image) at
    `pixel_error`, the camera put back afterwards."""
    display.LodPixelError = pixel_error
    camera.Azimuth(1.0)
    start = time.perf_counter()
    Render(view)
    seconds = time.perf_counter() - start
    camera.Azimuth(-1.0)
    return seconds


display.LodPixelError = 0.0
full_path = screenshot(f"{args.scene}-{ranks}ranks-full.png")
display.LodPixelError = PIXEL_ERROR
lod_path = screenshot(f"{args.scene}-{ranks}ranks-lod.png")
rank0_levels = levels()
full_seconds = timed_render(0.0)
lod_seconds = timed_render(PIXEL_ERROR)
print(f"{args.scene} on {ranks} rank(s), box edge {args.box_edge}, LodPixelError {PIXEL_ERROR}: "
      f"rank 0 drew its boxes as blocks per level 0..4 {rank0_levels}")
print(f"frame times on this run (a new view each): full resolution {1e3 * full_seconds:.0f} ms, "
      f"LOD {1e3 * lod_seconds:.0f} ms")

failed = []
state = representation_state(display)
print(f"rank 0's representation: BuildMesh {args.build_mesh}, box path {state['BoxMode']}, "
      f"{state['NumberOfBoxes']} boxes")
if not state["BoxMode"]:
    failed.append("the representation did not take the box path")
if rank0_levels is not None and sum(rank0_levels[1:]) == 0:
    failed.append("rank 0 drew no box block coarser than full resolution")
full, lod = read_png(full_path), read_png(lod_path)
lod_within, lod_psnr = compare(lod, full)
print(f"{ranks} rank(s): LOD vs full resolution {lod_within:.4f} within 2/255, {lod_psnr:.1f} dB")
if lod_within >= 0.99 and lod_psnr >= 45.0:
    failed.append("the LOD image passes for the full-resolution image: the LOD was not used")
if not args.write_baseline:
    one_full = read_png(os.path.join(args.baseline_dir, f"{args.scene}-1ranks-full.png"))
    one_lod = read_png(os.path.join(args.baseline_dir, f"{args.scene}-1ranks-lod.png"))
    within, psnr = compare(lod, one_lod)
    print(f"{ranks} ranks LOD vs 1 rank LOD: {within:.4f} within 2/255, {psnr:.1f} dB")
    if not (within >= 0.99 and psnr >= 45.0):
        failed.append("the distributed LOD image differs from the one-process LOD image")
    c_within, c_psnr = compare(lod, one_full)
    print(f"{ranks} ranks LOD vs 1 rank full resolution: {c_within:.4f} within 2/255, "
          f"{c_psnr:.1f} dB")
    if c_within >= 0.99 and c_psnr >= 45.0:
        failed.append("the distributed LOD image passes for full resolution: it cannot fail")
    f_within, f_psnr = compare(full, one_full)
    print(f"{ranks} ranks full vs 1 rank full: {f_within:.4f} within 2/255, {f_psnr:.1f} dB")
    if not (f_within >= 0.99 and f_psnr >= 45.0):
        failed.append("the distributed full-resolution image differs from one process")
    _, one_lod_psnr = compare(one_lod, one_full)
    if lod_psnr < min(one_lod_psnr, 45.0) - 1.0:
        failed.append("the distributed LOD image is further from full resolution than one "
                      "process's")
for f in failed:
    print("FAIL:", f, flush=True)
if failed:
    sys.exit(1)
print("box level of detail: one-process images written" if args.write_baseline
      else f"box level of detail on {ranks} ranks matches one process")
