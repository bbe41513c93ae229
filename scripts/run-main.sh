#!/usr/bin/env bash
# Decant's main job from a fresh clone: install what is needed, build, and run.
# Until the closed-loop pour lands, the main job lists the built-in containers, records a
# simulated 25 s pour (scripted policy) to build/demo/pour with a preview picture of it, and
# opens the GUI (or, with no display, renders the GUI offscreen to build/decant.png).
set -euo pipefail
cd "$(dirname "$0")/.."

packaging/install-deps.sh
cmake --preset release
cmake --build --preset release

build/bin/decant-cli containers
mkdir -p build/demo
build/bin/decant-cli sim record --container tan_mug --initial-ml 350 --target-ml 150 --seconds 25 --seed 1 \
  --out build/demo/pour --overwrite
build/bin/decant-cli dataset preview build/demo/pour --frame 300 --out build/demo/preview.png
if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]; then
  exec build/bin/decant
else
  echo "No display: rendering the window offscreen instead."
  build/bin/decant --screenshot build/decant.png
fi
