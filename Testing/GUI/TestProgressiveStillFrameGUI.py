"""The ParaView GUI never freezes on a Phase Space Volume (issue 12, section 5).

Run by `paraview --script=... --exit` with DarkSheet's GUI part active (the plugin's Qt
auto-start turns progressive still frames on). On a Zel'dovich snapshot (64^3 z = 1 by
default), in the GUI's default view, with the engine Automatic picks (the CPU engine on
llvmpipe):
 1. a representation change (Outline -> Phase Space Volume) and
 2. new data (another seed, the same representation)
must each give a coarse picture at once, then the full-quality frame computed in the
background while the GUI's event loop runs: ParaView's progress bar is shown while it is
computed, the GUI renders its views when it is done, and the view shows it. The order of
these events is checked from DarkSheet's still-frame log (DARKSHEET_STILL_FRAME_LOG: the
mapper, the job and the GUI part append to it), for the frame's own key:
    coarse < progress-begin < finished < views-rendered < shown,  finished < progress-end.
The time from the data being ready (or the representation change) to the first picture,
and to the full-quality frame, are printed: measurements, not asserted.
Environment: DARKSHEET_PLUGIN, DARKSHEET_GUI_PLUGIN, DARKSHEET_STILL_FRAME_LOG, DARKSHEET_GUI_TESTS (this
directory), optionally DARKSHEET_GUI_GRID (default 64).
"""
import os
import sys
import time

from paraview.simple import *  # noqa: F401,F403

# A --script has no __file__: the test driver says where the helpers are.
sys.path.insert(0, os.environ["DARKSHEET_GUI_TESTS"])
from darksheet_gui import process_events, wait_for  # noqa: E402

plugin = os.environ["DARKSHEET_PLUGIN"]
log_path = os.environ["DARKSHEET_STILL_FRAME_LOG"]
grid = int(os.environ.get("DARKSHEET_GUI_GRID", "64"))
failures = []


def events(since_line=0):
    """The log's events [(unix seconds, event, key hash)] from line `since_line` on."""
    if not os.path.exists(log_path):
        return []
    with open(log_path) as f:
        lines = f.read().splitlines()[since_line:]
    out = []
    for line in lines:
        ms, event, key = line.split()
        out.append((int(ms) / 1000.0, event, key))
    return out


def log_length():
    return len(events())


def settled_after(start_line):
    """The full frame was shown and the progress bar went away after it finished."""
    seen = [e for _, e, _ in events(start_line)]
    return "shown" in seen and "progress-end" in seen[seen.index("finished"):]


def check_progressive(what, start_line, t0, t_returned):
    """Runs the event loop until the full frame is shown; checks and times the events."""
    if not wait_for(lambda: settled_after(start_line), timeout=600, step=0.05):
        failures.append(f"{what}: the full-quality frame was never shown, or the progress "
                        "bar stayed")
    seen = events(start_line)
    print(f"{what}: events " + ", ".join(f"{e}@{t - t0:.2f}s" for t, e, _ in seen))
    coarse = [(i, t, k) for i, (t, e, k) in enumerate(seen) if e == "coarse"]
    if not coarse:
        failures.append(f"{what}: no coarse frame was drawn")
        return
    i_coarse, t_coarse, key = coarse[0]

    def first(event, key=None, after=-1):
        for i, (t, e, k) in enumerate(seen):
            if e == event and i > after and (key is None or k == key):
                return i, t
        return None, None

    i_finished, t_finished = first("finished", key)
    i_rendered, _ = first("views-rendered", after=i_finished if i_finished is not None else -1)
    i_shown, t_shown = first("shown", key)
    i_progress, _ = first("progress-begin", after=i_coarse)
    if i_finished is None:
        failures.append(f"{what}: the full frame never finished")
        return
    if not i_coarse < i_finished:
        failures.append(f"{what}: the coarse frame came after the full frame finished")
    if i_progress is None or not i_progress < i_finished:
        failures.append(f"{what}: no progress bar while the full frame was computed")
    if i_rendered is None or i_shown is None or not i_finished < i_rendered < i_shown:
        failures.append(f"{what}: the GUI did not render the finished frame into the view")
    print(f"{what}: first picture {t_coarse - t0:.3f} s after it (Render returned after "
          f"{t_returned - t0:.3f} s); full-quality frame finished after {t_finished - t0:.2f} s, "
          f"shown after {(t_shown or float('nan')) - t0:.2f} s")
    return t_coarse - t0


# The log is appended to: this run's events are those after its current end.
base = log_length()
LoadPlugin(plugin, ns=globals())
# DarkSheet's GUI part, a client-only plugin (what a GUI user loads beside DarkSheet).
LoadPlugin(os.environ["DARKSHEET_GUI_PLUGIN"], remote=False, ns=globals())
if not any(e == "progressive-on" for _, e, _ in events(base)):
    failures.append("DarkSheet's GUI part did not turn progressive still frames on")

source = ZeldovichSource(GridSize=grid, Redshift=1.0, Seed=7)
t_read = time.time()
source.UpdatePipeline()
print(f"Zel'dovich {grid}^3 z = 1: data ready after {time.time() - t_read:.2f} s")
view = GetActiveViewOrCreate("RenderView")
display = Show(source, view)
display.SetRepresentationType("Outline")
Render(view)
process_events(0.5)
print(f"view size {list(view.ViewSize)}")

# 1. A representation change.
start = log_length()
t0 = time.time()
display.SetRepresentationType("Phase Space Volume")
Render(view)
first_change = check_progressive("representation change", start, t0, time.time())

# 2. New data in the same representation (its generation is not timed: "after the read").
source.Seed = 8
source.UpdatePipeline()
start = log_length()
t0 = time.time()
Render(view)
first_data = check_progressive("new data", start, t0, time.time())

# The mapper is not wrapped for Python here (it shows as its VTK base); its PrintSelf is.
mapper = display.GetClientSideObject().GetActiveRepresentation().GetActiveVolumeMapper()
engine = [line.strip() for line in str(mapper).splitlines() if "Engine:" in line]
print("mapper:", engine)
if failures:
    print("FAIL: " + "; ".join(failures))
else:
    print(f"DarkSheet GUI shows a first picture before the full frame: {first_change:.3f} s "
          f"after a representation change, {first_data:.3f} s after new data")
