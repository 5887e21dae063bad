"""The scene and the comparison shared by the magnified-screenshot tests in pvpython
(TestMagnifiedScreenshot.py) and in the GUI (Testing/GUI/TestMagnifiedScreenshotGUI.py).

The scene: the z = 1 snapshot as Phase Space Volume (K = 64) with an opaque sphere inside,
on black, seen from an oblique perspective camera. The comparison: a W x H view saved at
2W x 2H against a 2W x 2H view saved at its own size.
"""
import math
import os

import numpy as np
from paraview import simple
from paraview.vtk.util.numpy_support import vtk_to_numpy
from paraview.vtk.vtkIOImage import vtkPNGReader


def make_scene(data):
    """Opens the snapshot and shows the scene in the active render view: (view, display)."""
    reader = simple.OpenDataFile(os.path.join(data, "gadget4-n32", "hdf5", "snapshot_001.hdf5"))
    reader.BuildMesh = 1  # the tet path, as before ParaView's default became Automatic
    reader.UpdatePipeline()
    view = simple.GetActiveViewOrCreate("RenderView")
    view.OrientationAxesVisibility = 0
    view.Background = [0.0, 0.0, 0.0]
    try:  # ParaView 5.11 uses a palette unless told otherwise
        view.UseColorPaletteForBackground = 0
    except AttributeError:
        pass
    display = simple.Show(reader, view)
    display.SetRepresentationType("Phase Space Volume")
    simple.ColorBy(display, ("CELLS", "Density"))
    display.KBufferSize = 64
    sphere = simple.Sphere(Center=[25000, 25000, 25000], Radius=9000, ThetaResolution=48,
                           PhiResolution=48)
    simple.Show(sphere, view)
    camera = view.GetActiveCamera()
    camera.SetFocalPoint(25000, 25000, 25000)
    camera.SetPosition(25000 + 2.1 * 50000 * math.cos(0.4), 25000 + 1.3 * 50000 * math.sin(0.4),
                       25000 + 1.1 * 50000)
    camera.SetViewUp(0, 0, 1)
    camera.SetViewAngle(30)
    return view, display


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


def compare(magnified, direct, small, label):
    """Prints how `magnified` (the small view saved at twice its size) matches `direct` and
    returns the failures: PSNR under 40 dB, quadrants that look like copies of each other
    (closer to each other than 10x the image's error), or too few lit pixels to tell."""
    value = psnr(magnified, direct)
    h, w = small[1], small[0]
    quadrants = [magnified[y:y + h, x:x + w] for y in (0, h) for x in (0, w)]
    error = rms(magnified, direct)
    closest = min(rms(quadrants[i], quadrants[j]) for i in range(4) for j in range(i + 1, 4))
    lit = np.mean(direct.max(axis=2) > 8)
    print(f"{label}: magnified vs direct {2 * w}x{2 * h}: PSNR {value:.2f} dB, "
          f"RMS {error:.3f}; closest two quadrants RMS {closest:.2f}; {100 * lit:.1f} % lit")
    failures = []
    if value < 40.0:
        failures.append(f"{label}: PSNR {value:.2f} dB < 40 dB")
    if not closest > 10.0 * max(error, 0.1):
        failures.append(f"{label}: quadrants look like copies (RMS {closest:.2f})")
    if lit < 0.2:
        failures.append(f"{label}: only {100 * lit:.1f} % of pixels lit: nothing to compare")
    return failures
