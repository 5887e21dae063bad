#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite. Tests that need a
# display (pvpython, pvbatch, the ParaView GUI, the VTK render-window tests) run under
# Xvfb with Mesa llvmpipe unless the caller's DISPLAY answers. Extra arguments go to ctest
# (e.g. -L python, -R Readme). A failing test fails the run: nothing is retried.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$here/Utilities/build.sh"
build="${DARKSHEET_BUILD_DIR:-$here/build}"
cd "$build"
mkdir -p Testing/Temporary

# Why -noreset (this used to be hidden by `--repeat until-pass:2`):
# An X server that is not told -noreset resets itself whenever its last client
# disconnects: it kills every client it still has, frees all resources and re-reads its
# auth file, and only then serves the clients that queued meanwhile. A client that
# connected in that window is still in its connection setup, so it does not count as a
# client that keeps the server up, and the reset kills it with the rest. Xlib's
# XOpenDisplay then returns NULL, which VTK reports as "bad X server connection.
# DISPLAY=:N. Aborting." and abort()s. The tests run one after another under one Xvfb,
# and every pvpython, pvbatch, paraview and VTK test process opens its own connections,
# so each test starts just as the previous one's last connection closes. Worse, pvpython
# and pvbatch close a display connection and open the next one at once while they start
# (Xvfb's -audit 4 log shows up to three in a row in one process), so the race is run
# several times inside every test.
# Measured on Debian 12's Xvfb 21.1.7, without -noreset: Python.PluginLoads.pvpython and
# .pvbatch looped 15 times under one xvfb-run aborted twice with that message (pvpython
# once, pvbatch once), and one run of `ctest -L python` lost pvbatch; in the audit log
# the victim is a second "client disconnected" just after the same process's first
# connection closed, with no "connected" line. A loop of bare XOpenDisplay processes lost 2 of 2000
# connections. With -noreset: 0 failures in 55 loops of the pair, 0 of 2000 and 0 of
# 10000 connections. The resets also cost about 0.25 s each (2000 connections: 9 min
# against 34 s).
# -nolisten tcp needs no mention: xvfb-run adds it itself. xvfb-run -a picks the first
# display without a /tmp/.X<n>-lock and moves on to the next number when Xvfb cannot take
# it, so concurrent runs on one machine get different displays. Xvfb's own messages go to
# Testing/Temporary/xvfb.log.
xvfb_args='-screen 0 1280x1024x24 -noreset'

# The caller's display is used when it answers (a desktop session, whose window manager
# stays connected, never resets). A set DISPLAY that does not answer (a stale ssh -X
# forward, a CI variable with no server) would make every X test abort with the message
# above, so then Xvfb is used instead. A bare `Xvfb :N &` provided by the caller must be
# started with -noreset for the reason above.
if [ -n "${DISPLAY:-}" ] && glxinfo -B >/dev/null 2>&1; then
  echo "run-tests: using the caller's display DISPLAY=$DISPLAY" >&2
  ctest --output-on-failure "$@"
else
  [ -z "${DISPLAY:-}" ] || echo "run-tests: DISPLAY=$DISPLAY does not answer; using Xvfb" >&2
  # Serial: the GL tests already use both cores through llvmpipe.
  xvfb-run -a -e "$build/Testing/Temporary/xvfb.log" -s "$xvfb_args" \
    ctest --output-on-failure "$@"
fi
