"""python -m ftnav: the figures and the viewer of a run directory, and the ftnav tool.

    python -m ftnav plot RUN_DIR [...]   the figures (ftnav.plot; as `ftnav plot`)
    python -m ftnav view RUN_DIR [...]   the HTML viewer (ftnav.view; as `ftnav view`)
    python -m ftnav COMMAND [...]        any other command (run, scenarios, suite, verify,
                                         bench, ...): the `ftnav` executable on PATH (or
                                         $FTNAV_EXE), with the same arguments and exit code

plot and view need only numpy and matplotlib, so they work after `pip install` without the
C++ tool; the simulation itself is the module (`import ftnav`: docs/python.md).
"""

import os
import shutil
import subprocess
import sys

USAGE = __doc__.split("\n\n")[1]


def _tool():
    exe = os.environ.get("FTNAV_EXE") or shutil.which("ftnav")
    return exe if exe and os.access(exe, os.X_OK) else None


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "help"):
        print("usage: python -m ftnav COMMAND [ARGS...]\n\n" + USAGE)
        tool = _tool()
        print("\nthe ftnav tool: " + (tool or "not found on PATH (set FTNAV_EXE)"))
        return 0 if argv else 2
    cmd, rest = argv[0], argv[1:]
    if cmd == "plot":
        from ftnav import plot
        return plot.main(rest)
    if cmd == "view":
        from ftnav import view
        return view.main(rest)
    tool = _tool()
    if tool is None:
        print("python -m ftnav: %s: needs the ftnav executable, which is not on PATH (build it "
              "with CMake and put its directory on PATH, or set FTNAV_EXE); here only plot and "
              "view work" % cmd, file=sys.stderr)
        return 2
    try:
        return subprocess.call([tool, cmd] + rest)
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
