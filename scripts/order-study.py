#!/usr/bin/env python3
"""What agents numbered in spatial order would save (issue 17, item 1; docs/performance.md):
lbf on random-N with its agents as generated (random spatial order) and renumbered along a
Morton (Z-order) curve of their starts, the same starts and goals, no fence, one thread.
Prints ns per agent-step of 8 steps after 2, twice each, interleaved.

    PYTHONPATH=build/release/python:python taskset -c 0 /usr/bin/python3 scripts/order-study.py 1000 100000 1000000

(The two runs are the same swarm with other numbers, not the same run bit for bit: ties between
equidistant agents go to the lower number.)
"""
import sys
import time

import numpy as np

import ftnav


def morton_order(p, bits=16):
    lo, hi = p.min(axis=0), p.max(axis=0)
    q = ((p - lo) / (hi - lo + 1e-12) * (2 ** bits - 1)).astype(np.uint64)
    code = np.zeros(len(p), dtype=np.uint64)
    for b in range(bits):
        for d in range(p.shape[1]):
            code |= ((q[:, d] >> np.uint64(b)) & np.uint64(1)) << np.uint64(p.shape[1] * b + d)
    return np.argsort(code, kind="stable")


def ns_per_agent_step(scenario, steps=8):
    sim = ftnav.Simulation(scenario, "lbf")
    for _ in range(2):
        sim.step()
    t = time.perf_counter()
    for _ in range(steps):
        sim.step()
    return (time.perf_counter() - t) / (steps * scenario.N) * 1e9


def main():
    print("| N | as generated [ns/agent-step] | Morton order [ns/agent-step] |")
    print("|---|---|---|")
    for n in [int(a) for a in sys.argv[1:]] or [1000, 100000]:
        base = ftnav.load_scenario(f"random-{n}")
        x = np.asarray(base.start, dtype=float).reshape(n, 2)
        g = np.asarray(base.goal, dtype=float).reshape(n, 2)
        perm = morton_order(x)
        params = dict(R=base.R, dt=base.params["dt"], fence=False)
        shuffled = ftnav.scenario_from_arrays(x, g, **params)
        ordered = ftnav.scenario_from_arrays(x[perm], g[perm], **params)
        a, b = [], []
        for _ in range(2):
            a.append(ns_per_agent_step(shuffled))
            b.append(ns_per_agent_step(ordered))
        print(f"| {n:,} | {a[0]:.0f}, {a[1]:.0f} | {b[0]:.0f}, {b[1]:.0f} |", flush=True)


if __name__ == "__main__":
    main()
