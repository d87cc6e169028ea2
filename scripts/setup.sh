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
  python3 python3-numpy python3-venv libxml2-utils python3-meshio
  python3-dev pybind11-dev python3-pytest python3-matplotlib
  openmpi-bin libopenmpi-dev
)
# MORPHCL_BLENDER=1 adds Debian's Blender, which the real-client tests open the frames in (CI sets it; without it
# that test says it was skipped).
if [ "${MORPHCL_BLENDER:-0}" = 1 ]; then packages+=(blender); fi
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

# The real clients of the tests, usd-core and pygltflib, from PyPI into a virtual environment of the build (numpy
# from Debian). Without PyPI the build still stands, and the tests that use them say they were skipped.
# MORPHCL_CLIENTS=0 leaves them out.
if [ "${MORPHCL_CLIENTS:-1}" != 0 ]; then
  venv="$build_dir/clients-venv"
  if ! "$venv/bin/python3" -c 'import numpy, pxr, pygltflib' 2> /dev/null; then
    echo "setup: installing usd-core and pygltflib from PyPI into $venv"
    /usr/bin/python3 -m venv --system-site-packages "$venv" &&
      "$venv/bin/pip" install -q --disable-pip-version-check "usd-core==26.11" "pygltflib==1.16.5" ||
      echo "setup: could not install usd-core and pygltflib; their tests will be skipped" >&2
  fi
fi
