#!/usr/bin/env bash
# The main job on the built-in default: set-up + build, then regenerate the reports in quick mode.
# Until the distance sweep exists, the main job exports the paper's nine objects (Table 1) as a BOP
# models folder and writes the catalogue table to reports/objects.md.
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
echo "reproduce: wrote $OUT/objects/{models,models_eval} and reports/objects.md"
