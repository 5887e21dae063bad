"""The DarkSheet plugin from pvpython, as a user scripts it.

LoadPlugin; OpenDataFile on GADGET files in every format picks our reader; the mesh has
the documented arrays and field data; a numbered series becomes time steps (the scale
factors); the Zel'dovich source works; the writer's files read back identically.
Exits non-zero on the first failure.
"""
import argparse
import math
import os
import sys

from paraview import servermanager
from paraview.simple import *  # noqa: F401,F403  (the pvpython idiom)

parser = argparse.ArgumentParser()
parser.add_argument("--plugin", required=True)
parser.add_argument("--data", required=True)
parser.add_argument("--output", required=True)
args = parser.parse_args()

failures = []


def check(condition, message):
    print(("ok   " if condition else "FAIL ") + message)
    if not condition:
        failures.append(message)


LoadPlugin(args.plugin, ns=globals())
data = os.path.join(args.data, "gadget4-n32")
snapshots = {
    "hdf5": os.path.join(data, "hdf5", "snapshot_003.hdf5"),
    "format2": os.path.join(data, "format2", "snapshot_003"),
    "format2_gadget2header": os.path.join(data, "format2_gadget2header", "snapshot_003"),
}

cell_counts = {}
for variant, path in snapshots.items():
    reader = OpenDataFile(path)
    check(reader is not None, f"OpenDataFile picks a reader for {variant}")
    if reader is None:
        continue
    check(reader.GetXMLName() == "NBodySnapshotReader",
          f"{variant}: the reader is DarkSheet's ({reader.GetXMLName()})")
    reader.BuildMesh = 1  # the tets (ParaView's default, Automatic, gives the particle piece)
    reader.UpdatePipeline()
    info = reader.GetDataInformation()
    cell_counts[variant] = info.GetNumberOfCells()
    check(info.GetNumberOfCells() == 6 * 32768,
          f"{variant}: {info.GetNumberOfCells()} tetrahedra = 6 * 32^3")
    cell_arrays = reader.CellData.keys()
    point_arrays = reader.PointData.keys()
    check("Density" in cell_arrays and "StreamParity" in cell_arrays,
          f"{variant}: cell arrays {cell_arrays}")
    check("Velocity" in point_arrays and "ParticleID" in point_arrays,
          f"{variant}: point arrays {point_arrays}")
    particles = servermanager.Fetch(reader, arg1=None, arg2=None, idx=1)
    check(particles.GetNumberOfPoints() == 32768, f"{variant}: particles output has 32768 points")

# A numbered series of snapshots becomes a time series with the scale factors as times.
series = [os.path.join(data, "hdf5", "snapshot_%03d.hdf5" % i) for i in range(4)]
reader = OpenDataFile(series)
times = list(reader.TimestepValues)
expected = [0.02, 0.25083466607680804, 0.4989242672157673, 0.9999999999999999]
check(len(times) == 4 and all(abs(t - e) < 1e-12 for t, e in zip(times, expected)),
      f"series time steps are the scale factors: {times}")
UpdatePipeline(time=times[1], proxy=reader)
mesh = servermanager.Fetch(reader)
a = mesh.GetFieldData().GetArray("ScaleFactor").GetValue(0)
check(abs(a - expected[1]) < 1e-12, f"time {times[1]} gives the snapshot with a = {a}")

# The Zel'dovich source (the embedded default) with its documented defaults.
source = ZeldovichSource(GridSize=16, BuildMesh=1)
source.UpdatePipeline()
check(source.GetDataInformation().GetNumberOfCells() == 6 * 16 ** 3,
      "Zel'dovich source gives 6 * 16^3 tetrahedra")

# Writer round trip: write the real particles as HDF5 and format 2, read back.
original = servermanager.Fetch(OpenDataFile(snapshots["hdf5"]))
for fmt, name in ((2, "roundtrip.hdf5"), (0, "roundtrip.gadget")):
    path = os.path.join(args.output, name)
    if os.path.exists(path):
        os.remove(path)
    reader = OpenDataFile(snapshots["hdf5"])
    SaveData(path, proxy=reader, Format=fmt)
    check(os.path.exists(path), f"writer wrote {name}")
    back = OpenDataFile(path)
    if back is None:
        check(False, f"{name} opens again")
        continue
    copy = servermanager.Fetch(back)
    same = copy.GetNumberOfPoints() == original.GetNumberOfPoints()
    worst = 0.0
    if same:
        for p in range(0, original.GetNumberOfPoints(), 37):
            x, y = original.GetPoint(p), copy.GetPoint(p)
            worst = max(worst, max(abs(x[i] - y[i]) for i in range(3)))
    check(same and worst == 0.0, f"{name} reads back identically (max diff {worst})")

if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
print("all pvpython checks passed")
