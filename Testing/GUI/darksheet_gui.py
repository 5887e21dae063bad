"""Helpers for DarkSheet's tests inside the ParaView GUI (paraview --script).

A --script runs on the GUI's thread, so nothing queued for the Qt event loop (widget
resizes, QTimer polls, deferred renders) happens until the script yields. ParaView's
Python has no Qt binding here, so process_events() calls
QCoreApplication::processEvents(flags, maxtime) from the Qt library the GUI already runs on.
"""
import ctypes
import ctypes.util
import time

_qt = None


def _qt_core():
    global _qt
    if _qt is None:
        _qt = ctypes.CDLL("libQt5Core.so.5", mode=ctypes.RTLD_GLOBAL)
        _qt.process = getattr(
            _qt, "_ZN16QCoreApplication13processEventsE6QFlagsIN10QEventLoop17ProcessEventsFlagEEi")
        # QFlags<ProcessEventsFlag> is one int, passed in a register; QEventLoop::AllEvents = 0.
        _qt.process.argtypes = [ctypes.c_int, ctypes.c_int]
        _qt.process.restype = None
    return _qt


def process_events(seconds=0.0):
    """Runs the Qt event loop for about `seconds` (at least one pass)."""
    end = time.time() + seconds
    qt = _qt_core()
    while True:
        qt.process(0, 50)
        if time.time() >= end:
            return
        time.sleep(0.01)


def wait_for(condition, timeout, step=0.05):
    """Runs the event loop until condition() is true; returns it (False on timeout)."""
    end = time.time() + timeout
    while time.time() < end:
        process_events(step)
        if condition():
            return True
    return bool(condition())
