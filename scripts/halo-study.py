#!/usr/bin/env python3
"""What a domain-decomposed run of random-N would exchange (docs/scale-out.md): the starts of
random-N split into K regions by recursive coordinate bisection (a median cut across the longer
side of each region, the agents shared in proportion), and for a halo depth w the agents within
w of a region that another rank owns. Prints, per (N, K, w), the largest halo over the regions,
as agents and as a share of the region's own, and the bytes of one exchange at B bytes a ghost.

    PYTHONPATH=build/release/python:python /usr/bin/python3 scripts/halo-study.py

Uses the starts only (the goals are as uniform): the worst region of a uniform swarm.
"""
import argparse

import numpy as np

import ftnav

GHOST_BYTES = 8 + 2 * 8 + 2 * 8 + 8 + 1  # id, x, v (2D), radius, arrived: what a neighbour reads


def bisect(idx, x, k):
    """indices of the agents split into k regions: (indices, (lo, hi) box) per region"""
    def split(ids, box, k):
        if k == 1:
            return [(ids, box)]
        lo, hi = box
        axis = int(np.argmax(hi - lo))
        k_left = k // 2
        order = ids[np.argsort(x[ids, axis], kind="stable")]
        cut = len(ids) * k_left // k
        plane = 0.5 * (x[order[cut - 1], axis] + x[order[cut], axis])
        left_hi, right_lo = hi.copy(), lo.copy()
        left_hi[axis] = plane
        right_lo[axis] = plane
        return split(order[:cut], (lo, left_hi), k_left) + split(order[cut:], (right_lo, hi), k - k_left)
    return split(idx, (x.min(axis=0), x.max(axis=0)), k)


def halo(x, box, own, w):
    """the agents outside `own` within w of the box (the region's border)"""
    lo, hi = box
    d = np.maximum(np.maximum(lo - x, x - hi), 0.0)
    near = np.sqrt((d * d).sum(axis=1)) <= w
    near[own] = False
    return int(near.sum())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--per-rank", type=int, default=200_000)
    ap.add_argument("--ranks", default="2,4,16")
    a = ap.parse_args()
    print("| N | K | agents per region | halo depth w [m] | largest halo [agents] | of the region | bytes per exchange |")
    print("|---|---|---|---|---|---|---|")
    for k in [int(v) for v in a.ranks.split(",")]:
        n = a.per_rank * k
        s = ftnav.load_scenario(f"random-{n}")
        x = np.asarray(s.start, dtype=float).reshape(n, 2)
        d_c = s.params["d_c"] if isinstance(s.params, dict) else s.params.d_c
        regions = bisect(np.arange(n), x, k)
        for w in (2 * d_c, 5 * d_c, 15.0):
            worst = max(halo(x, box, ids, w) for ids, box in regions)
            print(f"| {n:,} | {k} | {n // k:,} | {w:g} | {worst} | {100.0 * worst / (n // k):.2f} % "
                  f"| {worst * GHOST_BYTES / 1e6:.2f} MB |")


if __name__ == "__main__":
    main()
