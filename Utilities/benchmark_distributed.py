"""One run of the distributed benchmark: pvbatch under mpiexec, this script on rank 0 only.

Zel'dovich N^3 (default seed, z = 0) shown as Phase Space Volume at WxW, the oblique camera
and log transfer function of Testing/MPI/TestDistributedVolume.py, FXAA off. Writes to --out:
  timings.json      generate time, first and second screenshot times, engine, mesh size
  piece.<rank>      tets and KiB each rank holds *before* ParaView redistributes (written by a
                    programmable filter on every rank, so it measures whatever the source or
                    reader does: today everything sits on rank 0)
  image.npy         the screenshot (RGB, uint8), reference.npy with --reference
The per-rank log (redistribution, "N tets on this rank") and peak RSS come from
Utilities/benchmark-distributed.sh, which runs this and prints the table.
"""
import argparse
import json
import os
import sys
import time

import numpy as np
from paraview.simple import *  # noqa: F401,F403
from paraview.vtk.util.numpy_support import vtk_to_numpy
from paraview.vtk.vtkIOImage import vtkPNGReader

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "Testing", "MPI"))
from distributed_scene import (exact_reference, make_view, oblique_camera,  # noqa: E402
                               show_volume)
from vtkmodules.vtkParallelCore import vtkMultiProcessController

parser = argparse.ArgumentParser()
parser.add_argument("--plugin", required=True)
parser.add_argument("--grid", type=int, default=128)
parser.add_argument("--size", type=int, default=512)
parser.add_argument("--out", required=True)
parser.add_argument("--reference", action="store_true",
                    help="also render DarkSheet's exact CPU reference (PhaseSpaceReferenceRender)")
parser.add_argument("--snapshot", help="read this snapshot (the parallel reader) instead of "
                    "generating Zel'dovich --grid^3; --grid must be its Lagrangian grid")
parser.add_argument("--build-mesh", choices=["on", "off"], default="on",
                    help="off: the source makes the particle piece, which the representation "
                         "renders as Lagrangian boxes (no tets, no ParaView redistribution)")
parser.add_argument("--tets-as-boxes", choices=["on", "off"], default="on",
                    help="with --build-mesh on: the representation's TetPiecesAsBoxes (on: "
                         "the tets drawn as boxes from their particles; off: ParaView "
                         "redistributes the tets)")
args = parser.parse_args()
os.makedirs(args.out, exist_ok=True)
ranks = vtkMultiProcessController.GetGlobalController().GetNumberOfProcesses()
LoadPlugin(args.plugin, ns=globals())
timings = {"ranks": ranks, "grid": args.grid, "size": args.size, "build_mesh": args.build_mesh}

t0 = time.perf_counter()
if args.snapshot:  # each rank reads about 1/P of the file, then the slabs are routed
    zeldovich = OpenDataFile(args.snapshot)
    timings["snapshot"] = args.snapshot
else:
    zeldovich = ZeldovichSource()
    zeldovich.GridSize = args.grid  # Seed and Redshift keep their defaults (42, 0)
zeldovich.BuildMesh = 1 if args.build_mesh == "on" else 0
zeldovich.UpdatePipeline()
timings["generate_s"] = time.perf_counter() - t0
dims = zeldovich.FieldData["LagrangianDimensions"].GetRange(0)
if args.snapshot and int(dims[0]) != args.grid:
    sys.exit(f"benchmark: {args.snapshot} has a {int(dims[0])}^3 grid, not --grid {args.grid}")
box = float(zeldovich.FieldData["BoxSize"].GetRange(0)[0])  # the source's or the file's
timings["tets"] = 6 * args.grid ** 3  # the mesh's, also when the source makes none

# What each rank holds before redistribution: a pass-through filter runs on every rank.
counter = ProgrammableFilter(Input=zeldovich)
counter.OutputDataSetType = "Same as Input"
counter.Script = f"""
from vtkmodules.vtkParallelCore import vtkMultiProcessController
c = vtkMultiProcessController.GetGlobalController()
rank = c.GetLocalProcessId() if c else 0
data = self.GetInputDataObject(0, 0)
self.GetOutputDataObject(0).ShallowCopy(data)
with open({args.out!r} + "/piece.%d" % rank, "w") as f:
    f.write("%d %d\\n" % (data.GetNumberOfCells(), data.GetActualMemorySize()))
"""
counter.UpdatePipeline()
Delete(counter)

view = make_view(args.size, args.size)
display, lut, pwf = show_volume(zeldovich, view, box)
display.TetPiecesAsBoxes = 1 if args.tets_as_boxes == "on" else 0
timings["tets_as_boxes"] = args.tets_as_boxes
camera = oblique_camera(view, box)


def screenshot(name):
    path = os.path.join(args.out, name)
    start = time.perf_counter()
    SaveScreenshot(path, view, ImageResolution=[args.size, args.size])
    return path, time.perf_counter() - start


# The first screenshot includes ParaView's redistribution; the second is a still frame of
# data already in place (the log says whether anything moved in it).
_, timings["first_screenshot_s"] = screenshot("first.png")
shot, timings["still_frame_s"] = screenshot("image.png")
display.UpdatePropertyInformation()
timings["engine"] = display.GetProperty("EngineInUse").GetElement(0)

png = vtkPNGReader()
png.SetFileName(shot)
png.Update()
pixels = vtk_to_numpy(png.GetOutput().GetPointData().GetScalars())
np.save(os.path.join(args.out, "image.npy"),
        pixels.reshape(args.size, args.size, -1)[::-1, :, :3].copy())

if args.reference:
    start = time.perf_counter()
    exact = exact_reference(PhaseSpaceReferenceRender, zeldovich, camera, args.size, args.size, lut, pwf, display)
    np.save(os.path.join(args.out, "reference.npy"), exact.astype(np.uint8))
    timings["reference_s"] = time.perf_counter() - start

with open(os.path.join(args.out, "timings.json"), "w") as f:
    json.dump(timings, f, indent=1)
print("benchmark run done:", json.dumps(timings), flush=True)
