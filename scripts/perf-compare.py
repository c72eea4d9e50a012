#!/usr/bin/env python3
"""Before/after speed of two ftnav binaries on scripts/perf.sh's cases, interleaved in one run.

Machines here are noisy: each round runs every case with both binaries, in alternating order,
and the comparison is the median over rounds of each binary's agent-steps per second (each
`ftnav bench` call itself the median of its repeats). A ratio below 1 is the second binary
slower.

    scripts/perf-compare.py BEFORE_EXE AFTER_EXE [--rounds 5] [--threads 1] [--quick] [--cases LABEL ...]

--quick leaves out the 10^6-agent case; --cases runs only the named ones ("lbf random 1e4"). Prints a Markdown table, one row per case.
"""

import argparse
import csv
import os
import statistics
import subprocess
import sys
import tempfile

# scripts/perf.sh's cases: (label, bench arguments)
CASES = [
    ("lbf random 1e3", ["--controllers", "lbf", "--scenarios", "random", "--sizes", "1000", "--steps", "20"]),
    ("lbf random 1e4", ["--controllers", "lbf", "--scenarios", "random", "--sizes", "10000", "--steps", "20"]),
    ("lbf random 1e5", ["--controllers", "lbf", "--scenarios", "random", "--sizes", "100000", "--steps", "20"]),
    ("lbf random 1e6", ["--controllers", "lbf", "--scenarios", "random", "--sizes", "1000000", "--steps", "5",
                        "--warmup", "2"]),
    ("lbf random 1e4 3D", ["--controllers", "lbf", "--scenarios", "random", "--sizes", "10000", "--dimensions", "3",
                           "--steps", "10"]),
] + [("%s random 1e5" % c, ["--controllers", c, "--scenarios", "random", "--sizes", "100000", "--steps", "10"])
     for c in ("lbf-paper", "gradient", "orca", "cbf-qp", "apf")] + [
    ("orca circle 1e3", ["--controllers", "orca", "--scenarios", "circle", "--sizes", "1000", "--steps", "10"]),
    ("orca circle 1e5", ["--controllers", "orca", "--scenarios", "circle", "--sizes", "100000", "--steps", "10"]),
]


def bench(exe, args, threads, out):
    subprocess.run([exe, "bench", "--quiet", "--threads", threads, "--repeats", "3", "--out", out] + args,
                   check=True, stdout=subprocess.DEVNULL)
    with open(out) as f:
        return float(next(csv.DictReader(f))["agent_steps_per_second"])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--threads", default="1")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--cases", nargs="*", help="only the cases whose label is one of these")
    a = ap.parse_args()
    cases = [c for c in CASES if not (a.quick and "1e6" in c[0]) and (not a.cases or c[0] in a.cases)]
    speeds = {label: ([], []) for label, _ in cases}
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "b.csv")
        for r in range(a.rounds):
            for label, args in cases:
                order = (0, 1) if r % 2 == 0 else (1, 0)
                for which in order:
                    exe = (a.before, a.after)[which]
                    speeds[label][which].append(bench(exe, args, a.threads, out))
            print("round %d of %d done" % (r + 1, a.rounds), file=sys.stderr)
    print("| case (%s thread%s) | before agent-steps/s | after | after / before | rounds within |" %
          (a.threads, "" if a.threads == "1" else "s"))
    print("|---|---|---|---|---|")
    for label, _ in cases:
        b, f = speeds[label]
        mb, mf = statistics.median(b), statistics.median(f)
        spread = "%.2f-%.2f" % (min(x / y for x, y in zip(f, b)), max(x / y for x, y in zip(f, b)))
        print("| %s | %.4g | %.4g | %.3f | %s |" % (label, mb, mf, mf / mb, spread))


if __name__ == "__main__":
    main()
