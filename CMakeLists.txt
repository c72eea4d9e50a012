cmake_minimum_required(VERSION 3.25)
project(ftnav VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Finite-time motion planning of multi-agent systems with collision avoidance")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FTNAV_BUILD_TESTS "Build the tests" ON)
option(FTNAV_BUILD_APPS "Build the ftnav command-line tool" ON)
option(FTNAV_BUILD_BENCH "Build the Google Benchmark target ftnav_bench (bench/)" ON)
option(FTNAV_BUILD_PYTHON "Build the Python module _ftnav (pybind11) and its tests" ON)
option(FTNAV_MPI "Spread `ftnav suite` over MPI ranks (mpirun) when Open MPI is found" ON)
option(FTNAV_PCH "Precompile the header libraries most sources include (nlohmann/json, Eigen, GoogleTest, CLI11): about a third of every build's compile time" ON)
option(FTNAV_BUILD_FUZZ "Build the libFuzzer targets over the scenario reader, --set and verify (clang only; scripts/fuzz.sh)" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)

# Open MPI for `mpirun -np K ftnav suite` (src/mpi/, docs/scale-out.md): FTNAV_HAVE_MPI when found
set(FTNAV_HAVE_MPI OFF)
if(FTNAV_MPI)
  set(MPI_CXX_SKIP_MPICXX ON)  # the C API only, not the deprecated C++ bindings
  find_package(MPI COMPONENTS CXX)
  set(FTNAV_HAVE_MPI ${MPI_CXX_FOUND})
endif()

include(GNUInstallDirs)
include(cmake/python_install_dir.cmake)  # FTNAV_PYTHON_INSTALL_DIR (python/, apps/)
add_subdirectory(src)
add_subdirectory(examples)
if(FTNAV_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(FTNAV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FTNAV_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(FTNAV_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(FTNAV_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()

# --- install and export the CMake package ftnav::ftnav -------------------------------------
include(CMakePackageConfigHelpers)
install(DIRECTORY include/ftnav DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT ftnavTargets NAMESPACE ftnav:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ftnav)
configure_package_config_file(cmake/ftnavConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/ftnavConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ftnav)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/ftnavConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/ftnavConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/ftnavConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ftnav)
