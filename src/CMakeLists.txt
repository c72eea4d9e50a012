file(GLOB FTNAV_SCENARIO_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenarios/*.json)
string(REPLACE ";" "|" FTNAV_SCENARIO_LIST "${FTNAV_SCENARIO_FILES}")
set(FTNAV_EMBEDDED ${CMAKE_CURRENT_BINARY_DIR}/embedded_scenarios.cpp)
add_custom_command(
  OUTPUT ${FTNAV_EMBEDDED}
  COMMAND ${CMAKE_COMMAND} -DOUT=${FTNAV_EMBEDDED} "-DFILES=${FTNAV_SCENARIO_LIST}"
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_scenarios.cmake
  DEPENDS ${FTNAV_SCENARIO_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_scenarios.cmake
  COMMENT "Embedding built-in scenarios" VERBATIM)

# one file per controller under controllers/: each defines ControllerInfo controller_<stem>(),
# listed here for the registry (src/controller_registry.cpp), so a new controller is one new file
file(GLOB FTNAV_CONTROLLER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/controllers/*.cpp)
set(FTNAV_CONTROLLER_LIST "")
foreach(src IN LISTS FTNAV_CONTROLLER_SOURCES)
  get_filename_component(stem ${src} NAME_WE)
  string(APPEND FTNAV_CONTROLLER_LIST "FTNAV_CONTROLLER(${stem})\n")
endforeach()
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/controller_list.inc CONTENT "${FTNAV_CONTROLLER_LIST}")
# the solvers the controllers share (programs, projections, orderings)
file(GLOB FTNAV_SOLVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/solvers/*.cpp)

add_library(ftnav_core
  builtin.cpp
  builtin_world.cpp
  controller_registry.cpp
  domain.cpp
  edit.cpp
  renumber.cpp
  error.cpp
  events_io.cpp
  fence.cpp
  generators.cpp
  memory.cpp
  neighbors.cpp
  obstacle_grid.cpp
  obstacle_map.cpp
  output.cpp
  pack.cpp
  resolve.cpp
  routing.cpp
  run_dir.cpp
  run_writer.cpp
  safety_filter.cpp
  scenario_io.cpp
  scenario_write.cpp
  sha256.cpp
  integrate.cpp
  simulation.cpp
  step.cpp
  step_check.cpp
  suite.cpp
  summary.cpp
  temp_files.cpp
  verify.cpp
  verify_world.cpp
  world_io.cpp
  ${FTNAV_CONTROLLER_SOURCES}
  ${FTNAV_SOLVER_SOURCES}
  ${FTNAV_EMBEDDED})
add_library(ftnav::ftnav ALIAS ftnav_core)
set_target_properties(ftnav_core PROPERTIES EXPORT_NAME ftnav OUTPUT_NAME ftnav
                                            POSITION_INDEPENDENT_CODE ON)
target_include_directories(ftnav_core
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
find_package(Threads REQUIRED)
find_package(Boost 1.74 REQUIRED)  # header-only: Odeint's Dormand-Prince stepper
find_package(OpenMP REQUIRED)      # the per-agent loops (src/parallel.hpp); gcc's libgomp
target_link_libraries(ftnav_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
                                  PRIVATE Boost::headers OpenMP::OpenMP_CXX)
target_compile_features(ftnav_core PUBLIC cxx_std_20)
# parsed once, not in each of the ~50 sources (option FTNAV_PCH; tests/ and apps/ have their own)
if(FTNAV_PCH)
  target_precompile_headers(ftnav_core PRIVATE <nlohmann/json.hpp> <Eigen/Dense>)
endif()
# no fused multiply-add contraction: results must not depend on how the compiler schedules
# (-Wno-restrict: GCC 12 false positive on std::string concatenation, GCC bug 105651)
target_compile_options(ftnav_core PRIVATE -Wall -Wextra -Wpedantic $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict> -ffp-contract=off)

install(TARGETS ftnav_core EXPORT ftnavTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

# The processes of one command (mpi/cluster.hpp): MPI ranks in a build with Open MPI, else a
# world of one. Apart from the library, so that it and the Python module never load MPI.
if(FTNAV_HAVE_MPI)  # the top CMakeLists.txt looked for it
  add_library(ftnav_cluster STATIC mpi/cluster_mpi.cpp)
  target_link_libraries(ftnav_cluster PUBLIC ftnav_core PRIVATE MPI::MPI_CXX)
  target_compile_definitions(ftnav_cluster PUBLIC FTNAV_HAVE_MPI=1)
  message(STATUS "ftnav: MPI ${MPI_CXX_VERSION}: mpirun -np K ftnav suite spreads over ranks")
else()
  add_library(ftnav_cluster STATIC mpi/cluster_single.cpp)
  target_link_libraries(ftnav_cluster PUBLIC ftnav_core)
  target_compile_definitions(ftnav_cluster PUBLIC FTNAV_HAVE_MPI=0)
  if(FTNAV_MPI)
    message(STATUS "ftnav: Open MPI not found (apt-get install libopenmpi-dev openmpi-bin): built for one process")
  endif()
endif()
target_include_directories(ftnav_cluster PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/mpi PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(ftnav_cluster PRIVATE -Wall -Wextra -Wpedantic)
