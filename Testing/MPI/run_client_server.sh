#!/usr/bin/env bash
# Client-server as a cluster user runs it, on loopback: a pvpython client listens
# (ReverseConnect), `mpiexec -np RANKS pvserver -rc` connects back to it. Usage:
#   run_client_server.sh MPIEXEC "FLAG;FLAG..." PVSERVER PVPYTHON RANKS SCRIPT [ARGS...]
# The client's exit status is the test's; the server is stopped when the client is done (a
# client that hangs is ended by ctest's TIMEOUT, and the trap stops the server then too).
# DARKSHEET_SERVER_WITHOUT_DISPLAY=1 starts the server ranks without DISPLAY (compute nodes
# without an X server: ParaView then renders on the client).
set -u
mpiexec=$1 flags=${2//;/ } pvserver=$3 pvpython=$4 ranks=$5 script=$6
shift 6
# A free port: bind port 0, read what the kernel gave, release it.
port=$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
"$pvpython" --force-offscreen-rendering "$script" --reverse-connect "$port" --server-ranks "$ranks" "$@" &
client=$!
trap 'kill $client $server 2>/dev/null' EXIT
sleep 3 # the client must listen before the server tries to connect
no_display=()
[ "${DARKSHEET_SERVER_WITHOUT_DISPLAY:-0}" = 1 ] && no_display=(env -u DISPLAY)
# shellcheck disable=SC2086
"$mpiexec" $flags -np "$ranks" "${no_display[@]}" "$pvserver" --force-offscreen-rendering -rc \
  --client-host=localhost --server-port="$port" &
server=$!
wait $client
status=$?
kill $server 2>/dev/null
wait $server 2>/dev/null
exit $status
