#!/usr/bin/env bash
# Decant's main job from a fresh clone: install what is needed, build, and run.
# Until the simulator lands, the main job lists the built-in containers and opens the GUI
# (or, with no display, renders the GUI offscreen to build/decant.png).
set -euo pipefail
cd "$(dirname "$0")/.."

packaging/install-deps.sh
cmake --preset release
cmake --build --preset release

build/bin/decant-cli containers
if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]; then
  exec build/bin/decant
else
  echo "No display: rendering the window offscreen instead."
  build/bin/decant --screenshot build/decant.png
fi
