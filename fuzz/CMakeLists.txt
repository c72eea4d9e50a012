# libFuzzer target over the scenario reader: scripts/fuzz.sh builds and runs it
# (docs/reliability.md). Needs clang: -fsanitize=fuzzer is a clang option.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "FTNAV_BUILD_FUZZ needs clang (e.g. -DCMAKE_CXX_COMPILER=clang++-14), "
                      "not ${CMAKE_CXX_COMPILER_ID}")
endif()

# Only the reader's own sources, compiled into the target (instrumented through
# CMAKE_CXX_FLAGS, which scripts/fuzz.sh sets to -fsanitize=fuzzer-no-link,address,undefined):
# a rebuild after a change elsewhere in the library is then a few files, and an execution does
# not pay for code it never runs.
set(FTNAV_READER_SOURCES scenario_io.cpp scenario_write.cpp error.cpp fence.cpp generators.cpp neighbors.cpp
                          world_io.cpp routing.cpp obstacle_map.cpp obstacle_grid.cpp events_io.cpp memory.cpp)
list(TRANSFORM FTNAV_READER_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/src/)
add_executable(scenario_fuzz scenario_fuzz.cpp ${FTNAV_READER_SOURCES})
target_include_directories(scenario_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(scenario_fuzz PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json)
target_compile_features(scenario_fuzz PRIVATE cxx_std_20)
target_compile_options(scenario_fuzz PRIVATE -fsanitize=fuzzer,address,undefined -Wall -Wextra)
target_link_options(scenario_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
