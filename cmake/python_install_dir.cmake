# FTNAV_PYTHON_INSTALL_DIR: where `cmake --install` puts the Python package ftnav and the
# compiled module _ftnav (python/CMakeLists.txt), relative to the prefix; the installed
# `ftnav plot` and `ftnav view` look for the package there too (apps/CMakeLists.txt).
# The default is the first of these that ${Python3_EXECUTABLE} searches for the configured
# CMAKE_INSTALL_PREFIX, else the first:
#   lib/pythonX.Y/site-packages   (a venv, a non-Debian Python, ~/.local)
#   lib/python3/dist-packages     (Debian, prefix /usr)
#   lib/pythonX.Y/dist-packages   (Debian, prefix /usr/local: CMake's default)
# When the installed directory is not on that interpreter's path (another --prefix at install
# time), the install prints one line with the PYTHONPATH to set.
set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python used for the ftnav module")
if(NOT DEFINED CACHE{FTNAV_PYTHON_INSTALL_DIR})
  set(_ftnav_pydir "")
  if(EXISTS "${Python3_EXECUTABLE}")
    execute_process(
      COMMAND "${Python3_EXECUTABLE}" -c [=[
import os, sys, sysconfig
prefix = sys.argv[1]
v = sysconfig.get_python_version()
dirs = ["lib/python%s/site-packages" % v, "lib/python3/dist-packages", "lib/python%s/dist-packages" % v]
path = {os.path.normpath(p) for p in sys.path}
print(next((d for d in dirs if os.path.normpath(os.path.join(prefix, d)) in path), dirs[0]))
]=] "${CMAKE_INSTALL_PREFIX}"
      OUTPUT_VARIABLE _ftnav_pydir OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _ftnav_rc)
    if(NOT _ftnav_rc EQUAL 0)
      set(_ftnav_pydir "")
    endif()
  endif()
  if(_ftnav_pydir STREQUAL "")
    set(_ftnav_pydir share/ftnav/python)  # no interpreter to ask: needs PYTHONPATH
  endif()
  set(FTNAV_PYTHON_INSTALL_DIR "${_ftnav_pydir}" CACHE STRING
      "Where the Python package ftnav and _ftnav are installed, relative to the prefix")
endif()
