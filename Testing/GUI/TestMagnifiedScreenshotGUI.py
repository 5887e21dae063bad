"""In the ParaView GUI, a screenshot at twice the view's size shows the view, magnified
(issue 12, section 4; the pvpython half is Testing/Python/TestMagnifiedScreenshot.py).

Run by `paraview --script=... --exit`. The GUI sizes its views to their widgets, so the
sizes are set the way a GUI user does, with the layout's preview mode. For each engine
of the Phase Space Volume: a W x H view saved at 2W x 2H (ParaView renders it in 2 x 2
tiles) must match the same scene in a 2W x 2H view saved at its own size: PSNR >= 40 dB
(the rays are the same; a one-pixel shift is at about 20-25 dB, the 2 x 2 copies of the
bug at about 10 dB), and the quadrants must differ from each other by far more than the
magnified image from the direct one. The screenshots are taken while DarkSheet's GUI part
is active (progressive still frames on): a screenshot must still be the full-quality frame.
Environment: DARKSHEET_PLUGIN, DARKSHEET_GUI_PLUGIN, DARKSHEET_DATA, DARKSHEET_OUTPUT (a directory),
DARKSHEET_GUI_TESTS (this directory).
"""
import math
import os
import sys

from paraview.simple import *  # noqa: F401,F403
import numpy as np
from paraview.vtk.util.numpy_support import vtk_to_numpy
from paraview.vtk.vtkIOImage import vtkPNGReader

# A --script has no __file__: the test driver says where the helpers are.
sys.path.insert(0, os.environ["DARKSHEET_GUI_TESTS"])
from darksheet_gui import process_events, wait_for  # noqa: E402

plugin = os.environ["DARKSHEET_PLUGIN"]
data = os.environ["DARKSHEET_DATA"]
output = os.environ["DARKSHEET_OUTPUT"]
LoadPlugin(plugin, ns=globals())
# DarkSheet's GUI part, a client-only plugin (what a GUI user loads beside DarkSheet).
LoadPlugin(os.environ["DARKSHEET_GUI_PLUGIN"], remote=False, ns=globals())

reader = OpenDataFile(os.path.join(data, "gadget4-n32", "hdf5", "snapshot_001.hdf5"))
reader.UpdatePipeline()
view = GetActiveViewOrCreate("RenderView")
layout = GetLayout(view)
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
sphere = Sphere(Center=[25000, 25000, 25000], Radius=9000, ThetaResolution=48, PhiResolution=48)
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


def rms(a, b):
    return math.sqrt(np.mean((a - b) ** 2))


def shot(name, view_size, resolution):
    layout.PreviewMode = view_size
    # The widgets are resized by the event loop.
    if not wait_for(lambda: list(view.ViewSize) == list(view_size), 30):
        failures.append(f"the view did not take the size {view_size}: {list(view.ViewSize)}")
    Render(view)
    path = os.path.join(output, name)
    SaveScreenshot(path, view, ImageResolution=resolution)
    return read_png(path)


small = [100, 90]
large = [2 * small[0], 2 * small[1]]
engines = [None]
if "Engine" in display.ListProperties():
    engines = ["GPU", "CPU Exact"]
failures = []
process_events(0.5)
for engine in engines:
    if engine:
        display.Engine = engine
    tag = str(engine).replace(" ", "")
    direct = shot(f"MagnifiedScreenshotGUI-{tag}-direct.png", large, large)
    magnified = shot(f"MagnifiedScreenshotGUI-{tag}-magnified.png", small, large)
    if magnified.shape != direct.shape:
        failures.append(f"{engine}: screenshot sizes {magnified.shape} vs {direct.shape}")
        continue
    value = psnr(magnified, direct)
    h, w = small[1], small[0]
    quadrants = [magnified[y:y + h, x:x + w] for y in (0, h) for x in (0, w)]
    error = rms(magnified, direct)
    closest = min(rms(quadrants[i], quadrants[j]) for i in range(4) for j in range(i + 1, 4))
    lit = np.mean(direct.max(axis=2) > 8)
    print(f"GUI, engine {engine}: magnified vs direct {large[0]}x{large[1]}: PSNR {value:.2f} dB, "
          f"RMS {error:.3f}; closest two quadrants RMS {closest:.2f}; {100 * lit:.1f} % lit")
    if value < 40.0:
        failures.append(f"{engine}: PSNR {value:.2f} dB < 40 dB")
    if not closest > 10.0 * max(error, 0.1):
        failures.append(f"{engine}: quadrants look like copies (RMS {closest:.2f})")
    if lit < 0.2:
        failures.append(f"{engine}: only {100 * lit:.1f} % of pixels lit: nothing to compare")
layout.PreviewMode = [0, 0]
if failures:
    print("FAIL: " + "; ".join(failures))
else:
    print("GUI magnified screenshots match the view")
