"""The GPU mass map from pvpython, as a user scripts it, and a clean exit.

Issue 12: a pvpython script that used the mass map ended with "X Error of failed
request: GLXBadContext" at exit. This script runs the Phase Space Column Density filter
(its own offscreen GL context) next to a render view (ParaView's context), checks the mass
in view against the snapshot's mass, fetches the image, deletes the filter, runs a second
one and ends with sys.exit(0), as scripts that report through their exit code do. ctest
fails the test on a non-zero exit or on "X Error" / "GLXBadContext" in the output
(CMakeLists.txt).

The cause was ParaView's, not the filter's: sys.exit() reaches exit() from inside the
script, and ParaView 5.11 then destroys its views from a static destructor after the GL
libraries' own, so even a plain Sphere in a render view ended with GLXBadContext and exit
code 1. Plugin/Representation/PhaseSpaceExitGuard.cxx finalizes ParaView first. Without
it this script fails (checked: exit code 1 and the X error).
"""
import os
import sys

from paraview import servermanager
from paraview.simple import *  # noqa: F401,F403  (the pvpython idiom)

LoadPlugin(os.environ["DARKSHEET_PLUGIN"], ns=globals())
snap = OpenDataFile(os.path.join(os.environ["DARKSHEET_DATA"], "gadget4-n32", "hdf5",
                                 "snapshot_003.hdf5"))
snap.BuildMesh = 1  # the tets, as before ParaView's default became Automatic
view = GetActiveViewOrCreate("RenderView")
view.ViewSize = [64, 64]
Show(snap, view)
Render(view)

particle_mass = snap.FieldData["ParticleMass"].GetRange()[0]
total = 32768 * particle_mass
first = PhaseSpaceColumnDensity(Input=snap, ViewDirection=[0, 0, -1], Resolution=[48, 40])
image = servermanager.Fetch(first)
mass = image.GetFieldData().GetArray("MassInView").GetValue(0)
print("mass in view / snapshot mass - 1 = %.3e" % (mass / total - 1.0))
if abs(mass / total - 1.0) > 1e-6:
    print("FAIL: the mass map does not hold the snapshot's mass")
    sys.exit(1)
Delete(first)
del first

# A second filter (a second private context), left alive until the interpreter exits.
second = PhaseSpaceColumnDensity(Input=snap, ViewDirection=[0.3, -0.2, -1], Resolution=[32, 32])
second.UpdatePipeline()
Render(view)
print("mass maps done; exiting")
sys.exit(0)
