"""The compiled module _ftnav for `pip install .` (pyproject.toml has the rest).

setuptools' build_ext runs CMake on this source tree with the Release configuration and only
what the module needs (the library and the target _ftnav: no apps, tests or benchmarks), for
the interpreter that runs pip, and copies the module into the wheel. The CMake build directory
is setuptools' build_temp (build/temp.*), so a second `pip install .` rebuilds incrementally.

The build's parallelism is CMake's own: the environment variable CMAKE_BUILD_PARALLEL_LEVEL
(unset: one job). FTNAV_CMAKE_ARGS adds arguments to the CMake configure step (split on
spaces), e.g. FTNAV_CMAKE_ARGS="-G Ninja"; CMAKE names the cmake to run (default: on PATH).
"""

import os
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = os.path.dirname(os.path.abspath(__file__))


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build_dir = os.path.abspath(os.path.join(self.build_temp, "cmake"))
        os.makedirs(build_dir, exist_ok=True)
        cmake = os.environ.get("CMAKE") or "cmake"
        configure = [
            cmake, "-S", HERE, "-B", build_dir,
            "-DCMAKE_BUILD_TYPE=Release",
            "-DFTNAV_BUILD_TESTS=OFF", "-DFTNAV_BUILD_APPS=OFF", "-DFTNAV_BUILD_BENCH=OFF",
            "-DFTNAV_BUILD_FUZZ=OFF", "-DFTNAV_BUILD_PYTHON=ON",
            # the module is for the interpreter that builds it (a venv's python is fine: it
            # shares the ABI and the headers of the interpreter it was made from)
            "-DPython3_EXECUTABLE=" + sys.executable,
            "-DFTNAV_REQUIRE_PYTHON_MODULE=ON",
        ] + os.environ.get("FTNAV_CMAKE_ARGS", "").split()
        try:
            import pybind11  # Debian's python3-pybind11, seen through --system-site-packages
            configure.append("-Dpybind11_DIR=" + pybind11.get_cmake_dir())
        except ImportError:
            pass  # pybind11-dev's /usr/lib/cmake/pybind11
        subprocess.check_call(configure)
        subprocess.check_call([cmake, "--build", build_dir, "--target", "_ftnav"])
        built = [f for f in os.listdir(os.path.join(build_dir, "python"))
                 if f.startswith("_ftnav.") and f.endswith(".so")]
        if len(built) != 1:
            raise RuntimeError("ftnav: expected one _ftnav*.so in %s/python, found %s"
                               % (build_dir, built))
        dest = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(dest) or ".", exist_ok=True)
        shutil.copyfile(os.path.join(build_dir, "python", built[0]), dest)


setup(packages=["ftnav"], package_dir={"": "python"},
      package_data={"ftnav": ["view.html", "view.js"]},
      ext_modules=[Extension("_ftnav", sources=[])], cmdclass={"build_ext": CMakeBuild})
