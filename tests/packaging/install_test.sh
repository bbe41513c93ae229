#!/usr/bin/env bash
# The .deb a user installs: built by CPack from this build, checked by lintian, unpacked into a
# private root (what `dpkg -i` would put under /), and its programs run from an empty working
# directory, so that they find their resources under the install prefix, never in this source
# tree. Usage: install_test.sh BUILD_DIR
set -euo pipefail
build=$(realpath "$1")
here=$(dirname "$(realpath "$0")")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "install_test: $*" >&2; exit 1; }

for tool in cpack dpkg-deb lintian desktop-file-validate appstreamcli; do
  command -v "$tool" >/dev/null || fail "'$tool' is missing: run packaging/install-deps.sh"
done

# 1. The package, as `cmake --build --preset release --target package` makes it.
cpack --config "$build/CPackConfig.cmake" -B "$work/pkg" >"$work/cpack.log" 2>&1 ||
  { cat "$work/cpack.log" >&2; fail "cpack failed"; }
deb=$(ls "$work"/pkg/decant_*.deb) || fail "cpack wrote no .deb"
depends=$(dpkg-deb -f "$deb" Depends)
# dpkg-shlibdeps found the libraries' packages; the platform plugins are listed by hand.
for needed in libtorch libqt6widgets6 libopencv-core libassimp libembree qt6-qpa-plugins; do
  [[ "$depends" == *"$needed"* ]] || fail "Depends lacks $needed: $depends"
done

# 2. Debian's own checks: no lintian error or warning, valid desktop entry and metainfo.
lintian --fail-on error,warning "$deb" >&2 ||
  fail "lintian found errors or warnings in $(basename "$deb")"
root="$work/root"
dpkg-deb -x "$deb" "$root"
desktop-file-validate "$root/usr/share/applications/io.github.decant.Decant.desktop" ||
  fail "desktop-file-validate failed"
appstreamcli validate --no-net "$root/usr/share/metainfo/io.github.decant.Decant.metainfo.xml" ||
  fail "appstreamcli validate failed"
for f in usr/bin/decant usr/bin/decant-cli usr/bin/decant-sim-node \
         usr/share/icons/hicolor/scalable/apps/io.github.decant.Decant.svg \
         usr/share/doc/decant/copyright usr/share/doc/decant/changelog.gz \
         usr/share/man/man1/decant-cli.1.gz usr/share/decant/resources/models/mf-det/model.json \
         usr/share/decant/resources/sim/default.json; do
  [ -e "$root/$f" ] || fail "the package lacks /$f"
done

# 3. The installed programs, from an empty directory, with nothing pointing at this tree.
mkdir "$work/cwd" && cd "$work/cwd"
unset DECANT_RESOURCES
export XDG_RUNTIME_DIR="$work/xdg" && mkdir -m 700 "$XDG_RUNTIME_DIR"
"$root/usr/bin/decant-cli" containers --json >containers.json
/usr/bin/python3 - "$root" <<'PY'
import json, os, sys
j = json.load(open("containers.json"))
want = os.path.join(sys.argv[1], "usr/share/decant/resources")
assert os.path.realpath(j["resources"]) == os.path.realpath(want), (j["resources"], want)
assert len(j["containers"]) == 4, j["containers"]
PY
"$root/usr/bin/decant-cli" sim record --container tan_mug --initial-ml 300 --target-ml 100 --seconds 1 --seed 1 --out rec >record.log
[ -s rec/meta.json ] && [ -s rec/frames.csv ] || fail "sim record wrote no sequence"
frames=$(($(wc -l <rec/frames.csv) - 1))
[ "$frames" -ge 20 ] || fail "sim record --seconds 1 wrote $frames frames"
"$root/usr/bin/decant-cli" dataset check rec >/dev/null || fail "the recording does not validate"
# A network, through the libtorch plugin the package puts beside its programs.
[ -n "$(find "$root/usr/lib" -path '*/decant/libdecant_learning_torch.so')" ] ||
  fail "the package lacks the networks' plugin (libdecant_learning_torch.so)"
# The estimate locates the container too, through the locator's plugin (PCL) beside the programs.
[ -n "$(find "$root/usr/lib" -path '*/decant/libdecant_locator_pcl.so')" ] ||
  fail "the package lacks the container locator's plugin (libdecant_locator_pcl.so)"
"$root/usr/bin/decant-cli" estimate rec --method model-free --json >estimate.json ||
  fail "a model-free estimate failed: the installed programs did not find the networks' or the locator's plugin"
/usr/bin/python3 -c 'import json; j = json.load(open("estimate.json")); assert j["frames"] >= 20 and j["model"] == "mf-det-ft4", j'
# A JPEG, through the image codecs' plugin (OpenCV's imgcodecs) beside the programs.
[ -n "$(find "$root/usr/lib" -path '*/decant/libdecant_imgcodecs.so')" ] ||
  fail "the package lacks the image codecs' plugin (libdecant_imgcodecs.so)"
mkdir views && cp "$here/../data/thermal_checkerboard/Img05.jpg" views/
"$root/usr/bin/decant-cli" calibrate detect --images views --board 6x5 --json >detect.json ||
  fail "a JPEG view failed: the installed programs did not find the image codecs' plugin"
/usr/bin/python3 -c 'import json; j = json.load(open("detect.json")); assert j["found"] == 1, j'
QT_QPA_PLATFORM=offscreen "$root/usr/bin/decant" --screenshot shot.png
/usr/bin/python3 - <<'PY'
import struct
png = open("shot.png", "rb").read()
assert png[:8] == b"\x89PNG\r\n\x1a\n", "shot.png is not a PNG"
width, height = struct.unpack(">II", png[16:24])
assert width > 400 and height > 300, (width, height)
assert len(png) > 20000, f"the screenshot is {len(png)} bytes: blank?"
PY
"$root/usr/bin/decant-sim-node" --version | grep -q "decant-sim-node 0.1" || fail "sim node version"
echo "install_test: $(basename "$deb") ($(du -h "$deb" | cut -f1)) installs and runs"
