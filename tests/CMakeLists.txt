find_package(GTest REQUIRED)
include(GoogleTest)

# ftnav_add_test(NAME source...): a GoogleTest executable linked to the library, registered
# with ctest test by test. FTNAV_EXE and FTNAV_SOURCE_DIR are given to the tests that run the
# command-line tool or read the repository's files.
function(ftnav_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE ftnav::ftnav GTest::gtest_main)
  # src/: the private headers (grid, solvers), tested directly
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(${name} PRIVATE
    FTNAV_EXE="$<TARGET_FILE:ftnav>" FTNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # -O1 in Release and RelWithDebInfo (the asan preset): a test's own code needs no more (the
  # library it tests keeps its flags), and compiles in less time (lbf_test.cpp: 23.5 -> 17.6 s
  # in Release; under the sanitizers with line tables only, -g1, 72 -> 37 s)
  target_compile_options(${name} PRIVATE -Wall -Wextra $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict> $<$<CONFIG:Release,RelWithDebInfo>:-O1>)
  if(TARGET ftnav)
    add_dependencies(${name} ftnav)
  endif()
  # one precompiled header for every test (their flags are the same): GoogleTest, json, Eigen,
  # built with the first test and reused by the others
  if(FTNAV_PCH)
    get_property(owner GLOBAL PROPERTY FTNAV_TEST_PCH_OWNER)
    if(owner)
      target_precompile_headers(${name} REUSE_FROM ${owner})
    else()
      target_precompile_headers(${name} PRIVATE <gtest/gtest.h> <nlohmann/json.hpp> <Eigen/Dense>)
      set_property(GLOBAL PROPERTY FTNAV_TEST_PCH_OWNER ${name})
    endif()
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

file(GLOB FTNAV_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(src IN LISTS FTNAV_TEST_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  ftnav_add_test(${name} ${src})
endforeach()

# the installed CMake package works for a downstream project
add_test(NAME installed_package_downstream
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/downstream -P ${CMAKE_CURRENT_SOURCE_DIR}/downstream/check.cmake)
# label "packaging": the asan preset skips it (an instrumented libftnav.a does not link into the
# uninstrumented downstream project; docs/reliability.md)
set_tests_properties(installed_package_downstream PROPERTIES TIMEOUT 300 LABELS packaging)

# the golden test: fingerprints of a fixed set of runs (tests/golden/golden.py; after an
# intended change of results: /usr/bin/python3 tests/golden/golden.py build/release/apps/ftnav --update)
find_program(FTNAV_GOLDEN_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(FTNAV_GOLDEN_PYTHON AND TARGET ftnav)
  add_test(NAME golden COMMAND ${FTNAV_GOLDEN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/golden/golden.py $<TARGET_FILE:ftnav>)
  set_tests_properties(golden PROPERTIES TIMEOUT 300)
  # the hostile sweep (tests/hostile/hostile.py, docs/reliability.md): every class of bad input
  # and situation tried, each case against its promise; no ulimit -v under the sanitizers (their
  # shadow memory is address space)
  set(_hostile_args $<TARGET_FILE:ftnav>)
  if(CMAKE_CXX_FLAGS MATCHES "-fsanitize")
    list(APPEND _hostile_args --no-limits)
  endif()
  add_test(NAME hostile_sweep COMMAND ${FTNAV_GOLDEN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/hostile/hostile.py ${_hostile_args})
  set_tests_properties(hostile_sweep PROPERTIES TIMEOUT 600)
  # ftnav under mpirun (tests/mpi/mpi_test.py, docs/scale-out.md), one ctest per check. Built
  # without MPI, the checks under mpirun are skipped (77) with a message and the refusal to run
  # as K copies is checked; with MPI but no mpirun on the machine, skipped too
  set(_mpi_checks suite_circle suite_paper compare_3d run_split run_split_dense run_split_threads run_split_rebalanced run_refuses bad_input
                  one_process_commands other_build rank_dies run_rank_dies
                  no_mpi_refuses_copies)
  if(FTNAV_HAVE_MPI)
    set(_mpi ON)
  else()
    set(_mpi OFF)
  endif()
  foreach(check IN LISTS _mpi_checks)
    add_test(NAME mpi_${check} COMMAND ${FTNAV_GOLDEN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/mpi/mpi_test.py
                                       $<TARGET_FILE:ftnav> --mpi ${_mpi} --only ${check})
    set_tests_properties(mpi_${check} PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77 LABELS mpi)
  endforeach()
endif()
