#!/usr/bin/env bash
# Installs exactly the Debian 12 packages SeedDEM needs that are missing. Idempotent.
set -euo pipefail
PKGS=(build-essential cmake git pkg-config ca-certificates
      libopenmpi-dev openmpi-bin petsc-dev libhdf5-openmpi-dev libeigen3-dev
      libvtk9-dev libgtest-dev libyaml-cpp-dev libcli11-dev libboost-math-dev
      nlohmann-json3-dev python3 python3-numpy python3-h5py python3-matplotlib
      paraview xvfb xauth procps
      clang libclang-rt-14-dev)  # libFuzzer harnesses (tests/fuzz, SEEDDEM_BUILD_FUZZERS)
# xvfb, xauth: pvbatch renders through an X display; tests/e2e/paraview.sh
# runs it under xvfb-run on a headless machine.
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# ParaView's Python modules (python3-paraview) conflict with python3-vtk9 at
# the package level, so they are only downloaded: tests/e2e/paraview.sh
# unpacks the cached .deb into the build tree for pvbatch (measured: paraview
# installs in ~1 min 45 s, the download takes ~10 s, on 2 cores).
PVDEB_DIR=/var/cache/seeddem
cache_paraview_python() {
  ls "$PVDEB_DIR"/python3-paraview_*.deb >/dev/null 2>&1 && return 0
  $SUDO mkdir -p "$PVDEB_DIR"
  (cd "$PVDEB_DIR" && $SUDO apt-get download -q python3-paraview </dev/null) ||
    echo "install-deps: could not download python3-paraview (the ParaView test will skip)"
}
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PKGS[@]} packages present"
  cache_paraview_python
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}" </dev/null
cache_paraview_python
