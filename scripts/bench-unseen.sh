#!/usr/bin/env bash
# The paper's protocol on containers Decant has never seen, each given only as a solid mesh: the
# scanned YCB mug (tests/data/ycb) and the four shapes of tests/data/shapes (a straight cylinder,
# a tumbler, a wide bowl, a mug with a handle), exported to STL first. 10 pours each (PER), seed 7.
#
#   scripts/bench-unseen.sh                          # the paper's configuration
#   OPTIONS="--label-edge-px 1 --liquid-given-edge 0.8 --stop-model stop.json" \
#     WORK=build/unseen-stop scripts/bench-unseen.sh # another one (a stop model from
#                                                    # scripts/fit-stop-model.sh, say)
#
# About 13 s a pour on 2 cores (50 pours: 11 minutes); build first.
set -euo pipefail
cd "$(dirname "$0")/.."

CLI=${CLI:-build/bin/decant-cli}
WORK=${WORK:-build/unseen}
SEED=${SEED:-7}
PER=${PER:-10}
read -r -a OPTIONS <<< "${OPTIONS:-}"

mkdir -p "$WORK/meshes"
meshes=(tests/data/ycb/mug.obj)
for shape in tests/data/shapes/*/; do
  name=$(basename "$shape")
  "$CLI" geometry export --container "./$shape" --out "$WORK/meshes/$name.stl" > /dev/null
  meshes+=("$WORK/meshes/$name.stl")
done
"$CLI" bench pours --protocol paper --seed "$SEED" --pours-per-container "$PER" \
  --container-mesh "${meshes[@]}" --out "$WORK/pours" ${OPTIONS[@]+"${OPTIONS[@]}"} --json \
  > "$WORK/bench.json"
python3 - "$WORK/bench.json" <<'PY' || true
import json, sys
j = json.load(open(sys.argv[1]))
print("mean |error| %.1f ml over %d pours" % (j["mean_abs_error_ml"], len(j["pours"])))
for name, c in sorted(j.get("per_container", {}).items()):
    print("  %-12s %.1f ml" % (name, c["mean_abs_error_ml"]))
PY
