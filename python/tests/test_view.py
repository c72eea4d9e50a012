"""The HTML viewer in headless Chromium: loads without errors, the slider moves the agents,
the first and last frames look different, obstacles and the workspace box are drawn where they
are. Needs FTNAV_CHROMIUM (ctest sets it)."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(__file__))
from cdp import Browser  # noqa: E402
from worlds import world_2d  # noqa: E402

from ftnav import view  # noqa: E402

CHROMIUM = os.environ.get("FTNAV_CHROMIUM")
pytestmark = pytest.mark.skipif(not CHROMIUM, reason="FTNAV_CHROMIUM not set")


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    run = tmp_path_factory.mktemp("run")
    subprocess.run([os.environ["FTNAV_EXE"], "run", "paper-example-1", "--controller", "lbf",
                    "--out", str(run), "--record-every", "20", "--quiet"], check=True)
    html = view.write_html(str(run))
    b = Browser(CHROMIUM)
    try:
        b.open("file://" + html + "#trails=0")
        yield b, run
    finally:
        b.close()


SETTLE = "new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))"


def _shot(b, frame):
    """Screenshot of a frame once it has reached the screen: two animation frames later, then
    100 ms and two more (on a loaded machine two frames alone were once not enough: the same
    frame's first screenshot differed from its second)."""
    b.eval("ftnav.setFrame(%s)" % frame)
    b.eval(SETTLE)
    b.eval("new Promise(r => setTimeout(r, 100))")
    b.eval(SETTLE)
    return b.screenshot()


def _colour(px):
    """'moving' (blue), 'arrived' (green) or 'other' for an RGBA pixel."""
    r, g, b, _ = px
    if b > 150 and r < 80:
        return "moving"
    if g > 130 and r < 80 and b < 80:
        return "arrived"
    return "other"


def test_loads_without_errors(page):
    b, _ = page
    assert b.eval("typeof window.ftnav") == "object"
    assert b.eval("ftnav.draws()") >= 1
    assert b.errors() == []


def test_slider_moves_the_agents(page):
    b, run = page
    with open(os.path.join(run, "scenario.json")) as f:
        agents = json.load(f)["agents"]
    with open(os.path.join(run, "summary.json")) as f:
        assert json.load(f)["all_arrived"]
    last = b.eval("ftnav.frames") - 1
    # through the slider's own input event, as a user moves it
    drag = ("(() => { const s = document.getElementById('slider'); s.value = '%s';"
            " s.dispatchEvent(new Event('input')); return ftnav.frame(); })()")
    assert b.eval(drag % 0) == 0
    for a in agents:  # at frame 0 each agent is drawn at its start, none yet at its goal
        assert _colour(b.eval("ftnav.pixel(%s)" % json.dumps(a["start"]))) == "moving"
        assert _colour(b.eval("ftnav.pixel(%s)" % json.dumps(a["goal"]))) == "other"
    assert b.eval(drag % last) == last
    for a in agents:  # at the last frame every agent sits at its goal, arrived
        assert _colour(b.eval("ftnav.pixel(%s)" % json.dumps(a["goal"]))) == "arrived"
        assert _colour(b.eval("ftnav.pixel(%s)" % json.dumps(a["start"]))) == "other"
    status = b.eval("document.getElementById('status').textContent")
    assert "arrived 4/4" in status
    assert b.errors() == []


def test_first_and_last_screenshots_differ(page):
    b, _ = page
    first = _shot(b, 0)
    last = _shot(b, "ftnav.frames - 1")
    again = _shot(b, 0)
    assert first[:8] == b"\x89PNG\r\n\x1a\n"
    assert first != last
    assert first == again  # the same frame draws the same picture


def test_hash_selects_the_last_frame(page):
    b, _ = page
    b.eval("location.hash = 'frame=last'")
    b.eval("new Promise(r => setTimeout(r, 50))")
    assert b.eval("ftnav.frame()") == b.eval("ftnav.frames") - 1


# a box workspace with one obstacle of each 2D kind, waypoints and visibility routing
WORLD = world_2d(1.0, agents=2)

WORLD3D = {"name": "world3d", "dimension": 3, "dt": 0.05, "t_end": 1.0,
           "workspace": {"box": {"min": [-15, -15, -10], "max": [15, 15, 10]}},
           "obstacles": [{"box": {"min": [-3, -4, 2], "max": [3, 4, 8]}}],
           "agents": [{"start": [-10, 0, 0], "goal": [10, 0, 0]},
                      {"start": [10, 10, -5], "goal": [-10, 10, -5]}]}


def _world_page(d, doc):
    (d / "world.json").write_text(json.dumps(doc))
    subprocess.run([os.environ["FTNAV_EXE"], "run", str(d / "world.json"), "--controller",
                    "lbf", "--out", str(d / "run"), "--record-every", "5", "--quiet"], check=True)
    return view.write_html(str(d / "run"))


def _grey(px, lo, hi):
    """An RGBA pixel of a grey in [lo, hi] (obstacles are grey, agents blue or green)."""
    return max(px[:3]) - min(px[:3]) <= 6 and lo <= px[0] <= hi


def test_obstacles_and_workspace_are_drawn(tmp_path):
    html = _world_page(tmp_path, WORLD)
    b = Browser(CHROMIUM)
    try:
        b.open("file://" + html + "#trails=0")
        assert b.eval("ftnav.frame()") == 0
        pixel = lambda p: b.eval("ftnav.pixel(%s)" % json.dumps(p))  # noqa: E731
        # inside the polygon (off its label), the circle, the box: filled grey
        for p in ([1, -3], [-12, 6], [13.5, 6.5]):
            assert _grey(pixel(p), 150, 215), (p, pixel(p))
        assert _grey(pixel([10, -9]), 0, 120)  # the segment: a thick dark line
        for p in ([-16, 8], [6, -9], [18, 10]):  # free space inside the box: white
            assert pixel(p)[:3] == [255, 255, 255], (p, pixel(p))
        # the box workspace's outline, and nothing outside it
        edge = [pixel([x, 0]) for x in (-20, 20)] + [pixel([0, y]) for y in (-12, 12)]
        assert all(_grey(px, 0, 200) for px in edge), edge
        assert pixel([0, 12.6])[:3] == [255, 255, 255]
        assert b.errors() == []
    finally:
        b.close()


def test_3d_obstacles_follow_the_plane(tmp_path):
    """A box above the x-y plane's agents: its projection in x-y and in x-z."""
    html = _world_page(tmp_path, WORLD3D)
    b = Browser(CHROMIUM)
    try:
        b.open("file://" + html + "#trails=0")
        pixel = lambda p: b.eval("ftnav.pixel(%s)" % json.dumps(p))  # noqa: E731
        assert _grey(pixel([0, 0, 5]), 180, 235)    # x-y: the box's shadow (faint)
        assert _grey(pixel([0, -6, 5]), 255, 255)   # x-y: beside it, white
        plane = ("(() => { const s = document.getElementById('plane'); s.value = '0,2';"
                 " s.dispatchEvent(new Event('change')); })()")
        b.eval(plane)
        assert _grey(pixel([0, -6, 5]), 180, 235)   # x-z: y does not count, z = 5 is in it
        assert _grey(pixel([0, 0, -5]), 255, 255)   # x-z: below the box, white
        assert b.errors() == []
    finally:
        b.close()


def test_many_agents_are_decimated_and_play(tmp_path):
    """10^4 agents: the page stays within the value budget, loads and plays."""
    n, frames = 10000, 60
    rng = np.random.default_rng(3)
    x0 = rng.uniform(-90, 90, (n, 2))
    run = tmp_path
    doc = {"name": "many", "dimension": 2, "R": 98.0, "r": 0.3, "d_c": 0.7, "dt": 0.01,
           "agents": [{"start": s, "goal": [-s[0], -s[1]]} for s in x0.tolist()]}
    (run / "scenario.json").write_text(json.dumps(doc))
    with open(run / "trajectory.csv", "w") as f:  # straight lines start -> goal
        f.write("t,agent,x,y,vx,vy,B\n")
        for k in range(frames):
            a = k / (frames - 1)
            p = x0 * (1 - 2 * a)
            f.writelines("%g,%d,%.4f,%.4f,0,0,\n" % (k * 0.01, i, p[i, 0], p[i, 1])
                         for i in range(n))
    html = view.write_html(str(run))
    assert os.path.getsize(html) < 40e6
    b = Browser(CHROMIUM)
    try:
        b.open("file://" + html + "#play")
        b.eval("new Promise(r => setTimeout(r, 500))")
        assert b.eval("ftnav.draws()") > 2  # the animation ran
        assert b.eval("ftnav.frame()") > 0
        assert b.errors() == []
    finally:
        b.close()
