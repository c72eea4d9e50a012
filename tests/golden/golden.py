#!/usr/bin/env python3
"""The golden test: fingerprints of a fixed set of runs, stored in the repository.

Each run is `ftnav run` of a short scenario (every controller, 2D and 3D, certified and not,
both integrators, both trajectory formats). Its fingerprint is the SHA-256 of every data file
of the run directory (trajectory, distances, scenario.json; not the manifest run.json, whose run
id is random) and of summary.json in a canonical
form: keys sorted, the wall-clock fields (wall_seconds, agent_steps_per_second) left out. A
change of any recorded number, counter or stop reason changes it; a reordering of summary.json's
fields does not.

    golden.py FTNAV_EXE              check against tests/golden/fingerprints.json (exit 1 on change)
    golden.py FTNAV_EXE --update     rewrite the file and say what changed, run by run

The stored file also keeps each run's canonical summary, so that a change is reported field by
field ("lbf circle-8 2D: makespan 3.334 -> 3.335"), not only as a new hash.
"""

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
STORE = os.path.join(HERE, "fingerprints.json")
WALL_CLOCK = ("wall_seconds", "agent_steps_per_second")

# (name, scenario, controller, extra arguments). Short runs: the whole set takes seconds.
RUNS = []
for controller in ("lbf-paper", "gradient", "lbf", "orca", "cbf-qp", "apf"):
    RUNS.append((f"{controller} circle-8 2D", "circle-8", controller, ["--t-end", "4", "--record-every", "50"]))
    RUNS.append((f"{controller} random-12-3 3D", "random-12-3", controller,
                 ["--set", "dimension=3", "--t-end", "3", "--record-every", "50"]))
RUNS += [
    # certified where the controller's default is not, and the reverse
    ("lbf-paper paper-example-2 certified", "paper-example-2", "lbf-paper",
     ["--set", "certified=true", "--t-end", "2", "--record-every", "100"]),
    ("orca circle-8 certified", "circle-8", "orca", ["--set", "certified=true", "--t-end", "3", "--record-every", "100"]),
    ("lbf random-20-7 uncertified", "random-20-7", "lbf", ["--set", "certified=false", "--t-end", "6", "--record-every", "100"]),
    # long steps: the certification halves steps (rejected_steps > 0)
    ("lbf random-30-2 dt 0.05", "random-30-2", "lbf", ["--dt", "0.05", "--t-end", "10", "--record-every", "5"]),
    ("lbf paper-example-1 rk45", "paper-example-1", "lbf",
     ["--set", "integrator=rk45", "--dt", "0.01", "--t-end", "6", "--record-every", "20"]),
    ("lbf paper-example-1 npy", "paper-example-1", "lbf", ["--format", "npy", "--t-end", "5", "--record-every", "25"]),
    ("lbf circle-8 speed limit", "circle-8", "lbf", ["--set", "max_speed=5", "--t-end", "8", "--record-every", "200"]),
    ("cbf-qp circle-16 deadlocks", "circle-16", "cbf-qp", ["--t-end", "25", "--record-every", "0"]),
    ("lbf-paper neighbor_velocity simultaneous", "paper-example-2", "lbf-paper",
     ["--set", "neighbor_velocity=simultaneous", "--t-end", "3", "--record-every", "0"]),
]


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def canonical_summary(path):
    with open(path) as f:
        s = json.load(f)
    for k in WALL_CLOCK:
        s.pop(k, None)
    return s


def fingerprint(exe, run, work):
    name, scenario, controller, extra = run
    out = os.path.join(work, name.replace(" ", "_"))
    cmd = [exe, "run", scenario, "--controller", controller, "--out", out, "--quiet", "--threads", "1", *extra]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise SystemExit(f"golden: {name}: `{' '.join(cmd)}` exited {res.returncode}: {res.stderr.strip()}")
    summary = canonical_summary(os.path.join(out, "summary.json"))
    files = {"summary.json": hashlib.sha256(json.dumps(summary, sort_keys=True).encode()).hexdigest()}
    for f in sorted(os.listdir(out)):
        # run.json, the manifest, holds a random run id and summary.json's hash (wall-clock
        # fields included): not a data file, and the data files' hashes are taken here anyway
        if f not in ("summary.json", "run.json"):
            files[f] = sha256(os.path.join(out, f))
    brief = {k: v for k, v in summary.items() if k != "per_agent"}
    return {"command": [scenario, controller, *extra], "files": files, "summary": brief}


def differences(old, new):
    """Lines saying what changed between two fingerprints of one run."""
    lines = []
    for f in sorted(set(old["files"]) | set(new["files"])):
        a, b = old["files"].get(f), new["files"].get(f)
        if a != b:
            lines.append(f"    {f}: {'(none)' if a is None else a[:12]} -> {'(none)' if b is None else b[:12]}")
    for k in sorted(set(old["summary"]) | set(new["summary"])):
        a, b = old["summary"].get(k, "(none)"), new["summary"].get(k, "(none)")
        if a != b:
            lines.append(f"    summary {k}: {a} -> {b}")
    return lines


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("exe", help="the ftnav tool")
    ap.add_argument("--update", action="store_true", help="rewrite fingerprints.json and report the changes")
    a = ap.parse_args()
    stored = {}
    if os.path.exists(STORE):
        with open(STORE) as f:
            stored = json.load(f)
    with tempfile.TemporaryDirectory(prefix="ftnav-golden-") as work:
        now = {run[0]: fingerprint(a.exe, run, work) for run in RUNS}
    changed = []
    for name in sorted(set(stored) | set(now)):
        if name not in now:
            changed.append(f"  {name}: removed")
        elif name not in stored:
            changed.append(f"  {name}: new")
        elif stored[name]["files"] != now[name]["files"]:
            changed.append(f"  {name}: changed")
            changed += differences(stored[name], now[name])
    if a.update:
        with open(STORE, "w") as f:
            json.dump(now, f, indent=1, sort_keys=True)
            f.write("\n")
        print(f"golden: {len(now)} runs written to {STORE}")
        print("\n".join(changed) if changed else "golden: nothing changed")
        return 0
    if changed:
        print("golden: results changed (tests/golden/golden.py FTNAV_EXE --update to accept):")
        print("\n".join(changed))
        return 1
    print(f"golden: {len(now)} runs, every fingerprint as stored")
    return 0


if __name__ == "__main__":
    sys.exit(main())
