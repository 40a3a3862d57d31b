#!/usr/bin/env bash
# Set-up, build and the tests: the GoogleTest suites (ctest) and the Python tests (Debian's python3).
# Usage: bash tools/test.sh [--fast]
#   (no option)  the full suite, as CI runs it (.ci/run): every test.
#   --fast       the edit loop, ~3 min on 2 cores: the ctest tests labelled `fast` (cmake/DlppfTargets.cmake:
#                a suite's SLOW filter labels the others `slow`) and the Python tests not marked `slow`
#                (tests/python/conftest.py); no detector is trained.
set -euo pipefail
cd "$(dirname "$0")/.."
fast=0
for arg in "$@"; do
  case "$arg" in
    --fast) fast=1 ;;
    *) echo "usage: bash tools/test.sh [--fast]" >&2; exit 2 ;;
  esac
done
bash tools/setup.sh
JOBS=${DLPPF_JOBS:-$(nproc)}
start=$(date +%s)
if (( fast )); then
  # The two halves side by side: many Python tests wait on servers and sockets, which the GoogleTest
  # suites fill (161 s together against 196 s one after the other, on 2 cores).
  log=build/ctest_fast.log
  ctest --test-dir build --output-on-failure -j"$JOBS" --timeout 900 -L fast >"$log" 2>&1 &
  ctest_pid=$!
  py_rc=0
  /usr/bin/python3 -m pytest -q -p no:cacheprovider --durations=8 -m "not slow" tests/python || py_rc=$?
  ctest_rc=0
  wait "$ctest_pid" || ctest_rc=$?
  if (( ctest_rc )); then cat "$log"; else tail -3 "$log"; fi
  echo "tests (fast tier): done in $(( $(date +%s) - start )) s"
  exit $(( ctest_rc || py_rc ))
fi
ctest --test-dir build --output-on-failure -j"$JOBS" --timeout 900
# The compact detector the pipeline's Python tests use: the default model when it is cached (tools/reproduce.sh
# trains it: 1200 images and 200 piles, 2400 iterations, ~35 min), else a smaller one for the tests alone (600 images and
# 30 piles, 1100 iterations, ~9 min), cached apart
# so that the reports never use it. Both budgets are iterations: the same weights on every machine.
if [[ -z "${DLPPF_DETECTOR_MODEL:-}" && ! -f out/detector/compact/compact.onnx ]]; then
  DLPPF_DETECTOR_MODEL=$(bash tools/detector.sh --iterations 1100 --images 600 --piles 30 --cache "$PWD/out/detector_test" | tail -1)
  export DLPPF_DETECTOR_MODEL
fi
bash tools/detector.sh >/dev/null
# Debian's interpreter explicitly: a pyenv python3 earlier on PATH lacks Debian's numpy/torch.
/usr/bin/python3 -m pytest -q -p no:cacheprovider --durations=12 tests/python
echo "tests: done in $(( $(date +%s) - start )) s"
