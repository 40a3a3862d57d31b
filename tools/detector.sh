#!/usr/bin/env bash
# The default compact detector, cached: prints its folder. Trains it when missing (the training data from
# the simulated rig, then python3 -m dlppf.detect train on 2 threads), so that the pipeline's tests and
# tools/reproduce.sh use one model. DLPPF_DETECTOR_MODEL points at another model folder instead.
# The budget is in iterations (deterministic: the same weights on every machine of a CPU family; 2400 take
# about 12 min on 2 cores), not minutes, so that a fresh clone regenerates the committed tables.
#   bash tools/detector.sh [--object-set paper|lmo | --models DIR] [--iterations N] [--images N] [--piles N] [--cache DIR]
# (--cache: a folder of its own for a model trained with other settings, e.g. tools/test.sh's smaller one;
# --object-set lmo: the eight LineMOD scans of eval/configs/paper_lmo.json, cached in out/detector_lmo;
# --models DIR: your own objects (dlppf objects import), cached in DIR/detector;
# --piles N: of the paper set's training images, N more are Bullet piles of the grasp experiment (default
# 200 with the 1200 images: the banana and ducks as Table 6 sees them; ~8 min on 2 cores).)
# The paper set's model has the nine objects and the banana (class 10): a cached model without it is
# retrained.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
ITERATIONS=2400
IMAGES=1200
PILES=""
CACHE=""
OBJECT_SET=paper
while (($#)); do
  case "$1" in
    --iterations) ITERATIONS="$2"; shift 2 ;;
    --images) IMAGES="$2"; shift 2 ;;
    --piles) PILES="$2"; shift 2 ;;
    --cache) CACHE="$2"; shift 2 ;;
    --object-set) OBJECT_SET="$2"; shift 2 ;;
    --models)
      [[ -d "${2:-}" ]] || { echo "detector.sh: --models needs a models folder, got '${2:-}'" >&2; exit 2; }
      MODELS="$(cd "$2" && pwd)"; OBJECT_SET="$MODELS"; shift 2 ;;
    *) echo "detector.sh: unknown option $1 (expected --object-set, --models, --iterations, --images, --piles, --cache)" >&2; exit 2 ;;
  esac
done
case "$OBJECT_SET" in
  paper) CACHE=${CACHE:-"$ROOT/out/detector"} ;;
  lmo) CACHE=${CACHE:-"$ROOT/out/detector_lmo"} ;;
  /*) CACHE=${CACHE:-"$OBJECT_SET/detector"} ;;
  *) echo "detector.sh: --object-set must be paper or lmo (or give --models DIR), got '$OBJECT_SET'" >&2; exit 2 ;;
esac
if [[ $OBJECT_SET == paper && -n "${DLPPF_DETECTOR_MODEL:-}" ]]; then
  [[ -f "$DLPPF_DETECTOR_MODEL/compact.onnx" ]] || { echo "detector.sh: $DLPPF_DETECTOR_MODEL has no compact.onnx" >&2; exit 2; }
  echo "$DLPPF_DETECTOR_MODEL"
  exit 0
fi
MODEL="$CACHE/compact"
DATA="$CACHE/data"
# A paper-set cache from before the banana was a class: its model and data are made again.
if [[ $OBJECT_SET == paper && -f "$MODEL/compact.json" ]] &&
  ! /usr/bin/python3 -c 'import json, sys; sys.exit(10 not in json.load(open(sys.argv[1]))["classes"])' "$MODEL/compact.json"; then
  echo "detector.sh: the cached model in $MODEL has no banana class; retraining" >&2
  rm -rf "$MODEL" "$DATA"
fi
if [[ -f "$MODEL/compact.onnx" && -f "$MODEL/best.pt" ]]; then
  echo "$MODEL"
  exit 0
fi
if [[ ! -f "$DATA/models/models_info.json" ]]; then
  echo "detector.sh: simulating the training data ($DATA)" >&2
  PILE_ARGS=()
  if [[ $OBJECT_SET == paper ]]; then PILE_ARGS=(--piles "${PILES:-$((IMAGES / 6))}"); fi
  "$ROOT/build/bin/dlppf" simulate detector-train --object-set "$OBJECT_SET" --out "$DATA" --images "$IMAGES" \
    "${PILE_ARGS[@]}" --seed 1 --quiet >&2
fi
echo "detector.sh: training the compact detector for $ITERATIONS iterations ($MODEL)" >&2
rm -rf "$MODEL.partial"
PYTHONPATH="$ROOT/tools/python" /usr/bin/python3 -m dlppf.detect train --arch compact --data "$DATA" \
  --out "$MODEL.partial" --iterations "$ITERATIONS" --threads 2 --patience 100 --quiet >"$CACHE/training.json"
rm -rf "$MODEL"
mv "$MODEL.partial" "$MODEL"
echo "$MODEL"
