"""BuildMesh Automatic (the ParaView default): tets only when a consumer asks for cells.

The real 32^3 z = 0 snapshot, pvbatch on 1..3 ranks (the script on rank 0):
1. Show() of the reader is a Phase Space Volume display straight away (the reader's hint),
   output 0 stays the Lagrangian particle piece (0 cells on every rank, data memory under
   64 bytes per particle) and the image equals the BuildMesh On image (>= 45 dB, 99 % of
   pixels within 2/255). Its colour-array list offers Density all the same, and the colour
   map rescales to the tets' Density range (the BuildMesh On array's, exactly).
2. A Threshold on the same reader gets the tets (6 N cells); the volume, now drawn from the
   tets, still gives the same image, and further renders and Threshold updates do not make
   the reader execute again (no alternation between the two consumers).
3. Back to the particle piece at the reader's next update once the Threshold is deleted.
4. The Phase Space Column Density mass map and the Phase Space Reference Render on a fresh
   Automatic reader build no tets, and the mass map equals the BuildMesh On mass map.
Environment: DARKSHEET_PLUGIN, DARKSHEET_DATA, DARKSHEET_OUTPUT, DARKSHEET_RANKS.
"""
import os
import sys
import time

import numpy as np
from paraview import servermanager
from paraview.simple import *  # noqa: F401,F403
from paraview.vtk.util.numpy_support import vtk_to_numpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from distributed_scene import (compare, make_view, oblique_camera, read_png,  # noqa: E402
                               represented_cell_range, show_volume)

WIDTH, HEIGHT = 160, 136
N = 32 ** 3
BOX = 50000.0
SNAPSHOT = os.path.join(os.environ["DARKSHEET_DATA"], "gadget4-n32", "hdf5", "snapshot_003.hdf5")
output = os.environ["DARKSHEET_OUTPUT"]
ranks = int(os.environ.get("DARKSHEET_RANKS", "1"))
LoadPlugin(os.environ["DARKSHEET_PLUGIN"], ns=globals())

failures = []


def check(ok, what):
    print(("ok: " if ok else "FAIL: ") + what, flush=True)
    if not ok:
        failures.append(what)






def cells_and_bytes_per_particle(source):
    """Output 0's cells over all ranks and its data memory per particle, from ParaView's data
    information gathered again from the data as it is now (which updates nothing)."""
    source.SMProxy.GetOutputPort(0).InvalidateDataInformation()
    info = source.GetDataInformation()
    return info.GetNumberOfCells(), 1024.0 * info.GetMemorySize() / N


class Executions:
    """Counts the reader's executions (rank 0's; every rank executes alike) and times them."""

    def __init__(self, proxy):
        self.count, self.seconds, self._start = 0, 0.0, None
        algorithm = self.algorithm = proxy.GetClientSideObject()
        algorithm.AddObserver("StartEvent", self._on_start)
        algorithm.AddObserver("EndEvent", self._on_end)

    def _on_start(self, *_):
        self._start = time.perf_counter()

    def _on_end(self, *_):
        self.count += 1
        print("  (the reader executed: rank 0's output 0 has %d cells)"
              % self.algorithm.GetOutputDataObject(0).GetNumberOfCells(), flush=True)
        self.seconds = time.perf_counter() - self._start

    def since(self, before):
        return self.count - before


view = make_view(WIDTH, HEIGHT)


def screenshot(name):
    path = os.path.join(output, name)
    Render(view)
    SaveScreenshot(path, view, ImageResolution=[WIDTH, HEIGHT])
    return read_png(path)


def images_agree(a, b, what):
    close, psnr = compare(a, b)
    check(close >= 0.99 and psnr >= 45.0,
          "%s: %.2f %% of pixels within 2/255, %.1f dB" % (what, 100 * close, psnr))


# ---- 1. Show as Phase Space Volume: the particle piece ----
reader = OpenDataFile(SNAPSHOT)
check(reader.BuildMesh == "Automatic",
      "the reader's ParaView default is BuildMesh %s" % reader.BuildMesh)
executions = Executions(reader)
shown = Show(reader, view)
check(shown.Representation == "Phase Space Volume",
      "Show() gives a %s display (the reader's hint)" % shown.Representation)
display, lut, pwf = show_volume(reader, view, BOX)
Render(view)  # paraview.simple resets the camera on a view's first render
oblique_camera(view, BOX)
automatic_image = screenshot("automatic.png")
cells, particle_bytes = cells_and_bytes_per_particle(reader)
check(cells == 0, "Automatic + Phase Space Volume: output 0 has %d cells (the particle piece)" % cells)
check(particle_bytes < 64.0, "particle piece: %.1f bytes per particle of data" % particle_bytes)
first_read = executions.seconds

tets = OpenDataFile(SNAPSHOT)
tets.BuildMesh = 1
Hide(reader, view)
tet_display, _, _ = show_volume(tets, view, BOX)
oblique_camera(view, BOX)
tet_image = screenshot("buildmesh-on.png")
tet_cells, tet_bytes = cells_and_bytes_per_particle(tets)
check(tet_cells == 6 * N, "BuildMesh On: %d cells" % tet_cells)
print("data memory: particle piece %.1f, tets %.1f bytes per particle (%d ranks)" % (
    particle_bytes, tet_bytes, ranks), flush=True)
images_agree(automatic_image, tet_image, "Automatic (Lagrangian boxes) against BuildMesh On")
tet_range = tets.CellData["Density"].GetRange()
Delete(tet_display)
Delete(tets)
del tets
Show(reader, view)

# The particle piece has no Density: the representation's stand-in for its tets offers it
# to the colour-array list, and the colour map rescales to the tets' own range, gathered
# from every rank (the float densities, so exactly the BuildMesh On array's range).
Render(view)
colour_arrays = display.GetProperty("ColorArrayName").SMProperty.GetDomain("array_list")
offered = [colour_arrays.GetString(i) for i in range(colour_arrays.GetNumberOfStrings())]
check("Density" in offered, "Automatic: the colour-array list offers %s, no Density" % offered)
shown_range = represented_cell_range(display, "Density") or (None, None)
check(shown_range == tet_range, "Automatic: the represented Density ranges over [%r, %r], the "
      "tets' over [%r, %r]" % (shown_range + tet_range))
points, opacities = list(lut.RGBPoints), list(pwf.Points)
display.RescaleTransferFunctionToDataRange(False, True)
rescaled = (lut.RGBPoints[0], lut.RGBPoints[-4])  # log scale: through log10 and back
check(all(abs(a - b) <= 1e-12 * b for a, b in zip(rescaled, tet_range)),
      "Automatic: the colour map rescales to [%r, %r], the tets' Density ranges over [%r, %r]"
      % (rescaled + tet_range))
lut.RGBPoints, pwf.Points = points, opacities

# ---- 2. A cell consumer on the same reader gets the tets ----
before = executions.count
threshold = Threshold(Input=reader)
threshold.Scalars = ["CELLS", "Density"]
threshold.LowerThreshold = 0.0
threshold.UpperThreshold = 1e38
threshold.UpdatePipeline()
switch_to_tets = executions.seconds
check(executions.since(before) == 1, "the Threshold made the reader execute %d time(s)"
      % executions.since(before))
kept = threshold.GetDataInformation().GetNumberOfCells()
check(kept == 6 * N, "Threshold on the Automatic reader: %d cells (6 N = %d)" % (kept, 6 * N))
cells, _ = cells_and_bytes_per_particle(reader)
check(cells == 6 * N, "the reader's output 0 now holds the tets: %d cells" % cells)
before = executions.count
images_agree(screenshot("automatic-after-threshold.png"), automatic_image,
             "the volume from the tets after the Threshold against the particle piece's")
threshold.UpperThreshold = 1e37
threshold.UpdatePipeline()
screenshot("automatic-after-threshold-2.png")
check(executions.since(before) == 0, "renders and Threshold updates after that: %d reader "
      "executions (no alternation)" % executions.since(before))

# ---- 3. Back to the particle piece ----
# Once the cell consumer is gone, the reader's next update (here an UpdatePipeline with a
# time, as the GUI's Apply or a time step does; nothing else changed) makes the particle
# piece again.
Delete(threshold)
del threshold
before = executions.count
reader.UpdatePipeline(1.0)
switch_to_particles = executions.seconds
cells, _ = cells_and_bytes_per_particle(reader)
check(executions.since(before) == 1 and cells == 0,
      "without the Threshold the next update is the particle piece again: %d cells, %d "
      "execution(s)" % (cells, executions.since(before)))
back_image = screenshot("automatic-back.png")
images_agree(back_image, automatic_image, "the particle piece's volume again")
print("reader executions on rank 0: particle piece %.3f s, particles -> tets %.3f s, "
      "tets -> particles %.3f s (each reads the file again)" % (
          first_read, switch_to_tets, switch_to_particles), flush=True)
Delete(display)
Delete(reader)
del reader

# ---- 4. The mass map and the reference render build no tets ----
def mass_map(source):
    image = PhaseSpaceColumnDensity(Input=source, ViewDirection=[0, 0, -1], ViewUp=[0, 1, 0],
                                    Resolution=[64, 48])
    image.UpdatePipeline()
    column = vtk_to_numpy(servermanager.Fetch(image).GetPointData().GetArray("ColumnDensity"))
    Delete(image)
    return np.array(column, dtype=np.float64)


fresh = OpenDataFile(SNAPSHOT)
automatic_map = mass_map(fresh)
cells, _ = cells_and_bytes_per_particle(fresh)
check(cells == 0, "Phase Space Column Density on an Automatic reader: %d cells" % cells)
reference = PhaseSpaceReferenceRender(Input=fresh, Mode=1, ImageSize=[16, 16])  # Column Density:
# Emission-Absorption needs one rank
reference.UpdatePipeline()
cells, _ = cells_and_bytes_per_particle(fresh)
check(cells == 0, "Phase Space Reference Render on an Automatic reader: %d cells" % cells)
Delete(reference)
on = OpenDataFile(SNAPSHOT)
on.BuildMesh = 1
tet_map = mass_map(on)
scale = max(1e-30, float(np.abs(tet_map).max()))
worst = float(np.abs(automatic_map - tet_map).max()) / scale
check(automatic_map.sum() > 0 and worst < 1e-5,
      "mass map of the Automatic reader == BuildMesh On's (worst %.2e of the peak)" % worst)

if failures:
    print("FAIL: %d check(s) failed" % len(failures), flush=True)
    sys.exit(1)
print("automatic mesh on %d ranks: particle piece for the Phase Space consumers, tets on "
      "request" % ranks, flush=True)
