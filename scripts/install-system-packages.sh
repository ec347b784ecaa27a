#!/usr/bin/env bash
# Installs the Debian 12 packages that building and testing mocap-annotator need.
# Used by the README's first command and by .ci/run, so that both stay in step.
set -euo pipefail
packages=(build-essential pkg-config ca-certificates)
if [ "$(id -u)" -eq 0 ]; then sudo=(); else sudo=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -q
"${sudo[@]}" apt-get install -y -q --no-install-recommends "${packages[@]}"
