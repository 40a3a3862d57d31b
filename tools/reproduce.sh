#!/usr/bin/env bash
# The main job on the built-in default: set-up + build, then regenerate the reports in quick mode.
# Until the distance sweep exists, the main job exports the paper's nine objects (Table 1) as a BOP
# models folder (reports/objects.md) and collects the paper's turntable dataset on the simulated rig with
# one repeat per pose (reports/turntable.md, reports/turntable_preview.png).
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
SIM="./build/bin/dlppf simulate turntable --out $OUT/tt --repeats 1 --quiet"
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
  sed -n '3,$p' "$OUT/tt_summary.txt" | sed '2i|---|---|---|---|---|---|---|---|---|---|'
} >reports/turntable.md.tmp
mv reports/turntable.md.tmp reports/turntable.md
echo "reproduce: wrote $OUT/objects, $OUT/tt and reports/{objects.md,turntable.md,turntable_preview.png}"
