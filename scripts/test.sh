#!/usr/bin/env bash
# The README's test command: set up a fresh Debian 12 machine, build, run every test; then the
# whole suite again under ASan+UBSan (scripts/sanitize.sh, build/asan, clang) and 40 s of fuzzing
# each of the scenario reader, the --set parser and verify's reader (scripts/fuzz.sh, with the
# fuzz targets build/asan already holds); docs/reliability.md.
# FTNAV_QUICK=1 skips the sanitizer suite and the fuzz run (the Release build and tests only).
set -euo pipefail
cd "$(dirname "$0")/.."
stage() { echo "== $1 (at ${SECONDS} s)"; }
stage setup; scripts/setup.sh
stage "Release build"; scripts/build.sh
stage "Release tests"; ctest --preset release
if [ "${FTNAV_QUICK:-0}" != 1 ]; then
  stage "ASan+UBSan build and tests"; scripts/sanitize.sh
  stage fuzzing; FTNAV_FUZZ_BUILD_DIR=build/asan scripts/fuzz.sh 40
fi
stage done
