"""The "Phase Space Volume" representation from pvpython, as a user scripts it.

LoadPlugin; OpenDataFile on a GADGET snapshot; Show with the new representation; log
colour and opacity maps on Density; SaveScreenshot; the screenshot is compared with the
exact CPU reference renderer's image of the same camera (DarkSheet's own oracle): at least
99.9 % of pixels within 2/255 when K covers the depth complexity. Also checks that K and
the mode reach the mapper, that column-density mode renders, and that the scale settings
(LOD, interactive image reduction, memory budget) reach the mapper.
Environment: DARKSHEET_PLUGIN, DARKSHEET_DATA, DARKSHEET_OUTPUT (a directory).
"""
import math
import os
import sys

from paraview import servermanager
from paraview.simple import *  # noqa: F401,F403
import numpy as np
from paraview.vtk.util.numpy_support import vtk_to_numpy
from paraview.vtk.vtkIOImage import vtkPNGReader

plugin = os.environ["DARKSHEET_PLUGIN"]
data = os.environ["DARKSHEET_DATA"]
output = os.environ["DARKSHEET_OUTPUT"]
LoadPlugin(plugin, ns=globals())

reader = OpenDataFile(os.path.join(data, "gadget4-n32", "hdf5", "snapshot_001.hdf5"))
reader.BuildMesh = 1  # the tet path (ParaView's default, Automatic, gives the particle piece)
reader.UpdatePipeline()
view = GetActiveViewOrCreate("RenderView")
view.ViewSize = [128, 112]
view.OrientationAxesVisibility = 0
view.Background = [0.0, 0.0, 0.0]
try:  # ParaView 5.11 uses a palette unless told otherwise
    view.UseColorPaletteForBackground = 0
except AttributeError:
    pass
display = Show(reader, view)
available = display.GetProperty("Representation").Available
assert "Phase Space Volume" in available, f"representation types: {available}"
display.SetRepresentationType("Phase Space Volume")
# The GPU engine's check (Automatic would take the exact CPU engine on llvmpipe, which
# TestMagnifiedScreenshot and TestPhaseSpaceCPUEngine cover).
display.Engine = "GPU"
ColorBy(display, ("CELLS", "Density"))
display.KBufferSize = 512
display.DensityScale = "Log10"
display.TransferFunctionMode = "Color Map Editor"

# Log colour and opacity maps over the density range of the snapshot.
mesh = servermanager.Fetch(reader)
density = vtk_to_numpy(mesh.GetCellData().GetArray("Density"))
mean = float(mesh.GetFieldData().GetArray("MeanDensity").GetValue(0))
lut = GetColorTransferFunction("Density")
lut.UseLogScale = 1
nodes = [(-0.5, 0.05, 0.0, 0.15, 0.0), (0.3, 0.45, 0.1, 0.65, 0.03), (1.2, 0.95, 0.35, 0.4, 0.15),
         (2.2, 1.0, 0.75, 0.2, 0.5), (3.5, 1.0, 1.0, 0.95, 0.9)]
lut.RGBPoints = [v for n in nodes for v in (mean * 10 ** n[0], n[1], n[2], n[3])]
pwf = GetOpacityTransferFunction("Density")
pwf.UseLogScale = 1
pwf.Points = [v for n in nodes for v in (mean * 10 ** n[0], n[4], 0.5, 0.0)]
display.ScalarOpacityUnitDistance = 50000.0 / 32

camera = view.GetActiveCamera()
camera.SetFocalPoint(25000, 25000, 25000)
camera.SetPosition(25000 + 2.1 * 50000 * math.cos(0.4), 25000 + 1.3 * 50000 * math.sin(0.4),
                   25000 + 1.1 * 50000)
camera.SetViewUp(0, 0, 1)
camera.SetViewAngle(30)
Render(view)
shot = os.path.join(output, "PhaseSpaceRepresentation.png")
SaveScreenshot(shot, view, ImageResolution=[128, 112])

# The representation's active mapper must be DarkSheet's, whatever SelectMapper says.
# (K reaching it is shown by the comparison below: with the default K = 16 the image
# would differ from the reference in the dense halos; depth complexity here is <= 392.)
active = display.GetClientSideObject().GetActiveRepresentation().GetActiveVolumeMapper()
print("active volume mapper:", active.GetClassName())
assert active.GetClassName() == "vtkPhaseSpaceVolumeMapper", active.GetClassName()

# The exact reference image of the same camera and transfer functions.
reference = PhaseSpaceReferenceRender(Input=reader)
reference.ImageSize = [128, 112]
reference.CameraPosition = camera.GetPosition()
reference.CameraFocalPoint = camera.GetFocalPoint()
reference.CameraViewUp = camera.GetViewUp()
reference.CameraViewAngle = camera.GetViewAngle()
reference.ColorTransferFunction = lut
reference.ScalarOpacityFunction = pwf
reference.ScalarOpacityUnitDistance = display.ScalarOpacityUnitDistance
reference.UpdatePipeline()
image = servermanager.Fetch(reference)
rgba = vtk_to_numpy(image.GetPointData().GetArray("RGBA")).reshape(112, 128, 4)
expected = np.clip(np.rint(255.0 * rgba[::-1, :, :3]), 0, 255).astype(np.int32)

png = vtkPNGReader()
png.SetFileName(shot)
png.Update()
got = vtk_to_numpy(png.GetOutput().GetPointData().GetScalars()).reshape(112, 128, -1)
got = got[::-1, :, :3].astype(np.int32)
worst = np.abs(got - expected).max(axis=2)
within = float((worst <= 2).mean())
print(f"GPU representation vs reference: {within:.4f} of pixels within 2/255, worst {worst.max()}")
status = 0
if within < 0.999:
    print("FAIL: representation differs from the reference")
    status = 1

# The exact CPU engine behind the same representation gives the reference's picture too.
display.Engine = "CPU Exact"
Render(view)
cpu_shot = os.path.join(output, "PhaseSpaceRepresentationCPU.png")
SaveScreenshot(cpu_shot, view, ImageResolution=[128, 112])
display.UpdatePropertyInformation()
print("engine in use:", display.GetProperty("EngineInUse").GetData())
png.SetFileName(cpu_shot)
png.Modified()
png.Update()
got = vtk_to_numpy(png.GetOutput().GetPointData().GetScalars()).reshape(112, 128, -1)
worst = np.abs(got[::-1, :, :3].astype(np.int32) - expected).max(axis=2)
within = float((worst <= 2).mean())
print(f"CPU representation vs reference: {within:.4f} of pixels within 2/255, worst {worst.max()}")
if within < 0.999 or display.GetProperty("EngineInUse").GetData() != "CPU exact":
    print("FAIL: the CPU engine's representation differs from the reference")
    status = 1
display.Engine = "GPU"


def screenshot_rgb(name):
    """The view's screenshot at the test size, rows top-down, as int RGB."""
    path = os.path.join(output, name)
    SaveScreenshot(path, view, ImageResolution=[128, 112])
    png.SetFileName(path)
    png.Modified()
    png.Update()
    pixels = vtk_to_numpy(png.GetOutput().GetPointData().GetScalars()).reshape(112, 128, -1)
    return pixels[::-1, :, :3].astype(np.int32)


def filter_rgb(nodes_are_densities):
    """The reference filter's image of the view with the current maps, as int RGB."""
    reference.TransferFunctionNodesAreDensities = nodes_are_densities
    reference.UpdatePipeline()
    pixels = vtk_to_numpy(servermanager.Fetch(reference).GetPointData().GetArray("RGBA"))
    pixels = pixels.reshape(112, 128, 4)[::-1, :, :3]
    return np.clip(np.rint(255.0 * pixels), 0, 255).astype(np.int32)


# ParaView's colour maps place their nodes at densities, and under Log10 the representation
# reads them so whatever the maps' Log Scale: the same maps with Log Scale off draw the same
# picture (read as log10 values, a linear map's nodes left the image empty).
log_mode = screenshot_rgb("PhaseSpaceRepresentationLogMaps.png")
lut.UseLogScale = 0
pwf.UseLogScale = 0
linear_mode = screenshot_rgb("PhaseSpaceRepresentationLinearMaps.png")
differing = int((log_mode != linear_mode).any(axis=2).sum())
print(f"maps with Log Scale off against on, DensityScale Log10: {differing} pixels differ")
if differing:
    print("FAIL: under Log10 the maps' Log Scale changed the picture")
    status = 1
# ParaView's default maps, as a user gets them on colouring by Density: a linear colour
# map and opacity ramp over the data range. The image shows the web, and is the reference
# filter's; with the nodes read as log10 values (VTK's convention) it would be empty.
lut.ApplyPreset("Cool to Warm", True)
lut.RescaleTransferFunction(float(density.min()), float(density.max()))
pwf.Points = [float(density.min()), 0.0, 0.5, 0.0, float(density.max()), 1.0, 0.5, 0.0]
default_maps = screenshot_rgb("PhaseSpaceRepresentationDefaultMaps.png")
lit = float((default_maps.max(axis=2) > 20).mean())
as_log10 = float((filter_rgb(0).max(axis=2) > 20).mean())
worst = np.abs(default_maps - filter_rgb(1)).max(axis=2)
within = float((worst <= 2).mean())
print(f"ParaView's default maps: {lit:.2f} of pixels lit ({as_log10:.2f} with the nodes read as "
      f"log10 values), {within:.4f} within 2/255 of the reference filter")
if not (lit > 0.2 and as_log10 < 0.05 and within >= 0.999):
    print("FAIL: ParaView's default maps do not show the web under Log10")
    status = 1

# Column-density mode renders (the mass map). A screenshot of it is left out: with one,
# pvpython's exit hits a GLXBadContext in VTK's FXAA teardown (not diagnosed yet).
display.PhaseSpaceMode = "Column Density"
Render(view)
# The default transfer function (DarkSheet's automatic preset) must give a first image
# that shows the web: a good part of the view lit, nothing saturated everywhere.
display.TransferFunctionMode = "DarkSheet Cosmic Web (automatic)"
display.PhaseSpaceMode = "Emission-Absorption"
display.KBufferSize = 16
Render(view)
first = os.path.join(output, "PhaseSpaceRepresentationDefault.png")
SaveScreenshot(first, view, ImageResolution=[128, 112])
png.SetFileName(first)
png.Modified()
png.Update()
lit = vtk_to_numpy(png.GetOutput().GetPointData().GetScalars())[:, :3].max(axis=1)
fraction = float((lit > 20).mean())
print(f"default first image: {fraction:.2f} of pixels lit, {float((lit > 250).mean()):.3f} saturated")
if not (0.2 < fraction and (lit > 250).mean() < 0.2):
    print("FAIL: the default transfer function does not show the web")
    status = 1
# The scale settings of the panel reach the mapper.
display.InteractiveImageReduction = 3
display.MaximumInteractiveLodPixelError = 64.0
display.InteractiveLodPixelError = 12.0
display.LodPixelError = 2.0
display.MemoryBudgetMiB = 256
Render(view)
# The mapper class is not wrapped for Python here (it shows as its VTK base), but its
# PrintSelf is virtual: read the settings from what it prints.
printed = str(active)
expected = ["InteractiveImageReduction: 3 ", "InteractiveLodPixelError: 12", "LodPixelError: 2 ",
            "MemoryBudgetMiB: 256", "MaximumInteractiveLodPixelError: 64", "Engine: GPU"]
missing = [e for e in expected if e not in printed]
print("mapper scale settings missing from its PrintSelf:", missing)
if missing:
    print("FAIL: scale settings did not reach the mapper")
    status = 1
if status:
    sys.exit(status)
print("DarkSheet representation matches the reference")
