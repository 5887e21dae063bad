"""Two render views, each with the GPU engine, and a clean exit.

ParaView's teardown releases each view's representations with another view's GL context
current. The engine's objects are names in its own view's context: deleted in the other
context they deleted that view's objects of the same names, and the second view's own
release then failed ("glDeleteProgram: GL_INVALID_VALUE", which VTK reported at exit as
"failed at glDeleteFramebuffers ... OpenGL errors detected"). The mapper now makes its
window's context current for the release (vtkPhaseSpaceVolumeMapper::
ReleaseGraphicsResources). ctest fails the test on a non-zero exit or on those messages
(CMakeLists.txt). Also checked: closing the first view leaves the second view's image as it
was.
"""
import os
import sys

import numpy as np
from paraview.simple import *  # noqa: F401,F403  (the pvpython idiom)
from paraview.vtk.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOImage import vtkPNGReader

LoadPlugin(os.environ["DARKSHEET_PLUGIN"], ns=globals())
snap = OpenDataFile(os.path.join(os.environ["DARKSHEET_DATA"], "gadget4-n32", "hdf5",
                                 "snapshot_003.hdf5"))
out = os.environ.get("DARKSHEET_OUTPUT", ".")


def grab(view, name):
    path = os.path.join(out, name)
    SaveScreenshot(path, view, ImageResolution=[96, 80])
    reader = vtkPNGReader()
    reader.SetFileName(path)
    reader.Update()
    return vtk_to_numpy(reader.GetOutput().GetPointData().GetScalars()).astype(int)


def gpu_view(azimuth):
    """A render view of the snapshot as Phase Space Volume, GPU engine, rendered once."""
    view = CreateRenderView()
    view.ViewSize = [96, 80]
    display = Show(snap, view)
    display.SetRepresentationType("Phase Space Volume")
    display.Engine = "GPU"
    ResetCamera(view)
    view.GetActiveCamera().Azimuth(azimuth)
    Render(view)
    return view


views = [gpu_view(0.0), gpu_view(40.0)]

second = grab(views[1], "TwoViews-second.png")
if second.max() == 0:
    print("FAIL: the second view is black")
    sys.exit(1)
Delete(views[0])
del views[0]
again = grab(views[0], "TwoViews-second-again.png")
difference = np.abs(again - second).max()
print("second view before/after the first closed: largest difference %d" % difference)
if difference != 0:
    print("FAIL: closing the first view changed the second")
    sys.exit(1)
# A third view; the two left are released at exit, with the first one's gone.
gpu_view(80.0)
print("two views done; exiting")
sys.exit(0)
