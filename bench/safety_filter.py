#!/usr/bin/env python3
"""Agent-filters per second of ftnav.safety_filter from Python (numpy arrays in and out).

The configuration of bench/bench_safety_filter.cpp: a jittered lattice of spacing 2.4 m,
desired velocities uniform in [-1, 1] m/s per axis, dt = 0.05 s, seed 1; the best of
`--repeat` timings of `--calls` calls each (docs/performance.md, "Safety filter").

    PYTHONPATH=build/release/python:python /usr/bin/python3 bench/safety_filter.py --n 10000 --threads 1
"""

import argparse
import time

import numpy as np

import ftnav


def lattice(n, dim, seed=1):
    rng = np.random.default_rng(seed)
    side = int(np.ceil(n ** (1.0 / dim)))
    idx = np.stack(np.unravel_index(np.arange(n), (side,) * dim), axis=1)
    return 2.4 * idx + rng.uniform(-0.2, 0.2, (n, dim)), rng.uniform(-1.0, 1.0, (n, dim))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--dim", type=int, default=2)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--calls", type=int, default=50)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    x, v = lattice(a.n, a.dim)
    ftnav.safety_filter(x, v, 0.05, threads=a.threads)  # warm-up
    best = float("inf")
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        for _ in range(a.calls):
            ftnav.safety_filter(x, v, 0.05, threads=a.threads)
        best = min(best, (time.perf_counter() - t0) / a.calls)
    print(f"safety_filter N={a.n} dim={a.dim} threads={a.threads}: {best * 1e3:.3f} ms per call, "
          f"{a.n / best:.3g} agent-filters/s")


if __name__ == "__main__":
    main()
