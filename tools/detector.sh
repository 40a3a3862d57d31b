#!/usr/bin/env bash
# The default compact detector, cached: prints its folder. Trains it when missing (the training data from
# the simulated rig, then python3 -m dlppf.detect train on 2 threads), so that the pipeline's tests and
# tools/reproduce.sh use one model. DLPPF_DETECTOR_MODEL points at another model folder instead.
# The budget is in iterations (deterministic: the same weights on every machine of a CPU family; 2400 take
# about 12 min on 2 cores), not minutes, so that a fresh clone regenerates the committed tables.
#   bash tools/detector.sh [--object-set paper|lmo | --models DIR] [--iterations N] [--images N] [--cache DIR]
# (--cache: a folder of its own for a model trained with other settings, e.g. tools/test.sh's smaller one;
# --object-set lmo: the eight LineMOD scans of eval/configs/paper_lmo.json, cached in out/detector_lmo;
# --models DIR: your own objects (dlppf objects import), cached in DIR/detector.)
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
ITERATIONS=2400
IMAGES=1200
CACHE=""
OBJECT_SET=paper
while (($#)); do
  case "$1" in
    --iterations) ITERATIONS="$2"; shift 2 ;;
    --images) IMAGES="$2"; shift 2 ;;
    --cache) CACHE="$2"; shift 2 ;;
    --object-set) OBJECT_SET="$2"; shift 2 ;;
    --models)
      [[ -d "${2:-}" ]] || { echo "detector.sh: --models needs a models folder, got '${2:-}'" >&2; exit 2; }
      MODELS="$(cd "$2" && pwd)"; OBJECT_SET="$MODELS"; shift 2 ;;
    *) echo "detector.sh: unknown option $1 (expected --object-set, --models, --iterations, --images, --cache)" >&2; exit 2 ;;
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
if [[ -f "$MODEL/compact.onnx" && -f "$MODEL/best.pt" ]]; then
  echo "$MODEL"
  exit 0
fi
DATA="$CACHE/data"
if [[ ! -f "$DATA/train_pbr/000001/scene_gt.json" ]]; then
  echo "detector.sh: simulating the training data ($DATA)" >&2
  "$ROOT/build/bin/dlppf" simulate detector-train --object-set "$OBJECT_SET" --out "$DATA" --images "$IMAGES" --seed 1 --quiet >&2
fi
echo "detector.sh: training the compact detector for $ITERATIONS iterations ($MODEL)" >&2
rm -rf "$MODEL.partial"
PYTHONPATH="$ROOT/tools/python" /usr/bin/python3 -m dlppf.detect train --arch compact --data "$DATA" \
  --out "$MODEL.partial" --iterations "$ITERATIONS" --threads 2 --patience 100 --quiet >"$CACHE/training.json"
rm -rf "$MODEL"
mv "$MODEL.partial" "$MODEL"
echo "$MODEL"
