"""ctest python_pip_install (label packaging): `pip install` of the source tree works.

    /usr/bin/python3 python/tests/pip_install_check.py SOURCE_DIR [FTNAV_EXE]

In a fresh temporary directory: copies the source tree (without build/ and .git, so the
check neither reads nor leaves build files in the tree), makes a venv with
`/usr/bin/python3 -m venv --system-site-packages`, runs
`pip install --no-index --no-build-isolation` of the copy into it (CMake's parallelism:
CMAKE_BUILD_PARALLEL_LEVEL, 2 unless set), and then, from a directory outside the source
tree and without PYTHONPATH: a short Simulation run through `import ftnav`,
`python -m ftnav --help`, and every SOURCE_DIR/examples/python/*.py, each in an empty
directory of its own with MPLBACKEND=Agg (and FTNAV_EXE, the built tool, when given). Each
must exit 0. Prints how long each step took.
"""

import glob
import os
import shutil
import subprocess
import sys
import tempfile
import time

IMPORT_CHECK = r"""
import numpy as np, ftnav, _ftnav
assert "site-packages" in ftnav.__file__ and "site-packages" in _ftnav.__file__, (ftnav.__file__, _ftnav.__file__)
sc = ftnav.scenario_from_arrays(np.array([[-5.0, 0], [5, 0]]), np.array([[5.0, 0.5], [-5, -0.5]]),
                                R=20.0, k1=10.0, dt=1e-2, t_end=5.0, fence=False)
sim = ftnav.Simulation(sc)
assert sim.run() > 0 and np.isfinite(sim.x).all()
import ftnav.plot, ftnav.view, ftnav.rundir
print("import ftnav: ok,", ftnav.__file__, "steps", sim.steps, "t", sim.t)
"""


def step(what, cmd, **kw):
    t0 = time.monotonic()
    print("pip_install_check: " + what + ": " + " ".join(cmd), flush=True)
    rc = subprocess.call(cmd, **kw)
    print("pip_install_check: %s: exit %d after %.1f s" % (what, rc, time.monotonic() - t0),
          flush=True)
    if rc != 0:
        sys.exit("pip_install_check: %s failed (exit %d)" % (what, rc))


def main():
    source = os.path.abspath(sys.argv[1])
    exe = sys.argv[2] if len(sys.argv) > 2 else ""
    t0 = time.monotonic()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env.setdefault("CMAKE_BUILD_PARALLEL_LEVEL", "2")
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    with tempfile.TemporaryDirectory(prefix="ftnav-pip-") as tmp:
        src = os.path.join(tmp, "src")
        shutil.copytree(source, src, symlinks=True, ignore=shutil.ignore_patterns(
            ".git", "build", "out", "__pycache__", "*.egg-info"))
        venv = os.path.join(tmp, "venv")
        step("venv", ["/usr/bin/python3", "-m", "venv", "--system-site-packages", venv], env=env)
        python = os.path.join(venv, "bin", "python")
        env["PATH"] = os.path.join(venv, "bin") + os.pathsep + env.get("PATH", "")
        env["CMAKE"] = os.environ.get("CMAKE", "cmake")
        step("pip install", [python, "-m", "pip", "install", "--no-index", "--no-build-isolation",
                             src], env=env, cwd=tmp)
        shutil.rmtree(src)  # from here on, the installed package only
        run_env = dict(env, MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1")
        if exe:
            run_env["FTNAV_EXE"] = exe
        work = os.path.join(tmp, "run")
        os.mkdir(work)
        step("import", [python, "-c", IMPORT_CHECK], env=run_env, cwd=work)
        step("python -m ftnav --help", [python, "-m", "ftnav", "--help"], env=run_env, cwd=work)
        examples = sorted(glob.glob(os.path.join(source, "examples", "python", "*.py")))
        for path in examples:
            d = os.path.join(tmp, "example-" + os.path.basename(path)[:-3])
            os.mkdir(d)
            step("example " + os.path.relpath(path, source), [python, path], env=run_env, cwd=d)
    print("pip_install_check: ok: pip install, import, python -m ftnav and %d example(s) in "
          "%.1f s" % (len(examples), time.monotonic() - t0))


if __name__ == "__main__":
    main()
