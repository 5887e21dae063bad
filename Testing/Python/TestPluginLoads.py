"""Smoke test run by pvpython, pvbatch and the ParaView GUI (--script): the plugin loads,
a GADGET snapshot opens with DarkSheet's reader, and the mesh renders to a screenshot.

Arguments come from the environment (the GUI passes none to scripts):
DARKSHEET_PLUGIN, DARKSHEET_DATA, DARKSHEET_OUTPUT (a PNG path).
"""
import os
import sys

from paraview.simple import *  # noqa: F401,F403

plugin = os.environ["DARKSHEET_PLUGIN"]
data = os.environ["DARKSHEET_DATA"]
output = os.environ["DARKSHEET_OUTPUT"]

LoadPlugin(plugin, ns=globals())
reader = OpenDataFile(os.path.join(data, "gadget4-n32", "format2_gadget2header", "snapshot_003"))
assert reader is not None and reader.GetXMLName() == "NBodySnapshotReader", "wrong reader"
reader.BuildMesh = 1  # the tets (ParaView's default, Automatic, gives the particle piece)
reader.UpdatePipeline()
cells = reader.GetDataInformation().GetNumberOfCells()
assert cells == 6 * 32 ** 3, f"{cells} cells"
view = GetActiveViewOrCreate("RenderView")
display = Show(reader, view)
ColorBy(display, ("CELLS", "Density"))
view.ViewSize = [320, 240]
ResetCamera(view)
if os.path.exists(output):
    os.remove(output)
SaveScreenshot(output, view, ImageResolution=[320, 240])
assert os.path.getsize(output) > 1000, "empty screenshot"
print(f"DarkSheet plugin loaded, {cells} tetrahedra rendered to {output}")
