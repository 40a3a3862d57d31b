#!/usr/bin/env bash
# Set-up, build and every test: the GoogleTest suites (ctest) and the Python tests (Debian's python3).
# Usage: bash tools/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
JOBS=${DLPPF_JOBS:-$(nproc)}
start=$(date +%s)
ctest --test-dir build --output-on-failure -j"$JOBS" --timeout 900
# The default compact detector the pipeline's integration test uses (trained once, ~15 min, then cached).
bash tools/detector.sh >/dev/null
# Debian's interpreter explicitly: a pyenv python3 earlier on PATH lacks Debian's numpy/torch.
/usr/bin/python3 -m pytest -q -p no:cacheprovider tests/python
echo "tests: done in $(( $(date +%s) - start )) s"
