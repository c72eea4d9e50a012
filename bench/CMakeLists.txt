# Google Benchmark (Debian libbenchmark-dev): agent-steps per second of one step, per
# controller, scenario family and N (docs/performance.md). `ftnav bench` measures the same
# without the dependency and writes CSV; this target is for benchmark's own tooling
# (--benchmark_repetitions, --benchmark_format=json, compare.py).
find_package(benchmark REQUIRED)
add_executable(ftnav_bench bench_step.cpp)
target_link_libraries(ftnav_bench PRIVATE ftnav::ftnav benchmark::benchmark)
target_compile_options(ftnav_bench PRIVATE -Wall -Wextra)
find_package(OpenMP REQUIRED)
string(TOUPPER "${CMAKE_BUILD_TYPE}" FTNAV_BENCH_BUILD_TYPE)
target_compile_definitions(ftnav_bench PRIVATE
  FTNAV_VERSION="${PROJECT_VERSION}"
  FTNAV_BUILD_FLAGS="${CMAKE_BUILD_TYPE} ${CMAKE_CXX_FLAGS_${FTNAV_BENCH_BUILD_TYPE}} -ffp-contract=off ${OpenMP_CXX_FLAGS}")

# the safety filter (include/ftnav/safety_filter.hpp): agent-filters per second
add_executable(ftnav_bench_safety_filter bench_safety_filter.cpp)
target_link_libraries(ftnav_bench_safety_filter PRIVATE ftnav::ftnav benchmark::benchmark)
target_compile_options(ftnav_bench_safety_filter PRIVATE -Wall -Wextra)

# lbf under the caller's nominal: a new nominal and a step (docs/performance.md, "Safety filter")
add_executable(ftnav_bench_external_nominal bench_external_nominal.cpp)
target_link_libraries(ftnav_bench_external_nominal PRIVATE ftnav::ftnav benchmark::benchmark)
target_compile_options(ftnav_bench_external_nominal PRIVATE -Wall -Wextra)
