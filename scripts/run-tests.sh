#!/usr/bin/env bash
# Decant's whole test suite from a fresh clone: install what is needed, build, run every test
# (unit, gui, integration). GUI tests run offscreen; those that need OpenGL run under Xvfb.
set -euo pipefail
cd "$(dirname "$0")/.."

packaging/install-deps.sh
cmake --preset release
cmake --build --preset release
xvfb-run -a -s "-screen 0 1280x1024x24" ctest --preset release "$@"
