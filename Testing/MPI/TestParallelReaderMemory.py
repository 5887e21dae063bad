# Memory per rank of output 0 with and without BuildMesh (pvbatch --symmetric): the 64^3
# Zel'dovich source, each rank's piece, GetActualMemorySize per particle the rank owns.
# The Lagrangian particle piece holds a float position and velocity, a 64-bit ID and, on
# pieces, a ghost byte per point, and one extra plane (the ghost plane): it must stay under
# 33 * (1 + 1 / planes per rank) + 1 bytes per owned particle, against about 190 for the
# tets. The Particles output adds its vertices (8 bytes per particle) to the piece: its
# point arrays are the piece's first points. Rank 0 prints every rank's numbers.
#
# usage: TestParallelReaderMemory.py [grid size, default 64]
import os
import sys

import numpy as np

from paraview.simple import LoadPlugin
from vtkmodules.vtkParallelCore import vtkMultiProcessController

LoadPlugin(os.environ["DARKSHEET_PLUGIN"], ns=globals())
controller = vtkMultiProcessController.GetGlobalController()
rank, ranks = controller.GetLocalProcessId(), controller.GetNumberOfProcesses()
n = int(sys.argv[1]) if len(sys.argv) > 1 else 64

web = ZeldovichSource(GridSize=n)
algorithm = web.GetClientSideObject()


def point_arrays(data):
    """The non-empty point arrays of a point set (its coordinates included), by the address
    of their memory: the Particles output shares or views the piece's."""
    arrays = [data.GetPoints().GetData()] if data.GetPoints() else []
    arrays += [data.GetPointData().GetAbstractArray(i) for i in range(data.GetPointData().GetNumberOfArrays())]
    return {str(a.GetVoidPointer(0)): a for a in arrays if a.GetNumberOfTuples() > 0}


measured = []
for build_mesh in (1, 0):
    web.BuildMesh = build_mesh
    web.UpdatePipeline()
    port0, port1 = algorithm.GetOutputDataObject(0), algorithm.GetOutputDataObject(1)
    owned = port1.GetNumberOfPoints()
    # The Particles output may share or view the piece's arrays: count their memory once.
    shared = point_arrays(port0).keys() & point_arrays(port1).keys()
    shared_bytes = sum(1024.0 * point_arrays(port1)[k].GetActualMemorySize() for k in shared)
    measured += [1024.0 * port0.GetActualMemorySize(), port0.GetNumberOfPoints(),
                 port0.GetNumberOfCells(), owned, 1024.0 * port1.GetActualMemorySize() - shared_bytes]
gathered = np.zeros(len(measured) * ranks)
controller.AllGather(np.array(measured), gathered, len(measured))
if rank == 0:
    for r, row in enumerate(gathered.reshape(ranks, 2, -1)):
        for label, (memory, points, cells, owned, particles_memory) in zip(("tets", "particle piece"), row):
            print("%d^3 Zel'dovich, rank %d/%d, %s: output 0 %.2f MiB, %d points, %d cells, "
                  "%.1f bytes per owned particle, %.1f per point; Particles output %.1f more "
                  "bytes per particle (memory it shares with output 0 not counted)" % (
                      n, r, ranks, label, memory / 2**20, points, cells, memory / owned,
                      memory / points, particles_memory / owned))
        (tets, _, _, owned, _), (piece, points, cells, _, particles_memory) = row
        planes = owned / (n * n)
        assert cells == 0, (r, cells)
        assert particles_memory / owned < 8.1, (r, "Particles output", particles_memory / owned)
        assert piece / owned < 33 * (1 + 1 / planes) + 1, (r, piece / owned)
        assert tets / owned > 150, (r, tets / owned)
    print("particle piece: every rank of %d under its bound" % ranks)
