"""FXAA in a view rendered on several ranks: the representation says so, once.

On one process ParaView leaves volumes out of FXAA; a distributed view applies it to IceT's
composited image, volume included, so a scene shown on P ranks with ParaView's default
(FXAA on) is not the one-process picture (snapshot_003 at 320 x 240, 3 ranks against 1:
47.5 dB and up to 50/255 on the caustics; 59 dB and 3/255 with FXAA off). Phase Space
Volume warns on rank 0, once per display, naming the setting; it must not warn with FXAA
off, nor on one process, where nothing is composited.

Usage: pvbatch under mpiexec (ROOT_SCRIPT: the script on rank 0). Environment:
DARKSHEET_PLUGIN, DARKSHEET_DATA, DARKSHEET_RANKS.
"""
import os

from paraview.simple import (CreateRenderView, Delete, LoadPlugin, OpenDataFile, Render,
                             Show)
from vtkmodules.vtkCommonCore import vtkOutputWindow, vtkStringOutputWindow

LoadPlugin(os.environ["DARKSHEET_PLUGIN"], ns=globals())
RANKS = int(os.environ["DARKSHEET_RANKS"])
SNAPSHOT = os.path.join(os.environ["DARKSHEET_DATA"], "gadget4-n32", "hdf5", "snapshot_003.hdf5")
snapshot = OpenDataFile(SNAPSHOT)


MESSAGE = "FXAA is on in a view rendered on several ranks"


def fxaa_warnings(use_fxaa, renders=2):
    """The FXAA warnings of a new view and display over `renders` renders, and all the
    messages. pvbatch prints Python's output through the output window too, so the capture
    is put back before anything else is printed."""
    original = vtkOutputWindow.GetInstance()
    captured = vtkStringOutputWindow()
    vtkOutputWindow.SetInstance(captured)
    try:
        view = CreateRenderView(ViewSize=[96, 72], UseFXAA=use_fxaa)
        display = Show(snapshot, view)
        display.SetRepresentationType("Phase Space Volume")
        for _ in range(renders):
            Render(view)
        Delete(display)
        Delete(view)
    finally:
        vtkOutputWindow.SetInstance(original)
    text = captured.GetOutput()
    return text.count(MESSAGE), text


with_fxaa, messages_with = fxaa_warnings(1)
without_fxaa, messages_without = fxaa_warnings(0)
print("ranks %d: warnings with FXAA %d, without %d" % (RANKS, with_fxaa, without_fxaa))
expected = 1 if RANKS > 1 else 0
if with_fxaa != expected or without_fxaa != 0:
    print("FAIL: expected %d warning(s) with FXAA on and none with it off; the messages:\n%s\n%s"
          % (expected, messages_with, messages_without))
