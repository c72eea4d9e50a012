#!/usr/bin/env python3
"""ftnav under mpirun (docs/scale-out.md): the same tables from K = 1..4 ranks as from one
process, one run split across K ranks writing the files one process writes, and the failures a
job of several ranks can meet, each against its promise.

    mpi_test.py FTNAV_EXE --mpi ON|OFF [--only NAME]

--mpi says whether FTNAV_EXE was built with MPI. Built without (FTNAV_MPI=OFF), only the
refusal to run as K copies is tested. Without mpirun on the machine the test is skipped (exit
77, with a message). Run as root, mpirun needs OMPI_ALLOW_RUN_AS_ROOT(_CONFIRM), set here.
"""
import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

SKIP = 77
# one machine: shared memory and self only, without the cross-memory attach that containers
# refuse (it would warn on every run)
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           OMPI_MCA_rmaps_base_oversubscribe="1", OMPI_MCA_btl="self,vader",
           OMPI_MCA_btl_vader_single_copy_mechanism="none")


def mpirun(k, *args, **kw):
    return subprocess.run(["mpirun", "-q", "--oversubscribe", "-np", str(k), *args], env=ENV,
                          capture_output=True, text=True, timeout=600, **kw)


def without_wall(path):
    """A table's lines with its wall-clock column (the last) removed: the only one that may
    differ between two runs of the same suite."""
    out = []
    with open(path) as f:
        for line in f:
            line = line.rstrip("\n")
            if path.endswith(".md"):
                cells = line.split("|")
                out.append("|".join(cells[:-2]))  # the line ends "| wall |"
            else:
                out.append(line.rsplit(",", 1)[0])
    return out


def same_tables(a, b):
    for name in ("table.csv", "table.md", "cases.csv"):
        x, y = without_wall(os.path.join(a, name)), without_wall(os.path.join(b, name))
        if x != y:
            first = next(i for i in range(min(len(x), len(y)) + 1) if i >= min(len(x), len(y)) or x[i] != y[i])
            return f"{name} differs at line {first + 1}"
    return None


def ftnav_lines(stderr):
    """what ftnav said on stderr: its lines start with "error: " (Open MPI's own warnings, which
    a machine's setup may add, are not ftnav's)"""
    return [l for l in stderr.splitlines() if l.startswith("error: ")]


def one_line_error(r, code, words):
    lines = ftnav_lines(r.stderr)
    if r.returncode != code:
        return f"exit {r.returncode}, expected {code}; stderr: {r.stderr[-400:]}"
    if len(lines) != 1 or words not in lines[0]:
        return f"expected one line 'error: ...{words}...', got: {r.stderr.splitlines()}"
    return None


def check_same_results(exe, tmp, command):
    """command's tables from one process and from 1, 2, 3 and 4 ranks, without the wall column"""
    ref = os.path.join(tmp, "one")
    r = subprocess.run([exe, *command, "--out", ref, "--quiet"], capture_output=True, text=True, timeout=600)
    if r.returncode != 0:
        return f"one process: exit {r.returncode}: {r.stderr}"
    for k in (1, 2, 3, 4):
        out = os.path.join(tmp, f"ranks-{k}")
        r = mpirun(k, exe, *command, "--out", out, "--quiet", "--jobs", "1")
        if r.returncode != 0:
            return f"{k} ranks: exit {r.returncode}: {r.stderr[-400:]}"
        if ftnav_lines(r.stderr):
            return f"{k} ranks: an error: {r.stderr[-400:]}"
        if diff := same_tables(ref, out):
            return f"{k} ranks: {diff}"
        print(f"  {' '.join(command)}: {k} ranks: tables as one process's")
    return None


def test_suite_circle(exe, tmp):   # every controller, 2D, five cases of 4..64 agents
    return check_same_results(exe, tmp, ["suite", "circle"])


def test_suite_paper(exe, tmp):    # the paper's examples (2D, a fence of static agents)
    return check_same_results(exe, tmp, ["suite", "paper"])


def test_compare_3d(exe, tmp):     # 3D among boxes, one case, every controller
    return check_same_results(exe, tmp, ["compare", "boxes-20"])


def differing_file(a, b):
    """the first file of run directory a that differs from b's (summary.json without its wall-clock
    fields, run.json not at all: its digests cover them), or None"""
    names = sorted(os.listdir(a))
    if sorted(os.listdir(b)) != names:
        return f"files {names} against {sorted(os.listdir(b))}"
    for name in names:
        if name == "run.json":
            continue
        with open(os.path.join(a, name), "rb") as f:
            x = f.read()
        with open(os.path.join(b, name), "rb") as f:
            y = f.read()
        if name == "summary.json":
            def keep(t):
                return [l for l in t.splitlines() if b'"wall_seconds"' not in l and b'"agent_steps_per_second"' not in l]
            x, y = keep(x), keep(y)
        if x != y:
            return name
    return None


# One run split across K ranks (docs/scale-out.md): every file as one process writes it.
# (scenario, controller, ranks, --set values): the cases, shortened in time
SPLIT_CASES = [
    ("random-2000", "lbf", (1, 2, 3, 4), ["t_end=0.6"]),
    ("random-2000", "orca", (1, 2, 3, 4), ["t_end=0.6"]),
    ("random-2000", "cbf-qp", (1, 2, 3, 4), ["t_end=0.6"]),
    ("circle-1000", "lbf", (2, 3, 4), ["t_end=0.8"]),
    ("circle-1000", "orca", (2, 3, 4), ["t_end=0.8"]),
    ("circle-1000", "cbf-qp", (2, 4), ["t_end=0.8"]),
    ("random-500", "lbf", (2, 3, 4), ["dimension=3", "t_end=2"]),
    ("random-500", "orca", (1, 2, 3, 4), ["dimension=3", "t_end=2"]),
    ("random-500", "cbf-qp", (2, 3), ["dimension=3", "t_end=2"]),
    ("random-200", "lbf-paper", (2, 3), ["t_end=2"]),
    ("random-200", "gradient", (2, 4), ["t_end=2"]),
    ("random-200", "apf", (3,), ["t_end=4"]),
    ("random-3", "lbf", (4,), ["t_end=5"]),            # ranks that hold no agent
    ("pillars-100", "orca", (2, 3), ["t_end=4"]),      # obstacles, radii 0.3-1.5 m
    ("boxes-20", "cbf-qp", (2, 4), ["t_end=4"]),       # 3D, boxes, radii
    ("rvo2-roadmap", "orca", (3,), ["t_end=8"]),       # routes through waypoints
    ("random-200", "orca", (2, 4), ["certified=true", "t_end=3"]),  # 12091 rejected steps, halved everywhere
    ("random-100", "lbf-paper", (3, 4), ["certified=true", "t_end=1"]),  # 5040
]
# dense-200, seeds 1-10: a check of its own (run_split_dense), so that neither check nears ctest's
# timeout of 600 s beside other tests (together they took 420 s, and once over 600 s, in ctest -j2)
DENSE_SPLIT_CASES = [(f"random-200-{seed}", c, (1 + seed % 4,), ["R=98", "t_end=6"])
                     for seed in range(1, 11) for c in ("lbf", "orca", "cbf-qp")]


def check_split(exe, tmp, scenario, controller, ranks, sets, extra=()):
    args = ["run", scenario, "--controller", controller, "--quiet", "--record-every", "7", *extra]
    for v in sets:
        args += ["--set", v]
    ref = os.path.join(tmp, "one")
    r = subprocess.run([exe, *args, "--out", ref], capture_output=True, text=True, timeout=600)
    if r.returncode != 0:
        return f"one process: exit {r.returncode}: {r.stderr}"
    for k in ranks:
        out = os.path.join(tmp, f"ranks-{k}")
        r = mpirun(k, exe, *args, "--out", out)
        if r.returncode != 0 or ftnav_lines(r.stderr):
            return f"{scenario} {controller} on {k} ranks: exit {r.returncode}: {r.stderr[-400:]}"
        if diff := differing_file(ref, out):
            return f"{scenario} {controller} {' '.join(sets)} on {k} ranks: {diff} differs"
        shutil.rmtree(out)
    print(f"  run {scenario} --controller {controller} {' '.join(sets)}: ranks {ranks}: every file as one process's")
    shutil.rmtree(ref)
    return None


def check_splits(exe, tmp, cases):
    for scenario, controller, ranks, sets in cases:
        if problem := check_split(exe, tmp, scenario, controller, ranks, sets):
            return problem
    return None


def test_run_split(exe, tmp):
    """one swarm split across ranks: trajectory.csv, distances.csv, scenario.json and summary.json
    as one process writes them, for every controller that splits, 2D and 3D"""
    return check_splits(exe, tmp, SPLIT_CASES)


def test_run_split_dense(exe, tmp):
    """the same for dense-200's seeds 1-10 (R = 98 m), lbf, orca and cbf-qp"""
    return check_splits(exe, tmp, DENSE_SPLIT_CASES)


def test_run_split_threads(exe, tmp):
    """two threads per rank and the npy trajectory: the same bits"""
    return check_split(exe, tmp, "random-2000", "orca", (2,), ["t_end=0.4"], ["--threads", "2", "--format", "npy"])


def test_run_split_rebalanced(exe, tmp):
    """every goal in a corner of random-200's disk (R = 98 m): the regions cut from the starts empty and
    one fills, so they are cut again on the way (the last line says how often), and the files
    stay one process's"""
    r = subprocess.run([exe, "show", "random-200", "--set", "dt=0.02", "--set", "t_end=12", "--set", "max_speed=5"],
                       capture_output=True, text=True, timeout=60, check=True)
    doc = json.loads(r.stdout)
    for i, a in enumerate(doc["agents"]):  # as tests/domain_test.cpp: a lattice of 3 m
        a["goal"] = [40.0 + 3.0 * (i % 16), -24.0 + 3.0 * (i // 16)]
    path = os.path.join(tmp, "gather.json")
    with open(path, "w") as f:
        json.dump(doc, f)
    if problem := check_split(exe, tmp, path, "lbf", (2, 3, 4), []):
        return problem
    out = os.path.join(tmp, "told")
    r = mpirun(4, exe, "run", path, "--controller", "orca", "--record-every", "0", "--out", out)
    m = re.search(r"the regions cut again (\d+) times", r.stdout)
    if r.returncode != 0 or not m or int(m.group(1)) == 0:
        return f"4 ranks: exit {r.returncode}, the regions were not cut again: {r.stdout[-300:]}{r.stderr[-300:]}"
    return None


def test_run_refuses(exe, tmp):
    """a controller that cannot split yet (lbf-paper solving every agent in one serial order):
    one line, exit 2, nothing written"""
    out = os.path.join(tmp, "serial")
    r = mpirun(2, exe, "run", "random-20", "--controller", "lbf-paper", "--set", "neighbor_velocity=simultaneous",
               "--out", out)
    return one_line_error(r, 2, "cannot run split across processes yet") or (os.path.exists(out) and f"{out} was made")


def test_bad_input(exe, tmp):
    """an unknown controller: every rank reads it alike; one line, exit 2, nothing written"""
    out = os.path.join(tmp, "bad")
    r = mpirun(3, exe, "suite", "circle", "--controllers", "lbf,nope", "--out", out)
    return one_line_error(r, 2, 'unknown controller "nope"') or (os.path.exists(out) and f"{out} was made")


def test_one_process_commands(exe, tmp):
    """the commands that do not spread over ranks (bench, verify, ...) refuse K > 1"""
    out = os.path.join(tmp, "bench")
    r = mpirun(2, exe, "bench", "--controllers", "orca", "--scenarios", "random", "--sizes", "100", "--out", out)
    return one_line_error(r, 2, "not across 2 MPI ranks") or (os.path.exists(out) and f"{out} was made")


def test_other_build(exe, tmp):
    """a rank that runs another build: exit 1, one line naming the rank, nothing written"""
    other = os.path.join(tmp, "ftnav-other")
    shutil.copy(exe, other)
    with open(other, "ab") as f:
        f.write(b"another build")
    out = os.path.join(tmp, "mixed")
    r = subprocess.run(["mpirun", "-q", "--oversubscribe", "-np", "1", exe, "suite", "circle", "--out", out, ":",
                        "-np", "1", other, "suite", "circle", "--out", out],
                       env=ENV, capture_output=True, text=True, timeout=600)
    return one_line_error(r, 1, "rank 1 runs another build") or (os.path.exists(out) and f"{out} was made")


def test_rank_dies(exe, tmp):
    """rank 1 killed while the suite runs: rank 0 says so in one line, nothing under a final
    name (the exit code is mpirun's: that of the rank that died)"""
    return kill_rank_1(exe, tmp, ["suite", "random-20", "--controllers", "lbf,orca", "--jobs", "1"],
                       "the job ended before the suite did", allowed=[])


def test_run_rank_dies(exe, tmp):
    """rank 1 killed while a split run goes on: the same one line from rank 0, no temporary
    file and no run.json (scenario.json, written first, may stay: verify refuses the directory)"""
    return kill_rank_1(exe, tmp, ["run", "random-2000", "--controller", "orca", "--record-every", "10"],
                       "the job ended before the run did", allowed=["scenario.json"])


def kill_rank_1(exe, tmp, command, words, allowed):
    out = os.path.join(tmp, "killed")
    p = subprocess.Popen(["mpirun", "-q", "--oversubscribe", "-np", "2", exe, *command, "--out", out, "--quiet"],
                         env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    victim = None
    deadline = time.time() + 60
    while victim is None and time.time() < deadline:
        time.sleep(0.2)
        for pid in os.listdir("/proc"):
            if not pid.isdigit():
                continue
            try:
                with open(f"/proc/{pid}/environ", "rb") as f:
                    env = f.read().split(b"\0")
                with open(f"/proc/{pid}/cmdline", "rb") as f:
                    cmd = f.read()
            except OSError:
                continue
            if b"OMPI_COMM_WORLD_RANK=1" in env and out.encode() in cmd and exe.encode() in cmd.split(b"\0")[0]:
                victim = int(pid)
    if victim is None:
        p.kill()
        return "rank 1 was not found"
    time.sleep(1.0)  # well inside the run (about 10 s)
    os.kill(victim, signal.SIGKILL)
    _, err = p.communicate(timeout=120)
    lines = ftnav_lines(err)
    if p.returncode == 0:
        return "exit 0 after a rank died"
    if len(lines) != 1 or words not in lines[0]:
        return f"expected one line from rank 0, got: {err.splitlines()}"
    left = [f for f in os.listdir(out) if f not in allowed] if os.path.isdir(out) else []
    return left and f"left in {out}: {left}"


def test_no_mpi_refuses_copies(exe, tmp):
    """a build without MPI started as one of K copies says so instead of running K times"""
    env = dict(ENV, OMPI_COMM_WORLD_SIZE="2", OMPI_COMM_WORLD_RANK="0")
    out = os.path.join(tmp, "copies")
    r = subprocess.run([exe, "suite", "circle", "--out", out], env=env, capture_output=True, text=True, timeout=60)
    return one_line_error(r, 2, "built without MPI") or (os.path.exists(out) and f"{out} was made")


WITH_MPI = [test_suite_circle, test_suite_paper, test_compare_3d, test_run_split, test_run_split_dense, test_run_split_threads,
            test_run_split_rebalanced,
            test_run_refuses, test_bad_input, test_one_process_commands, test_other_build, test_rank_dies,
            test_run_rank_dies]
WITHOUT_MPI = [test_no_mpi_refuses_copies]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("exe")
    ap.add_argument("--mpi", choices=["ON", "OFF"], required=True)
    ap.add_argument("--only")
    a = ap.parse_args()
    exe = os.path.abspath(a.exe)
    tests = WITH_MPI if a.mpi == "ON" else WITHOUT_MPI
    if a.only:
        known = [t.__name__ for t in WITH_MPI + WITHOUT_MPI]
        if "test_" + a.only not in known:
            print(f"no check {a.only} (known: {', '.join(known)})")
            return 1
        tests = [t for t in tests if t.__name__ == "test_" + a.only]
        if not tests:
            print(f"SKIPPED: {a.only} is for a build " + ("without" if a.mpi == "ON" else "with") +
                  " MPI" + ("" if a.mpi == "ON" else " (FTNAV_MPI=ON and libopenmpi-dev installed)"))
            return SKIP
    if a.mpi == "ON" and not shutil.which("mpirun"):
        print("SKIPPED: no mpirun on this machine (scripts/setup.sh installs openmpi-bin)")
        return SKIP
    failed = 0
    for t in tests:
        with tempfile.TemporaryDirectory() as tmp:
            problem = t(exe, tmp)
        print(("FAIL " if problem else "ok   ") + t.__name__ + (f": {problem}" if problem else ""))
        failed += bool(problem)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
