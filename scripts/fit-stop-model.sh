#!/usr/bin/env bash
# Fits a stop rule for one estimator configuration from training pours, then measures it on the
# paper's protocol with other seeds. What is learned is each container's mean signed error on the
# training pours (decant-cli train-stop); the test pours never feed it.
#
#   scripts/fit-stop-model.sh                       # 20 bins read between the steps, the
#                                                   # labels' edge scored apart (2.0 ml, README)
#   OPTIONS="--bins 20 --interpolate-steps" scripts/fit-stop-model.sh   # another configuration
#
# About 8 to 15 minutes per 30 pours on 2 cores; build first (scripts/run-main.sh or cmake --build).
set -euo pipefail
cd "$(dirname "$0")/.."

CLI=${CLI:-build/bin/decant-cli}
WORK=${WORK:-build/accuracy}
TRAIN_SEED=${TRAIN_SEED:-101}
TEST_SEED=${TEST_SEED:-7}
read -r -a OPTIONS <<< "${OPTIONS:---bins 20 --label-edge-px 1 --liquid-given-edge 0.8 --interpolate-steps}"

mkdir -p "$WORK"
# Training pours are reused only for the options they were made with.
if [ -f "$WORK/train/bench.json" ] && [ "$(cat "$WORK/options" 2>/dev/null)" != "${OPTIONS[*]}" ]; then
  echo "fit-stop-model.sh: $WORK/train was made with other options ($(cat "$WORK/options" 2>/dev/null || echo unknown)); use another WORK or remove it" >&2
  exit 2
fi
printf '%s' "${OPTIONS[*]}" > "$WORK/options"
if [ ! -f "$WORK/train/bench.json" ]; then
  "$CLI" bench pours --protocol paper --seed "$TRAIN_SEED" --out "$WORK/train" "${OPTIONS[@]}" \
    --json > "$WORK/train.json"
fi
"$CLI" train-stop "$WORK/train" --out "$WORK/stop.json"
"$CLI" bench pours --protocol paper --seed "$TEST_SEED" --out "$WORK/test" "${OPTIONS[@]}" \
  --stop-model "$WORK/stop.json" --json > "$WORK/test.json"
python3 -c "import json,sys; j=json.load(open(sys.argv[1])); print('test: mean |error| %.1f ml' % j['mean_abs_error_ml'])" "$WORK/test.json" 2>/dev/null || true
