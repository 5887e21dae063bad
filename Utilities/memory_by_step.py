"""Resident memory of every rank after each step of showing a snapshot as Phase Space
Volume (or another display type, for ParaView's own share), for Documentation/distributed.md.

Between the steps a ProgrammableFilter on every rank calls malloc_trim(0) (so that freed
heap is not counted) and appends VmRSS and VmHWM (peak) of /proc/self/status to
OUT/mem.<rank>. Note: the filter itself executes the reader at the first step.

Usage (the script on rank 0):
  mpiexec -np P pvbatch memory_by_step.py PLUGIN SNAPSHOT BUILDMESH "Phase Space Volume"|Outline OUT
"""
import os
import sys

from paraview.simple import (CreateRenderView, Delete, LoadPlugin, OpenDataFile,
                             ProgrammableFilter, Render, Show)

plugin, snapshot, build_mesh, display_type, out = sys.argv[1:6]
LoadPlugin(plugin, ns=globals())
os.makedirs(out, exist_ok=True)


def record(label, source):
    # The probe's script runs in this interpreter on rank 0, and ParaView changes its globals
    # around it (numpy_interface's names): they are put back afterwards.
    saved = dict(globals())
    probe = ProgrammableFilter(Input=source)
    probe.OutputDataSetType = "Same as Input"
    probe.Script = f"""
import ctypes
from vtkmodules.vtkParallelCore import vtkMultiProcessController
controller = vtkMultiProcessController.GetGlobalController()
rank = controller.GetLocalProcessId() if controller else 0
self.GetOutputDataObject(0).ShallowCopy(self.GetInputDataObject(0, 0))
ctypes.CDLL("libc.so.6").malloc_trim(0)
status = dict(line.split(":", 1) for line in open("/proc/self/status") if ":" in line)
with open({out!r} + "/mem.%d" % rank, "a") as f:
    f.write("{label}: RSS %s, peak %s\\n" % (status["VmRSS"].strip(), status["VmHWM"].strip()))
"""
    probe.UpdatePipeline()
    Delete(probe)
    for name in [n for n in globals() if n not in saved]:
        del globals()[name]
    globals().update(saved)


reader = OpenDataFile(snapshot)
reader.BuildMesh = int(build_mesh)
record("read", reader)
view = CreateRenderView(ViewSize=[256, 256], UseFXAA=0)
display = Show(reader, view)
display.SetRepresentationType(display_type)
if display_type == "Phase Space Volume":
    display.Engine = "CPU Exact"
view.Update()
record("Show + update", reader)
Render(view)
record("first frame", reader)
Render(view)
record("second frame", reader)
print(f"memory by step written to {out}/mem.<rank>")
