#!/usr/bin/env bash
# Screenshots of the annotator window on the bundled demo, for the README: the real program
# in a real window under Xvfb, rendered by Mesa's software Vulkan, driven by xdotool. Works on
# a copy of the demo project (the demo itself is never edited). Also measures the interface
# frame time during playback (MOCAP_ANNOTATOR_STATS) and prints it.
# Needs: xvfb xdotool imagemagick mesa-vulkan-drivers (scripts/install-system-packages.sh).
# Writes docs/screenshots/*.png.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
out=$root/docs/screenshots
mkdir -p "$out"
cargo build --release --quiet
work=$(mktemp -d)
cp assets/demo/balancing.mocap.json "$work/"
ln -s "$root/assets/demo/cam01.mp4" "$work/cam01.mp4"
display=:97
Xvfb "$display" -screen 0 1600x900x24 >/dev/null 2>&1 &
xvfb=$!
app=
trap 'kill $app $xvfb 2>/dev/null || true; rm -rf "$work"' EXIT
export DISPLAY="$display"
sleep 1
stats=$work/stats.json
. "$root/scripts/window-lib.sh"
# Starts the program on $1 in a 1600 × 900 window and gives it $2 seconds to open the file.
launch() {
  launch_window "$1" "$stats" 1600 900
  sleep "$2"
}
launch "$work/balancing.mocap.json" 8
shot() { sleep "${2:-2}"; import -window root "$out/$1.png"; echo "$out/$1.png"; }
# Without a window manager Xvfb gives the window no keyboard focus, so the script uses the
# mouse only: the tool buttons, the menus and the timeline.
click() { xdotool mousemove "$1" "$2" click 1; sleep 0.4; }
# Image pixel → screen, for the portrait 1080×1920 demo fitted in the central view.
at() { mouse_at_image "$1" "$2" 1600 900; }
frame() { click "$(( 13 + $1 * 1579 / 99 ))" 842; }
select_tool() { click 42 60; }
floor_tool() { click 120 60; }
joint_tool() { click 192 60; }
undo() { click 53 12; click 80 38; }

shot overview
# An in-between frame once the tracking has run: joints that follow their 2D tracks have a
# cyan centre, the timeline's strip shows each in-between's lost tracks, and the hovered
# joint says where its value came from.
frame 25
at 463 991
shot inbetween 3
frame 0
# The floor tool: two corners placed, the third following the cursor.
floor_tool
at 40 1360; xdotool click 1; sleep 0.3
at 750 1900; xdotool click 1; sleep 0.3
at 1000 1500
shot floor-tool
select_tool
# The joint tool on a frame that is not a key-frame yet: head, right shoulder, right elbow.
frame 5
joint_tool
at 520 260; xdotool click 1; sleep 0.3
at 440 440; xdotool click 1; sleep 0.3
at 380 620; xdotool click 1; sleep 0.3
at 600 700
shot joint-tool 4
undo; undo; undo
frame 0
# Select: a joint of frame 0 picked (yellow ring).
select_tool
at 384 474; xdotool click 1
shot select-tool 3
# The help panel, from the Help menu.
click 186 12; click 215 38
shot help
click 186 12; click 215 38
# Playback of the whole clip from frame 0: the frame-time figure (written when it ends).
click 26 814; sleep 6
kill "$app" 2>/dev/null || true
wait "$app" 2>/dev/null || true
cat "$stats" 2>/dev/null || echo "no stats written"
# Shot cuts: an edit of the demo (frames 0-39, 20 frames of FFmpeg's test pattern, frames
# 60-99 mirrored) opened as a new video: the window finds the cuts by itself and draws them on
# the timeline; the status says where they are.
ffmpeg -v error -i assets/demo/cam01.mp4 -f lavfi -i testsrc2=size=1080x1920:rate=60 \
  -i assets/demo/cam01.mp4 -filter_complex \
  "[0:v]trim=end_frame=40,setsar=1,settb=1/60,setpts=N[a];[1:v]trim=end_frame=20,format=yuv420p,setsar=1,settb=1/60,setpts=N[b];[2:v]trim=start_frame=60:end_frame=100,hflip,setsar=1,settb=1/60,setpts=N[c];[a][b][c]concat=n=3:v=1[out]" \
  -map "[out]" -r 60 -c:v libx264 -pix_fmt yuv420p "$work/edit.mp4"
stats=$work/stats-cuts.json
launch "$work/edit.mp4" 10
frame 50
shot shot-cuts 3
kill "$app" 2>/dev/null || true
wait "$app" 2>/dev/null || true
