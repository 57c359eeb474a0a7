#!/bin/bash
# usage: benches/scripts/native_viewer.sh FILE.rrd [SECONDS]
# Opens FILE.rrd in the native Rerun viewer (`rerun FILE.rrd`) on a virtual
# display (Xvfb; Debian packages xvfb and mesa-vulkan-drivers: the viewer
# then renders with lavapipe, Mesa's software Vulkan) and prints, every 2 s,
# the viewer process's resident memory and the CPU seconds it has used: the
# file is read in when the CPU time stops growing. Ends the viewer after
# SECONDS (default 120).
set -u
F=$1; T=${2:-120}
D=:$((70 + RANDOM % 20))
Xvfb $D -screen 0 1600x900x24 >/dev/null 2>&1 &
XP=$!
trap 'kill $XP 2>/dev/null' EXIT
sleep 2
DISPLAY=$D rerun "$F" >/dev/null 2>&1 &
VP=$!
# The viewer is the process of the largest RSS among the launcher and its
# descendants (`rerun` may be a Python entry point that starts the binary).
viewer() {
  local best=$VP most=0 p r
  for p in $VP $(pgrep -P $VP) $(for c in $(pgrep -P $VP); do pgrep -P $c; done); do
    r=$(awk '/VmRSS/{print $2}' /proc/$p/status 2>/dev/null || echo 0)
    [ "${r:-0}" -gt "$most" ] && { most=$r; best=$p; }
  done
  echo $best
}
start=$(date +%s)
for _ in $(seq 1 $((T / 2))); do
  sleep 2
  kill -0 $VP 2>/dev/null || { echo "the viewer exited"; exit 1; }
  P=$(viewer)
  rss=$(awk '/VmRSS/{print int($2/1024)}' /proc/$P/status)
  cpu=$(awk '{printf "%.1f", ($14+$15)/100}' /proc/$P/stat)
  echo "t=$(( $(date +%s) - start ))s rss=${rss}MB cpu=${cpu}s"
done
kill $VP 2>/dev/null; sleep 1; pkill -P $VP 2>/dev/null
