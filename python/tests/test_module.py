"""The Python module against independent references: the scenario files read with json,
the barrier and distances by brute force in numpy, Euler's rule, and the ftnav tool's own
run directory for the same scenario."""

import gc
import json
import os
import subprocess
import threading

import numpy as np
import pytest

import ftnav
from ftnav.rundir import Run

SOURCE = os.path.join(os.path.dirname(__file__), "..", "..")
EXAMPLE1 = os.path.join(SOURCE, "scenarios", "paper-example-1.json")


def brute_nearest(x, statics):
    """(index, distance) of each point's nearest other point, kinetic then static."""
    allp = np.concatenate([x, statics]) if len(statics) else x
    d = np.linalg.norm(x[:, None, :] - allp[None, :, :], axis=2)
    d[np.arange(len(x)), np.arange(len(x))] = np.inf
    return np.argmin(d, axis=1), np.min(d, axis=1)


def test_builtins_and_controllers_are_listed():
    names = [n for n, _ in ftnav.scenarios()]
    assert "paper-example-1" in names and "paper-example-2" in names
    ctrl = {c["name"]: c for c in ftnav.controllers()}
    assert {"lbf-paper", "lbf", "gradient"} <= set(ctrl)


def test_scenario_matches_its_file():
    with open(EXAMPLE1) as f:
        doc = json.load(f)
    sc = ftnav.load_scenario("paper-example-1")
    assert sc.N == len(doc["agents"]) and sc.dimension == 2
    np.testing.assert_array_equal(sc.start, [a["start"] for a in doc["agents"]])
    np.testing.assert_array_equal(sc.goal, [a["goal"] for a in doc["agents"]])
    assert sc.params["k1"] == doc["k1"] and sc.params["dt"] == doc["dt"]
    assert sc.M == len(sc.static_radius) == sc.static_position.shape[0] > 0
    # the fence: M static agents on the circle of radius R
    np.testing.assert_allclose(np.linalg.norm(sc.static_position, axis=1), sc.R)
    # the same scenario from the file path and from its own resolved document
    again = ftnav.load_scenario(EXAMPLE1)
    np.testing.assert_array_equal(again.static_position, sc.static_position)
    assert sc.to_json()["agents"] == [{"start": a["start"], "goal": a["goal"]} for a in doc["agents"]]


def test_settings_are_applied_and_bad_input_is_one_line():
    sc = ftnav.load_scenario("paper-example-1", settings={"k1": 20, "dt": 0.002})
    assert sc.params["k1"] == 20 and sc.params["dt"] == 0.002
    with pytest.raises(ftnav.InputError) as e:
        ftnav.load_scenario("no-such-scenario")
    assert "no-such-scenario" in str(e.value) and "\n" not in str(e.value)
    assert isinstance(e.value, ValueError)
    with pytest.raises(ftnav.InputError, match="dt"):
        ftnav.load_scenario("paper-example-1", settings={"dt": -1})
    with pytest.raises(ftnav.InputError):
        ftnav.Simulation(ftnav.load_scenario("paper-example-1"), controller="no-such-controller")
    # a key that is not a field of the document is a controller option, checked by the controller
    opt = ftnav.load_scenario("paper-example-1", settings={"neighbor_velocity": "previous"})
    assert opt.options == {"neighbor_velocity": "previous"}
    assert ftnav.Simulation(opt, controller="lbf-paper").step()
    bad = ftnav.load_scenario("paper-example-1", settings={"neighbor_velocity": "sideways"})
    with pytest.raises(ftnav.InputError, match="neighbor_velocity"):
        ftnav.Simulation(bad, controller="lbf-paper")


def test_scenario_from_arrays():
    starts = np.array([[-10.0, 0.0], [10.0, 0.0], [0.0, 10.0]])
    goals = -starts
    sc = ftnav.scenario_from_arrays(starts, goals, R=30.0, k1=5.0, dt=0.01, t_end=20.0)
    np.testing.assert_array_equal(sc.start, starts)
    np.testing.assert_array_equal(sc.goal, goals)
    assert sc.R == 30.0 and sc.params["k1"] == 5.0
    np.testing.assert_allclose(np.linalg.norm(sc.static_position, axis=1), 30.0)
    plain = ftnav.scenario_from_arrays(starts, goals, R=30.0, fence=False,
                                       static_positions=[[0.0, 0.0]], static_radii=[2.0])
    assert plain.M == 1 and plain.static_radius[0] == 2.0
    with pytest.raises(ftnav.InputError, match="goals"):
        ftnav.scenario_from_arrays(starts, goals[:2])
    with pytest.raises(ftnav.InputError, match="starts"):
        ftnav.scenario_from_arrays(np.zeros((3, 4)), np.zeros((3, 4)))
    with pytest.raises(ftnav.InputError):
        ftnav.scenario_from_arrays(starts, goals, r=-1.0)
    three = ftnav.scenario_from_arrays(np.array([[1.0, 2.0, 3.0]]), np.array([[0.0, 0.0, 5.0]]))
    assert three.dimension == 3 and three.start.shape == (1, 3)


def test_arrays_are_read_only_views_kept_alive_by_their_owner():
    sim = ftnav.Simulation(ftnav.load_scenario("paper-example-1"))
    x, v, B = sim.x, sim.v, sim.B
    for a in (x, v, B, sim.arrived, sim.scenario.start):
        assert not a.flags.writeable and not a.flags.owndata
        with pytest.raises(ValueError):
            a[0] = 0
    assert np.shares_memory(x, sim.x)  # no copy: the same buffer each time
    assert x.shape == (4, 2) and B.shape == (4,) and sim.arrived.dtype == bool
    expected = x.copy()
    del sim
    gc.collect()
    np.testing.assert_array_equal(x, expected)  # the owner lives while a view does


def test_barrier_and_distances_at_the_start_against_brute_force():
    sc = ftnav.load_scenario("paper-example-2")
    sim = ftnav.Simulation(sc)
    p = sc.params
    idx, d = brute_nearest(sim.x, sc.static_position)
    # paper eq. 4: B_i = ||x_i - tau_i||^2 / x0, x0 = d_i - d_c + 1/eps, d_i to the nearest agent
    e2 = np.sum((sim.x - sc.goal) ** 2, axis=1)
    np.testing.assert_allclose(sim.B, e2 / (d - p["d_c"] + 1 / p["eps"]), rtol=1e-12)
    assert sim.min_distance_now == pytest.approx(d.min(), rel=1e-12)
    assert sim.min_distance <= sim.min_distance_now  # the run's, as summary()["min_distance"]
    gi, gd = ftnav.nearest(sim.x, sc.static_position)
    np.testing.assert_array_equal(gi, idx)
    np.testing.assert_allclose(gd, d, rtol=1e-12)


def test_nearest_against_brute_force():
    rng = np.random.default_rng(7)
    for dim in (2, 3):
        pts = rng.uniform(-50, 50, (500, dim))
        statics = rng.uniform(-50, 50, (40, dim))
        idx, d = ftnav.nearest(pts, statics)
        bi, bd = brute_nearest(pts, statics)
        np.testing.assert_array_equal(idx, bi)
        np.testing.assert_allclose(d, bd, rtol=1e-12)
    with pytest.raises(ftnav.InputError):
        ftnav.nearest(np.zeros((3, 4)), np.zeros((0, 4)))


def test_a_step_is_euler():
    """x_{k+1} = x_k + dt v_k (paper's explicit Euler, lbf-paper uncertified)."""
    sim = ftnav.Simulation(ftnav.load_scenario("paper-example-1"), controller="lbf-paper")
    dt = sim.scenario.params["dt"]
    for _ in range(5):
        x0, v0 = sim.x.copy(), sim.v.copy()
        assert sim.step()
        np.testing.assert_allclose(sim.x, x0 + dt * v0, rtol=0, atol=1e-12)
    assert sim.steps == 5 and sim.t == pytest.approx(5 * dt)


def test_step_and_run_agree_and_run_matches_the_tool(tmp_path):
    sc = ftnav.load_scenario("paper-example-1")
    a, b = ftnav.Simulation(sc, controller="lbf"), ftnav.Simulation(sc, controller="lbf")
    for _ in range(300):
        a.step()
    assert b.run(max_steps=300) == 300
    np.testing.assert_array_equal(a.x, b.x)
    taken = b.run()
    assert b.stopped and not b.step() and taken > 0
    s = b.summary()
    # the same run by the command-line tool
    subprocess.run([os.environ["FTNAV_EXE"], "run", "paper-example-1", "--controller", "lbf",
                    "--out", str(tmp_path), "--record-every", "100", "--quiet"], check=True)
    with open(tmp_path / "summary.json") as f:
        ref = json.load(f)
    for k in ("steps", "t_final", "arrived", "makespan", "min_distance", "safety_violations",
              "stop_reason", "controller"):
        assert s[k] == ref[k], k
    run = Run(str(tmp_path))
    np.testing.assert_array_equal(run.x[-1], b.x)  # the tool's last recorded state
    assert b.arrived.all() and b.arrived_count == 4


def test_run_of_a_large_swarm_keeps_the_bits_of_step():
    """run() keeps 20,000 agents in spatial order while it steps (across a resort at step 64):
    the same positions and ids, back in id order, as step() by step()."""
    sc = ftnav.load_scenario("random-20000")
    a, b = ftnav.Simulation(sc, controller="lbf"), ftnav.Simulation(sc, controller="lbf")
    for _ in range(70):
        a.step()
    assert b.run(max_steps=70) == 70
    np.testing.assert_array_equal(b.ids, np.arange(20000))
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.v, b.v)
    assert a.summary()["min_distance"] == b.summary()["min_distance"]


def test_run_releases_the_gil():
    """While run() steps, this thread sees the step count change: it holds no GIL."""
    sc = ftnav.load_scenario("paper-example-2", settings={"t_end": 1e6})
    sim = ftnav.Simulation(sc, controller="lbf-paper")
    seen, started = set(), threading.Event()

    def work():
        started.set()
        sim.run(max_steps=200000)

    t = threading.Thread(target=work)
    t.start()
    started.wait()
    while t.is_alive():
        seen.add(sim.steps)
    t.join()
    seen.discard(0)
    seen.discard(sim.steps)
    assert len(seen) >= 2  # intermediate counts, seen while run() was going on


def test_agents_of_their_own_size_and_speed():
    """radii and max_speeds reach the scenario; lbf keeps each pair's own safety distance
    r_i + r_j + d_c - 2 r and each agent's own limit, checked here at every step."""
    starts = np.array([[-12.0, 0.0], [12.0, 0.5], [0.0, -12.0]])
    goals = -starts
    sc = ftnav.scenario_from_arrays(starts, goals, radii=[0.5, 1.5, 1.0], max_speeds=[2.0, 4.0, 3.0],
                                    R=40.0, r=0.5, d_c=1.2, k1=2.0, t_end=30.0)
    assert sc.radius.tolist() == [0.5, 1.5, 1.0]
    assert sc.max_speed.tolist() == [2.0, 4.0, 3.0]
    assert sc.safety_distance(0, 1) == pytest.approx(0.5 + 1.5 + 0.2)
    sim = ftnav.Simulation(sc, "lbf")
    least = np.inf
    while True:
        x, v = np.array(sim.x), np.array(sim.v)
        for i in range(3):
            assert np.linalg.norm(v[i]) <= sc.max_speed[i] * (1 + 1e-9)
            for j in range(i + 1, 3):
                least = min(least, np.linalg.norm(x[i] - x[j]) - sc.safety_distance(i, j))
        if not sim.step():
            break
    assert least >= -1e-9
    s = sim.summary()
    assert s["all_arrived"] and s["safety_violations"] == 0
    assert [a["radius"] for a in s["per_agent"]] == [0.5, 1.5, 1.0]
    with pytest.raises(ValueError, match="radii: 2 values for 3 agents"):
        ftnav.scenario_from_arrays(starts, goals, radii=[1.0, 1.0])
