#!/usr/bin/env bash
# Installs the Debian 12 packages DarkSheet needs to build and test.
# paraview-dev does not pull in its own build dependencies, so they are listed here
# (see ParaView plugin notes); the list is sufficient, not proven minimal.
set -euo pipefail

packages=(
  # ParaView 5.11 with its bundled VTK 9.2, and what find_package(ParaView) needs
  paraview paraview-dev python3-paraview
  mpi-default-dev libhdf5-openmpi-dev qtbase5-dev qttools5-dev libqt5svg5-dev
  libqt5opengl5-dev qtxmlpatterns5-dev-tools python3-dev python3-mpi4py libglew-dev
  libutfcpp-dev libdouble-conversion-dev zlib1g-dev libtiff-dev libtheora-dev libpng-dev
  libnetcdf-dev libxml2-dev liblzma-dev liblz4-dev libjpeg-dev libgl2ps-dev libgdal-dev
  libfreetype-dev libavcodec-dev libavformat-dev libavutil-dev libswscale-dev
  libexpat1-dev libboost-dev libx11-dev libgl-dev
  # our own dependencies
  cmake g++ libglm-dev libfftw3-dev libepoxy-dev libegl-dev libgtest-dev
  # headless tests and the peer reader
  xvfb xauth mesa-utils libgl1-mesa-dri python3-yt python3-h5py python3-numpy
)
# Wanted, not needed: the build and the other tests go on without them.
optional=(
  # the reference GLSL compiler: the shader variants this GL cannot build
  # (Testing/Engine/TestShaderVariants.cxx; without it CMake warns and skips that test)
  glslang-tools
)

Missing() {
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || echo "$p"
  done
}
mapfile -t missing < <(Missing "${packages[@]}")
mapfile -t missingOptional < <(Missing "${optional[@]}")
if [ ${#missing[@]} -eq 0 ] && [ ${#missingOptional[@]} -eq 0 ]; then
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO=sudo
export DEBIAN_FRONTEND=noninteractive
if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${#missing[@]} Debian packages: ${missing[*]}" >&2
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
if [ ${#missingOptional[@]} -gt 0 ]; then
  echo "install-deps: installing the optional ${missingOptional[*]}" >&2
  { $SUDO apt-get update -qq &&
    $SUDO apt-get install -y -qq --no-install-recommends "${missingOptional[@]}" >/dev/null; } ||
    echo "install-deps: could not install ${missingOptional[*]}; going on without" >&2
fi
