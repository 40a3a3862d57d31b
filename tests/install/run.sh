#!/usr/bin/env bash
# find_package(dlppf) from an install prefix (issue 25): installs the built tree into a scratch prefix, then
# configures, builds and runs tests/install/app, a project that knows dlppf only through that prefix.
# Usage: run.sh BUILD_DIR SCRATCH_DIR
set -euo pipefail
build=$1
scratch=$2
src=$(cd "$(dirname "$0")" && pwd)
rm -rf "$scratch"
cmake --install "$build" --prefix "$scratch/prefix" >/dev/null
test -f "$scratch/prefix/include/dlppf/src/ppf/ppf.h"
test -f "$scratch/prefix/lib/cmake/dlppf/dlppfConfig.cmake"
test -x "$scratch/prefix/bin/dlppf"
cmake -S "$src/app" -B "$scratch/app" -DCMAKE_PREFIX_PATH="$scratch/prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$scratch/app" >/dev/null
# The program must not reach into the source tree: its compile lines name only the prefix's include dir.
root=$(cd "$src/../.." && pwd)
if grep -Eq -- "(-I|-isystem )$root( |/src|/datasets|/calibration|/eval|$)" "$scratch/app/CMakeFiles/app.dir/flags.make"; then
  echo "the outside project's flags name the source tree" >&2
  exit 1
fi
"$scratch/app/app"
