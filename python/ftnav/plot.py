"""The figures of a run directory (paper Fig. 1-4 and more), as PNG and SVG files in it.

    /usr/bin/python3 -m ftnav.plot RUN_DIR [--times T1,T2,...] [--formats png,svg]

writes into RUN_DIR:

    distances.*   inter-agent distances d_ij(t) and min_j d_ij(t), with the line d = d_c
                  (paper Fig. 1, 2); a second panel zooms in near d_c
    snapshots.*   the state at the chosen times: agents as disks of their radii, goals, trails
                  so far, the fence (paper Fig. 3, 4), and the world: obstacles, a box
                  workspace's outline, waypoints and routes; 3D runs: x-y and x-z projections
    view3d.*      3D runs only: a 3D view of the final state with the trails, box and sphere
                  obstacles and a box workspace as wireframes
    barrier.*     B_i(t) (paper eq. 4) on a log scale (controllers with a barrier only)
    speeds.*      ||v_i(t)||; with more than 40 agents the median, 90 % and max over agents

Runs whose events add or remove agents: each agent is drawn while it exists (its id beside it
in the snapshots), each snapshot shows the goals in force at its time; d_ij of a pair is
drawn while both exist.

Exit codes as the ftnav tool: 2 for a directory that is not a run (missing files, bad
values), 1 for a read or write that fails.
"""

import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection, LineCollection, PatchCollection  # noqa: E402
from matplotlib.patches import Circle, Polygon, Rectangle  # noqa: E402

from ftnav.rundir import Run, RunError, report_error  # noqa: E402

MAX_FRAMES = 2000      # frames read for the time series
MAX_TRAILS = 400       # agents drawn with a trail in a snapshot
MANY_AGENTS = 40       # above this, speeds and B are shown as quantiles over agents
MAX_LABELS = 200       # obstacles drawn with their labels at most
MAX_ID_LABELS = 60     # runs whose agents change: agents labelled by id in snapshots at most
OBSTACLE_FACE, OBSTACLE_EDGE = "0.72", "0.35"  # the greys of obstacles
plt.rcParams.update({"font.size": 9, "axes.titlesize": 9, "svg.hashsalt": "ftnav",
                     "svg.fonttype": "none"})


def _save(fig, run, name, formats):
    paths = []
    for fmt in formats:
        p = os.path.join(run.dir, name + "." + fmt)
        # a fixed date keeps the files the same from run to run
        meta = {"Date": None} if fmt == "svg" else {"Software": "ftnav.plot"}
        fig.savefig(p, dpi=120, bbox_inches="tight", metadata=meta)
        paths.append(p)
    plt.close(fig)
    return paths


def _title(run, what):
    return "%s / %s: %s" % (run.name, run.controller, what)


def plot_distances(run, formats):
    """Paper Fig. 1, 2: d_ij(t) for every pair (N <= 20), min distance, d_c."""
    fig, (ax, zoom) = plt.subplots(2, 1, figsize=(7, 5.6), sharex=True,
                                   gridspec_kw={"height_ratios": [3, 2]})
    t, dmin = run.dist_t, run.min_distance
    if len(t) == 0:  # no distances.csv: from the positions read (kinetic pairs only)
        t, dmin = run.t, _min_kinetic_distance(run.x)
    for a in (ax, zoom):
        if run.pair_distance is not None:
            a.plot(t, run.pair_distance, lw=0.8, alpha=0.8)
        a.plot(t, dmin, color="k", lw=1.6, label="min distance (fence included)")
        a.axhline(run.d_c, color="r", ls="--", lw=1.2, label="d_c = %g m" % run.d_c)
    ax.set_ylabel("distance between centres [m]")
    pairs = "%d pairs d_ij" % run.pair_distance.shape[1] if run.pair_distance is not None else \
        "pairs not recorded (N > 20)"
    ax.set_title(_title(run, "inter-agent distances (%s)" % pairs))
    ax.legend(loc="upper right", fontsize=8)
    finite = dmin[np.isfinite(dmin)]
    top = max(3 * run.d_c, float(np.percentile(finite, 10)) if finite.size else 0)
    zoom.set_ylim(0, top)
    zoom.set_ylabel("near d_c [m]")
    zoom.set_xlabel("t [s]")
    if finite.size:
        k = int(np.nanargmin(dmin))
        note = "recorded min %.4g m at t = %.4g s" % (dmin[k], t[k])
        run_min = (run.summary or {}).get("min_distance")
        if run_min is not None and run_min < dmin[k] - 1e-12:
            note += "\nmin over every step %.4g m (summary.json)" % run_min
            zoom.axhline(run_min, color="0.3", ls=":", lw=1)
        zoom.annotate(note, (t[k], dmin[k]),
                      xytext=(0.55, 0.15), textcoords="axes fraction", fontsize=8,
                      arrowprops={"arrowstyle": "->", "lw": 0.8})
    return _save(fig, run, "distances", formats)


def _min_kinetic_distance(x):
    out = np.full(len(x), np.nan)
    if x.shape[1] < 2 or x.shape[1] > 2000:
        return out
    for k, p in enumerate(x):
        p = p[np.all(np.isfinite(p), axis=1)]  # the agents there
        if len(p) < 2:
            continue
        d = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=2)
        np.fill_diagonal(d, np.inf)
        out[k] = d.min()
    return out


def _disks(ax, centres, radius, **kw):
    """Disks of true radius [m] (data units), fast for 10^4 of them."""
    r = np.broadcast_to(np.asarray(radius, dtype=float), (len(centres),))
    ax.add_collection(EllipseCollection(2 * r, 2 * r, np.zeros(len(r)), units="xy",
                                        offsets=centres, offset_transform=ax.transData, **kw))


def _obstacle_patch(o, i, j):
    """The filled shape of an obstacle in the plane (i, j): a polygon, a circle, a box, or in
    3D the projection of a box or a sphere; None for a segment (a line)."""
    if o.kind == "polygon":
        return Polygon(o.points, closed=True)
    if o.kind in ("circle", "sphere"):
        return Circle(o.points[0, [i, j]], o.radius)
    if o.kind == "box":
        lo, hi = o.points[:, [i, j]]
        return Rectangle(lo, *(hi - lo))
    return None


def draw_obstacles(ax, run, plane):
    """Obstacles in the plane: polygons, boxes and circles filled grey, segments as thick
    lines, labels at their centres; in 3D the projections of boxes and spheres, faint so that
    agents behind them show through."""
    i, j = plane
    patches = [p for p in (_obstacle_patch(o, i, j) for o in run.obstacles) if p is not None]
    if patches:
        ax.add_collection(PatchCollection(patches, facecolors=OBSTACLE_FACE,
                                          edgecolors=OBSTACLE_EDGE, linewidths=0.6, zorder=1,
                                          alpha=1.0 if run.dim == 2 else 0.35, gid="obstacles"))
    segments = [o.points for o in run.obstacles if o.kind == "segment"]
    if segments:
        ax.add_collection(LineCollection(segments, colors=OBSTACLE_EDGE, lw=2.5, zorder=1,
                                         capstyle="round", gid="segments"))
    if len(run.obstacles) <= MAX_LABELS:
        for o in run.obstacles:
            if o.label:
                ax.annotate(o.label, o.points[:, [i, j]].mean(axis=0), fontsize=6, color="0.15",
                            ha="center", va="center", zorder=5)


def draw_workspace(ax, run, plane):
    """A box workspace as its outline. The disk shows as the panels' limits and the fence;
    without a workspace there is nothing to draw."""
    if run.box is None:
        return
    lo, hi = run.box[:, list(plane)]
    ax.add_patch(Rectangle(lo, *(hi - lo), fill=False, edgecolor="0.25", lw=1.0, zorder=1,
                           gid="workspace"))


def draw_routes(ax, run, plane, agents):
    """The agents' waypoints (small diamonds) and routes (dashed thin lines from the start
    through the route's points to the goal), each in its agent's colour."""
    i, j = plane
    colors = _colors(run.N)
    routed = [a for a in agents if len(run.routes[a])]
    if routed:
        # from where it begins (NaN: not known, from its first point) through it to the goal
        lines = [np.vstack([run.route_origin[a], run.routes[a], run.goal[a]])[:, [i, j]]
                 for a in routed]
        lines = [q[np.all(np.isfinite(q), axis=1)] for q in lines]
        ax.add_collection(LineCollection(lines, colors=colors[routed], lw=0.7, linestyles="--",
                                         alpha=0.8, zorder=2, gid="routes"))
    marked = [a for a in agents if len(run.waypoints[a])]
    if marked:
        p = np.concatenate([run.waypoints[a] for a in marked])
        c = np.repeat(colors[marked], [len(run.waypoints[a]) for a in marked], axis=0)
        ax.scatter(p[:, i], p[:, j], marker="D", s=10, facecolors="none", edgecolors=c, lw=0.7,
                   zorder=3, gid="waypoints")


def draw_world(ax, run, plane, agents):
    """The workspace, obstacles and the routes of `agents` in the plane (i, j)."""
    draw_workspace(ax, run, plane)
    draw_obstacles(ax, run, plane)
    draw_routes(ax, run, plane, agents)


def limits(run, plane):
    """The x and y limits of a panel in the plane (i, j) [m]: the disk's square as before; with
    a box or no workspace what there is to see (Run.bounds) with a margin."""
    if run.workspace == "disk":
        lim = _extent(run)
        return (-lim, lim), (-lim, lim)
    lo, hi = run.bounds()[:, list(plane)]
    pad = 0.03 * float(np.max(hi - lo))
    return (lo[0] - pad, hi[0] + pad), (lo[1] - pad, hi[1] + pad)


def _snapshot_axes(ax, run, k, plane, trails):
    """One snapshot panel: state of frame k in the plane (i, j) of coordinates: the agents
    there at frame k, their goals then, the trails so far of those that existed by then."""
    i, j = plane
    names = "xyz"
    here = run.present[k]
    if run.M:
        # a 3D fence projects onto the whole disk: faint, so that agents show through it
        _disks(ax, run.static_position[:, [i, j]], run.static_radius, facecolors="0.6",
               edgecolors="0.4", linewidths=0.3, alpha=1.0 if run.dim == 2 else 0.12)
    shown = trails if trails is not None else np.arange(run.N)
    # routes and waypoints of the agents there whose last goal has been given by then
    routed = shown[here[shown] & (_last_goal_time(run)[shown] <= run.t[k] + 1e-9)]
    draw_world(ax, run, plane, routed)
    if trails is not None and k > 0:
        trails = trails[run.present[:k + 1, trails].any(axis=0)]
        seg = run.x[:k + 1][:, trails][:, :, [i, j]].transpose(1, 0, 2)
        ax.add_collection(LineCollection(seg, colors=_colors(run.N)[trails], lw=0.6,
                                         alpha=0.6))
    goal = run.goal_at(run.t[k])[here]
    ax.scatter(goal[:, i], goal[:, j], marker="x", s=12 if run.N < 100 else 3,
               c=_colors(run.N)[here], lw=0.8, zorder=3)
    _disks(ax, run.x[k][here][:, [i, j]], run.radius[here], facecolors=_colors(run.N)[here],
           edgecolors="k", linewidths=0.6, zorder=4)
    if run.agents_change and run.N <= MAX_ID_LABELS:  # which agent is which, as they come and go
        for c in np.flatnonzero(here):
            ax.annotate(str(run.ids[c]), run.x[k, c, [i, j]], xytext=(4, 4),
                        textcoords="offset points", fontsize=6, zorder=5)
    xlim, ylim = limits(run, plane)
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    ax.set_xlabel(names[i] + " [m]")
    ax.set_ylabel(names[j] + " [m]")
    arrived = int(np.sum(here & (run.arrival_times() <= run.t[k] + 1e-12)))
    ax.set_title("t = %.4g s, %d/%d arrived" % (run.t[k], arrived, np.sum(here)))


def _last_goal_time(run):
    """(N) when each agent was given its last goal [s]."""
    return np.array([gt[-1] for gt in run.goal_times]).reshape(run.N)


def _extent(run):
    """Half-width of the snapshot panels [m]: the workspace, or wider so that agents that left
    it stay in view (up to 10 R, where a run is stopped as diverged)."""
    far = np.nanmax(np.abs(run.x), initial=0.0) if run.x.size else 0.0
    return 1.05 * min(max(run.R, far + float(np.max(run.radius, initial=run.r))), 10 * run.R)


def _colors(n):
    cmap = plt.get_cmap("tab10" if n <= 10 else "tab20" if n <= 20 else "viridis")
    if n <= 20:
        return np.array([cmap(i % cmap.N) for i in range(n)])
    return cmap(np.linspace(0, 1, n))


def snapshot_frames(run, times):
    if times:
        return [run.frame_at(t) for t in times]
    # default: 4 times evenly spread over the run
    return sorted({run.frame_at(t) for t in np.linspace(run.t[0], run.t[-1], 4)})


def _snapshot_title(run):
    sizes = ("radius r = %g m" % run.r if np.all(run.radius == run.r)
             else "their own radii, %g to %g m" % (run.radius.min(), run.radius.max()))
    shown = ["agents (disks of %s)" % sizes, "goals (x)", "trails"]
    if run.agents_change:
        shown[0] = "agents by id (disks of %s, while they exist)" % sizes
    if run.M:
        shown.append("fence")
    if run.obstacles:
        shown.append("obstacles (grey)")
    if any(len(w) for w in run.waypoints):
        shown.append("waypoints (diamonds)")
    if any(len(r) for r in run.routes):
        shown.append("routes (dashed)")
    return _title(run, ", ".join(shown))


def _panel_layout(run, planes):
    """The size (w, h) of a snapshot panel [inch], and whether the frames go down the figure
    rather than across: so for a world more than twice as wide as tall (a corridor)."""
    (x0, x1), (y0, y1) = limits(run, planes[0])
    wide = (x1 - x0) / (y1 - y0)
    if wide <= 2:
        return (3.3, 3.4), False
    w = min(10.0, 2.0 * wide)
    return (w, 0.9 + w / wide), True


def snapshot_figure(run, times):
    """The figure of plot_snapshots (not saved)."""
    frames = snapshot_frames(run, times)
    planes = [(0, 1)] if run.dim == 2 else [(0, 1), (0, 2)]
    (w, h), down = _panel_layout(run, planes)
    rows, cols = (len(frames), len(planes)) if down else (len(planes), len(frames))
    fig, axes = plt.subplots(rows, cols, figsize=(w * cols, h * rows), squeeze=False)
    trails = np.unique(np.linspace(0, run.N - 1, min(run.N, MAX_TRAILS)).astype(int))
    for c, k in enumerate(frames):
        for r, plane in enumerate(planes):
            _snapshot_axes(axes[c][r] if down else axes[r][c], run, k, plane, trails)
    fig.suptitle(_snapshot_title(run))
    fig.tight_layout()
    return fig


def plot_snapshots(run, times, formats):
    """Paper Fig. 3, 4: the state at the chosen times (2D; 3D: x-y and x-z projections)."""
    return _save(snapshot_figure(run, times), run, "snapshots", formats)


def _box_edges(lo, hi):
    """The 12 edges of the box [lo, hi] (3D), as (12 x 2 x 3) segments."""
    corners = np.array([[(hi if b >> k & 1 else lo)[k] for k in range(3)] for b in range(8)])
    return np.array([[corners[a], corners[a | 1 << k]] for a in range(8) for k in range(3)
                     if not a >> k & 1])


def _sphere_rings(centre, radius, n=32):
    """Three great circles of a sphere (x-y, x-z, y-z), as (3 x n+1 x 3) polylines."""
    u = np.linspace(0, 2 * np.pi, n + 1)
    c, s, z = np.cos(u), np.sin(u), np.zeros_like(u)
    return centre + radius * np.array([np.stack(p, axis=1) for p in
                                       ((c, s, z), (c, z, s), (z, c, s))])


def _world3d(ax, run):
    """Box and sphere obstacles (grey) and a box workspace (dark) as wireframes."""
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    lines = []
    for o in run.obstacles:
        lines += list(_box_edges(*o.points) if o.kind == "box" else
                      _sphere_rings(o.points[0], o.radius))
    if lines:
        ax.add_collection(Line3DCollection(lines, colors=OBSTACLE_EDGE, lw=0.6,
                                           gid="obstacles"))
    if run.box is not None:
        ax.add_collection(Line3DCollection(_box_edges(*run.box), colors="0.25", lw=0.8,
                                           gid="workspace"))


def view3d_figure(run):
    """The figure of plot_view3d (not saved)."""
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection="3d")
    k = len(run.t) - 1
    colors = _colors(run.N)
    trails = np.unique(np.linspace(0, run.N - 1, min(run.N, MAX_TRAILS)).astype(int))
    for i in trails:
        ax.plot(run.x[:, i, 0], run.x[:, i, 1], run.x[:, i, 2], lw=0.6, color=colors[i])
    here = run.present[k]  # the agents there at the end, with their last goals
    ax.scatter(run.x[k, here, 0], run.x[k, here, 1], run.x[k, here, 2], c=colors[here], s=8,
               depthshade=False)
    ax.scatter(run.goal[here, 0], run.goal[here, 1], run.goal[here, 2], c=colors[here],
               marker="x", s=8)
    if run.M:
        ax.scatter(*run.static_position.T, c="0.6", s=1, alpha=0.3)
    _world3d(ax, run)
    lo, hi = run.bounds()
    for set_lim, a, b in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), lo, hi):
        set_lim(a, b)
    if run.workspace != "disk":  # true proportions (the disk keeps matplotlib's 4:4:3)
        ax.set_box_aspect(hi - lo, zoom=0.9)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    world = ", obstacles (grey)" if run.obstacles else ""
    ax.set_title(_title(run, "t = %.4g s, trails and goals (x)%s" % (run.t[k], world)))
    return fig


def plot_view3d(run, formats):
    """3D runs: the final state with trails in a 3D view."""
    return _save(view3d_figure(run), run, "view3d", formats)


def _per_agent_lines(ax, t, values, label):
    """One line per agent, or median / 90 % / max over agents when there are many."""
    if values.shape[1] <= MANY_AGENTS:
        ax.plot(t, values, lw=0.8)
        return
    with np.errstate(all="ignore"), __import__("warnings").catch_warnings():
        __import__("warnings").simplefilter("ignore", RuntimeWarning)
        q = np.nanpercentile(values, [50, 90, 100], axis=1)
    ax.plot(t, q[2], color="C3", lw=1, label="max over agents")
    ax.plot(t, q[1], color="C1", lw=1, label="90 %")
    ax.plot(t, q[0], color="C0", lw=1.4, label="median")
    ax.legend(fontsize=8, title=label, title_fontsize=8)


def plot_barrier(run, formats):
    """B_i(t) (paper eq. 4) on a log scale; B_i = 0 at the goal is left out."""
    if run.B is None:
        return []
    fig, ax = plt.subplots(figsize=(7, 3.6))
    with np.errstate(invalid="ignore"):
        B = np.where(run.B > 0, run.B, np.nan)
    _per_agent_lines(ax, run.t, B, "B_i over agents")
    ax.set_yscale("log")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("B_i [m] (log scale)")
    ax.set_title(_title(run, "barrier B_i = ||x_i - tau_i||^2 / x0 (paper eq. 4)"))
    return _save(fig, run, "barrier", formats)


def plot_speeds(run, formats):
    fig, ax = plt.subplots(figsize=(7, 3.6))
    _per_agent_lines(ax, run.t, run.speed, "||v_i|| over agents")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("speed ||v_i|| [m/s]")
    ax.set_title(_title(run, "commanded speeds"))
    if np.nanmax(run.speed, initial=0) > 0:
        ax.set_yscale("symlog", linthresh=max(1e-3, float(np.nanmedian(run.speed)) * 0.1)
                      if np.nanmax(run.speed) > 100 * max(np.nanmedian(run.speed), 1e-9)
                      else 1.0)
    return _save(fig, run, "speeds", formats)


def plot_run(run_dir, times=None, formats=("png", "svg"), max_frames=MAX_FRAMES):
    """Every figure of a run directory; returns the paths written."""
    run = Run(run_dir, max_frames=max_frames, times=times)
    out = []
    out += plot_distances(run, formats)
    out += plot_snapshots(run, times, formats)
    if run.dim == 3:
        out += plot_view3d(run, formats)
    out += plot_barrier(run, formats)
    out += plot_speeds(run, formats)
    return out


def parse_times(text):
    if text is None or text == "":
        return None
    try:
        times = [float(s) for s in text.split(",")]
    except ValueError:
        raise RunError("command line: --times: expected numbers t1,t2,... [s], got %r"
                       % text) from None
    if any(not np.isfinite(t) or t < 0 for t in times):
        raise RunError("command line: --times: times must be finite and >= 0 [s]")
    return times


def main(argv=None):
    ap = argparse.ArgumentParser(prog="ftnav plot", description=__doc__.split("\n")[0])
    ap.add_argument("run_dir", metavar="RUN_DIR", help="a directory written by `ftnav run`")
    ap.add_argument("--times", help="snapshot times t1,t2,... [s] (default: 4 evenly spread)")
    ap.add_argument("--formats", default="png,svg", help="file formats (default png,svg)")
    ap.add_argument("--max-frames", type=int, default=MAX_FRAMES,
                    help="recorded frames read at most, evenly spread (default %(default)s)")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    try:
        formats = [f.strip() for f in a.formats.split(",") if f.strip()]
        bad = [f for f in formats if f not in ("png", "svg", "pdf")]
        if bad or not formats:
            raise RunError("command line: --formats: expected png, svg or pdf, got %r" % a.formats)
        if a.max_frames < 2:
            raise RunError("command line: --max-frames: must be >= 2")
        paths = plot_run(a.run_dir, parse_times(a.times), formats, a.max_frames)
    except (RunError, OSError) as e:
        return report_error(e, a.run_dir)
    if not a.quiet:
        for p in paths:
            print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
