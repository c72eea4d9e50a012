"""The runtime API from Python: ids, new goals and limits, agents added and removed, a driven
run recorded into a run directory that `ftnav verify` accepts, and refused edits that change
nothing."""
import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import ftnav

ROOT = pathlib.Path(__file__).resolve().parents[2]


def four():
    starts = np.array([[-12.0, 1], [12, 3], [1, -12], [-4, 12]])
    goals = np.array([[12.0, -1], [-12, 2], [-2, 12], [3, -12]])
    return ftnav.scenario_from_arrays(starts, goals, R=20, dt=0.01, t_end=40, controller="lbf")


def test_ids_goals_and_agents_change_between_steps():
    sim = ftnav.Simulation(four())
    np.testing.assert_array_equal(sim.ids, [0, 1, 2, 3])
    for _ in range(100):
        sim.step()
    new = sim.add_agent([0, 15], [0, -15], radius=0.8, max_speed=3)
    assert new == 4
    sim.remove_agent(2)
    np.testing.assert_array_equal(sim.ids, [0, 1, 3, 4])
    assert sim.x.shape == (4, 2)
    sim.set_goal(1, [4, -14], waypoints=[[10, -6]])
    sim.set_max_speed(4, 2.0)
    assert sim.v.shape == (4, 2)  # the velocity of the edited state
    sim.run()
    s = sim.summary()
    assert [a["agent"] for a in s["per_agent"]] == [0, 1, 2, 3, 4]
    assert s["per_agent"][2]["removed_at"] == pytest.approx(1.0)
    assert s["per_agent"][4]["added_at"] == pytest.approx(1.0)
    assert s["all_arrived"] and s["safety_violations"] == 0
    kinds = [next(k for k in e if k != "t") for e in sim.events]
    assert kinds == ["add", "remove", "set_goal", "set_max_speed"]
    assert sim.min_distance <= sim.min_distance_now


@pytest.mark.parametrize("edit, argument", [
    (lambda s: s.set_goal(9, [1, 1]), "set_goal.agent"),
    (lambda s: s.set_goal(0, [1, 1, 1]), "set_goal: goal"),
    (lambda s: s.set_goal(0, [float("nan"), 1]), "set_goal.goal"),
    (lambda s: s.set_goal(0, "here"), "set_goal: goal"),
    (lambda s: s.set_goal(-1, [1, 1]), "set_goal: agent"),
    (lambda s: s.set_max_speed(0, -2.0), "set_max_speed.max_speed"),
    (lambda s: s.add_agent([-12, 1.5], [0, 15]), "add_agent.start"),
    (lambda s: s.add_agent([[0, 0]], [0, 15]), "add_agent: start"),
    (lambda s: s.add_agent([0, 0], [0, 15], radius=-1), "add_agent: radius"),
    (lambda s: s.remove_agent(17), "remove_agent.agent"),
])
def test_a_refused_edit_names_its_argument_and_changes_nothing(edit, argument):
    sim = ftnav.Simulation(four())
    sim.step()
    before = (sim.x.copy(), sim.v.copy(), sim.ids.copy())
    with pytest.raises(ValueError, match=argument.replace(".", r"\.")):
        edit(sim)
    np.testing.assert_array_equal(sim.x, before[0])
    np.testing.assert_array_equal(sim.v, before[1])
    np.testing.assert_array_equal(sim.ids, before[2])
    assert sim.events == []


def test_a_recorded_driven_run_verifies_and_replays_bit_identically(tmp_path):
    sim = ftnav.Simulation(four())
    sim.record(str(tmp_path / "run"), record_every=5)
    while sim.step():
        if sim.steps == 50:
            sim.add_agent([0, 15], [0, -15])
        if sim.steps == 120:
            sim.remove_agent(0)
    sim.close()
    exe = os.environ.get("FTNAV_EXE")
    if exe:
        out = subprocess.run([exe, "verify", str(tmp_path / "run")], capture_output=True, text=True)
        assert out.returncode == 0, out.stdout + out.stderr
    doc = json.loads((tmp_path / "run" / "scenario.json").read_text())
    assert [e["t"] for e in doc["events"]] == [0.5, 1.2]
    again = ftnav.Simulation(ftnav.load_scenario(str(tmp_path / "run" / "scenario.json")))
    again.record(str(tmp_path / "again"), record_every=5)
    again.run()
    again.close()
    for name in ("trajectory.csv", "distances.csv"):
        assert (tmp_path / "run" / name).read_bytes() == (tmp_path / "again" / name).read_bytes(), name


def test_the_changing_goals_example_runs(tmp_path):
    env = dict(os.environ)
    out = subprocess.run([sys.executable, str(ROOT / "examples" / "python" / "changing_goals.py"), str(tmp_path / "r")],
                         capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "identical trajectory" in out.stdout
