#!/usr/bin/env bash
# The default compact detector, cached: prints its folder. Trains it when missing (the training data from
# the simulated rig, then python3 -m dlppf.detect train on 2 threads), so that the pipeline's tests and
# tools/reproduce.sh use one model. DLPPF_DETECTOR_MODEL points at another model folder instead.
#   bash tools/detector.sh [--minutes M]
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
MINUTES=12
if [[ "${1:-}" == "--minutes" ]]; then MINUTES="$2"; fi
if [[ -n "${DLPPF_DETECTOR_MODEL:-}" ]]; then
  [[ -f "$DLPPF_DETECTOR_MODEL/compact.onnx" ]] || { echo "detector.sh: $DLPPF_DETECTOR_MODEL has no compact.onnx" >&2; exit 2; }
  echo "$DLPPF_DETECTOR_MODEL"
  exit 0
fi
CACHE="$ROOT/out/detector"
MODEL="$CACHE/compact"
if [[ -f "$MODEL/compact.onnx" && -f "$MODEL/best.pt" ]]; then
  echo "$MODEL"
  exit 0
fi
DATA="$CACHE/data"
if [[ ! -f "$DATA/train_pbr/000001/scene_gt.json" ]]; then
  echo "detector.sh: simulating the training data ($DATA)" >&2
  "$ROOT/build/bin/dlppf" simulate detector-train --out "$DATA" --images 1200 --seed 1 --quiet >&2
fi
echo "detector.sh: training the compact detector for $MINUTES min ($MODEL)" >&2
rm -rf "$MODEL.partial"
PYTHONPATH="$ROOT/tools/python" /usr/bin/python3 -m dlppf.detect train --arch compact --data "$DATA" \
  --out "$MODEL.partial" --minutes "$MINUTES" --threads 2 --patience 100 --quiet >"$CACHE/training.json"
rm -rf "$MODEL"
mv "$MODEL.partial" "$MODEL"
echo "$MODEL"
