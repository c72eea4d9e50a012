# The examples (docs/cpp-api.md, docs/python.md), each run by ctest so that they stay true.
add_executable(step_loop cpp/step_loop.cpp)
target_link_libraries(step_loop PRIVATE ftnav::ftnav)
target_compile_options(step_loop PRIVATE -Wall -Wextra)
if(FTNAV_BUILD_TESTS)
  add_test(NAME example_step_loop COMMAND step_loop ${CMAKE_CURRENT_BINARY_DIR}/step_loop-run)
  set_tests_properties(example_step_loop PROPERTIES TIMEOUT 300)
endif()
