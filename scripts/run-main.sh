#!/usr/bin/env bash
# Decant's main job from a fresh clone: install what is needed, build, and run.
# The main job: a closed-loop pour in the simulator (150 ml into the tan mug, the paper's
# controller on the model-based thermal estimate). With a display it runs live in the Decant
# window (Pour tab). Without one it runs headless, recorded to build/demo/pour with a preview
# picture, and the window showing that recording is rendered offscreen to build/decant.png.
set -euo pipefail
cd "$(dirname "$0")/.."

packaging/install-deps.sh
cmake --preset release
cmake --build --preset release

build/bin/decant-cli containers
mkdir -p build/demo
if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]; then
  # The pour, live in the Decant window (recorded under build/demo/pours/).
  cd build/demo
  exec ../bin/decant --pour --container tan_mug --initial-ml 350 --target-ml 150
fi
echo "No display: pouring headless, then rendering the window offscreen."
build/bin/decant-cli pour --backend sim --container tan_mug --initial-ml 350 --target-ml 150 \
  --seed 1 --out build/demo/pour --overwrite
build/bin/decant-cli dataset preview build/demo/pour --frame 200 --out build/demo/preview.png
build/bin/decant --screenshot build/decant.png --panel sequence --sequence build/demo/pour \
  --frame 200
