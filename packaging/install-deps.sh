#!/usr/bin/env bash
# Installs every Debian 12 package that Decant's build, applications and tests need.
# Idempotent: packages already present are left alone. Runs `apt-get update` itself.
# Works as root, or as a user with sudo.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build ccache pkg-config git clang-format
  # core libraries
  libeigen3-dev libassimp-dev libembree-dev libopencv-dev libpcl-dev nlohmann-json3-dev
  libcli11-dev
  # reading calibration YAML (OpenCV writes it; its parser can loop on a mangled file)
  libyaml-cpp-dev
  # networks (libtorch 1.13, CPU)
  libtorch-dev
  # the BLAS libtorch multiplies with: the reference BLAS is 50x slower (DESIGN.md, traps)
  libopenblas0-openmp
  # CRC-32 of a network's weights archive before libtorch reads it
  zlib1g-dev
  # PNGs encoded and read directly (core/sensors/src/png_codec.h), without OpenCV's imgcodecs;
  # libdeflate inflates Decant's own PNGs
  libpng-dev libdeflate-dev
  # Qt6 GUI, charts and the VTK 3D view
  qt6-base-dev qt6-charts-dev libqt6opengl6-dev qt6-svg-dev libxkbcommon-dev libgl-dev
  libvtk9-dev
  # ROS1 for Baxter (roscpp, rosbag, message generation) and a roscore for integration tests
  libroscpp-dev librosbag-dev libsensor-msgs-dev libstd-msgs-dev libmessage-filters-dev
  # rosbag's compressions, which import-bag decompresses to check a bag before rosbag reads it
  libroslz4-dev libbz2-dev
  ros-message-generation
  python3-gencpp ros-core
  # tests and benchmarks (python3: the suite's lists and scripts/random-containers.py)
  libgtest-dev libgmock-dev libbenchmark-dev xvfb xauth python3
  # the Debian package and its checks (manual pages, dpkg-shlibdeps, lintian, desktop files)
  help2man dpkg-dev fakeroot lintian desktop-file-utils appstream
  # fuzzing the loaders (the fuzz preset): clang with libFuzzer
  clang-16 libfuzzer-16-dev libclang-rt-16-dev
)

if [ "$(id -u)" -eq 0 ]; then
  sudo_cmd=()
elif command -v sudo >/dev/null 2>&1; then
  sudo_cmd=(sudo)
else
  echo "install-deps: run as root or install sudo" >&2
  exit 1
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q '^install ok installed$'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  exit 0
fi

echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -q
"${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
