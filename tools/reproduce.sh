#!/usr/bin/env bash
# The main job on the built-in default: set-up + build, then regenerate the reports in quick mode.
# Until the distance sweep exists, the main job exports the paper's nine objects (Table 1) as a BOP
# models folder (reports/objects.md), calibrates the simulated rig (reports/calibration.md), collects the
# paper's turntable dataset on it with one repeat per pose and the calibrated GT (reports/turntable.md,
# reports/turntable_preview.png), and benchmarks the PPF estimator on its 0.2 m split
# (reports/ppf_bench.md).
# Usage: bash tools/reproduce.sh [OUT_DIR]   (default out/)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-out}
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
  echo "rendered ChArUco images with grey-level noise 2, D435 clouds); 1-sigma from Ceres' covariance."
  echo
  sed -n '3,$p' "$OUT/calib_res/report.md"
} >reports/calibration.md.tmp
mv reports/calibration.md.tmp reports/calibration.md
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
  echo "Mean number of measured depth points on the visible target (D435 at 320x240 for test_hand_*,"
  echo "rc_visard 65 at 640x480 for test_top), object ids as in Table 1:"
  echo
  sed -n '3,/^calibrated GT/p' "$OUT/tt_summary.txt" | grep -v '^calibrated GT' | sed '2i|---|---|---|---|---|---|---|---|---|---|'
  echo
  echo "The GT of the turntable's target from the calibrated rig (scene_gt.json) against the simulator's"
  echo "true GT (scene_gt_true.json), placement noise 2 mm / 2 deg:"
  echo
  sed -n '/^calibrated GT/,$p' "$OUT/tt_summary.txt" | sed -n '2,$p' | sed '2i|---|---|---|---|---|'
} >reports/turntable.md.tmp
mv reports/turntable.md.tmp reports/turntable.md
BENCH="./build/bin/dlppf bench ppf --dataset $OUT/tt --split test_hand_200 --methods ppf --targets $OUT/tt/test_targets_turntable_test_hand_200.json"
{
  echo "# PPF estimator on the 0.2 m split (quick mode)"
  echo
  echo "Command: \`$BENCH\` on $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //'))."
  echo "The peers (\`--methods ppf,opencv-ppf,pcl-ppf --limit 9\`) take seconds per target and minutes of training."
  echo
  $BENCH 2>/dev/null
} >reports/ppf_bench.md.tmp
mv reports/ppf_bench.md.tmp reports/ppf_bench.md
echo "reproduce: wrote $OUT/objects, $OUT/calib, $OUT/calib_res, $OUT/tt and reports/{objects.md,calibration.md,turntable.md,turntable_preview.png,ppf_bench.md}"
