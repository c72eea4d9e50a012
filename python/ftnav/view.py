"""A self-contained HTML player of a run directory (and, optionally, a GIF or MP4).

    /usr/bin/python3 -m ftnav.view RUN_DIR [--out FILE] [--max-frames F] [--gif|--mp4]

The page needs no network: the data is embedded as base64 little-endian Float32/Int32
arrays and drawn by hand-written canvas 2D code (view.js next to this file). With many
agents the frames are decimated so that frames x agents x dimension stays below
VALUE_BUDGET values (about 4 bytes each, 5.3 in base64); the viewer interpolates linearly
between the frames it has. docs/viewer.md describes what is drawn and the controls.
"""

import argparse
import base64
import json
import os
import shutil
import subprocess
import sys

import numpy as np

from ftnav import _ftnav as _core
from ftnav.rundir import OBSTACLE_KINDS, Run, RunError, pick_frames, report_error

VALUE_BUDGET = 6_000_000  # positions embedded at most (floats)
MAX_FRAMES = 3000         # frames embedded at most
MAX_TRAIL_AGENTS = 3000   # agents drawn with a trail


def _b64(a, dtype):
    return base64.b64encode(np.ascontiguousarray(a, dtype=np.dtype(dtype).newbyteorder("<"))
                            .tobytes()).decode("ascii")


def frame_budget(n_agents, dim, max_frames=MAX_FRAMES):
    """Frames to embed for n agents: all up to max_frames, fewer when agents are many."""
    return int(max(2, min(max_frames, VALUE_BUDGET // max(1, n_agents * dim))))


def closest_pairs(x, static_position, present=None):
    """For each frame of x (F x N x dim): (i, j, d) of the closest pair, kinetic-kinetic or
    kinetic-static (j >= N is static agent j - N), as in distances.csv's min_distance; with
    present (F x N), among the agents there at each frame (i, j columns of x)."""
    if present is not None and not present.all():
        F, N, _ = x.shape
        pi = np.full(F, -1, dtype=np.int32)
        pj = np.full(F, -1, dtype=np.int32)
        pd = np.full(F, np.nan)
        for k in range(F):
            cols = np.flatnonzero(present[k])
            i, j, dk = closest_pairs(x[k:k + 1, cols], static_position)
            if i[0] >= 0:
                pi[k] = cols[i[0]]
                pj[k] = cols[j[0]] if j[0] < len(cols) else N + j[0] - len(cols)
                pd[k] = dk[0]
        return pi, pj, pd
    F, N, _ = x.shape
    pi = np.full(F, -1, dtype=np.int32)
    pj = np.full(F, -1, dtype=np.int32)
    pd = np.full(F, np.nan)
    if N == 0 or (N == 1 and len(static_position) == 0):
        return pi, pj, pd
    for k in range(F):
        if _core is not None:
            idx, dist = _core.nearest(np.ascontiguousarray(x[k]), static_position)
        elif N <= 3000:  # without the compiled module: all pairs
            allp = np.concatenate([x[k], static_position])
            d = np.linalg.norm(x[k][:, None, :] - allp[None, :, :], axis=2)
            d[np.arange(N), np.arange(N)] = np.inf
            idx, dist = np.argmin(d, axis=1), np.min(d, axis=1)
        else:
            continue
        i = int(np.argmin(dist))
        pi[k], pj[k], pd[k] = i, int(idx[i]), dist[i]
    return pi, pj, pd


def _ragged(arrays, width):
    """Lists of rows as one (P x width) array and the (n + 1) offsets of each list in it."""
    start = np.concatenate([[0], np.cumsum([len(a) for a in arrays], dtype=np.int64)])
    flat = np.concatenate([np.reshape(a, (-1, width)) for a in arrays] + [np.empty((0, width))])
    return flat, start.astype(np.int32)


def _obstacle_values(o):
    """An obstacle's numbers as the page reads them: polygon, segment: x, y of each vertex;
    box: min then max; circle, sphere: centre then radius."""
    v = o.points.ravel()
    return np.append(v, o.radius) if o.kind in ("circle", "sphere") else v


def world_data(run):
    """The world's part of the page's document: workspace, obstacles, waypoints, routes."""
    values, ostart = _ragged([_obstacle_values(o) for o in run.obstacles], 1)
    route, rstart = _ragged(run.routes, run.dim)
    waypoint, wstart = _ragged(run.waypoints, run.dim)
    return {
        "workspace": run.workspace,                   # disk, box or none
        "box": None if run.box is None else run.box.ravel().tolist(),  # min, max [m]
        "bounds": run.bounds().ravel().tolist(),      # lowest, highest corner to show [m]
        "obstacle_kinds": list(OBSTACLE_KINDS),       # the names of obstacle_kind's codes
        "obstacle_kind": _b64([OBSTACLE_KINDS.index(o.kind) for o in run.obstacles], "i4"),
        "obstacle_start": _b64(ostart, "i4"),         # (K + 1) offsets into obstacle_values
        "obstacle_values": _b64(values, "f4"),        # _obstacle_values of each [m]
        "obstacle_labels": {str(k): o.label for k, o in enumerate(run.obstacles) if o.label},
        "start": _b64(run.route_origin, "f4"),        # (N x dim) where routes begin [m]
        "route_start": _b64(rstart, "i4"),            # (N + 1) offsets into route (points)
        "route": _b64(route, "f4"),                   # (P x dim) route points [m]
        "waypoint_start": _b64(wstart, "i4"),         # (N + 1) offsets into waypoint (points)
        "waypoint": _b64(waypoint, "f4"),             # (Q x dim) waypoints [m]
    }


def build_data(run):
    """The document the page reads: metadata plus base64 arrays."""
    arrival = run.arrival_times()
    pi, pj, pd = closest_pairs(run.x, run.static_position, run.present)
    arrived = np.array([int(np.sum(here & (arrival <= t + 1e-12)))
                        for t, here in zip(run.t, run.present)], dtype=np.int32)
    goals, goal_start = _ragged(run.goals, run.dim)
    trail_agents = np.unique(np.linspace(0, run.N - 1, min(run.N, MAX_TRAIL_AGENTS))
                             .astype(np.int32))
    sm = run.summary or {}
    return {
        "name": run.name, "controller": run.controller, "dim": run.dim,
        "N": run.N, "M": run.M, "F": len(run.t), "recorded_frames": run.frame_count,
        "R": run.R, "r": run.r, "d_c": run.d_c,
        "stop_reason": sm.get("stop_reason"), "makespan": sm.get("makespan"),
        "run_min_distance": sm.get("min_distance"),
        "t": _b64(run.t, "f8"),
        "x": _b64(run.x, "f4"),                       # (F x N x dim) [m]
        "goal": _b64(run.goal, "f4"),                 # (N x dim) [m]
        "static": _b64(run.static_position, "f4"),    # (M x dim) [m]
        "static_r": _b64(run.static_radius, "f4"),    # (M) [m]
        "agent_r": _b64(run.radius, "f4"),            # (N) [m]
        "arrival": _b64(np.nan_to_num(arrival, nan=np.inf), "f8"),  # (N) [s], inf: never
        "pair_i": _b64(pi, "i4"), "pair_j": _b64(pj, "i4"),  # (F) closest pair
        "pair_d": _b64(pd, "f4"),                     # (F) its distance [m]
        "arrived": _b64(arrived, "i4"),               # (F) agents arrived by t
        "trail_agents": _b64(trail_agents, "i4"),
        # agents that come and go: the id of each column, the agents there at each frame,
        # each agent's goals in order and when each was given (one each for a fixed set)
        "agents_change": bool(run.agents_change),
        "ids": _b64(run.ids, "i4"),                   # (N)
        "present": _b64(run.present.sum(axis=1), "i4"),  # (F) agents there
        "goal_start": _b64(goal_start, "i4"),         # (N + 1) offsets into goals (points)
        "goals": _b64(goals, "f4"),                   # (G x dim) [m]
        "goal_times": _b64(np.concatenate(run.goal_times), "f8"),  # (G) [s]
        **world_data(run),
    }


def render_html(data):
    here = os.path.dirname(os.path.abspath(__file__))
    with open(os.path.join(here, "view.html")) as f:
        page = f.read()
    with open(os.path.join(here, "view.js")) as f:
        script = f.read()
    # </ cannot occur in the JSON (base64, numbers, names escaped below), so the script holds
    doc = json.dumps(data, allow_nan=False, separators=(",", ":")).replace("</", "<\\/")
    title = "ftnav: %s / %s" % (data["name"], data["controller"])
    title = title.replace("&", "&amp;").replace("<", "&lt;")
    # the data last: nothing is looked for inside it
    return (page.replace("@SCRIPT@", script.replace("</script", "<\\/script"))
            .replace("@TITLE@", title).replace("@DATA@", doc))


def load(run_dir, max_frames=None):
    """The run read with the frames the viewer embeds."""
    try:  # N and dim from the scenario first, to know how many frames to read
        with open(os.path.join(os.path.abspath(run_dir), "scenario.json")) as f:
            s = json.load(f)
        n, dim = len(s.get("agents", [])), int(s.get("dimension", 2))
        n += sum(isinstance(e, dict) and "add" in e for e in s.get("events") or [])
    except (OSError, ValueError, AttributeError, TypeError):
        n, dim = 1, 2  # Run() below reports the problem
    return Run(run_dir, max_frames=frame_budget(n, dim, max_frames or MAX_FRAMES))


def write_html(run_dir, out=None, max_frames=None):
    """Writes the viewer page of a run; returns its path (default RUN_DIR/view.html)."""
    run = load(run_dir, max_frames)
    out = out or os.path.join(run.dir, "view.html")
    html = render_html(build_data(run))
    tmp = os.path.join(os.path.dirname(os.path.abspath(out)), "." + os.path.basename(out) + ".tmp")
    with open(tmp, "w") as f:
        f.write(html)
    os.replace(tmp, out)
    return out


def write_movie(run_dir, out, kind, max_frames=300, fps=25):
    """GIF (Pillow, or ffmpeg) or MP4 (ffmpeg) of the run, drawn with matplotlib."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.animation as animation
    import matplotlib.pyplot as plt
    from matplotlib.collections import EllipseCollection

    from ftnav import plot

    ffmpeg = shutil.which("ffmpeg")
    if kind == "mp4" and not ffmpeg:
        raise MissingTool("--mp4 needs ffmpeg, which is not installed (apt-get install ffmpeg); "
                          "--gif works without it, and so does the HTML viewer")
    if kind == "gif" and not ffmpeg:
        try:
            import PIL  # noqa: F401
        except ImportError:
            raise MissingTool("--gif needs ffmpeg or Pillow (apt-get install ffmpeg or "
                              "python3-pil); neither is installed") from None
    run = Run(run_dir, max_frames=max_frames)
    out = out or os.path.join(run.dir, "view." + kind)
    frames = pick_frames(len(run.t), max_frames)
    fig, ax = plt.subplots(figsize=(5, 5), dpi=100)
    if run.workspace == "disk":  # the disk's square, as before
        xlim = ylim = (-1.05 * run.R, 1.05 * run.R)
    else:
        xlim, ylim = plot.limits(run, (0, 1))
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    plot.draw_world(ax, run, (0, 1), range(run.N))
    if run.M:
        d = 2 * run.static_radius
        ax.add_collection(EllipseCollection(d, d, np.zeros(run.M), units="xy",
                                            offsets=run.static_position[:, :2],
                                            offset_transform=ax.transData, facecolors="0.6"))
    ax.scatter(run.goal[:, 0], run.goal[:, 1], marker="x", s=6, c="0.5", lw=0.6)
    d = 2 * run.radius
    where = lambda k: np.nan_to_num(run.x[k][:, :2], nan=1e6 * run.R)  # noqa: E731 (away)
    agents = EllipseCollection(d, d, np.zeros(run.N), units="xy", offsets=where(0),
                               offset_transform=ax.transData, facecolors="C0",
                               edgecolors="k", linewidths=0.4)
    ax.add_collection(agents)
    title = ax.set_title("")
    arrival = run.arrival_times()

    def draw(k):
        agents.set_offsets(where(k))
        agents.set_facecolors(np.where((arrival <= run.t[k] + 1e-12)[:, None],
                                       [[0.16, 0.63, 0.24, 1]], [[0.12, 0.47, 0.71, 1]]))
        title.set_text("%s / %s   t = %.3f s" % (run.name, run.controller, run.t[k]))
        return agents, title

    anim = animation.FuncAnimation(fig, draw, frames=frames, blit=False)
    writer = (animation.FFMpegWriter(fps=fps) if ffmpeg else animation.PillowWriter(fps=fps))
    anim.save(out, writer=writer)
    plt.close(fig)
    return out


class MissingTool(Exception):
    """An optional external tool is not installed."""


def main(argv=None):
    ap = argparse.ArgumentParser(prog="ftnav view", description=__doc__.split("\n")[0])
    ap.add_argument("run_dir", metavar="RUN_DIR", help="a directory written by `ftnav run`")
    ap.add_argument("--out", help="output file (default RUN_DIR/view.html, .gif or .mp4)")
    ap.add_argument("--max-frames", type=int, default=None,
                    help="frames embedded at most (default %d; fewer with many agents)"
                    % MAX_FRAMES)
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--gif", action="store_true", help="write an animated GIF instead")
    g.add_argument("--mp4", action="store_true", help="write an MP4 (needs ffmpeg) instead")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    try:
        if a.max_frames is not None and a.max_frames < 2:
            raise RunError("command line: --max-frames: must be >= 2")
        if a.gif or a.mp4:
            path = write_movie(a.run_dir, a.out, "gif" if a.gif else "mp4",
                               max_frames=a.max_frames or 300)
        else:
            path = write_html(a.run_dir, a.out, a.max_frames)
    except MissingTool as e:
        print("ftnav view: skipped: %s" % e, file=sys.stderr)
        return 0
    except (RunError, OSError) as e:
        return report_error(e, a.run_dir)
    if not a.quiet:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
