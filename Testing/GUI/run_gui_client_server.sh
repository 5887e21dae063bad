#!/usr/bin/env bash
# The ParaView GUI as a client of `mpiexec -np RANKS pvserver` on loopback, as a cluster
# user connects to a server (File > Connect): the server listens on a free port, the GUI
# connects at start (--server-url) and runs SCRIPT. Usage:
#   run_gui_client_server.sh MPIEXEC "FLAG;FLAG..." PVSERVER PARAVIEW RANKS SCRIPT
# The GUI's output is the test's (it exits 0 even when its script fails); the server is
# stopped when the GUI is done, and by the trap if ctest's TIMEOUT ends a hung GUI.
set -u
mpiexec=$1 flags=${2//;/ } pvserver=$3 paraview=$4 ranks=$5 script=$6
# A free port: bind port 0, read what the kernel gave, release it.
port=$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
log=$(mktemp)
# shellcheck disable=SC2086
"$mpiexec" $flags -np "$ranks" "$pvserver" --force-offscreen-rendering --server-port="$port" \
  > "$log" 2>&1 &
server=$!
trap 'kill $server 2>/dev/null; rm -f "$log"' EXIT
for _ in $(seq 1 120); do # until the server listens (about 2 s here), at most a minute
  grep -q "Accepting connection" "$log" && break
  kill -0 $server 2>/dev/null || { cat "$log"; echo "FAIL: pvserver did not start"; exit 1; }
  sleep 0.5
done
DARKSHEET_SERVER_RANKS=$ranks "$paraview" --server-url="cs://localhost:$port" \
  --script="$script" --exit
status=$?
kill $server 2>/dev/null
wait $server 2>/dev/null
cat "$log"
exit $status
