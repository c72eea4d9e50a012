#!/usr/bin/env bash
# Builds and runs the whole test suite under AddressSanitizer and UndefinedBehaviorSanitizer:
# the CMake preset "asan" (build/asan, clang, RelWithDebInfo, -fsanitize=address,undefined, with
# the fuzz targets). Any
# sanitizer report fails its test. Extra arguments go to ctest (e.g. -R cli_).
#   scripts/sanitize.sh [ctest options...]
# FTNAV_SANITIZE_JOBS sets the build parallelism (default 2).
set -euo pipefail
cd "$(dirname "$0")/.."
cmake --preset asan >/dev/null
cmake --build --preset asan -j"${FTNAV_SANITIZE_JOBS:-2}" >/dev/null
ctest --preset asan "$@"
