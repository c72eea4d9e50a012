# The Python package ftnav: the pybind11 module _ftnav, the figures (ftnav.plot) and the
# viewer (ftnav.view). Built against Debian's /usr/bin/python3, whose site packages hold
# numpy, matplotlib, pytest and pybind11.
#
# Use from the build tree:  PYTHONPATH=<build>/python:<source>/python /usr/bin/python3
# After install:            PYTHONPATH=<prefix>/share/ftnav/python /usr/bin/python3
# the package (plot, view) is installed even without the compiled module
set(FTNAV_PYTHON_INSTALL_DIR ${CMAKE_INSTALL_DATADIR}/ftnav/python)
install(DIRECTORY ftnav DESTINATION ${FTNAV_PYTHON_INSTALL_DIR} PATTERN "__pycache__" EXCLUDE)

set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python used for the ftnav module")
find_package(Python3 COMPONENTS Interpreter Development)
if(Python3_FOUND)
  # with Python3 found first, pybind11 builds for that interpreter (its "new" FindPython mode)
  find_package(pybind11 CONFIG QUIET
               HINTS /usr/lib/python3/dist-packages/pybind11/share/cmake/pybind11)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "ftnav: Python module not built (needs Python3 Interpreter+Development at "
                 "${Python3_EXECUTABLE} and pybind11: apt-get install python3-dev pybind11-dev); "
                 "`ftnav plot` and `ftnav view` still work with python3-matplotlib")
  return()
endif()
message(STATUS "ftnav: Python module _ftnav for ${Python3_EXECUTABLE} (${Python3_VERSION}), "
               "pybind11 ${pybind11_VERSION}")

pybind11_add_module(_ftnav MODULE src/module.cpp src/safety_filter_binding.cpp)
target_link_libraries(_ftnav PRIVATE ftnav::ftnav)
target_include_directories(_ftnav PRIVATE ${PROJECT_SOURCE_DIR}/src)  # the grid, for nearest()
target_compile_options(_ftnav PRIVATE -Wall -Wextra)
set_target_properties(_ftnav PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# installed next to the package, so one PYTHONPATH entry finds both
install(TARGETS _ftnav LIBRARY DESTINATION ${FTNAV_PYTHON_INSTALL_DIR})

# tests: pytest with the built module and the source package on the path
if(FTNAV_BUILD_TESTS)
  set(_ftnav_pyenv
      "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}:${CMAKE_CURRENT_SOURCE_DIR}"
      "FTNAV_EXE=$<TARGET_FILE:ftnav>"
      "PYTHONDONTWRITEBYTECODE=1"
      "MPLBACKEND=Agg")
  add_test(NAME python_module
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_module.py)
  add_test(NAME python_plot
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_plot.py)
  add_test(NAME python_safety_filter
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_safety_filter.py)
  add_test(NAME python_examples
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_examples.py)
  set_tests_properties(python_module python_plot python_safety_filter python_examples PROPERTIES ENVIRONMENT "${_ftnav_pyenv}" TIMEOUT 300)
  if(EXISTS /usr/bin/chromium)
    add_test(NAME python_viewer_chromium
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                     ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_view.py)
    set_tests_properties(python_viewer_chromium PROPERTIES
                         ENVIRONMENT "${_ftnav_pyenv};FTNAV_CHROMIUM=/usr/bin/chromium" TIMEOUT 300)
  else()
    message(STATUS "ftnav: viewer browser test not registered (no /usr/bin/chromium; "
                   "apt-get install chromium)")
  endif()
endif()
