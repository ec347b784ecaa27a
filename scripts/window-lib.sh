# Shared by scripts/screenshots.sh and scripts/window-timings.sh (sourced, not run): starting
# the real program under Xvfb and placing the mouse on the demo's image. Needs $root (the
# repository) and DISPLAY set.

# Starts the program on $1 with its figures written to $2 (its pid in $app), waits for its
# window and sizes it $3 × $4 at the top left; what follows $4 goes to the program's command
# line.
launch_window() {
  MOCAP_ANNOTATOR_STATS="$2" "$root/target/release/mocap-annotator" "${@:5}" "$1" 2>/dev/null &
  app=$!
  for _ in $(seq 60); do
    xdotool search --name mocap-annotator >/dev/null 2>&1 && break
    sleep 0.5
  done
  local window
  window=$(xdotool search --name mocap-annotator | head -1)
  xdotool windowsize "$window" "$3" "$4" windowmove "$window" 0 0
}

# Clicks three joints (head, right shoulder, right elbow) with the joint tool on frame 5 of
# the demo (not a key-frame) in a $1 × $2 window, waiting $3 seconds after each.
click_three_joints_on_frame_5() {
  xdotool mousemove $((13 + 5 * ($1 - 21) / 99)) $(($2 - 58)) click 1
  sleep 0.5
  xdotool mousemove 192 60 click 1
  sleep 0.5
  local joint
  for joint in "520 260" "440 440" "380 620"; do
    # shellcheck disable=SC2086
    mouse_at_image ${joint% *} ${joint#* } "$1" "$2"
    xdotool click 1
    sleep "$3"
  done
}

# Moves the mouse to pixel ($1, $2) of the portrait 1080 × 1920 demo, fitted in the central
# view of a $3 × $4 window (the tools panel 250 px wide, the 3D view 360 px, the image 129 px
# shorter than the window, below a 28 px menu bar).
mouse_at_image() {
  local scale_num=$(($4 - 129))
  local left=$((($3 - 110) / 2 - 540 * scale_num / 1920))
  xdotool mousemove $((left + $1 * scale_num / 1920)) $((28 + $2 * scale_num / 1920))
}
