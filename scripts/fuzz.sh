#!/usr/bin/env bash
# Fuzzes the scenario reader (fuzz/scenario_fuzz.cpp) with libFuzzer for SECONDS (default 60):
# configures a clang build with address and undefined-behaviour sanitizers in build/fuzz,
# builds the target and runs it on a copy of the seed corpus fuzz/corpus (new inputs found go
# to build/fuzz/corpus, the seeds stay as they are). A crash, leak or hang leaves its input in
# build/fuzz/artifacts/ and exits non-zero.
#   scripts/fuzz.sh [SECONDS] [extra libFuzzer options...]
# Environment: FTNAV_FUZZ_BUILD_DIR (default build/fuzz), CXX (default clang++-14 or clang++),
# FTNAV_FUZZ_JOBS (build parallelism, default 2).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
shift || true
build="${FTNAV_FUZZ_BUILD_DIR:-build/fuzz}"
cxx="${CXX:-$(command -v clang++-14 || command -v clang++)}"
flags="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g"

cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_CXX_FLAGS="$flags" -DFTNAV_BUILD_FUZZ=ON -DFTNAV_BUILD_TESTS=OFF \
  -DFTNAV_BUILD_APPS=OFF -DFTNAV_BUILD_PYTHON=OFF -DFTNAV_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" -j"${FTNAV_FUZZ_JOBS:-2}" --target scenario_fuzz >/dev/null

mkdir -p "$build/corpus" "$build/artifacts"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export ASAN_OPTIONS="detect_leaks=1"
"$build/fuzz/scenario_fuzz" "$build/corpus" fuzz/corpus \
  -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=4096 \
  -dict=fuzz/scenario.dict -artifact_prefix="$build/artifacts/" -print_final_stats=1 "$@"
