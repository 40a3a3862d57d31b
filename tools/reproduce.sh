#!/usr/bin/env bash
# The main job on the built-in default: set-up + build, then the distance sweep of the paper (Tables 3-5,
# Fig. 20, ablations, distance curve, estimator and detector comparisons) on the simulated rig, and the
# pick-and-place trials of Table 6.
#   bash tools/reproduce.sh            quick mode -> reports/paper_quick/ (the sweeps ~8 min on 2 cores; from
#                                      a fresh clone ~55 min with the build and the two detectors' training)
#   bash tools/reproduce.sh --full     the full protocol of eval/configs/paper.json -> reports/paper/
#                                      (~90 min on 2 cores; its main sweep 39 min)
#   --resume                           continue an interrupted sweep (its journal under OUT_DIR)
#   --maskrcnn                         also the paper's Mask R-CNN (a model cached in out/detector/maskrcnn,
#                                      ~1.4 s per top view on 2 cores) as proposed_200_maskrcnn
#   --tables                           the sweeps of Tables 3-5 only (the paper set and the lmo block):
#                                      no sensor ablation and no Table 6 trials (full: ~53 min, not 90)
#   --extras                           also the earlier reports: the calibration's 1-sigmas over 30 seeds,
#                                      the turntable dataset, the PPF benchmark, the detector's held-out
#                                      scores and the client-server pipeline
# Also always: the nine objects (reports/objects.md) and the rig's calibration (reports/calibration.md),
# which the sweep's calibrated GT uses. Usage: bash tools/reproduce.sh [--full] [--resume] [--maskrcnn] [--tables] [--extras] [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
MODE=quick
RESUME=()
EXTRAS=0
MASKRCNN=0
TABLES=0
OUT=out
for arg in "$@"; do
  case "$arg" in
    --full) MODE=full ;;
    --resume) RESUME=(--resume) ;;
    --extras) EXTRAS=1 ;;
    --maskrcnn) MASKRCNN=1 ;;
    --tables) TABLES=1 ;;
    -*) echo "reproduce.sh: unknown option $arg (expected --full, --resume, --maskrcnn, --tables, --extras)" >&2; exit 2 ;;
    *) OUT=$arg ;;
  esac
done
bash tools/setup.sh
./build/bin/dlppf objects export --out "$OUT/objects"
./build/bin/dlppf dataset check --dataset "$OUT/objects"
mkdir -p reports
{
  echo "# The nine objects of Table 1 (procedural catalogue)"
  echo
  echo "Command: \`build/bin/dlppf objects show\` (models written by \`build/bin/dlppf objects export --out $OUT/objects\`)"
  echo
  ./build/bin/dlppf objects show
} >reports/objects.md.tmp
mv reports/objects.md.tmp reports/objects.md
./build/bin/dlppf simulate calibration --out "$OUT/calib" >/dev/null
CAL="./build/bin/dlppf calibrate all --input $OUT/calib --out $OUT/calib_res"
$CAL >"$OUT/calib_summary.txt"
{
  echo "# Ground-truth calibration of the simulated rig"
  echo
  echo "Commands: \`build/bin/dlppf simulate calibration --out $OUT/calib\`, \`$CAL\`"
  echo
  echo "Measurements with the simulator's noise (robot repeatability 0.02 mm / 0.01 deg, tip touches 0.1 mm,"
  echo "rendered ChArUco images with grey-level noise 2, D435 clouds). 1-sigma: each solver's covariance,"
  echo "cluster-robust by view, with what it inherits from the calibrations it builds on (calibration.h);"
  echo "checked against the true error over 30 seeds in reports/calibration_study.md (--extras)."
  echo
  sed -n '3,$p' "$OUT/calib_res/report.md"
} >reports/calibration.md.tmp
mv reports/calibration.md.tmp reports/calibration.md
PY="env PYTHONPATH=tools/python /usr/bin/python3"
MODEL=$(bash tools/detector.sh)
MODEL=${MODEL#"$PWD"/}  # relative, so that the reports name the same command in any clone

# The distance sweep (issue: distance sweep).
QUICK=()
DEST=reports/paper
if [[ $MODE == quick ]]; then
  QUICK=(--quick)
  DEST=reports/paper_quick
fi
SWEEP_DIR="$OUT/paper_$MODE"
# The paper's Mask R-CNN runs in Python on the sweep's own top views (exported with the same seeds); its
# detections file is what paper.json's proposed_200_maskrcnn reads (skipped, and noted, without it).
rm -f out/sweep_maskrcnn_detections.json
if [[ $MASKRCNN == 1 ]]; then
  [[ -f out/detector/maskrcnn/maskrcnn.pt ]] || { echo "reproduce.sh: --maskrcnn needs a model in out/detector/maskrcnn (python3 -m dlppf.detect train --arch maskrcnn)" >&2; exit 2; }
  ./build/bin/dlppf sweep --config eval/configs/paper.json --calibration "$OUT/calib_res" --export-top "$OUT/sweep_top_$MODE" "${QUICK[@]}"
  $PY -m dlppf.detect infer --model out/detector/maskrcnn --dataset "$OUT/sweep_top_$MODE" --split test_top \
    --out out/sweep_maskrcnn_detections.json
fi
./build/bin/dlppf sweep --config eval/configs/paper.json --out "$SWEEP_DIR" --threads "$(nproc)" \
  --calibration "$OUT/calib_res" --detector "$MODEL" "${QUICK[@]}" "${RESUME[@]}"
$PY -m dlppf.plots sweep "$SWEEP_DIR"
rm -rf "$DEST.tmp"
mkdir -p "$DEST.tmp"
(cd "$SWEEP_DIR" && cp -r -- *.md *.csv *.json *.png results timings failures "$OLDPWD/$DEST.tmp/")
rm -rf "$DEST"
mv "$DEST.tmp" "$DEST"
echo "reproduce: the $MODE sweep in $SWEEP_DIR, its reports in $DEST/"

# The lmo object set (eval/configs/paper_lmo.json): the same protocol on the eight real LineMOD scans of
# ../shared/data/lmo, the proposed pipeline located by a compact detector trained on them by the same
# path (tools/detector.sh --object-set lmo, ~16 min once, cached in out/detector_lmo). Its Table 3 block
# is appended to table3.md; its own tables go to lmo/.
LMO_MODEL=$(bash tools/detector.sh --object-set lmo)
LMO_MODEL=${LMO_MODEL#"$PWD"/}
LMO_DIR="$OUT/paper_lmo_$MODE"
./build/bin/dlppf sweep --config eval/configs/paper_lmo.json --out "$LMO_DIR" --threads "$(nproc)" \
  --calibration "$OUT/calib_res" --detector "$LMO_MODEL" "${QUICK[@]}" "${RESUME[@]}"
mkdir -p "$DEST/lmo"
(cd "$LMO_DIR" && cp -- table3.md table4.md table5.md ablations.md summary.json "$OLDPWD/$DEST/lmo/")
{
  echo
  echo "# The lmo object set: the real LineMOD scans on the same rig"
  echo
  sed -n '3p' "$LMO_DIR/table3.md"
  echo
  echo "The eight scans of LM-O (ids as in BOP's LM-O; Drill = driller, Duck = duck, Glue = glue, Holep ="
  echo "holepuncher are the paper's own objects, quoted beside them). Tables 4-5 and the ablations: lmo/."
  sed -n '/^## 5cm5deg/,/^## Against/p' "$LMO_DIR/table3.md" | sed '$d' | sed 's/^## /## lmo: /'
} >>"$DEST/table3.md"

[[ $TABLES == 1 ]] && exit 0

# The sensor ablation: the same protocol with the eye-in-hand depth from a rendered IR pair matched by
# OpenCV's SGBM instead of the analytic stereo error model (eval/configs/paper_sgbm.json; quick ~3 min).
SGBM_DIR="$OUT/paper_sgbm_$MODE"
./build/bin/dlppf sweep --config eval/configs/paper_sgbm.json --out "$SGBM_DIR" --threads "$(nproc)" \
  --calibration "$OUT/calib_res" --detector "$MODEL" "${QUICK[@]}" "${RESUME[@]}"
mkdir -p "$DEST/sgbm"
(cd "$SGBM_DIR" && cp -- table3.md table4.md table5.md ablations.md summary.json "$OLDPWD/$DEST/sgbm/")

# Table 6: the pick-and-place trials on simulated piles, the 2F-85 and the suction cup on the same piles,
# the boxes from the default detector (the nine objects and the banana); the ablation with oracle boxes
# (a perfect detector) into grasp/oracle/, its rows appended to table6.md; and the detector's AP50 on
# those very piles (grasp/detector_piles.md). Quick: 5 trials per object (~8 min); full: the paper's 30
# (~40 min) into reports/grasp/, and the success rate against the pile's size (10 trials per object and
# size, oracle boxes, ~25 min) into reports/pile_curve/.
if [[ $MODE == quick ]]; then
  GRASP_DEST="$DEST/grasp"
  GRASP=(--objects duck,banana --trials 5 --images 2 --gripper 2f85,suction --seed 1 --quiet)
else
  GRASP_DEST=reports/grasp
  GRASP=(--objects duck,banana --trials 30 --gripper 2f85,suction --seed 1 --quiet)
fi
rm -rf "$GRASP_DEST"
./build/bin/dlppf grasp "${GRASP[@]}" --detector "$MODEL" --out "$GRASP_DEST"
./build/bin/dlppf grasp "${GRASP[@]}" --locate oracle --images 0 --out "$GRASP_DEST/oracle"
{
  echo
  echo "## Ablation: oracle boxes"
  echo
  echo "The same trials (piles, views, estimates' seeds) with each object's visible box in the top view as Step 2's"
  echo "boxes, a perfect detector (\`dlppf grasp ... --locate oracle\`, grasp/oracle/):"
  echo
  sed -n '/^| |/,/^|---/p' "$GRASP_DEST/oracle/table6.md"
  grep '^| .*, ours' "$GRASP_DEST/oracle/table6.md" | sed 's/, ours/, ours, oracle boxes/'
} >>"$GRASP_DEST/table6.md"
TRIALS=$([[ $MODE == quick ]] && echo 5 || echo 30)
rm -rf "$OUT/table6_piles"
./build/bin/dlppf simulate piles --out "$OUT/table6_piles" --objects duck,banana --piles "$TRIALS" --seed 1 --quiet >/dev/null
./build/bin/dlppf detect --model "$MODEL" --dataset "$OUT/table6_piles" --split test_top --out "$OUT/table6_piles_dets.json" >/dev/null
$PY -m dlppf.detect evaluate --detections "$OUT/table6_piles_dets.json" --dataset "$OUT/table6_piles" --split test_top \
  --out "$OUT/table6_piles_eval.json" >/dev/null
$PY -m dlppf.detect per-class --evaluation "$OUT/table6_piles_eval.json" --dataset "$OUT/table6_piles" \
  --title "The default detector on Table 6's own piles (held out)" \
  --note "Commands: \`build/bin/dlppf simulate piles --out $OUT/table6_piles --objects duck,banana --piles $TRIALS --seed 1\`" \
  --note "(the top view of each trial's pile exactly as \`dlppf grasp --seed 1\` drops and views it; no training pile is one" \
  --note "of them), \`build/bin/dlppf detect --model $MODEL\`, \`python3 -m dlppf.detect evaluate\` (COCO rule, visible boxes," \
  --note "every instance with a visible pixel). Every pile object is counted, also the ones under others." \
  --out "$GRASP_DEST/detector_piles.md" >/dev/null
if [[ $MODE == full ]]; then
  ./build/bin/dlppf grasp --objects duck,banana --trials 10 --pile-curve 1,3,5,8 --gripper 2f85,suction --images 0 \
    --locate oracle --out reports/pile_curve --seed 1 --quiet
fi
[[ $EXTRAS == 1 ]] || exit 0

# Are the calibration's 1-sigmas honest? 30 seeds of the simulated rig (~8 min).
/usr/bin/python3 tools/calibration_study.py --seeds 30 --gt --work "$OUT/calibration_study" --out reports/calibration_study.md >/dev/null

SIM="./build/bin/dlppf simulate turntable --out $OUT/tt --repeats 1 --calibration $OUT/calib_res --placement-noise 2,2 --quiet"
$SIM >"$OUT/tt_summary.txt"
./build/bin/dlppf dataset preview "$OUT/tt" --out reports/turntable_preview.png --thumb-width 200 >/dev/null
{
  echo "# Turntable dataset on the simulated rig (quick mode: 12 steps x 9 objects x 1 repeat)"
  echo
  echo "Command: \`$SIM\`; preview: \`build/bin/dlppf dataset preview $OUT/tt --out reports/turntable_preview.png\`"
  echo
  sed -n '1p' "$OUT/tt_summary.txt" | sed 's/ in [0-9.]* s.*//'
  echo
  echo "Mean number of measured depth points on the visible target (D435 at 320x240 for test_hand*,"
  echo "rc_visard 65 at 640x480 for test_top), object ids as in Table 1:"
  echo
  sed -n '3,/^calibrated GT/p' "$OUT/tt_summary.txt" | grep -v '^calibrated GT' | sed '2i|---|---|---|---|---|---|---|---|---|---|'
  echo
  echo "The GT of the turntable's target from the calibrated rig (scene_gt.json) against the simulator's"
  echo "true GT (scene_gt_true.json), placement noise 2 mm / 2 deg:"
  echo
  sed -n '/^calibrated GT/,$p' "$OUT/tt_summary.txt" | sed -n '2,$p' | sed '2i|---|---|---|---|---|'
  echo
  echo "Depth noise per sensor mode on a fronto-parallel plane (\`./build/bin/dlppf simulate noise\`): the std"
  echo "of the measured depth against the datasheet's RMS law z^2 sigma_d / (f B) of the measuring mode, and"
  echo "of what the application receives. The D435 has no 320x240 mode: 640x480 decimated by librealsense's"
  echo "filter (median of four independent measurements: 0.60 of their std, 0.30 std nearer)."
  echo
  ./build/bin/dlppf simulate noise
} >reports/turntable.md.tmp
mv reports/turntable.md.tmp reports/turntable.md
BENCH_ON="./build/bin/dlppf bench ppf --dataset $OUT/tt --split test_hand200 --targets $OUT/tt/test_targets_turntable_test_hand200.json"
BENCH="$BENCH_ON --methods ppf"
PEERS="$BENCH_ON --methods ppf,opencv-ppf,pcl-ppf --limit 9"
{
  echo "# PPF estimator on the 0.2 m split (quick mode)"
  echo
  echo "Command: \`$BENCH\` on $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //'))."
  echo
  $BENCH 2>/dev/null
  echo
  echo "## Beside OpenCV's and PCL's PPF"
  echo
  echo "The same bench on 9 of those targets, evenly spaced over the file (one per object), all three"
  echo "estimators in one run (the peers take seconds per target): \`$PEERS\`."
  echo
  $PEERS 2>/dev/null
} >reports/ppf_bench.md.tmp
mv reports/ppf_bench.md.tmp reports/ppf_bench.md
# The 2D detectors (issue: detector): the default compact model (trained once, cached by tools/detector.sh)
# in C++ on the held-out turntable top views, and the paper's Mask R-CNN when a trained one is cached.
HELD=out/detector/data/heldout
DETECT="./build/bin/dlppf detect --model $MODEL --dataset $HELD --split test_top --out $OUT/detections_compact.json"
$DETECT >/dev/null
$PY -m dlppf.detect evaluate --detections "$OUT/detections_compact.json" --dataset $HELD --split test_top \
  --out "$OUT/detections_compact_eval.json" >/dev/null
ENTRIES=(--entry "compact (C++, OpenCV DNN)=$OUT/detections_compact_eval.json,$MODEL/compact.onnx")
# The paper's Mask R-CNN, every cached point of its training: out/detector/maskrcnn and the earlier points
# kept beside it as out/detector/maskrcnn_M (copies of the model after M minutes of one resumed run), in
# order of training time (one row per training time: out/detector/maskrcnn is often also the latest copy).
NOTES=()
sidecar() {  # FILE KEY: one field of a model's JSON sidecar
  $PY -c 'import json, sys; print(json.load(open(sys.argv[1])).get(sys.argv[2], "not recorded"))' "$1" "$2"
}
mapfile -t MASKRCNNS < <(for d in out/detector/maskrcnn out/detector/maskrcnn_*; do
  [[ -f $d/maskrcnn.pt && -f $d/maskrcnn.json ]] && echo "$(sidecar "$d/maskrcnn.json" training_seconds) $d"
done | sort -g -u -k1,1 | cut -d" " -f2-)
for MR in "${MASKRCNNS[@]}"; do
  NAME=$(basename "$MR")
  $PY -m dlppf.detect infer --model "$MR" --dataset $HELD --split test_top --out "$OUT/detections_$NAME.json" >/dev/null
  $PY -m dlppf.detect evaluate --detections "$OUT/detections_$NAME.json" --dataset $HELD --split test_top \
    --out "$OUT/detections_${NAME}_eval.json" >/dev/null
  ENTRIES+=(--entry "maskrcnn ($(sidecar "$MR/maskrcnn.json" backbone), torch)=$OUT/detections_${NAME}_eval.json,$MR/maskrcnn.pt")
done
if ((${#MASKRCNNS[@]})); then
  MR_DATA=$(sidecar "${MASKRCNNS[-1]}/maskrcnn.json" training_data)
  [[ $MR_DATA == "not recorded" ]] && MR_DATA=DATA
  NOTES+=(--note "Mask R-CNN: \`python3 -m dlppf.detect train --arch maskrcnn --backbone $(sidecar "${MASKRCNNS[-1]}/maskrcnn.json" backbone) --data $MR_DATA --out out/detector/maskrcnn --minutes M --resume\` (one run, resumed to each point; SGD, the schedule stretched to M at each resume), \`python3 -m dlppf.detect infer\` (torch, score >= 0.05).")
fi
$PY -m dlppf.detect compare "${ENTRIES[@]}" --out reports/detector.md \
  --note "Commands: \`bash tools/detector.sh\` (training), \`$DETECT\`, \`python3 -m dlppf.detect evaluate\` (COCO rules, visible boxes and masks)." \
  --note "Held-out split: the turntable protocol's top view (1280x960), each target with 3 occluders, 108 images; $(nproc) cores." \
  "${NOTES[@]}" >/dev/null

# The pipeline over the client-server interface (issue: pipeline): dlppf serve on the simulated rig, the
# Python client with the compact detector, one cycle per object.
rm -rf "$OUT/serve" "$OUT/client"
SERVE="./build/bin/dlppf serve --port 0 --port-file $OUT/serve.port --out $OUT/serve --objects 1,2,3,4,5,6,7,8,9 --seed 1"
rm -f "$OUT/serve.port"
$SERVE >"$OUT/serve.log" 2>&1 &
SERVER_PID=$!
for _ in $(seq 600); do [[ -f "$OUT/serve.port" ]] && break; sleep 0.1; done
CLIENT="python3 -m dlppf.client run --server http://127.0.0.1:PORT/RPC2 --detector compact --model $MODEL --cycles 9 --out $OUT/client"
$PY -m dlppf.client run --server "http://127.0.0.1:$(cat "$OUT/serve.port")/RPC2" --detector compact --model "$MODEL" \
  --cycles 9 --out "$OUT/client" --quiet --threads 2 >/dev/null
kill -TERM $SERVER_PID
wait $SERVER_PID
$PY -m dlppf.client report --run "$OUT/client" --truth "$OUT/serve/ground_truth.jsonl" --out reports/pipeline.md \
  --made-by "\`$SERVE\`, \`$CLIENT\`" >/dev/null

echo "reproduce: also wrote $OUT/tt and reports/{turntable.md,turntable_preview.png,ppf_bench.md,detector.md,pipeline.md}"
