# The Python package ftnav: the pybind11 module _ftnav, the figures (ftnav.plot) and the
# viewer (ftnav.view). Built against Debian's /usr/bin/python3, whose site packages hold
# numpy, matplotlib, pytest and pybind11.
#
# From the build tree:  PYTHONPATH=<build>/python:<source>/python /usr/bin/python3
# pip (setup.py drives this file: Release, the library and _ftnav only):
#   /usr/bin/python3 -m venv --system-site-packages V
#   V/bin/pip install --no-index --no-build-isolation <source>
# cmake --install: the package and _ftnav go to <prefix>/${FTNAV_PYTHON_INSTALL_DIR}, the
#   interpreter's own site directory for the configured prefix (cmake/python_install_dir.cmake),
#   so `import ftnav` needs no PYTHONPATH; installed elsewhere, the install prints the
#   PYTHONPATH to set. The package (plot, view) is installed even without the compiled module.
option(FTNAV_REQUIRE_PYTHON_MODULE "Fail (not skip) when _ftnav cannot be built (setup.py)" OFF)
install(DIRECTORY ftnav DESTINATION ${FTNAV_PYTHON_INSTALL_DIR} PATTERN "__pycache__" EXCLUDE)
# one line when the installed package is not where the interpreter looks
install(CODE "
  set(_dir \"\${CMAKE_INSTALL_PREFIX}/${FTNAV_PYTHON_INSTALL_DIR}\")
  execute_process(COMMAND \"${Python3_EXECUTABLE}\" -c
    \"import os, sys; sys.exit(os.path.normpath(sys.argv[1]) not in map(os.path.normpath, sys.path))\"
    \"\${_dir}\" RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
  if(NOT _rc EQUAL 0)
    message(STATUS \"ftnav: ${Python3_EXECUTABLE} does not search \${_dir}: set PYTHONPATH=\${_dir} to import ftnav\")
  endif()")

find_package(Python3 COMPONENTS Interpreter Development)
if(Python3_FOUND)
  # with Python3 found first, pybind11 builds for that interpreter (its "new" FindPython mode)
  find_package(pybind11 CONFIG QUIET
               HINTS /usr/lib/python3/dist-packages/pybind11/share/cmake/pybind11)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  if(FTNAV_REQUIRE_PYTHON_MODULE)
    set(_ftnav_level FATAL_ERROR)
  else()
    set(_ftnav_level STATUS)
  endif()
  message(${_ftnav_level} "ftnav: Python module not built (needs Python3 Interpreter+Development at "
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

# installed next to the package, so one directory on the path finds both
install(TARGETS _ftnav LIBRARY DESTINATION ${FTNAV_PYTHON_INSTALL_DIR})

# tests: pytest with the built module and the source package on the path
if(FTNAV_BUILD_TESTS)
  set(_ftnav_pyenv
      "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}:${CMAKE_CURRENT_SOURCE_DIR}"
      "FTNAV_EXE=$<TARGET_FILE:ftnav>"
      "PYTHONDONTWRITEBYTECODE=1"
      "MPLBACKEND=Agg")
  # python/tests/test_<name>.py as ctest python_<name>
  set(_ftnav_pytests module plot edits safety_filter examples rundir_events)
  foreach(t IN LISTS _ftnav_pytests)
    add_test(NAME python_${t}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_${t}.py)
    set_tests_properties(python_${t} PROPERTIES ENVIRONMENT "${_ftnav_pyenv}" TIMEOUT 300)
  endforeach()
  # `pip install` of the source tree into a fresh venv, then import ftnav, python -m ftnav and
  # examples/python/*.py from outside the tree (python/tests/pip_install_check.py). It builds
  # the library and _ftnav once more (Release, CMAKE_BUILD_PARALLEL_LEVEL=2): 3 minutes or so.
  # Label "packaging": the asan preset skips it.
  add_test(NAME python_pip_install
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/pip_install_check.py
                   ${PROJECT_SOURCE_DIR} $<TARGET_FILE:ftnav>)
  set_tests_properties(python_pip_install PROPERTIES LABELS packaging TIMEOUT 1500
                       ENVIRONMENT "CMAKE_BUILD_PARALLEL_LEVEL=2;CMAKE=${CMAKE_COMMAND}")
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
