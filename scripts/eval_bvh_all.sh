#!/usr/bin/env bash
# Re-makes docs/eval-bvh-latest.md: `mocap-eval` over the shared motion capture takes in every
# set-up the README quotes, and the plain OpenCV baseline beside the fit (needs ../shared and
# `pip install opencv-python-headless numpy scipy`). About 20 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet -p mocap-annotator-eval
bvh=(../shared/data/bvh/*.bvh)
baseline="python3 ../shared/baselines/opencv_baseline.py"
out=docs/eval-bvh-latest.md
tmp=$(mktemp)
trap 'rm -f "$tmp"' EXIT
{
  echo '# Output of `mocap-eval --bvh ../shared/data/bvh/*.bvh` for the README set-ups'
  echo
  echo 'Every run scores each take with a pose prior trained without its subject (`--pose-prior held-out`, the default). Made by `scripts/eval_bvh_all.sh`.'
  for setup in "--camera static" "--camera panzoom" "--no-hints" "--joint-noise 0" "--stature" \
    "--no-hints --stature" "--hints-where-uncertain" "--pose-prior none --no-hints"; do
    echo
    echo "## $setup"
    # shellcheck disable=SC2086
    target/release/mocap-eval --bvh "${bvh[@]}" $setup
  done
  for setup in "" "--camera panzoom" "--no-hints"; do
    echo
    echo "## $setup --solver-command \"$baseline\""
    # shellcheck disable=SC2086
    target/release/mocap-eval --bvh "${bvh[@]}" $setup --solver-command "$baseline"
  done
} >"$tmp"
chmod 644 "$tmp"
mv "$tmp" "$out"
echo "wrote $out"
