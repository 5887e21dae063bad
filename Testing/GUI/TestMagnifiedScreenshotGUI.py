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
import os
import sys

from paraview.simple import *  # noqa: F401,F403

# A --script has no __file__: the test driver says where the helpers are.
sys.path.insert(0, os.environ["DARKSHEET_GUI_TESTS"])
from darksheet_gui import process_events, wait_for  # noqa: E402
sys.path.insert(0, os.path.join(os.environ["DARKSHEET_GUI_TESTS"], "..", "Python"))
from magnified_screenshot import compare, make_scene, read_png  # noqa: E402

plugin = os.environ["DARKSHEET_PLUGIN"]
data = os.environ["DARKSHEET_DATA"]
output = os.environ["DARKSHEET_OUTPUT"]
LoadPlugin(plugin, ns=globals())
# DarkSheet's GUI part, a client-only plugin (what a GUI user loads beside DarkSheet).
LoadPlugin(os.environ["DARKSHEET_GUI_PLUGIN"], remote=False, ns=globals())

view, display = make_scene(data)
layout = GetLayout(view)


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
    failures += compare(magnified, direct, small, f"GUI, engine {engine}")
layout.PreviewMode = [0, 0]
if failures:
    print("FAIL: " + "; ".join(failures))
else:
    print("GUI magnified screenshots match the view")
