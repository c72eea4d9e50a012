"""A run whose events add and remove agents and change goals (scenarios/examples/events-2d.json):
ftnav.rundir reads it by frame and id (ids, present, positions against trajectory.csv's rows),
every figure and the viewer page are made from it, and a trajectory whose rows are not grouped
by frame in ascending id is refused with a one-line error naming the file and line. Needs
FTNAV_EXE; the page is also loaded in Chromium where FTNAV_CHROMIUM is set."""

import base64
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from ftnav import plot, view
from ftnav.rundir import Run, RunError

EXE = os.environ.get("FTNAV_EXE")
CHROMIUM = os.environ.get("FTNAV_CHROMIUM")
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EVENTS = os.path.join(ROOT, "scenarios", "examples", "events-2d.json")
pytestmark = pytest.mark.skipif(not EXE, reason="FTNAV_EXE not set")


def ftnav_cli(*args):
    return subprocess.run([EXE, *map(str, args)], capture_output=True, text=True)


@pytest.fixture(scope="module")
def events_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("events") / "run"
    r = ftnav_cli("run", EVENTS, "--out", d, "--record-every", "10", "--quiet")
    assert r.returncode == 0, r.stderr
    return d


def _rows(run_dir):
    return np.genfromtxt(run_dir / "trajectory.csv", delimiter=",", skip_header=1)


def test_reader_gives_ids_and_presence(events_run):
    raw = _rows(events_run)
    run = Run(str(events_run))
    assert run.agents_change and run.N == 5 and run.dim == 2
    np.testing.assert_array_equal(run.ids, [0, 1, 2, 3, 4])  # agent 4 added at t = 1 s
    times = np.unique(raw[:, 0])
    assert run.frame_count == len(times)
    np.testing.assert_array_equal(run.t, times)
    assert run.x.shape == (len(times), 5, 2) and run.present.shape == (len(times), 5)
    for k, t in enumerate(run.t):
        rows = raw[raw[:, 0] == t]
        cols = np.searchsorted(run.ids, rows[:, 1].astype(int))
        np.testing.assert_array_equal(np.flatnonzero(run.present[k]), cols)
        np.testing.assert_array_equal(run.x[k, cols], rows[:, 2:4])
        np.testing.assert_array_equal(run.v[k, cols], rows[:, 4:6])
        np.testing.assert_array_equal(run.B[k, cols], rows[:, 6])
        assert np.all(np.isnan(run.x[k, ~run.present[k]]))
    # agent 4 exists from t = 1 s, agent 2 until its removal at t = 3 s
    np.testing.assert_array_equal(run.present[:, 4], run.t >= 1 - 1e-9)
    np.testing.assert_array_equal(run.present[:, 2], run.t < 3 - 1e-9)
    assert run.added_at[4] == 1 and run.removed_at[2] == 3 and np.isinf(run.removed_at[0])
    np.testing.assert_array_equal(run.start[4], [0, 15])
    assert run.radius[4] == 0.8
    # goals: agent 0 sent elsewhere at 6 s, agent 1 at 2 s by way of a waypoint
    np.testing.assert_array_equal(run.goal[0], [-12, -4])
    np.testing.assert_array_equal(run.goal_at(5.0)[0], [12, -1])
    np.testing.assert_array_equal(run.goal_at(6.0)[0], [-12, -4])
    np.testing.assert_array_equal(run.goal_times[1], [0, 2])
    np.testing.assert_array_equal(run.waypoints[1], [[10, -6]])
    with open(events_run / "summary.json") as f:
        per_agent = json.load(f)["per_agent"]
    assert [a["agent"] for a in per_agent] == list(run.ids)
    arrival = run.arrival_times()
    for a, t in zip(per_agent, arrival):
        assert (a["arrival_time"] is None and np.isnan(t)) or a["arrival_time"] == t
    # distances.csv: the first frame's pairs, NaN once agent 2 is gone
    assert run.pair_names[:3] == ["d_0_1", "d_0_2", "d_0_3"]
    late = run.dist_t > 3.5
    assert np.all(np.isnan(run.pair_distance[late, 1])) and np.all(np.isfinite(
        run.pair_distance[late, 0]))
    # decimated: the frames asked for are among those read, first and last kept
    few = Run(str(events_run), max_frames=5, times=[2.95, 3.0])
    assert few.frames[0] == 0 and few.frames[-1] == run.frame_count - 1
    for tq in (2.95, 3.0):
        k = int(np.argmin(np.abs(run.t - tq)))
        assert k in few.frames
        f = list(few.frames).index(k)
        np.testing.assert_array_equal(few.present[f], run.present[k])
        np.testing.assert_array_equal(few.x[f], run.x[k])


def test_every_figure_and_the_page(events_run, tmp_path):
    paths = plot.plot_run(str(events_run), times=[0, 1, 2.5, 3, 6, 14], formats=("png", "svg"))
    names = {os.path.basename(p) for p in paths}
    assert names == {n + e for n in ("distances", "snapshots", "barrier", "speeds")
                     for e in (".png", ".svg")}
    svg = (events_run / "snapshots.svg").read_text()
    assert "t = 1 s, 0/5 arrived" in svg and "t = 3 s, 0/4 arrived" in svg
    r = ftnav_cli("plot", events_run, "--quiet")
    assert r.returncode == 0, r.stderr
    out = view.write_html(str(events_run), str(tmp_path / "page.html"))
    html = open(out).read()
    tag = '<script id="ftnav-data" type="application/json">'
    start = html.index(tag) + len(tag)
    data = json.loads(html[start:html.index("</script>", start)])
    run = Run(str(events_run))
    assert data["N"] == 5 and data["agents_change"]
    ids = np.frombuffer(base64.b64decode(data["ids"]), dtype="<i4")
    np.testing.assert_array_equal(ids, run.ids)
    present = np.frombuffer(base64.b64decode(data["present"]), dtype="<i4")
    np.testing.assert_array_equal(present, run.present.sum(axis=1))
    x = np.frombuffer(base64.b64decode(data["x"]), dtype="<f4").reshape(run.x.shape)
    np.testing.assert_array_equal(np.isnan(x), np.isnan(run.x))
    pi = np.frombuffer(base64.b64decode(data["pair_i"]), dtype="<i4")
    assert np.all(run.present[np.arange(len(pi)), pi])  # the closest pair: agents there
    r = ftnav_cli("view", events_run, "--out", tmp_path / "cli.html", "--quiet")
    assert r.returncode == 0, r.stderr
    r = ftnav_cli("view", events_run, "--gif", "--max-frames", "5", "--out", tmp_path / "a.gif")
    assert r.returncode == 0, r.stderr
    if CHROMIUM:
        _check_page(out, run)


def _check_page(html, run):
    sys.path.insert(0, os.path.dirname(__file__))
    from cdp import Browser

    b = Browser(CHROMIUM)
    try:
        b.open("file://" + html + "#trails=-1")
        assert b.eval("ftnav.draws()") >= 1
        pixel = lambda p: b.eval("ftnav.pixel(%s)" % json.dumps(list(map(float, p))))  # noqa
        blue = lambda px: px[2] > 150 and px[0] < 80  # noqa: E731 (a moving agent)
        k2 = int(np.flatnonzero(run.present[:, 2])[-1])  # agent 2's last frame
        b.eval("ftnav.setFrame(%d)" % k2)
        assert blue(pixel(run.x[k2, 2]))
        b.eval("ftnav.setFrame(%d)" % (k2 + 1))  # removed: no longer drawn
        assert not blue(pixel(run.x[k2, 2]))
        status = b.eval("document.getElementById('status').textContent")
        assert "/4 " in status
        b.eval("ftnav.setFrame(0)")  # agent 4 not yet there
        assert not blue(pixel(run.start[4])) and "arrived 0/4" in b.eval(
            "document.getElementById('status').textContent")
        k4 = int(np.flatnonzero(run.present[:, 4])[0])
        b.eval("ftnav.setFrame(%d)" % k4)
        assert blue(pixel(run.x[k4, 4]))
        b.eval("ftnav.setFrame(ftnav.frames - 1)")
        b.eval("location.hash = 'play'")
        b.eval("new Promise(r => setTimeout(r, 300))")
        assert b.errors() == []
    finally:
        b.close()


def _copy_run(src, dst):
    dst.mkdir()
    for f in ("scenario.json", "summary.json", "distances.csv"):
        shutil.copy(src / f, dst / f)
    return (src / "trajectory.csv").read_text().splitlines(keepends=True)


def test_rows_out_of_order_are_refused(events_run, tmp_path):
    lines = _copy_run(events_run, tmp_path / "swapped")
    k = next(i for i, ln in enumerate(lines) if ln.startswith("1.1,"))  # a frame of 5 agents
    lines[k + 1], lines[k + 2] = lines[k + 2], lines[k + 1]  # its agents 1 and 2 swapped
    (tmp_path / "swapped" / "trajectory.csv").write_text("".join(lines))
    with pytest.raises(RunError) as e:
        Run(str(tmp_path / "swapped"))
    msg = str(e.value)
    assert "trajectory.csv: line %d: agent 1 after agent 2" % (k + 3) in msg
    assert "ascending id" in msg and "\n" not in msg
    for cmd in ("plot", "view"):
        r = ftnav_cli(cmd, tmp_path / "swapped")
        assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
        assert "line %d" % (k + 3) in r.stderr
    # frames not grouped: a frame's rows split by another frame's
    lines = _copy_run(events_run, tmp_path / "split")
    k = next(i for i, ln in enumerate(lines) if ln.startswith("0.1,"))
    lines.insert(k + 2, lines.pop(next(i for i, ln in enumerate(lines) if ln.startswith("0.2,"))))
    (tmp_path / "split" / "trajectory.csv").write_text("".join(lines))
    with pytest.raises(RunError, match=r"line %d: t = 0.1 after t = 0.2.*grouped by frame"
                       % (k + 4)):
        Run(str(tmp_path / "split"))
    # an id no scenario agent or event gives
    lines = _copy_run(events_run, tmp_path / "unknown")
    lines.append("%s,9,0,0,0,0,1\n" % lines[-1].split(",")[0])  # after agent 4, last frame
    (tmp_path / "unknown" / "trajectory.csv").write_text("".join(lines))
    with pytest.raises(RunError, match="agent 9 is neither"):
        Run(str(tmp_path / "unknown"))


def test_fixed_set_rows_out_of_order_are_refused(tmp_path):
    """Without events that add or remove agents: frames of the scenario's N agents, 0 to N-1
    at one t; a swap within a frame (the row count still a whole number of frames) is refused."""
    d = tmp_path / "cr"
    r = ftnav_cli("run", os.path.join(ROOT, "scenarios", "examples", "crossing-2d.json"),
                  "--out", d, "--t-end", "2", "--record-every", "50", "--quiet")
    assert r.returncode == 0, r.stderr
    run = Run(str(d))
    assert not run.agents_change and run.present.all()
    np.testing.assert_array_equal(run.ids, np.arange(run.N))
    lines = (d / "trajectory.csv").read_text().splitlines(keepends=True)
    lines[2 * run.N + 1], lines[2 * run.N + 2] = lines[2 * run.N + 2], lines[2 * run.N + 1]
    (d / "trajectory.csv").write_text("".join(lines))
    with pytest.raises(RunError, match=r"trajectory.csv: line %d: agent 1 where agent 0 was "
                       r"expected" % (2 * run.N + 2)):
        Run(str(d))
