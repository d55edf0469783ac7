#!/usr/bin/env bash
# Installs the Debian 12 packages magvis needs (idempotent), then configures
# and builds the release tree in build/. Run as root or with sudo available.
#   scripts/setup.sh            install + configure + build
#   scripts/setup.sh --deps     install the packages only
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  cmake ninja-build g++ pkg-config
  libeigen3-dev libgeographiclib-dev libfftw3-dev libhdf5-dev libyaml-cpp-dev
  libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev
  gnuplot-nox
  libopencv-core-dev libopencv-imgproc-dev libopencv-features2d-dev libopencv-calib3d-dev
  libopencv-imgcodecs-dev libopencv-flann-dev
  liblcm-dev liblcm-bin libglib2.0-dev
  clang-14 libclang-rt-14-dev   # libFuzzer runtime for scripts/fuzz.sh
  clang-format-14 clang-tidy-14 nlohmann-json3-dev
  libmatio-dev
  libgdal-dev gdal-bin   # gdal-bin: the tests make GeoTIFF/netCDF maps with GDAL's own tools
  gmt                    # the reference for upward continuation (grdfft) and gridding (surface)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  echo "setup: installing ${missing[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "setup: all packages present"
fi

[ "${1:-}" = "--deps" ] && exit 0

cmake --preset release
cmake --build --preset release
