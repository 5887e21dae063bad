"""A screenshot larger than the view shows the view, magnified: issue 12, section 4.

ParaView renders a screenshot larger than its view in tiles (vtkWindowToImageFilter with a
scale: per tile the camera's view angle shrinks and its WindowCenter moves, the render
window's TileScale / TileViewport are set). The Phase Space Volume must then draw each tile's
part of the picture, not the whole frustum in every tile (a 2 x 2 grid of copies).

For each engine (arguments: "GPU", "CPU Exact"; none: both): a W x H view saved at 2W x 2H
must match the same scene in a 2W x 2H view saved at its own size. Each tile is an off-axis
window of the big image and the engines render it as that rectangle of the on-axis image, so
the volume's rays are the same in both and the images differ only by rounding (measured
57 dB here, from the sphere's edges; the bug's 2 x 2 copies measured 18.8 dB): PSNR >= 40
dB is asked, a margin for other GPUs' float rounding. The quadrants must differ from each
other by far more than the image from the reference. An opaque sphere is in the scene, so
that rays stopping at opaque depth are checked in the tiles too (depth read per tile,
through the tile's projection). Then Automatic must choose the CPU engine on a software
rasterizer (llvmpipe here) and the GPU engine on hardware.
Environment: DARKSHEET_PLUGIN, DARKSHEET_DATA, DARKSHEET_OUTPUT (a directory).
"""
import math
import os
import sys

from paraview.simple import *  # noqa: F401,F403
import numpy as np
from paraview.vtk.util.numpy_support import vtk_to_numpy
from paraview.vtk.vtkIOImage import vtkPNGReader

plugin = os.environ["DARKSHEET_PLUGIN"]
data = os.environ["DARKSHEET_DATA"]
output = os.environ["DARKSHEET_OUTPUT"]
engines = sys.argv[1:] or ["all"]
if engines == ["all"]:
    engines = ["GPU", "CPU Exact"]
LoadPlugin(plugin, ns=globals())

reader = OpenDataFile(os.path.join(data, "gadget4-n32", "hdf5", "snapshot_001.hdf5"))
reader.UpdatePipeline()
view = GetActiveViewOrCreate("RenderView")
view.OrientationAxesVisibility = 0
view.Background = [0.0, 0.0, 0.0]
try:  # ParaView 5.11 uses a palette unless told otherwise
    view.UseColorPaletteForBackground = 0
except AttributeError:
    pass
display = Show(reader, view)
display.SetRepresentationType("Phase Space Volume")
ColorBy(display, ("CELLS", "Density"))
display.KBufferSize = 64
sphere = Sphere(Center=[25000, 25000, 25000], Radius=9000, ThetaResolution=48,
                PhiResolution=48)
Show(sphere, view)

camera = view.GetActiveCamera()
camera.SetFocalPoint(25000, 25000, 25000)
camera.SetPosition(25000 + 2.1 * 50000 * math.cos(0.4), 25000 + 1.3 * 50000 * math.sin(0.4),
                   25000 + 1.1 * 50000)
camera.SetViewUp(0, 0, 1)
camera.SetViewAngle(30)


def read_png(path):
    png = vtkPNGReader()
    png.SetFileName(path)
    png.Update()
    image = png.GetOutput()
    w, h, _ = image.GetDimensions()
    pixels = vtk_to_numpy(image.GetPointData().GetScalars())
    return pixels.reshape(h, w, -1)[:, :, :3].astype(np.float64)


def psnr(a, b):
    mse = np.mean((a - b) ** 2)
    return math.inf if mse == 0 else 10.0 * math.log10(255.0 ** 2 / mse)


def shot(name, view_size, resolution):
    view.ViewSize = view_size
    Render(view)
    path = os.path.join(output, name)
    SaveScreenshot(path, view, ImageResolution=resolution)
    return read_png(path)


small = [100, 90]
large = [2 * small[0], 2 * small[1]]
failures = []
for engine in engines:
    display.Engine = engine
    tag = engine.replace(" ", "")
    reference = shot(f"MagnifiedScreenshot-{tag}-direct.png", large, large)
    magnified = shot(f"MagnifiedScreenshot-{tag}-magnified.png", small, large)
    assert magnified.shape == reference.shape, (magnified.shape, reference.shape)
    display.UpdatePropertyInformation()
    used = display.GetProperty("EngineInUse").GetData()
    value = psnr(magnified, reference)
    h, w = small[1], small[0]
    quadrants = [magnified[y:y + h, x:x + w] for y in (0, h) for x in (0, w)]
    rms = lambda a, b: math.sqrt(np.mean((a - b) ** 2))  # noqa: E731
    error = rms(magnified, reference)
    closest = min(rms(quadrants[i], quadrants[j]) for i in range(4) for j in range(i + 1, 4))
    lit = np.mean(reference.max(axis=2) > 8)
    print(f"engine '{engine}' (in use: {used}): magnified vs direct {large[0]}x{large[1]}: "
          f"PSNR {value:.2f} dB, RMS {error:.3f}; closest two quadrants RMS {closest:.2f}; "
          f"{100 * lit:.1f} % of pixels lit")
    if used != {"GPU": "GPU", "CPU Exact": "CPU exact"}[engine]:
        failures.append(f"{engine}: engine in use is {used}")
    if value < 40.0:
        failures.append(f"{engine}: PSNR {value:.2f} dB < 40 dB")
    if not closest > 10.0 * max(error, 0.1):
        failures.append(f"{engine}: quadrants look like copies (RMS {closest:.2f})")
    if lit < 0.2:
        failures.append(f"{engine}: only {100 * lit:.1f} % of pixels lit: nothing to compare")

# Automatic takes the exact CPU engine on a software rasterizer (llvmpipe here) and says so.
display.Engine = "Automatic"
view.ViewSize = small
Render(view)
display.UpdatePropertyInformation()
automatic = display.GetProperty("EngineInUse").GetData()
capabilities = view.GetRenderWindow().ReportCapabilities()
software = any(name in capabilities for name in ("llvmpipe", "softpipe", "swrast"))
print(f"Automatic on {'a software rasterizer' if software else 'hardware'}: {automatic}")
if automatic != ("CPU exact" if software else "GPU"):
    failures.append(f"Automatic chose {automatic}")

if failures:
    print("FAIL: " + "; ".join(failures))
    sys.exit(1)
print("magnified screenshots match the view")
