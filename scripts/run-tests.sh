#!/usr/bin/env bash
# Decant's whole test suite from a fresh clone: install what is needed, build, run every test
# (unit, gui, integration, the package's install test). GUI tests run offscreen; those that need
# OpenGL run under Xvfb. Then the loaders' fuzz targets are built with clang, ASan and UBSan
# (the fuzz preset) and each makes a short, seeded run from its corpus (tests/fuzz/README.md).
set -euo pipefail
cd "$(dirname "$0")/.."

packaging/install-deps.sh
cmake --preset release
cmake --build --preset release
xvfb-run -a -s "-screen 0 1280x1024x24" ctest --preset release "$@"
cmake --preset fuzz
cmake --build --preset fuzz
ctest --preset fuzz
