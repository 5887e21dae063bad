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
import os
import sys

from paraview.simple import *  # noqa: F401,F403
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from magnified_screenshot import compare, make_scene, read_png  # noqa: E402

plugin = os.environ["DARKSHEET_PLUGIN"]
data = os.environ["DARKSHEET_DATA"]
output = os.environ["DARKSHEET_OUTPUT"]
engines = sys.argv[1:] or ["all"]
if engines == ["all"]:
    engines = ["GPU", "CPU Exact"]
LoadPlugin(plugin, ns=globals())
view, display = make_scene(data)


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
    if used != {"GPU": "GPU", "CPU Exact": "CPU exact"}[engine]:
        failures.append(f"{engine}: engine in use is {used}")
    failures += compare(magnified, reference, small, f"engine '{engine}' (in use: {used})")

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
