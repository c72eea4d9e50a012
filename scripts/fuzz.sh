#!/usr/bin/env bash
# Fuzzes with libFuzzer (fuzz/, docs/reliability.md), each target for SECONDS (default 60):
#   scenario  the scenario reader (fuzz/scenario_fuzz.cpp)
#   set       the --set parser on fixed base documents (fuzz/set_fuzz.cpp)
#   verify    ftnav verify's reader and checks (fuzz/verify_fuzz.cpp)
# Configures a clang build with address and undefined-behaviour sanitizers in build/fuzz (or
# uses FTNAV_FUZZ_BUILD_DIR if it is configured with them, as build/asan is), builds the targets and runs each on a copy of its seed corpus fuzz/corpus/<target> (new
# inputs found go to build/fuzz/corpus/<target>, the seeds stay as they are). A crash, leak or
# hang leaves its input in build/fuzz/artifacts/ and exits non-zero.
#   scripts/fuzz.sh [SECONDS] [extra libFuzzer options...]
# Environment: FTNAV_FUZZ_TARGETS (default "scenario set verify"), FTNAV_FUZZ_BUILD_DIR
# (default build/fuzz), CXX (default clang++-14 or clang++), FTNAV_FUZZ_JOBS (build
# parallelism, default 2).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
shift || true
build="${FTNAV_FUZZ_BUILD_DIR:-build/fuzz}"
targets="${FTNAV_FUZZ_TARGETS:-scenario set verify}"
cxx="${CXX:-$(command -v clang++-14 || command -v clang++)}"
flags="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g1"

# a build directory already configured with the fuzz targets (the asan preset's build/asan, which
# scripts/test.sh passes) is only brought up to date; any other is configured here
if ! grep -qs '^FTNAV_BUILD_FUZZ:BOOL=ON' "$build/CMakeCache.txt"; then
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$cxx" \
    -DCMAKE_CXX_FLAGS="$flags" -DFTNAV_BUILD_FUZZ=ON -DFTNAV_BUILD_TESTS=OFF \
    -DFTNAV_BUILD_APPS=OFF -DFTNAV_BUILD_PYTHON=OFF -DFTNAV_BUILD_BENCH=OFF -DFTNAV_MPI=OFF >/dev/null
fi
names=()
for t in $targets; do names+=("${t}_fuzz"); done
cmake --build "$build" -j"${FTNAV_FUZZ_JOBS:-2}" --target "${names[@]}" >/dev/null

export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export ASAN_OPTIONS="detect_leaks=1"
for t in $targets; do
  case "$t" in
    scenario) max_len=4096 dict=fuzz/scenario.dict ;;
    set) max_len=1024 dict=fuzz/set.dict ;;
    verify) max_len=16384 dict=fuzz/verify.dict ;;
    *) echo "fuzz.sh: unknown target '$t' (scenario, set, verify)" >&2; exit 2 ;;
  esac
  mkdir -p "$build/corpus/$t" "$build/artifacts"
  echo "== fuzzing $t for $seconds s"
  "$build/fuzz/${t}_fuzz" "$build/corpus/$t" "fuzz/corpus/$t" \
    -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len="$max_len" \
    -dict="$dict" -artifact_prefix="$build/artifacts/$t-" -print_final_stats=1 "$@"
done
