#!/usr/bin/env bash
# The README's test command: set up a fresh Debian 12 machine, build, run every test; then the
# whole suite again under ASan+UBSan (scripts/sanitize.sh, build/asan) and 40 s of fuzzing each
# of the scenario reader, the --set parser and verify's reader (scripts/fuzz.sh, build/fuzz);
# docs/reliability.md.
# FTNAV_QUICK=1 skips the sanitizer suite and the fuzz run (the Release build and tests only).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
ctest --preset release
if [ "${FTNAV_QUICK:-0}" != 1 ]; then
  scripts/sanitize.sh
  scripts/fuzz.sh 40
fi
