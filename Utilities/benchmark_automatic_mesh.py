"""What a switch of BuildMesh Automatic costs (Documentation/distributed.md, "Automatic mesh").

Usage: DARKSHEET_PLUGIN=.../DarkSheet.so OUT=dir pvbatch --force-offscreen-rendering
       Utilities/benchmark_automatic_mesh.py [grid]   (default 128)
A Zel'dovich grid^3 (z = 0) is written once as GADGET-4 HDF5 into OUT and read by the reader
on Automatic: shown as Phase Space Volume (the particle piece), then a Threshold (the switch
to tets), then the Threshold deleted and the reader updated again (back to the particle
piece). Prints each reader execution's time and output 0's bytes per particle, and the
process's RSS and peak RSS after each step."""
import os, resource, sys, time
from paraview.simple import *
LoadPlugin(os.environ["DARKSHEET_PLUGIN"], ns=globals())
grid = int(sys.argv[1]) if len(sys.argv) > 1 else 128
path = os.path.join(os.environ.get("OUT", "."), "web%d.hdf5" % grid)
if not os.path.exists(path):
    web = ZeldovichSource(GridSize=grid, Redshift=0.0, Seed=7)
    SaveData(path, proxy=web, Format=2)
    Delete(web)
def rss():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
def cur():
    with open("/proc/self/status") as f:
        for l in f:
            if l.startswith("VmRSS"):
                return float(l.split()[1]) / 1024
reader = OpenDataFile(path)
alg = reader.GetClientSideObject()
t = {}
alg.AddObserver("StartEvent", lambda *a: t.__setitem__("s", time.perf_counter()))
alg.AddObserver("EndEvent", lambda *a: print("  reader executed in %.2f s: %d cells, output %.1f B/particle" % (
    time.perf_counter() - t["s"], alg.GetOutputDataObject(0).GetNumberOfCells(),
    1024.0 * alg.GetOutputDataObject(0).GetActualMemorySize() / grid**3), flush=True))
print("start: RSS %.0f MiB, peak %.0f MiB" % (cur(), rss()))
view = CreateRenderView(ViewSize=[256, 256])
d = Show(reader, view)
Render(view)
print("Automatic, shown as %s: RSS %.0f MiB, peak %.0f MiB" % (d.Representation, cur(), rss()), flush=True)
th = Threshold(Input=reader, Scalars=["CELLS", "Density"], LowerThreshold=0, UpperThreshold=1e38)
t0 = time.perf_counter(); th.UpdatePipeline()
print("Threshold (switch to tets, incl. threshold) %.2f s: RSS %.0f MiB, peak %.0f MiB" % (time.perf_counter() - t0, cur(), rss()), flush=True)
Delete(th); del th
t0 = time.perf_counter(); reader.UpdatePipeline(1.0)
print("Threshold deleted, next update (back to the particle piece) %.2f s: RSS %.0f MiB, peak %.0f MiB"
      % (time.perf_counter() - t0, cur(), rss()), flush=True)
