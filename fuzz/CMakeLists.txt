# libFuzzer targets (docs/reliability.md), built and run by scripts/fuzz.sh:
#   scenario_fuzz  the scenario reader (a document, then --set settings)
#   set_fuzz       the --set parser and its naming of overrides, on fixed base documents
#   verify_fuzz    ftnav verify's reader and checks (scenario.json, summary.json, trajectory.csv)
# Needs clang: -fsanitize=fuzzer is a clang option.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "FTNAV_BUILD_FUZZ needs clang (e.g. -DCMAKE_CXX_COMPILER=clang++-14), "
                      "not ${CMAKE_CXX_COMPILER_ID}")
endif()

# Beside the tests (the asan preset: clang, CMAKE_CXX_FLAGS with
# -fsanitize=fuzzer-no-link,address,undefined) the targets link the library the sanitized tests
# use, so it is compiled once for both. Alone (scripts/fuzz.sh's own build/fuzz), only the
# sources each target runs are compiled into it: a rebuild after a change elsewhere in the
# library is then a few files.

# The sources each target runs: compiled into it alone, and given coverage counters in the asan
# preset by fuzz/coverage-allowlist.txt, which must list every one of them (checked here).
set(FTNAV_READER_SOURCES scenario_io.cpp scenario_write.cpp error.cpp fence.cpp generators.cpp
                         neighbors.cpp world_io.cpp routing.cpp obstacle_map.cpp obstacle_grid.cpp
                         events_io.cpp memory.cpp)
set(FTNAV_SET_SOURCES resolve.cpp)
set(FTNAV_VERIFY_SOURCES verify.cpp verify_world.cpp run_dir.cpp sha256.cpp temp_files.cpp output.cpp)
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/coverage-allowlist.txt FTNAV_COVERED REGEX "^src:")
foreach(source IN LISTS FTNAV_READER_SOURCES FTNAV_SET_SOURCES FTNAV_VERIFY_SOURCES)
  if(NOT "src:*/src/${source}" IN_LIST FTNAV_COVERED)
    message(FATAL_ERROR "fuzz/coverage-allowlist.txt: no line src:*/src/${source}, a source the fuzz "
                        "targets run (fuzz/CMakeLists.txt): its code would get no coverage counters")
  endif()
endforeach()

if(FTNAV_BUILD_TESTS)
  add_library(ftnav_fuzz_reader INTERFACE)
  target_link_libraries(ftnav_fuzz_reader INTERFACE ftnav_core)
  target_include_directories(ftnav_fuzz_reader INTERFACE ${PROJECT_SOURCE_DIR}/src)
  set(FTNAV_SET_SOURCES)
  set(FTNAV_VERIFY_SOURCES)
else()
  list(TRANSFORM FTNAV_READER_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/src/)
  list(TRANSFORM FTNAV_SET_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/src/)
  list(TRANSFORM FTNAV_VERIFY_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/src/)
  add_library(ftnav_fuzz_reader OBJECT ${FTNAV_READER_SOURCES})
  target_include_directories(ftnav_fuzz_reader PUBLIC ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(ftnav_fuzz_reader PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
  target_compile_features(ftnav_fuzz_reader PUBLIC cxx_std_20)
  if(FTNAV_PCH)
    target_precompile_headers(ftnav_fuzz_reader PRIVATE <nlohmann/json.hpp> <Eigen/Dense>)
  endif()
endif()

function(ftnav_fuzz_target name)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_link_libraries(${name} PRIVATE ftnav_fuzz_reader)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -Wall -Wextra)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endfunction()

ftnav_fuzz_target(scenario_fuzz)
ftnav_fuzz_target(set_fuzz ${FTNAV_SET_SOURCES})
ftnav_fuzz_target(verify_fuzz ${FTNAV_VERIFY_SOURCES})
