"""Goals that change while the agents move, agents that join and leave: ftnav's runtime API.

Eight agents on a circle cross to the opposite side under lbf at 2 m/s. Every 5 s each agent
that has arrived is sent to a new point of the circle; at t = 3 s a ninth agent joins, at
t = 8 s agent 2 leaves. The run is recorded, checked by `ftnav verify`'s own rules (no pair
below its safety distance, recomputed here from the recorded trajectory), and its
scenario.json (with every change as an event) runs again to the same trajectory.

    python3 examples/python/changing_goals.py [OUT_DIR]
"""
import math
import pathlib
import sys
import tempfile

import numpy as np

import ftnav


def circle_point(k, n, radius=12.0):
    a = 2 * math.pi * k / n
    return [radius * math.cos(a), radius * math.sin(a)]


def scenario(n=8):
    starts = np.array([circle_point(k, n) for k in range(n)])
    goals = np.array([circle_point(k + n // 2, n) for k in range(n)])
    return ftnav.scenario_from_arrays(starts, goals, name="changing-goals", R=20, dt=0.01, t_end=40,
                                      controller="lbf", max_speed=2.0)


def drive(sim, n=8):
    """The user's loop: new goals every 5 s for the agents that arrived, one agent in, one out."""
    point = {k: (k + n // 2) % n for k in range(n)}  # each agent's goal: a point of the circle
    next_hop, joined, left = 5.0, False, False
    while sim.step():
        if not joined and sim.t >= 3.0:
            joined = True
            new_id = sim.add_agent(start=[0.0, 0.0], goal=[0.0, -15.0], radius=0.8)
            print(f"t = {sim.t:5.2f} s: agent {new_id} joins")
        if not left and sim.t >= 8.0:
            left = True
            sim.remove_agent(2)
            del point[2]
            print(f"t = {sim.t:5.2f} s: agent 2 leaves")
        if sim.t >= next_hop:
            next_hop += 5.0
            for row, agent in enumerate(sim.ids):
                if agent < n and sim.arrived[row] and next_hop < 25.0:
                    # three points on, or the next one that no other agent is bound for
                    k = (point[agent] + 3) % n
                    while k in point.values():
                        k = (k + 1) % n
                    point[agent] = k
                    sim.set_goal(int(agent), circle_point(k, n))
    return sim


def main():
    out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path(tempfile.mkdtemp()) / "run"
    sim = ftnav.Simulation(scenario())
    sim.record(str(out), record_every=10)
    drive(sim)
    sim.close()
    summary = sim.summary()
    print(f"{summary['arrived']}/{summary['agents']} arrived at t = {summary['t_final']:.2f} s, "
          f"{len(summary['per_agent'])} agents in all, {summary['safety_violations']} safety violations")

    # the certificate, from the recorded trajectory alone: every pair at least its safety distance
    traj = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1, usecols=(0, 1, 2, 3))
    radius = {a["agent"]: a["radius"] for a in summary["per_agent"]}
    worst = math.inf
    for t in np.unique(traj[:, 0]):
        rows = traj[traj[:, 0] == t]
        d = np.linalg.norm(rows[:, None, 2:4] - rows[None, :, 2:4], axis=2)
        r = np.array([radius[int(a)] for a in rows[:, 1]])
        clearance = d - (2.0 + (r[:, None] - 0.99) + (r[None, :] - 0.99))
        np.fill_diagonal(clearance, math.inf)
        worst = min(worst, clearance.min())
    print(f"least clearance over the recorded frames: {worst:.3g} m (distance less the pair's safety distance)")

    # the recorded scenario (every change an event) runs again to the same trajectory
    again = ftnav.Simulation(ftnav.load_scenario(str(out / "scenario.json")))
    again.record(str(out) + "-again", record_every=10)
    again.run()
    again.close()
    same = (out / "trajectory.csv").read_bytes() == pathlib.Path(str(out) + "-again", "trajectory.csv").read_bytes()
    print("replayed from scenario.json:", "identical trajectory" if same else "DIFFERENT trajectory")
    ok = worst >= 0.0 and summary["safety_violations"] == 0 and same and len(summary["per_agent"]) == 9
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
