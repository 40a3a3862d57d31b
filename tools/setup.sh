#!/usr/bin/env bash
# Installs dlppf's Debian 12 packages (only those missing; apt-get update first) and configures and
# builds the project in build/ (Release; ccache when available). Idempotent and quiet when everything is
# already there. Usage: bash tools/setup.sh [extra cmake args...]
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake ccache pkg-config git
  libeigen3-dev libpcl-dev libopencv-dev libopencv-contrib-dev libceres-dev libopenexr-dev
  nlohmann-json3-dev libgtest-dev libbenchmark-dev libembree-dev libxmlrpc-c++8-dev libnanoflann-dev
  libbullet-dev slurm-wlm munge clang libclang-rt-14-dev
  opencv-doc python3 python3-numpy python3-matplotlib python3-opencv python3-torch python3-torchvision
  python3-pytest python3-scipy
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if ((${#missing[@]})); then
  echo "setup: installing ${#missing[@]} Debian packages: ${missing[*]}"
  SUDO=""
  if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

JOBS=${DLPPF_JOBS:-$(nproc)}
mkdir -p build
if ! cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "$@" >build/configure.log 2>&1; then
  cat build/configure.log >&2
  echo "setup: cmake configure failed (log: build/configure.log)" >&2
  exit 1
fi
start=$(date +%s)
if ! cmake --build build -j"$JOBS" >build/build.log 2>&1; then
  grep -E -A5 "error|Error" build/build.log | head -60 >&2
  echo "setup: build failed (log: build/build.log)" >&2
  exit 1
fi
if grep -q "warning:" build/build.log; then
  grep "warning:" build/build.log | sort -u | head -20 >&2
fi
echo "setup: build ok ($(( $(date +%s) - start )) s, log: build/build.log)"
