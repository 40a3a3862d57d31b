#!/bin/bash
# Seed corpora for the fuzz targets from real files: what dlppf itself writes for a small simulated
# turntable dataset, the rig's calibration data and a PPF model, plus the LineMOD meshes of
# ../shared/data/lmo when present. Usage: fuzz/make_seeds.sh DLPPF_BINARY OUT_DIR
# Writes OUT_DIR/<target>/ (the committed fuzz/corpus/<target>/ files are added by tools/fuzz.sh).
# Targets that read several file kinds (bop_json, calibration_json) take the kind in the first byte.
set -euo pipefail
dlppf=$1
out=$2
here=$(cd "$(dirname "$0")" && pwd)
shared=${DLPPF_SHARED_DIR:-$here/../../shared}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$out"/{ply,bop_json,results_csv,detections_json,ppf_model,calibration_json,xmlrpc}

# A kind byte followed by a file.
prefixed() { { printf "\\x$(printf %02x "$1")"; cat "$2"; } > "$3"; }

"$dlppf" simulate turntable --out "$tmp/tt" --objects 3 --steps 2 --repeats 1 --distances 0.2 --seed 1 --quiet > /dev/null
scene=$(ls "$tmp/tt/test_top" | head -1)
prefixed 0 "$tmp/tt/camera_top.json" "$out/bop_json/camera.json"
prefixed 1 "$tmp/tt/test_top/$scene/scene_camera.json" "$out/bop_json/scene_camera.json"
prefixed 2 "$tmp/tt/test_top/$scene/scene_gt.json" "$out/bop_json/scene_gt.json"
prefixed 3 "$tmp/tt/test_top/$scene/scene_gt_info.json" "$out/bop_json/scene_gt_info.json"
prefixed 4 "$tmp/tt/models/models_info.json" "$out/bop_json/models_info.json"
prefixed 5 "$tmp/tt/test_targets_bop19_test_top.json" "$out/bop_json/test_targets_bop19.json"
if [ -f "$shared/data/lmo/models/models_info.json" ]; then
  prefixed 4 "$shared/data/lmo/models/models_info.json" "$out/bop_json/lmo_models_info.json"
fi
cp "$tmp/tt/models/obj_000003.ply" "$out/ply/duck.ply"
for f in "$shared"/data/lmo/models/obj_000001.ply; do [ -f "$f" ] && cp "$f" "$out/ply/lmo_$(basename "$f")"; done

"$dlppf" results from-gt --dataset "$tmp/tt" --split test_hand200 --out "$out/results_csv/gt.csv"
"$dlppf" results from-gt --dataset "$tmp/tt" --split test_hand200 --out "$out/results_csv/perturbed.csv" \
  --translation 5 --rotation 3 --seed 2

"$dlppf" ppf train --model "$tmp/tt/models/obj_000003.ply" --out "$out/ppf_model/duck.ppf" --sampling 0.1

"$dlppf" simulate calibration --out "$tmp/calib" --seed 1 > /dev/null
"$dlppf" calibrate all --input "$tmp/calib" --out "$tmp/calib_res" > /dev/null
prefixed 0 "$tmp/calib/pivot.json" "$out/calibration_json/pivot.json"
prefixed 1 "$tmp/calib/turntable.json" "$out/calibration_json/turntable.json"
prefixed 1 "$tmp/calib/turntable_board.json" "$out/calibration_json/turntable_board.json"
prefixed 2 "$tmp/calib/hand_eye.json" "$out/calibration_json/hand_eye.json"
prefixed 3 "$tmp/calib/placement.json" "$out/calibration_json/placement.json"
prefixed 4 "$tmp/calib_res/pivot_result.json" "$out/calibration_json/pivot_result.json"
prefixed 5 "$tmp/calib_res/turntable_result.json" "$out/calibration_json/turntable_result.json"
prefixed 6 "$tmp/calib_res/hand_eye_result.json" "$out/calibration_json/hand_eye_result.json"
prefixed 7 "$tmp/calib_res/top_camera_result.json" "$out/calibration_json/top_camera_result.json"
prefixed 8 "$tmp/calib_res/placement_result.json" "$out/calibration_json/placement_result.json"
echo "seeds in $out: $(find "$out" -type f | wc -l) files"
