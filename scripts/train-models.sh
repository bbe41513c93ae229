#!/usr/bin/env bash
# Makes the shipped models in resources/models/ from scratch: records a simulated training set
# (the paper's mix of containers and volumes), labels it with the thermal labeller, and trains the
# colour detectors on those labels (never on the simulator's truth). Resumable: a model whose
# checkpoint exists is continued (--resume), a recorded sequence is not recorded again.
#
#   scripts/train-models.sh                 # everything, with the figures in the README
#   ARCHS="lstm" ITERATIONS=200 scripts/train-models.sh   # a quicker, weaker model
#
# Build first (scripts/run-main.sh or cmake --build --preset release).
set -euo pipefail
cd "$(dirname "$0")/.."

# libgomp's idle threads sleep at once rather than spin, so that jobs run side by side here do not
# take each other's cores (README, "Seeing liquid in colour"); the same speed alone.
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-PASSIVE}
CLI=${CLI:-build/bin/decant-cli}
DATA=${DATA:-build/train/detector-data}
WORK=${WORK:-build/train/models}
SEQUENCES=${SEQUENCES:-72}
SECONDS_PER_POUR=${SECONDS_PER_POUR:-15}
SEED=${SEED:-202}
ARCHS=${ARCHS:-"lstm cnn mf"}
# Iterations per architecture (the LSTM-CNN, the shipped default, gets the most); ITERATIONS
# overrides them all.
ITERATIONS_lstm=${ITERATIONS:-2500}
ITERATIONS_cnn=${ITERATIONS:-600}
ITERATIONS_mf=${ITERATIONS:-400}
INPUT=${INPUT:-128}
# Share of the iterations on crops of liquid (the shipped LSTM-CNN: its first 750 of 2500).
PRETRAIN_lstm=${PRETRAIN:-0.3}
PRETRAIN_cnn=${PRETRAIN:-0.25}
PRETRAIN_mf=${PRETRAIN:-0.25}
BATCH=${BATCH:-4}
UNROLL=${UNROLL:-8}
# libtorch threads per architecture: the shipped CNN and multi-frame CNN were trained side by
# side, one thread each; a run's weights are reproducible for a given thread count.
THREADS_lstm=${THREADS:-1}
THREADS_cnn=${THREADS:-1}
THREADS_mf=${THREADS:-1}

# record_and_label DIR SEQUENCES SEED: a simulated dataset of that many pours, each labelled by
# the thermal labeller; what is already there is kept.
record_and_label() {
  local dir=$1 sequences=$2 seed=$3
  if [ ! -f "$dir/dataset.json" ]; then
    "$CLI" sim dataset --sequences "$sequences" --seed "$seed" --seconds "$SECONDS_PER_POUR" \
      --out "$dir" --overwrite
  fi
  for seq in "$dir"/seq_*; do
    if [ ! -f "$seq/labels/labels.json" ]; then
      "$CLI" label "$seq" --json > /dev/null
    fi
  done
}

record_and_label "$DATA" "$SEQUENCES" "$SEED"

for arch in $ARCHS; do
  out="$WORK/detector-$arch"
  resume=()
  if [ -f "$out/checkpoint.json" ] && [ ! -f "$out/model.json" ]; then resume=(--resume); fi
  iterations_var="ITERATIONS_$arch"
  threads_var="THREADS_$arch"
  pretrain_var="PRETRAIN_$arch"
  if [ ! -f "$out/model.json" ]; then
    "$CLI" train detector "$DATA" --arch "$arch" --out "$out" --iterations "${!iterations_var}" \
      --input-size "$INPUT" --batch "$BATCH" --unroll "$UNROLL" --window 4 --seed "$SEED" \
      --threads "${!threads_var}" --pretrain-fraction "${!pretrain_var}" --learning-rate 1e-3 --liquid-weight 2 "${resume[@]}" --json \
      > "$WORK/detector-$arch.json"
  fi
  mkdir -p "resources/models/detector-$arch"
  cp "$out/model.json" "$out/weights.pt" "resources/models/detector-$arch/"
done

# detector-lstm-ft: the LSTM-CNN fine-tuned from detector-lstm's weights on 24 new pours, with
# liquid pixels weighted as the rest (the weight of 2 had taught it to mark liquid where a pour
# usually has some, before any had arrived), no pre-training, Adam at 3e-4, two threads.
FT_DATA=${FT_DATA:-build/train/finetune-data}
FT_SEQUENCES=${FT_SEQUENCES:-24}
FT_SEED=${FT_SEED:-505}
FT_ITERATIONS=${FT_ITERATIONS:-1000}
# finetune_detector DATA OUT ITERATIONS RATE FROM SEED VAL THREADS [LIQUID_WEIGHT]: the LSTM-CNN
# continued from FROM's weights, liquid pixels weighted LIQUID_WEIGHT (default 1: as the rest), no
# pre-training; resumed where it stopped, and not run again once OUT has its model.
finetune_detector() {
  local data=$1 out=$2 iterations=$3 rate=$4 from=$5 seed=$6 val=$7 threads=$8 weight=${9:-1}
  local resume=()
  if [ -f "$out/model.json" ]; then return 0; fi
  if [ -f "$out/checkpoint.json" ]; then resume=(--resume); fi
  "$CLI" train detector "$data" --arch lstm --out "$out" --iterations "$iterations" \
    --input-size "$INPUT" --batch "$BATCH" --unroll "$UNROLL" --window 4 --seed "$seed" \
    --threads "$threads" --pretrain-fraction 0 --learning-rate "$rate" --liquid-weight "$weight" \
    --init-from "$from" --val-fraction "$val" "${resume[@]}" --json > "$out.json"
}
if [[ " $ARCHS " == *" lstm "* ]]; then
  record_and_label "$FT_DATA" "$FT_SEQUENCES" "$FT_SEED"
  out="$WORK/detector-lstm-ft"
  finetune_detector "$FT_DATA" "$out" "$FT_ITERATIONS" 3e-4 "$WORK/detector-lstm" "$FT_SEED" 0.25 2
  mkdir -p resources/models/detector-lstm-ft
  cp "$out/model.json" "$out/weights.pt" resources/models/detector-lstm-ft/
fi

# The model-free volume networks (issue 16), on the LSTM-CNN detector's detections and each
# sequence's ground truth (made where missing). The single-frame CNN first: the multi-frame and
# LSTM networks start from its tower. VOLUMES lists the variants; 96 px crops, not the paper's
# 160 (see the README for what each cost).
VOLUMES=${VOLUMES:-"cnn-det mf-det cnn-rgb"}
VOLUME_INPUT=${VOLUME_INPUT:-96}
VOLUME_SEED=${VOLUME_SEED:-2}
VOLUME_ITERATIONS_cnn=${VOLUME_ITERATIONS:-800}  # cnn-rgb: 600 (VOLUME_ITERATIONS=600 VOLUMES=cnn-rgb)
VOLUME_ITERATIONS_mf=${VOLUME_ITERATIONS:-900}
VOLUME_ITERATIONS_lstm=${VOLUME_ITERATIONS:-600}
for variant in $VOLUMES; do
  arch=${variant%%-*}
  inputs=${variant#*-}
  out="$WORK/$variant"
  iterations_var="VOLUME_ITERATIONS_$arch"
  extra=()
  case "$arch" in
    mf) extra=(--window 8 --window-stride 4 --batch 8) ;;
    lstm) extra=(--unroll 8 --batch 5) ;;
  esac
  if [ "$arch" != cnn ] && [ -f "$WORK/cnn-$inputs/model.json" ]; then
    extra+=(--tower-from "$WORK/cnn-$inputs")
  fi
  resume=()
  if [ -f "$out/checkpoint.json" ] && [ ! -f "$out/model.json" ]; then resume=(--resume); fi
  if [ ! -f "$out/model.json" ]; then
    "$CLI" train volume "$DATA" --arch "$arch" --inputs "$inputs" --detector detector-lstm \
      --out "$out" --iterations "${!iterations_var}" --input-size "$VOLUME_INPUT" \
      --learning-rate 1e-3 --label-sigma 1.5 --threads 1 --seed "$VOLUME_SEED" "${extra[@]}" \
      "${resume[@]}" \
      --json > "$WORK/$variant.json"
  fi
  mkdir -p "resources/models/$variant"
  cp "$out/model.json" "$out/weights.pt" "resources/models/$variant/"
done

# The volume networks on detector-lstm-ft's detections, shipped as mf-det and mf-rgb (they
# replace the mf-det above): 96 new pours, none of which either detector trained on, each
# labelled (for its ground truth) and detected, one detect per core. mf-det continues the one
# above (--init-from), mf-rgb starts from cnn-rgb's tower; the two train side by side, one thread
# each. FT_VOLUMES="" skips this.
FT_VOLUME_DATA=${FT_VOLUME_DATA:-build/train/volume-data}
FT_VOLUME_SEQUENCES=${FT_VOLUME_SEQUENCES:-96}
FT_VOLUME_SEED=${FT_VOLUME_SEED:-606}
FT_VOLUMES=${FT_VOLUMES:-"mf-det mf-rgb"}
if [ -n "$FT_VOLUMES" ]; then
  record_and_label "$FT_VOLUME_DATA" "$FT_VOLUME_SEQUENCES" "$FT_VOLUME_SEED"
  for seq in "$FT_VOLUME_DATA"/seq_*; do
    if [ ! -f "$seq/detections/detector-lstm-ft/detections.json" ]; then echo "$seq"; fi
  done | xargs -r -P 2 -I{} "$CLI" detect {} --model detector-lstm-ft --threads 1 --quiet --json \
    > /dev/null
  train_ft() {
    local variant=$1 out="$WORK/ft/$1" start iterations pretrain seed
    case "$variant" in
      mf-det) start=(--init-from "$WORK/mf-det") iterations=1000 pretrain=0 seed=3 ;;
      mf-rgb) start=(--tower-from "$WORK/cnn-rgb") iterations=800 pretrain=0.25 seed=4 ;;
      *) echo "FT_VOLUMES: $variant is not mf-det or mf-rgb" >&2; return 1 ;;
    esac
    local resume=()
    if [ -f "$out/checkpoint.json" ] && [ ! -f "$out/model.json" ]; then resume=(--resume); fi
    if [ ! -f "$out/model.json" ]; then
      mkdir -p "$WORK/ft"
      "$CLI" train volume "$FT_VOLUME_DATA" --arch mf --inputs "${variant#mf-}" \
        --detector detector-lstm-ft --out "$out" --iterations "$iterations" \
        --input-size "$VOLUME_INPUT" --window 8 --window-stride 4 --batch 8 \
        --learning-rate 1e-3 --label-sigma 1.5 --pretrain-fraction "$pretrain" --threads 1 \
        --seed "$seed" "${start[@]}" "${resume[@]}" --json > "$WORK/ft/$variant.json" \
        2> "$WORK/ft/$variant.log"
    fi
  }
  pids=()
  echo "training $FT_VOLUMES side by side: progress in $WORK/ft/<variant>.log" >&2
  for variant in $FT_VOLUMES; do
    train_ft "$variant" &
    pids+=($!)
  done
  for pid in "${pids[@]}"; do wait "$pid"; done
  for variant in $FT_VOLUMES; do
    mkdir -p "resources/models/$variant"
    cp "$WORK/ft/$variant/model.json" "$WORK/ft/$variant/weights.pt" "resources/models/$variant/"
  done
fi
# detector-lstm-ft2: detector-lstm-ft fine-tuned again with pours into four more container shapes
# (tests/data/shapes, given to the simulator as STL meshes, so rendered in its colour for a mesh)
# beside built-in pours of the volume networks' data (the first N of FT_VOLUME_DATA), in steps,
# each from the last: 32 mesh and 24 built-in pours, 1000 iterations at 3e-4; 32 and 48, 800 at
# 1e-4; FT2_STEPS=3 adds 64 and 64, 1000 at 1e-4 on one thread. Neither sees the YCB meshes or
# the six test pours (seed 303) of the README. FT2_STEPS=0 skips this.
FT2_STEPS=${FT2_STEPS:-2}
MESH_DATA=${MESH_DATA:-build/train/mesh-data}
MESH_SEED=${MESH_SEED:-700}
ROUGH_SEED=${ROUGH_SEED:-900}
RANDOM_SEED=${RANDOM_SEED:-1100}
if [ "$FT2_STEPS" -gt 0 ] && [[ " $ARCHS " == *" lstm "* ]]; then
  record_and_label "$FT_VOLUME_DATA" "$FT_VOLUME_SEQUENCES" "$FT_VOLUME_SEED"
  mkdir -p "$MESH_DATA/meshes" "$MESH_DATA/pours" "$MESH_DATA/rough-meshes" "$MESH_DATA/rough-pours"
  for shape in tests/data/shapes/*/; do
    "$CLI" geometry export --container "./$shape" --out "$MESH_DATA/meshes/$(basename "$shape").stl" \
      > /dev/null
  done
  # record_shape_pour smooth|rough I: pour I into shape I mod 4, 300/350/400 ml in the source, a
  # target of 100..250 ml, seed MESH_SEED + I (smooth) or ROUGH_SEED + I (rough). A rough pour's
  # shape is a roughened copy, sigma 0.2/0.3/0.4 mm, its noise seeded I + 1, or I + 1001 where
  # that noise leaves no closed cavity (pour 9's does).
  # record_shape_pour random|random2|random3 I: pour I into random shape I of that set (below),
  # seed RANDOM_SEED + I (random2: + 100, random3: + 200), the odd ones roughened by 0.2 or 0.3 mm.
  record_shape_pour() {
    set -e
    local kind=$1 i=$2 shapes=(cylinder handled_mug tumbler wide_bowl) inits=(300 350 400)
    local targets=(100 150 200 250) sigmas=(0.2 0.3 0.4)
    local shape=${shapes[$((i % 4))]} seq mesh seed
    case "$kind" in
      rough)
        seq=$MESH_DATA/rough-pours/seq_$(printf %04d "$i")_rough_$shape
        mesh=$MESH_DATA/rough-meshes/$(printf %04d "$i")_$shape.obj
        seed=$((ROUGH_SEED + i)) ;;
      random | random2 | random3)
        shape=shape_$(printf %04d "$i")
        seq=$MESH_DATA/$kind-pours/seq_${shape}
        mesh=$MESH_DATA/$kind-meshes/$shape.obj
        seed=$((RANDOM_SEED + i))
        case "$kind" in
          random2) seed=$((seed + 100)) ;;
          random3) seed=$((seed + 200)) ;;
        esac ;;
      *)
        seq=$MESH_DATA/pours/seq_$(printf %04d "$i")_$shape
        mesh=$MESH_DATA/meshes/$shape.stl
        seed=$((MESH_SEED + i)) ;;
    esac
    if [ -f "$seq/labels/labels.json" ]; then return 0; fi
    case "$kind" in
      rough)
        local export_rough=("$CLI" geometry export --container "./tests/data/shapes/$shape"
          --roughen-mm "${sigmas[$(((i / 4) % 3))]}" --out "$mesh")
        "${export_rough[@]}" --roughen-seed "$((i + 1))" > /dev/null 2>&1 ||
          "${export_rough[@]}" --roughen-seed "$((i + 1001))" > /dev/null ;;
      random | random2 | random3)
        local export_random=("$CLI" geometry export --container "$MESH_DATA/$kind-shapes/$shape"
          --out "$mesh")
        if [ $((i % 2)) -eq 1 ]; then
          export_random+=(--roughen-mm "${sigmas[$(((i / 2) % 2))]}" --roughen-seed "$((i + 1))")
        fi
        "${export_random[@]}" > /dev/null ;;
    esac
    "$CLI" sim record --container-mesh "$mesh" \
      --initial-ml "${inits[$(((i / 4) % 3))]}" --target-ml "${targets[$(((i * 7 + i / 4) % 4))]}" \
      --seconds "$SECONDS_PER_POUR" --seed "$seed" --out "$seq" --overwrite --json > /dev/null
    "$CLI" label "$seq" --json > /dev/null
  }
  export -f record_shape_pour
  export CLI MESH_DATA MESH_SEED ROUGH_SEED RANDOM_SEED SECONDS_PER_POUR
  # record_pours KIND N: record_shape_pour KIND 0 .. N-1, two at a time.
  record_pours() {
    seq 0 $(($2 - 1)) | xargs -P 2 -I{} bash -c "record_shape_pour $1 {}"
  }
  # random_shape_sets: the three sets of random shapes the steps below pour into (seed 1; seed 3,
  # with dished floors as well; seed 4, with wells). The same seed writes the same files.
  random_shape_sets() {
    mkdir -p "$MESH_DATA"/random{,2,3}-{meshes,pours}
    python3 scripts/random-containers.py --count 32 --seed 1 --out "$MESH_DATA/random-shapes" \
      > /dev/null
    python3 scripts/random-containers.py --count 32 --seed 3 --floors dished,dished,fillet,round \
      --out "$MESH_DATA/random2-shapes" > /dev/null
    python3 scripts/random-containers.py --count 32 --seed 4 --floors well,well,dished,flat \
      --out "$MESH_DATA/random3-shapes" > /dev/null
  }
  # step_or_shipped MODEL STEP: the directory of that step of detector-lstm-MODEL, or the shipped
  # detector-lstm-MODEL where the step was skipped.
  step_or_shipped() {
    local step="$WORK/detector-lstm-$1-$2"
    if [ -f "$step/model.json" ]; then echo "$step"; else echo "resources/models/detector-lstm-$1"; fi
  }
  mesh_pours=$((FT2_STEPS >= 3 ? 64 : 32))
  record_pours smooth "$mesh_pours"
  # link_pours DATA PREFIX N DIR: links in DATA to the first N sequences of DIR, as PREFIX_<name>.
  link_pours() {
    local data=$1 prefix=$2 n=$3 seqs=("$4"/seq_*/)
    for seq in "${seqs[@]:0:$n}"; do
      ln -sfn "$(realpath "$seq")" "$data/${prefix}_$(basename "$seq")"
    done
  }
  # shape_step MODEL STEP RANDOM3 RANDOM2 RANDOM ROUGH MESHES BUILTIN ITERATIONS RATE FROM SEED
  # VAL THREADS: a step's dataset (links to that many pours of the third, second and first
  # random-shape sets, rough, mesh and built-in pours), and the step trained on it.
  shape_step() {
    local model=$1 step=$2 random3=$3 random2=$4 random=$5 rough=$6 meshes=$7 builtin=$8
    local data="$WORK/$model-data-$step"
    mkdir -p "$data"
    link_pours "$data" u "$random3" "$MESH_DATA/random3-pours"
    link_pours "$data" t "$random2" "$MESH_DATA/random2-pours"
    link_pours "$data" s "$random" "$MESH_DATA/random-pours"
    link_pours "$data" r "$rough" "$MESH_DATA/rough-pours"
    link_pours "$data" m "$meshes" "$MESH_DATA/pours"
    link_pours "$data" b "$builtin" "$FT_VOLUME_DATA"
    finetune_detector "$data" "$WORK/detector-lstm-$model-$step" "${@:9}"
  }
  # ship_step MODEL STEP: the step's weights shipped as detector-lstm-MODEL (its model.json says
  # where it was made).
  ship_step() {
    local name="detector-lstm-$1" from="$WORK/detector-lstm-$1-$2"
    mkdir -p "resources/models/$name"
    cp "$from/weights.pt" "resources/models/$name/"
    sed "s/\"name\": *\"$name-[0-9]\"/\"name\":\"$name\"/" "$from/model.json" \
      > "resources/models/$name/model.json"
  }
  shape_step ft2 1 0 0 0 0 32 24 1000 3e-4 "$WORK/detector-lstm-ft" 909 0.25 2
  if [ "$FT2_STEPS" -ge 2 ]; then shape_step ft2 2 0 0 0 0 32 48 800 1e-4 "$WORK/detector-lstm-ft2-1" 910 0.15 2; fi
  if [ "$FT2_STEPS" -ge 3 ]; then shape_step ft2 3 0 0 0 0 64 64 1000 1e-4 "$WORK/detector-lstm-ft2-2" 911 0.15 1; fi
  last_ft2=$((FT2_STEPS > 3 ? 3 : FT2_STEPS))
  ship_step ft2 "$last_ft2"

  # detector-lstm-ft3: detector-lstm-ft2 once more, with 32 pours into roughened copies of the
  # same four shapes beside step 2's pours. A scan shades in speckles (the YCB mug's empty inside
  # was taken for liquid); `geometry export --roughen-mm` gives the shapes such a surface. Step 1:
  # the rough pours beside step 2's mesh and 48 built-in pours; step 2 (shipped): the same with 96
  # built-in pours, which wins back the built-in containers. FT3=0 skips this.
  if [ "${FT3:-1}" -gt 0 ]; then
    record_pours rough 32
    shape_step ft3 1 0 0 0 32 32 48 800 1e-4 "$WORK/detector-lstm-ft2-$last_ft2" 912 0.15 2
    shape_step ft3 2 0 0 0 32 32 96 600 1e-4 "$WORK/detector-lstm-ft3-1" 913 0.15 2
    ship_step ft3 2
  fi

  # detector-lstm-ft4: detector-lstm-ft3 once more, with pours into random shapes
  # (scripts/random-containers.py; the odd ones roughened by 0.2 or 0.3 mm). Every shape above is
  # deep, so its empty floor is hardly seen; a shallower or wider one shows a bright floor, and
  # detector-lstm-ft3 took that for liquid. Step 1: 32 pours into random shapes (seed 1) beside
  # the first 16 rough and 16 mesh pours and 64 built-in pours; step 2 (shipped): 32 more into
  # shapes with dished floors as well (seed 3), as the YCB mug has. FT4=0 skips this.
  if [ "${FT4:-1}" -gt 0 ]; then
    random_shape_sets
    record_pours random 32
    record_pours random2 32
    record_pours rough 16
    # From the step shipped as detector-lstm-ft3, or the shipped weights where FT3=0.
    shape_step ft4 1 0 0 32 16 16 64 600 1e-4 "$(step_or_shipped ft3 2)" 914 0.15 2
    shape_step ft4 2 0 32 32 16 16 64 600 1e-4 "$WORK/detector-lstm-ft4-1" 915 0.15 2
    ship_step ft4 2
  fi

  # detector-lstm-ft5: detector-lstm-ft4 once more, with 32 pours into random shapes (seed 4),
  # 11 of which have a well: a narrower well below a near-flat ledge, whose floor seen past the
  # ledge detector-lstm-ft4 still took for liquid (as in the YCB mug's scan), beside the first 16
  # of each of the two random sets above, of the rough and of the mesh pours, and 64 built-in
  # pours. Step 1 as before; step 2 (shipped) the same pours again, 600 iterations with liquid
  # pixels weighted 0.7, which costs a pixel taken for liquid more than one missed. FT5=0 skips
  # this. Where FT4=0 skipped the random sets, their first 16 pours are made here.
  if [ "${FT5:-1}" -gt 0 ]; then
    random_shape_sets
    record_pours random 16
    record_pours random2 16
    record_pours rough 16
    record_pours random3 32
    shape_step ft5 1 32 16 16 16 16 64 600 1e-4 "$(step_or_shipped ft4 2)" 916 0.15 2
    shape_step ft5 2 32 16 16 16 16 64 600 1e-4 "$WORK/detector-lstm-ft5-1" 917 0.15 2 0.7
    ship_step ft5 2
  fi

  # mf-det-ft4: the shipped mf-det continued on detector-lstm-ft4's detections (made here) of the
  # first 64 built-in pours of FT_VOLUME_DATA, 600 iterations on two threads. MF_FT4=0 skips this.
  if [ "${MF_FT4:-1}" -gt 0 ]; then
    data="$WORK/mf-det-ft4-data"
    mkdir -p "$data"
    link_pours "$data" b 64 "$FT_VOLUME_DATA"
    out="$WORK/mf-det-ft4"
    resume=()
    if [ -f "$out/checkpoint.json" ] && [ ! -f "$out/model.json" ]; then resume=(--resume); fi
    if [ ! -f "$out/model.json" ]; then
      "$CLI" train volume "$data" --arch mf --inputs det --detector detector-lstm-ft4 --out "$out" \
        --iterations 600 --input-size "$VOLUME_INPUT" --window 8 --window-stride 4 --batch 8 \
        --learning-rate 1e-3 --label-sigma 1.5 --pretrain-fraction 0 --threads 2 --seed 5 \
        --init-from resources/models/mf-det "${resume[@]}" --json > "$out.json"
    fi
    mkdir -p resources/models/mf-det-ft4
    cp "$out/weights.pt" "$out/model.json" resources/models/mf-det-ft4/
  fi

  # The five variants shipped last, on detector-lstm-ft4's detections of the same 64 pours, two
  # chains side by side on one thread each: cnn-depth (400 iterations), then mf-depth (300) and
  # lstm-depth on its tower; lstm-det and lstm-rgb on the towers of the shipped cnn-det and
  # cnn-rgb. The LSTM-CNNs read 56 px crops (1000 iterations): at 96 px the LSTM alone holds 5 M
  # weights, 21 MB, over a model's 20 MB. The README says what each cost. NINE=0 skips this.
  if [ "${NINE:-1}" -gt 0 ]; then
    data="$WORK/mf-det-ft4-data"  # the same 64 pours as mf-det-ft4's
    mkdir -p "$data"
    link_pours "$data" b 64 "$FT_VOLUME_DATA"
    # train_nine VARIANT ITERATIONS EXTRA...: one variant, resumed where its checkpoint is.
    train_nine() {
      local variant=$1 iterations=$2 size=$3 out="$WORK/nine/$1" resume=()
      shift 3
      if [ -f "$out/model.json" ]; then return 0; fi
      if [ -f "$out/checkpoint.json" ]; then resume=(--resume); fi
      mkdir -p "$WORK/nine"
      "$CLI" train volume "$data" --arch "${variant%%-*}" --inputs "${variant#*-}" \
        --detector detector-lstm-ft4 --out "$out" --iterations "$iterations" \
        --input-size "$size" --learning-rate 1e-3 --label-sigma 1.5 --threads 1 --seed 2 \
        "$@" "${resume[@]}" --json > "$out.json" 2> "$out.log"
    }
    (
      train_nine cnn-depth 400 "$VOLUME_INPUT"
      train_nine mf-depth 300 "$VOLUME_INPUT" --window 8 --window-stride 4 --batch 8 \
        --pretrain-fraction 0.25 --tower-from "$WORK/nine/cnn-depth"
      train_nine lstm-depth 1000 56 --unroll 8 --batch 5 --tower-from "$WORK/nine/cnn-depth"
    ) &
    depth_chain=$!
    train_nine lstm-det 1000 56 --unroll 8 --batch 5 --tower-from resources/models/cnn-det
    train_nine lstm-rgb 1000 56 --unroll 8 --batch 5 --tower-from resources/models/cnn-rgb
    wait "$depth_chain"
    for variant in cnn-depth mf-depth lstm-depth lstm-det lstm-rgb; do
      mkdir -p "resources/models/$variant"
      cp "$WORK/nine/$variant/weights.pt" "$WORK/nine/$variant/model.json" \
        "resources/models/$variant/"
    done
  fi
fi

# The simulated cup's outflow prior (resources/sim/outflow.json: how fast the target fills at each
# wrist angle, the model-free filter's prior in the simulator), fitted to the thermal ground truth
# of 24 new pours' 18 training sequences (2.2 min to record, about 2 min for the ground truth, a
# second to fit). OUTFLOW=0 skips it.
if [ "${OUTFLOW:-1}" != 0 ]; then
  OUTFLOW_DATA=${OUTFLOW_DATA:-build/train/outflow-data}
  if [ ! -f "$OUTFLOW_DATA/dataset.json" ]; then
    "$CLI" sim dataset --sequences 24 --seed 909 --seconds 15 --out "$OUTFLOW_DATA" --overwrite
  fi
  for seq in "$OUTFLOW_DATA"/seq_*; do
    if [ ! -f "$seq/groundtruth.csv" ]; then "$CLI" groundtruth "$seq" --json > /dev/null; fi
  done
  "$CLI" train-outflow "$OUTFLOW_DATA" --out resources/sim/outflow.json
fi
"$CLI" models
