#!/usr/bin/env bash
# Installs what morphcl needs on Debian 12 (or Ubuntu), then configures and builds it in build/.
# Idempotent and non-interactive; run it again after pulling. BUILD_DIR and CMAKE_ARGS override the defaults.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  g++ cmake ninja-build pkg-config git ca-certificates
  ocl-icd-opencl-dev opencl-clhpp-headers pocl-opencl-icd clinfo
  libcairo2-dev fonts-dejavu-core
  libeigen3-dev catch2 libbenchmark-dev libtinyobjloader-dev libcli11-dev
  libtinygltf-dev nlohmann-json3-dev libstb-dev
  libsuitesparse-dev libopenblas-dev libviennacl-dev
  clang-14 libclang-rt-14-dev llvm-14
  python3 python3-numpy libxml2-utils
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  echo "setup: installing ${missing[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

build_dir=${BUILD_DIR:-build}
# shellcheck disable=SC2086
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release ${CMAKE_ARGS:-}
cmake --build "$build_dir" --parallel "$(nproc)"
