#!/usr/bin/env python3
"""A user's own controller made safe by ftnav.safety_filter (docs/safety-filter.md).

50 agents (radius 0.99 m, safety distance d_c = 2 m) start on a circle of radius 20 m (2.5 m
apart, angles jittered by 0.002 rad, seed 1) and go to the antipodes with the user's own law:
proportional go-to-goal, v = 2 (goal - x) capped at 1 m/s, turned to the right by up to 45
degrees while more than 1.5 m from the goal (the filter keeps agents apart, not moving: with a
straight go-to-goal the 50 meet at the centre and press against each other for good; the
right-hand turn makes a roundabout of it). Every step of dt = 0.05 s the desired velocities
are filtered and the agents move x += dt * v_safe. The certificate is checked each step from
all pair distances (none below d_c); the run must end with every agent within 0.01 m of its
goal. Exit status 1 if either fails.

    PYTHONPATH=build/release/python:python /usr/bin/python3 examples/python/safety_filter.py
"""

import sys

import numpy as np

import ftnav

N, RADIUS, D_C, DT, SPEED, GAIN, TOL, MAX_STEPS = 50, 20.0, 2.0, 0.05, 1.0, 2.0, 0.01, 4000


def min_pair_distance(x):
    d = np.linalg.norm(x[:, None] - x[None, :], axis=2)
    return d[np.triu_indices(len(x), 1)].min()


def desired(x, goal):
    """The user's law: v = GAIN (goal - x), at most SPEED [m/s], turned right (up to 45
    degrees, fading out between 1.5 and 1 m from the goal); same speed."""
    v = GAIN * (goal - x)
    speed = np.linalg.norm(v, axis=1, keepdims=True)
    v = np.where(speed > SPEED, v * (SPEED / np.maximum(speed, 1e-300)), v)
    speed = np.minimum(speed, SPEED)
    turn = np.clip(np.linalg.norm(goal - x, axis=1, keepdims=True) / 2.0 - 0.5, 0.0, 1.0)
    w = v + turn * np.stack([v[:, 1], -v[:, 0]], axis=1)
    return w * (speed / np.maximum(np.linalg.norm(w, axis=1, keepdims=True), 1e-300))


def main():
    rng = np.random.default_rng(1)
    a = 2.0 * np.pi * np.arange(N) / N + 0.002 * rng.standard_normal(N)
    x = RADIUS * np.stack([np.cos(a), np.sin(a)], axis=1)
    goal = -x
    closest = min_pair_distance(x)
    assert closest >= D_C, "the starts must keep d_c"
    changed = flagged = steps = 0
    for steps in range(1, MAX_STEPS + 1):
        v_desired = desired(x, goal)
        v_safe, flags = ftnav.safety_filter(x, v_desired, DT, d_c=D_C, return_flags=True)
        changed += int(np.any(v_safe != v_desired, axis=1).sum())
        flagged += int(np.count_nonzero(flags))
        x = x + DT * v_safe
        closest = min(closest, min_pair_distance(x))
        if closest < D_C:
            print(f"FAILED: a pair at {closest:.9f} m < d_c = {D_C} m after step {steps}")
            return 1
        if np.all(np.linalg.norm(x - goal, axis=1) < TOL):
            break
    left = int(np.sum(np.linalg.norm(x - goal, axis=1) >= TOL))
    print(f"{N} agents, {steps} steps of {DT} s ({steps * DT:.2f} s): closest pair {closest:.6f} m "
          f"(d_c = {D_C} m), {changed} agent-steps changed by the filter, {flagged} flagged "
          f"(fallback or stopped), {N - left} of {N} arrived")
    if left:
        print(f"FAILED: {left} agents did not arrive within {MAX_STEPS} steps")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
