#!/usr/bin/env bash
# Builds Decant's Debian package and installs it system-wide (with sudo unless you are root):
# the programs in /usr/bin, the resources in /usr/share/decant, the desktop entry in the menu.
# Remove it again with `apt-get remove decant`.
set -euo pipefail
cd "$(dirname "$0")/.."

packaging/install-deps.sh
cmake --preset release
cmake --build --preset release --target package
deb=$(ls -t build/decant_*.deb | head -1)
sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
# apt-get resolves the package's Depends from Debian, as `dpkg -i` then `apt-get -f install`.
"${sudo_cmd[@]}" apt-get install -y -q "./$deb"
echo "install-package: installed $deb; run 'decant' or 'decant-cli --help'"
