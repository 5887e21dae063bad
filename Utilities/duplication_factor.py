"""Duplication factor of the Phase Space Volume representation's redistribution, in serial.

Under `mpiexec -np P pvbatch/pvserver` ParaView cuts space into P bricks (its kd-tree of the
mesh points) and gives every rank every tet that meets its brick
(vtkRedistributeDataSetFilter, ASSIGN_TO_ALL_INTERSECTING_REGIONS). The duplication factor is
(sum over bricks of the tets held) / (tets of the mesh). This script computes it in one
pvpython process, without moving any data:

- the bricks: vtkDIYKdTreeUtilities::GenerateCuts(mesh, P, use_cell_centers=false), as
  vtkPVRenderViewDataDeliveryManager::RedistributeDataForOrderedCompositing calls it for
  USE_DATA_FOR_LOAD_BALANCING. GenerateCuts is not wrapped in Python;
  vtkAdaptiveResampleToImage calls it with the same arguments and returns one image per cut
  spanning exactly that cut, so the cuts are read off its (5x5x5-sample) images. The kd-tree
  is DIY's histogram kd-tree over all points, so it does not depend on which rank holds them.
- which tets a brick gets: vtkKdNode::IntersectsCell as GenerateCellRegions calls it: the
  tet's bounding box must meet the closed brick; a box inside the brick, or a vertex inside
  it, is a hit; otherwise an exact convex test (vtkPlanesIntersection). Here the last one is a
  separating-axis test (brick axes, the 4 face normals, the 18 edge x axis products), which
  is exact for a tet against a box. Counted with numpy, in chunks.

Prints one line per (scene, P): tets, the count per brick, the factor with the exact test and
with the bounding-box test alone (an upper bound). Usage:
  pvpython Utilities/duplication_factor.py --plugin build/lib/.../DarkSheet.so
      [--data Testing/Data] [--bricks 2 4 8] [--zeldovich 128] [--snapshots 001 002 003]
"""
import argparse
import os
import sys
import time

import numpy as np
from paraview.simple import LoadPlugin, OpenDataFile
from paraview import simple
from vtkmodules.vtkFiltersParallelDIY2 import vtkAdaptiveResampleToImage
from vtkmodules.util.numpy_support import vtk_to_numpy

CHUNK = 1 << 20  # tets per numpy pass (about 0.3 GB of temporaries)
# Samples per axis of the images that carry the cuts: an image with no valid sample (all
# outside the mesh) comes back empty, and a cut's corners can lie outside it.
SAMPLES = 5


def kd_cuts(mesh, bricks):
    """ParaView's ordered-compositing cuts for `bricks` ranks, as (bricks, 6) bounds."""
    resample = vtkAdaptiveResampleToImage()
    resample.SetController(None)
    resample.SetNumberOfImages(bricks)
    resample.SetSamplingDimensions(SAMPLES, SAMPLES, SAMPLES)
    resample.SetInputDataObject(mesh)
    resample.Update()
    images = resample.GetOutputDataObject(0)
    cuts = []
    for i in range(images.GetNumberOfPartitions()):
        image = images.GetPartition(i)
        if image is None:
            continue
        origin, spacing = image.GetOrigin(), image.GetSpacing()
        cuts.append([v for a in range(3) for v in (origin[a], origin[a] + (SAMPLES - 1) * spacing[a])])
    if len(cuts) != bricks:
        raise RuntimeError(f"expected {bricks} kd-tree cuts, got {len(cuts)}")
    return np.array(cuts)


def tet_corners(mesh):
    points = vtk_to_numpy(mesh.GetPoints().GetData()).astype(np.float64)
    cells = mesh.GetCells()
    offsets = vtk_to_numpy(cells.GetOffsetsArray())
    if not np.all(np.diff(offsets) == 4):
        raise RuntimeError("the mesh is not made of tetrahedra only")
    connectivity = vtk_to_numpy(cells.GetConnectivityArray()).reshape(-1, 4)
    return points, connectivity


def separated(corners, lo, hi):
    """True where a separating axis exists between each tet (n,4,3) and the box [lo, hi]."""
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    rel = corners - centre  # box centred at the origin
    edges = [rel[:, j] - rel[:, i] for i, j in ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))]
    axes = [np.cross(rel[:, 1] - rel[:, 0], rel[:, 2] - rel[:, 0]),
            np.cross(rel[:, 1] - rel[:, 0], rel[:, 3] - rel[:, 0]),
            np.cross(rel[:, 2] - rel[:, 0], rel[:, 3] - rel[:, 0]),
            np.cross(rel[:, 2] - rel[:, 1], rel[:, 3] - rel[:, 1])]
    unit = np.eye(3)
    for e in edges:
        for a in range(3):
            axes.append(np.cross(e, unit[a]))
    apart = np.zeros(len(corners), dtype=bool)
    for axis in axes:
        projection = np.einsum("nkc,nc->nk", rel, axis)
        radius = np.abs(axis) @ half
        apart |= (projection.min(axis=1) > radius) | (projection.max(axis=1) < -radius)
    return apart


def count_per_brick(points, connectivity, cuts):
    exact = np.zeros(len(cuts), dtype=np.int64)
    by_box = np.zeros(len(cuts), dtype=np.int64)
    for start in range(0, len(connectivity), CHUNK):
        corners = points[connectivity[start:start + CHUNK]]
        tet_lo, tet_hi = corners.min(axis=1), corners.max(axis=1)
        for b, cut in enumerate(cuts):
            lo, hi = cut[0::2], cut[1::2]
            meets = np.all(tet_lo <= hi, axis=1) & np.all(tet_hi >= lo, axis=1)
            inside = np.all(tet_lo >= lo, axis=1) & np.all(tet_hi <= hi, axis=1)
            vertex_in = np.any(np.all((corners >= lo) & (corners <= hi), axis=2), axis=1)
            hit = meets & (inside | vertex_in)
            unsure = np.flatnonzero(meets & ~hit)
            if len(unsure):
                hit[unsure] = ~separated(corners[unsure], lo, hi)
            exact[b] += int(hit.sum())
            by_box[b] += int(meets.sum())
    return exact, by_box


def report(name, mesh, bricks_list):
    points, connectivity = tet_corners(mesh)
    tets = len(connectivity)
    bytes_per_tet = mesh.GetActualMemorySize() * 1024.0 / tets
    print(f"{name}: {tets} tets, {mesh.GetNumberOfPoints()} points, mesh {bytes_per_tet:.1f} B/tet "
          f"in memory", flush=True)
    for bricks in bricks_list:
        t0 = time.perf_counter()
        cuts = kd_cuts(mesh, bricks)
        exact, by_box = count_per_brick(points, connectivity, cuts)
        seconds = time.perf_counter() - t0
        print(f"  {name} P={bricks}: per brick {exact.tolist()}, total {int(exact.sum())}, "
              f"duplication {exact.sum() / tets:.4f} (bounding boxes only: "
              f"{by_box.sum() / tets:.4f}) [{seconds:.1f} s]", flush=True)
        for b, cut in enumerate(cuts):
            print("    brick %d: [%g, %g] x [%g, %g] x [%g, %g]" % ((b,) + tuple(cut)), flush=True)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--plugin", required=True)
    parser.add_argument("--data", default=os.path.join(os.path.dirname(__file__), "..",
                                                       "Testing", "Data"))
    parser.add_argument("--bricks", type=int, nargs="+", default=[2, 4, 8])
    parser.add_argument("--snapshots", nargs="*", default=["001", "002", "003"])
    parser.add_argument("--zeldovich", type=int, nargs="*", default=[128])
    args = parser.parse_args()
    LoadPlugin(args.plugin, ns=globals())
    for snap in args.snapshots:
        path = os.path.join(args.data, "gadget4-n32", "hdf5", f"snapshot_{snap}.hdf5")
        reader = OpenDataFile(path)
        reader.BuildMesh = 1  # the duplication of explicit tets
        reader.UpdatePipeline()
        mesh = reader.GetClientSideObject().GetOutputDataObject(0)
        z = reader.GetClientSideObject().GetOutputDataObject(0).GetFieldData().GetArray("Redshift")
        label = f"snapshot_{snap}" + (f" (z = {z.GetValue(0):.2f})" if z else "")
        report(label, mesh, args.bricks)
        simple.Delete(reader)
    for grid in args.zeldovich:
        source = globals()["ZeldovichSource"]()  # LoadPlugin defined it; default seed and z
        source.GridSize = grid
        source.BuildMesh = 1
        source.UpdatePipeline()
        report(f"Zel'dovich {grid}^3 (seed {source.Seed}, z = {source.Redshift})",
               source.GetClientSideObject().GetOutputDataObject(0), args.bricks)
        simple.Delete(source)
    return 0


if __name__ == "__main__":
    sys.exit(main())
