#!/usr/bin/env bash
# Installs what ftnav needs on Debian 12, only what is missing. Safe to run again.
set -euo pipefail
packages=(build-essential cmake git pkg-config
          libeigen3-dev nlohmann-json3-dev libcli11-dev libboost-dev
          googletest libgtest-dev libgmock-dev libbenchmark-dev
          python3 python3-dev python3-numpy python3-matplotlib python3-pytest python3-pybind11 pybind11-dev)
# the sanitizer build and scripts/fuzz.sh (scripts/test.sh runs both unless FTNAV_QUICK=1): clang,
# the libFuzzer and sanitizer runtimes (libclang_rt.fuzzer-x86_64.a) and its OpenMP runtime,
# which clang-14 only recommends
packages+=(clang-14 libclang-rt-14-dev libomp-14-dev)
# `pip install .` (ctest python_pip_install): a venv (its pip and setuptools come from
# python3.11-venv's bundled wheels), setuptools' backend and bdist_wheel
packages+=(python3-venv python3-setuptools python3-wheel)
# `mpirun -np K ftnav suite` and its tests (tests/mpi/, docs/scale-out.md); FTNAV_NO_MPI=1 leaves
# them out (the build is then for one process, and the MPI tests check only that)
[ "${FTNAV_NO_MPI:-0}" = 1 ] || packages+=(libopenmpi-dev openmpi-bin)
# the viewer's browser test and the optional animation export
[ "${FTNAV_NO_BROWSER:-0}" = 1 ] || packages+=(chromium)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  sudo=""; [ "$(id -u)" = 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
