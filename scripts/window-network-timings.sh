#!/usr/bin/env bash
# The window's figures while the pose network runs (issue 14): the same runs with the network
# on (a fresh copy of the demo, so its results are not cached and it works through the clip
# while the demo plays and joints are clicked) and off (`--no-network`), interleaved. Prints
# each run's MOCAP_ANNOTATOR_STATS: with the network on, `frame_interval_during_network_*` and
# `edit_to_overlay_during_network_*` are the playback frames and edits taken while it ran.
# Usage: scripts/window-network-timings.sh [runs] [WIDTHxHEIGHT]   (default: 3 runs, 1600x900)
# Needs: xvfb xdotool mesa-vulkan-drivers (scripts/install-system-packages.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
. "$root/scripts/window-lib.sh"
runs=${1:-3}
size=${2:-1600x900}
w=${size%x*}
h=${size#*x}
cargo build --release --quiet
work=$(mktemp -d)
display=:95
app=
Xvfb "$display" -screen 0 "${w}x${h}x24" >/dev/null 2>&1 &
xvfb=$!
trap 'kill $app $xvfb 2>/dev/null || true; rm -rf "$work"' EXIT
export DISPLAY="$display"
sleep 1
for run in $(seq "$runs"); do
  for mode in on off; do
    rm -rf "${work:?}"/*
    cp assets/demo/balancing.mocap.json "$work/"
    ln -sf "$root/assets/demo/cam01.mp4" "$work/cam01.mp4"
    stats=$work/stats.json
    flags=()
    [ "$mode" = off ] && flags=(--no-network)
    launch_window "$work/balancing.mocap.json" "$stats" "$w" "$h" "${flags[@]}"
    # The solve and the tracking take about a second; the network then starts on the clip.
    sleep 2.5
    # Play from frame 0 while the network works through the clip.
    xdotool mousemove 13 $((h - 58)) click 1
    sleep 0.3
    xdotool mousemove 26 $((h - 86)) click 1
    sleep 2.5
    # Three joints clicked on frame 5 (each edit solves again, and the network runs again on
    # the crops the edit moved).
    click_three_joints_on_frame_5 "$w" "$h" 1.5
    xdotool mousemove 13 $((h - 58)) click 1
    sleep 0.3
    xdotool mousemove 26 $((h - 86)) click 1
    sleep 3
    kill "$app" 2>/dev/null || true
    wait "$app" 2>/dev/null || true
    echo "$size run $run network $mode: $(cat "$stats" 2>/dev/null || echo 'no stats written')"
  done
done
