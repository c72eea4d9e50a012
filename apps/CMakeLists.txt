find_package(CLI11 REQUIRED)
add_executable(ftnav
  ftnav/main.cpp
  ftnav/input.cpp
  ftnav/cmd_run.cpp
  ftnav/cmd_scenarios.cpp
  ftnav/cmd_suite.cpp
  ftnav/cmd_bench.cpp
  ftnav/cmd_verify.cpp
  ftnav/cmd_plot.cpp)
# where `ftnav plot` and `ftnav view` find the Python package (cmd_plot.cpp)
set_source_files_properties(ftnav/cmd_plot.cpp PROPERTIES COMPILE_DEFINITIONS
  "FTNAV_PYTHON_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}/python\";FTNAV_PYTHON_BUILD_DIR=\"${PROJECT_BINARY_DIR}/python\";FTNAV_PYTHON_INSTALL_DIR=\"${FTNAV_PYTHON_INSTALL_DIR}\"")
target_link_libraries(ftnav PRIVATE ftnav::ftnav ftnav_cluster CLI11::CLI11)
target_compile_options(ftnav PRIVATE -Wall -Wextra -Wpedantic)
if(FTNAV_PCH)
  target_precompile_headers(ftnav PRIVATE <CLI/CLI.hpp> <nlohmann/json.hpp> <Eigen/Dense>)
endif()
install(TARGETS ftnav RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# what `ftnav bench` prints beside its figures (cmd_bench.cpp): version, build type and flags
find_package(OpenMP REQUIRED)
string(TOUPPER "${CMAKE_BUILD_TYPE}" FTNAV_BUILD_TYPE_UPPER)
set(FTNAV_BENCH_FLAGS "${CMAKE_BUILD_TYPE} ${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${FTNAV_BUILD_TYPE_UPPER}} $<JOIN:$<TARGET_PROPERTY:ftnav_core,COMPILE_OPTIONS>, > ${OpenMP_CXX_FLAGS}")
set_source_files_properties(ftnav/cmd_bench.cpp PROPERTIES COMPILE_DEFINITIONS
  "FTNAV_VERSION=\"${PROJECT_VERSION}\";FTNAV_BUILD_FLAGS=\"${FTNAV_BENCH_FLAGS}\"")
