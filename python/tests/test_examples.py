"""The examples under examples/python run and pass their own checks."""

import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run_example(name, timeout=300):
    """Runs examples/python/<name> with this interpreter and environment (PYTHONPATH finds ftnav)."""
    return subprocess.run([sys.executable, os.path.join(ROOT, "examples", "python", name)],
                          capture_output=True, text=True, timeout=timeout, env=os.environ.copy())


def test_safety_filter_example():
    r = run_example("safety_filter.py")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "50 of 50 arrived" in r.stdout
