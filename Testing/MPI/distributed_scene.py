"""The Phase Space Volume scene of the distributed tests and of the distributed benchmark
(Utilities/benchmark_distributed.py): a black view without FXAA, log colour and opacity
maps around the mesh's mean density, and an oblique camera from which every brick lies in
front of another somewhere.

ParaView applies FXAA (on by default) to the composited image of a distributed view but
not, on one process, to volumes: it blurs the thin caustics (measured: 40.9 dB against the
one-process image with it, 72 dB without). An exact image needs it off.
"""
import math

import numpy as np
from paraview import servermanager
from paraview.simple import (ColorBy, CreateRenderView, GetColorTransferFunction,
                             GetOpacityTransferFunction, Show)
from paraview.vtk.util.numpy_support import vtk_to_numpy
from paraview.vtk.vtkIOImage import vtkPNGReader

# (log10 of density / mean, r, g, b, opacity)
NODES = [(-0.5, 0.05, 0.0, 0.15, 0.0), (0.3, 0.45, 0.1, 0.65, 0.03), (1.2, 0.95, 0.35, 0.4, 0.15),
         (2.2, 1.0, 0.75, 0.2, 0.5), (3.5, 1.0, 1.0, 0.95, 0.9)]


def make_view(width, height):
    view = CreateRenderView()
    view.ViewSize = [width, height]
    view.OrientationAxesVisibility = 0
    view.Background = [0.0, 0.0, 0.0]
    view.UseFXAA = 0
    try:  # ParaView 5.11 uses a palette unless told otherwise
        view.UseColorPaletteForBackground = 0
    except AttributeError:
        pass
    return view


def show_volume(source, view, box):
    """Shows `source` as Phase Space Volume with the log maps; returns (display, lut, pwf).
    The field data's MeanDensity is the same on every rank and in every piece."""
    display = Show(source, view)
    display.SetRepresentationType("Phase Space Volume")
    ColorBy(display, ("CELLS", "Density"))
    display.DensityScale = "Log10"
    display.TransferFunctionMode = "Color Map Editor"
    mean = source.FieldData["MeanDensity"].GetRange()[0]
    lut = GetColorTransferFunction("Density")
    lut.UseLogScale = 1
    lut.RGBPoints = [v for n in NODES for v in (mean * 10 ** n[0], n[1], n[2], n[3])]
    pwf = GetOpacityTransferFunction("Density")
    pwf.UseLogScale = 1
    pwf.Points = [v for n in NODES for v in (mean * 10 ** n[0], n[4], 0.5, 0.0)]
    display.ScalarOpacityUnitDistance = box / 32
    return display, lut, pwf


def representation_state(display):
    """This process's Phase Space Volume representation as its PrintSelf says it: a dict of
    its own lines (BoxMode, NumberOfBoxes, TetPiecesAsBoxes, ...) as ints. Python sees the
    class as its VTK base only. Call it after a render: BoxMode is that update's path."""
    representation = display.GetClientSideObject().GetActiveRepresentation()
    state = {}
    for line in str(representation).splitlines():
        key, _, value = line.strip().partition(": ")
        if key in ("BoxMode", "NumberOfBoxes", "TetPiecesAsBoxes", "LagrangianBoxEdge",
                   "ClipToBrick") and key not in state:
            state[key] = int(value)
    if "BoxMode" not in state:
        raise RuntimeError("the display's representation does not print BoxMode: "
                           "not DarkSheet's Phase Space Volume?")
    return state


def represented_cell_range(display, name):
    """The range of cell array `name` in the display's represented data information (what
    the representation draws, gathered from every rank), or None without that array."""
    info = display.GetRepresentedDataInformation().GetCellDataInformation().GetArrayInformation(name)
    return info.GetComponentRange(0) if info else None


def oblique_camera(view, box):
    camera = view.GetActiveCamera()
    centre = 0.5 * box
    camera.SetFocalPoint(centre, centre, centre)
    camera.SetPosition(centre + 2.1 * box * math.cos(0.4), centre + 1.3 * box * math.sin(0.4),
                       centre + 1.1 * box)
    camera.SetViewUp(0, 0, 1)
    camera.SetViewAngle(30)
    return camera


def exact_reference(render, source, camera, width, height, lut, pwf, display):
    """DarkSheet's exact CPU reference of the same camera and maps, as rows top to bottom of
    0..255 RGB (what a screenshot's PNG holds), on one rank. `render` is the plugin's
    PhaseSpaceReferenceRender, which LoadPlugin puts in the caller's namespace only."""
    reference = render(Input=source)
    reference.ImageSize = [width, height]
    reference.CameraPosition = camera.GetPosition()
    reference.CameraFocalPoint = camera.GetFocalPoint()
    reference.CameraViewUp = camera.GetViewUp()
    reference.CameraViewAngle = camera.GetViewAngle()
    reference.ColorTransferFunction = lut
    reference.ScalarOpacityFunction = pwf
    reference.ScalarOpacityUnitDistance = display.ScalarOpacityUnitDistance
    reference.UpdatePipeline()
    rgba = vtk_to_numpy(servermanager.Fetch(reference).GetPointData().GetArray("RGBA"))
    rgba = rgba.reshape(height, width, 4)[::-1, :, :3]
    return np.clip(np.rint(255.0 * rgba), 0, 255).astype(np.int32)


def read_png(path):
    """A screenshot as rows top to bottom of 0..255 RGB (int32), at the size of the file."""
    png = vtkPNGReader()
    png.SetFileName(path)
    png.Update()
    width, height, _ = png.GetOutput().GetDimensions()
    pixels = vtk_to_numpy(png.GetOutput().GetPointData().GetScalars())
    return pixels.reshape(height, width, -1)[::-1, :, :3].astype(np.int32)


def compare(a, b):
    """(fraction of pixels within 2/255 in every channel, PSNR in dB) of two RGB images: the
    distributed tests ask for at least 0.99 and 45 dB (IceT reads 8 bits back per rank)."""
    worst = np.abs(a - b).max(axis=2)
    mse = float(((a - b) ** 2).mean())
    psnr = 10 * math.log10(255.0 ** 2 / mse) if mse > 0 else math.inf
    return float((worst <= 2).mean()), psnr


def covered(image):
    """The fraction of pixels that differ from the frame's corner (the background) by more
    than 8/255: a view that drew no volume covers nothing."""
    return float((np.abs(image - image[0, 0]).max(axis=2) > 8).mean())
