"""`ftnav plot` and `ftnav view` on run directories made by the tool: the files, the frames
chosen, the reader against numpy's own CSV parser, the world drawn (obstacles, workspace,
waypoints, routes) and the exit codes on bad input."""

import json
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from ftnav import plot, view
from ftnav.rundir import Run, RunError, read_obstacle

sys.path.insert(0, os.path.dirname(__file__))
from worlds import world_2d  # noqa: E402

EXE = os.environ.get("FTNAV_EXE")
PNG = b"\x89PNG\r\n\x1a\n"


def ftnav_cli(*args):
    return subprocess.run([EXE, *map(str, args)], capture_output=True, text=True)


@pytest.fixture(scope="module")
def run2d(tmp_path_factory):
    d = tmp_path_factory.mktemp("ex2")
    r = ftnav_cli("run", "paper-example-2", "--controller", "lbf", "--out", d,
                  "--record-every", "25", "--quiet")
    assert r.returncode == 0, r.stderr
    return d


@pytest.fixture(scope="module")
def run3d(tmp_path_factory):
    d = tmp_path_factory.mktemp("ball")
    doc = {"name": "ball", "dimension": 3, "R": 20.0, "dt": 0.01, "t_end": 10.0,
           "agents": [{"start": [-10, 0, 1], "goal": [10, 0, -1]},
                      {"start": [10, 1, 0], "goal": [-10, -1, 0]},
                      {"start": [0, -10, 0], "goal": [0, 10, 2]}]}
    (d / "ball.json").write_text(json.dumps(doc))
    r = ftnav_cli("run", d / "ball.json", "--controller", "lbf", "--out", d / "run",
                  "--record-every", "10", "--quiet")
    assert r.returncode == 0, r.stderr
    return d / "run"


# a box workspace with one obstacle of each 2D kind, waypoints and visibility routing
WORLD = world_2d(2.0)

WORLD3D = {"name": "world3d", "dimension": 3, "dt": 0.05, "t_end": 1.0,
           "workspace": {"box": {"min": [-15, -15, -10], "max": [15, 15, 10]}},
           "obstacles": [{"box": {"min": [-3, -4, -2], "max": [3, 4, 5]}},
                         {"sphere": {"center": [8, 7, -4], "radius": 2.5}}],
           "agents": [{"start": [-10, 0, 0], "goal": [10, 0, 0]},
                      {"start": [10, -8, 3], "goal": [-10, -8, 3]}]}


def _run_doc(d, doc):
    (d / "world.json").write_text(json.dumps(doc))
    r = ftnav_cli("run", d / "world.json", "--controller", "lbf", "--out", d / "run",
                  "--record-every", "5", "--quiet")
    assert r.returncode == 0, r.stderr
    return d / "run"


@pytest.fixture(scope="module")
def world2d(tmp_path_factory):
    return _run_doc(tmp_path_factory.mktemp("world"), WORLD)


@pytest.fixture(scope="module")
def world3d(tmp_path_factory):
    return _run_doc(tmp_path_factory.mktemp("world3d"), WORLD3D)


def _artist(ax, gid):
    found = [a for a in ax.get_children() if a.get_gid() == gid]
    assert len(found) == 1, "%s: %d artists" % (gid, len(found))
    return found[0]


def _extents(path):
    """(lo, hi) corners of a path's vertices."""
    v = path.vertices
    return v.min(axis=0), v.max(axis=0)


def test_reader_matches_numpy_loadtxt(run2d):
    raw = np.loadtxt(run2d / "trajectory.csv", delimiter=",", skiprows=1)
    run = Run(str(run2d))
    F = raw.shape[0] // run.N
    raw = raw.reshape(F, run.N, -1)
    assert run.frame_count == F and run.N == 20 and run.dim == 2
    np.testing.assert_array_equal(run.t, raw[:, 0, 0])
    np.testing.assert_array_equal(run.x, raw[:, :, 2:4])
    np.testing.assert_array_equal(run.v, raw[:, :, 4:6])
    np.testing.assert_array_equal(run.B, raw[:, :, 6])
    dist = np.loadtxt(run2d / "distances.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(run.pair_distance, dist[:, 2:])
    assert len(run.pair_names) == 190
    # decimated: first and last frames kept, plus the frames nearest the asked times
    few = Run(str(run2d), max_frames=5, times=[0.33, 2.0])
    assert few.frames[0] == 0 and few.frames[-1] == F - 1
    for tq in (0.33, 2.0):
        k = int(np.argmin(np.abs(raw[:, 0, 0] - tq)))
        assert k in few.frames
        np.testing.assert_array_equal(few.x[list(few.frames).index(k)], raw[k, :, 2:4])


def test_reader_takes_trajectory_npy(run2d, tmp_path):
    for f in ("scenario.json", "summary.json", "distances.csv"):
        shutil.copy(run2d / f, tmp_path / f)
    raw = np.loadtxt(run2d / "trajectory.csv", delimiter=",", skiprows=1)
    frames = raw.reshape(-1, 20, raw.shape[1])  # as `ftnav run --format npy` writes them
    np.save(tmp_path / "trajectory.npy", frames[:, :, 2:])
    np.save(tmp_path / "trajectory_t.npy", frames[:, 0, 0])
    a, b = Run(str(run2d)), Run(str(tmp_path))
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.t, b.t)


def test_plot_writes_every_figure(run2d):
    r = ftnav_cli("plot", run2d, "--times", "0,1,3,6")
    assert r.returncode == 0, r.stderr
    for name in ("distances", "snapshots", "barrier", "speeds"):
        with open(run2d / (name + ".png"), "rb") as f:
            assert f.read(8) == PNG
        ET.parse(run2d / (name + ".svg"))  # well-formed XML
    assert len(r.stdout.split()) == 8
    svg = (run2d / "snapshots.svg").read_text()
    for t in ("t = 0 s", "t = 1 s", "t = 3 s", "t = 6 s"):
        assert t in svg  # one panel per asked time (frames every 0.05 s)


def test_plot_3d_has_projections_and_a_3d_view(run3d):
    paths = plot.plot_run(str(run3d), formats=("png",))
    names = {os.path.basename(p) for p in paths}
    assert names == {"distances.png", "snapshots.png", "view3d.png", "barrier.png", "speeds.png"}


def test_plot_and_view_errors_are_one_line(tmp_path, run2d):
    missing = tmp_path / "nope"
    for cmd in ("plot", "view"):
        r = ftnav_cli(cmd, missing)
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and "nope" in r.stderr
    empty = tmp_path / "empty"
    empty.mkdir()
    r = ftnav_cli("plot", empty)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "scenario.json" in r.stderr
    shutil.copy(run2d / "scenario.json", empty / "scenario.json")
    r = ftnav_cli("view", empty)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "trajectory.csv" in r.stderr
    r = ftnav_cli("plot", run2d, "--times", "a,b")
    assert r.returncode == 2 and "--times" in r.stderr
    (empty / "trajectory.csv").write_text("t,agent,x,y,vx,vy,B\n0,0,1,2,3,4,5\n")
    with pytest.raises(RunError, match="whole number of frames"):
        Run(str(empty))


def test_view_is_self_contained(run2d, tmp_path):
    out = tmp_path / "page.html"
    r = ftnav_cli("view", run2d, "--out", out)
    assert r.returncode == 0, r.stderr
    html = out.read_text()
    assert "http://" not in html and "https://" not in html and " src=" not in html
    tag = '<script id="ftnav-data" type="application/json">'
    start = html.index(tag) + len(tag)
    data = json.loads(html[start:html.index("</script>", start)])
    run = Run(str(run2d))
    assert data["N"] == 20 and data["F"] == run.frame_count
    x = np.frombuffer(__import__("base64").b64decode(data["x"]), dtype="<f4")
    np.testing.assert_allclose(x.reshape(run.x.shape), run.x, rtol=1e-6, atol=1e-5)


def test_view_decimates_many_agents():
    assert view.frame_budget(10000, 2) * 10000 * 2 <= view.VALUE_BUDGET
    assert view.frame_budget(4, 2) == view.MAX_FRAMES


def test_gif_and_mp4(run2d, tmp_path):
    r = ftnav_cli("view", run2d, "--gif", "--max-frames", "5", "--out", tmp_path / "a.gif")
    assert r.returncode == 0, r.stderr
    with open(tmp_path / "a.gif", "rb") as f:
        assert f.read(6) in (b"GIF89a", b"GIF87a")
    r = ftnav_cli("view", run2d, "--mp4", "--max-frames", "5", "--out", tmp_path / "a.mp4")
    assert r.returncode == 0, r.stderr
    if shutil.which("ffmpeg"):
        assert (tmp_path / "a.mp4").stat().st_size > 0
    else:
        assert "skipped" in r.stderr and "ffmpeg" in r.stderr
        assert not (tmp_path / "a.mp4").exists()


def test_reader_reads_the_world(world2d):
    run = Run(str(world2d))
    assert run.workspace == "box"
    np.testing.assert_array_equal(run.box, [[-20, -12], [20, 12]])
    assert [o.kind for o in run.obstacles] == ["polygon", "segment", "circle", "box"]
    assert run.obstacles[0].label == "rock" and run.obstacles[2].radius == 2.5
    np.testing.assert_array_equal(run.waypoints[0], [[0, 8]])
    assert [len(w) for w in run.waypoints[1:]] == [0, 0]
    with open(world2d / "summary.json") as f:
        per_agent = json.load(f)["per_agent"]
    for i, a in enumerate(per_agent):
        np.testing.assert_array_equal(run.routes[i], a.get("route", np.empty((0, 2))))
    assert len(run.routes[1]) > 0  # round the segment: visibility routing gave a route
    lo, hi = run.bounds()
    assert np.all(lo <= [-20, -12]) and np.all(hi >= [20, 12])
    with pytest.raises(RunError, match=r"obstacles\[3\]: expected one of polygon"):
        read_obstacle({"blob": []}, 2, "obstacles[3]")
    with pytest.raises(RunError, match="malformed circle"):
        read_obstacle({"circle": {"center": [1, 2]}}, 2, "obstacles[0]")


def test_snapshots_draw_the_world(world2d):
    """Every obstacle at its place, the box's outline, waypoints and routes."""
    run = Run(str(world2d))
    fig = plot.snapshot_figure(run, [0.0])
    ax = fig.axes[0]
    filled = _artist(ax, "obstacles").get_paths()
    assert len(filled) == 3  # polygon, circle, box; the segment is a line
    np.testing.assert_allclose(filled[0].vertices[:4], WORLD["obstacles"][0]["polygon"])
    lo, hi = _extents(filled[1])  # the circle
    np.testing.assert_allclose(lo, [-14.5, 3.5], atol=1e-9)
    np.testing.assert_allclose(hi, [-9.5, 8.5], atol=1e-9)
    lo, hi = _extents(filled[2])  # the box
    np.testing.assert_allclose([lo, hi], [[11, 4], [16, 9]])
    np.testing.assert_allclose(_artist(ax, "segments").get_segments()[0], [[10, -10], [10, -3]])
    lo, hi = _extents(_artist(ax, "workspace").get_path().transformed(
        _artist(ax, "workspace").get_patch_transform()))
    np.testing.assert_allclose([lo, hi], [[-20, -12], [20, 12]])
    assert any(t.get_text() == "rock" for t in ax.texts)
    np.testing.assert_allclose(_artist(ax, "waypoints").get_offsets(), [[0, 8]])
    routes = _artist(ax, "routes").get_segments()
    assert len(routes) == sum(len(r) > 0 for r in run.routes)
    np.testing.assert_allclose(routes[0], [[-16, 0], [0, 8], [16, 0]])  # start, route, goal
    # the whole box in view, not the disk of R
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    assert x0 < -20 and x1 > 20 and y0 < -12 and y1 > 12 and y1 - y0 < 30 < 2 * run.R
    plt = __import__("matplotlib.pyplot").pyplot
    plt.close(fig)


def test_snapshots_project_3d_obstacles(world3d):
    """x-y and x-z panels: the projections of the box and the sphere, and of the workspace."""
    run = Run(str(world3d))
    fig = plot.snapshot_figure(run, [0.0])
    for ax, (i, j) in zip(fig.axes, [(0, 1), (0, 2)]):
        box, sphere = _artist(ax, "obstacles").get_paths()
        np.testing.assert_allclose(_extents(box), [[-3, [-4, -2][j - 1]], [3, [4, 5][j - 1]]])
        centre = np.array([8, 7, -4])[[i, j]]
        np.testing.assert_allclose(_extents(sphere), [centre - 2.5, centre + 2.5], atol=1e-9)
        ws = _artist(ax, "workspace")
        lo, hi = _extents(ws.get_path().transformed(ws.get_patch_transform()))
        np.testing.assert_allclose([lo, hi], [[-15, [-15, -10][j - 1]], [15, [15, 10][j - 1]]])
    fig3 = plot.view3d_figure(run)
    ax3 = fig3.axes[0]
    edges = _artist(ax3, "obstacles")._segments3d
    assert len(edges) == 12 + 3  # the box's edges, the sphere's three great circles
    np.testing.assert_allclose(np.min(edges[:12], axis=(0, 1)), [-3, -4, -2])
    np.testing.assert_allclose(np.max(edges[:12], axis=(0, 1)), [3, 4, 5])
    assert len(_artist(ax3, "workspace")._segments3d) == 12
    plt = __import__("matplotlib.pyplot").pyplot
    plt.close(fig)
    plt.close(fig3)


def test_disk_runs_keep_their_panels(run2d):
    """Without a world: nothing more drawn, the panels' limits the disk's square as before."""
    run = Run(str(run2d))
    assert run.workspace == "disk" and run.obstacles == [] and run.box is None
    fig = plot.snapshot_figure(run, [0.0])
    ax = fig.axes[0]
    assert not [a for a in ax.get_children()
                if a.get_gid() in ("obstacles", "segments", "workspace", "routes", "waypoints")]
    lim = plot._extent(run)
    np.testing.assert_allclose([ax.get_xlim(), ax.get_ylim()], [[-lim, lim]] * 2)
    __import__("matplotlib.pyplot").pyplot.close(fig)


def test_view_embeds_the_world(world2d, tmp_path):
    out = view.write_html(str(world2d), str(tmp_path / "page.html"))
    html = open(out).read()
    tag = '<script id="ftnav-data" type="application/json">'
    start = html.index(tag) + len(tag)
    data = json.loads(html[start:html.index("</script>", start)])

    def arr(key, dtype):
        return np.frombuffer(__import__("base64").b64decode(data[key]), dtype=dtype)

    assert data["workspace"] == "box" and data["box"] == [-20, -12, 20, 12]
    kinds = [data["obstacle_kinds"][k] for k in arr("obstacle_kind", "<i4")]
    assert kinds == ["polygon", "segment", "circle", "box"]
    at, values = arr("obstacle_start", "<i4"), arr("obstacle_values", "<f4")
    np.testing.assert_array_equal(values[at[0]:at[1]], np.ravel(WORLD["obstacles"][0]["polygon"]))
    np.testing.assert_array_equal(values[at[2]:at[3]], [-12, 6, 2.5])
    np.testing.assert_array_equal(values[at[3]:at[4]], [11, 4, 16, 9])
    assert data["obstacle_labels"] == {"0": "rock"}
    run = Run(str(world2d))
    rs, route = arr("route_start", "<i4"), arr("route", "<f4").reshape(-1, 2)
    for i in range(run.N):
        np.testing.assert_allclose(route[rs[i]:rs[i + 1]], run.routes[i], rtol=1e-6)
    np.testing.assert_array_equal(arr("waypoint", "<f4"), [0, 8])
    np.testing.assert_array_equal(arr("waypoint_start", "<i4"), [0, 1, 1, 1])
