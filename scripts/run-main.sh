#!/usr/bin/env bash
# Decant's main job from a fresh clone: install what is needed, build, and run.
# The main job: a closed-loop pour in the simulator (150 ml into the tan mug, the paper's
# controller on the model-based thermal estimate), recorded to build/demo/pour with a preview
# picture, then the GUI on that recording (or, with no display, the GUI rendered offscreen to
# build/decant.png).
set -euo pipefail
cd "$(dirname "$0")/.."

packaging/install-deps.sh
cmake --preset release
cmake --build --preset release

build/bin/decant-cli containers
mkdir -p build/demo
build/bin/decant-cli pour --backend sim --container tan_mug --initial-ml 350 --target-ml 150 \
  --seed 1 --out build/demo/pour --overwrite
build/bin/decant-cli dataset preview build/demo/pour --frame 200 --out build/demo/preview.png
if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]; then
  exec build/bin/decant --sequence build/demo/pour --frame 200
else
  echo "No display: rendering the window offscreen instead."
  build/bin/decant --screenshot build/decant.png --panel sequence --sequence build/demo/pour \
    --frame 200
fi
