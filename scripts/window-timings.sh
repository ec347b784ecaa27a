#!/usr/bin/env bash
# The window's figures for the README (issue 5): the time from an edit to the frame that shows
# its solution, and the interface frame time while the demo plays (from frame 0, the video
# decoded while it plays, then again from the frame cache), in the real program under Xvfb with Mesa's software Vulkan.
# Usage: scripts/window-timings.sh [runs] [WIDTHxHEIGHT ...]   (default: 3 runs, 1600x900 1920x1080)
# Needs: xvfb xdotool mesa-vulkan-drivers (scripts/install-system-packages.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
. "$root/scripts/window-lib.sh"
runs=${1:-3}
shift || true
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(1600x900 1920x1080)
cargo build --release --quiet
work=$(mktemp -d)
display=:96
xvfb=
app=
trap 'kill $app $xvfb 2>/dev/null || true; rm -rf "$work"' EXIT
for size in "${sizes[@]}"; do
  w=${size%x*}
  h=${size#*x}
  Xvfb "$display" -screen 0 "${w}x${h}x24" >/dev/null 2>&1 &
  xvfb=$!
  export DISPLAY="$display"
  sleep 1
  for run in $(seq "$runs"); do
    cp assets/demo/balancing.mocap.json "$work/"
    ln -sf "$root/assets/demo/cam01.mp4" "$work/cam01.mp4"
    stats=$work/stats.json
    rm -f "$stats"
    launch_window "$work/balancing.mocap.json" "$stats" "$w" "$h"
    # The solve and the tracking of the in-betweens finish in about 1 s.
    sleep 8
    # Three joints clicked with the joint tool on frame 5 (not a key-frame), each given time
    # to be solved and shown.
    click_three_joints_on_frame_5 "$w" "$h" 3
    # Back to frame 0 and play the clip to its end (the figures are written then), once the
    # re-solve and re-tracking of the edits are done.
    xdotool mousemove 13 $((h - 58)) click 1
    sleep 3
    xdotool mousemove 26 $((h - 86)) click 1
    sleep 5
    # Once more: the frames are in the cache now.
    xdotool mousemove 26 $((h - 86)) click 1
    sleep 5
    kill "$app" 2>/dev/null || true
    wait "$app" 2>/dev/null || true
    echo "$size run $run: $(cat "$stats" 2>/dev/null || echo 'no stats written')"
  done
  kill "$xvfb" 2>/dev/null || true
  wait "$xvfb" 2>/dev/null || true
  sleep 1
done
