"""The figures of a run directory (paper Fig. 1-4 and more), as PNG and SVG files in it.

    /usr/bin/python3 -m ftnav.plot RUN_DIR [--times T1,T2,...] [--formats png,svg]

writes into RUN_DIR:

    distances.*   inter-agent distances d_ij(t) and min_j d_ij(t), with the line d = d_c
                  (paper Fig. 1, 2); a second panel zooms in near d_c
    snapshots.*   the state at the chosen times: agents as disks of their radii, goals, trails
                  so far, the fence (paper Fig. 3, 4); 3D runs: x-y and x-z projections
    view3d.*      3D runs only: a 3D view of the final state with the trails
    barrier.*     B_i(t) (paper eq. 4) on a log scale (controllers with a barrier only)
    speeds.*      ||v_i(t)||; with more than 40 agents the median, 90 % and max over agents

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
from matplotlib.collections import EllipseCollection, LineCollection  # noqa: E402

from ftnav.rundir import Run, RunError, report_error  # noqa: E402

MAX_FRAMES = 2000      # frames read for the time series
MAX_TRAILS = 400       # agents drawn with a trail in a snapshot
MANY_AGENTS = 40       # above this, speeds and B are shown as quantiles over agents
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
        d = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=2)
        np.fill_diagonal(d, np.inf)
        out[k] = d.min()
    return out


def _disks(ax, centres, radius, **kw):
    """Disks of true radius [m] (data units), fast for 10^4 of them."""
    r = np.broadcast_to(np.asarray(radius, dtype=float), (len(centres),))
    ax.add_collection(EllipseCollection(2 * r, 2 * r, np.zeros(len(r)), units="xy",
                                        offsets=centres, offset_transform=ax.transData, **kw))


def _snapshot_axes(ax, run, k, plane, trails):
    """One snapshot panel: state of frame k in the plane (i, j) of coordinates."""
    i, j = plane
    names = "xyz"
    if run.M:
        # a 3D fence projects onto the whole disk: faint, so that agents show through it
        _disks(ax, run.static_position[:, [i, j]], run.static_radius, facecolors="0.6",
               edgecolors="0.4", linewidths=0.3, alpha=1.0 if run.dim == 2 else 0.12)
    if trails is not None and k > 0:
        seg = run.x[:k + 1][:, trails][:, :, [i, j]].transpose(1, 0, 2)
        ax.add_collection(LineCollection(seg, colors=_colors(run.N)[trails], lw=0.6,
                                         alpha=0.6))
    ax.scatter(run.goal[:, i], run.goal[:, j], marker="x", s=12 if run.N < 100 else 3,
               c=_colors(run.N), lw=0.8, zorder=3)
    _disks(ax, run.x[k][:, [i, j]], run.radius, facecolors=_colors(run.N), edgecolors="k",
           linewidths=0.6, zorder=4)
    lim = _extent(run)
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.set_xlabel(names[i] + " [m]")
    ax.set_ylabel(names[j] + " [m]")
    arrived = int(np.sum(run.arrival_times() <= run.t[k] + 1e-12))
    ax.set_title("t = %.4g s, %d/%d arrived" % (run.t[k], arrived, run.N))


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


def plot_snapshots(run, times, formats):
    """Paper Fig. 3, 4: the state at the chosen times (2D; 3D: x-y and x-z projections)."""
    frames = snapshot_frames(run, times)
    planes = [(0, 1)] if run.dim == 2 else [(0, 1), (0, 2)]
    rows, cols = len(planes), len(frames)
    fig, axes = plt.subplots(rows, cols, figsize=(3.3 * cols, 3.4 * rows), squeeze=False)
    trails = np.unique(np.linspace(0, run.N - 1, min(run.N, MAX_TRAILS)).astype(int))
    for c, k in enumerate(frames):
        for r, plane in enumerate(planes):
            _snapshot_axes(axes[r][c], run, k, plane, trails)
    sizes = ("radius r = %g m" % run.r if np.all(run.radius == run.r)
             else "their own radii, %g to %g m" % (run.radius.min(), run.radius.max()))
    fig.suptitle(_title(run, "agents (disks of %s), goals (x), trails, fence" % sizes))
    fig.tight_layout()
    return _save(fig, run, "snapshots", formats)


def plot_view3d(run, formats):
    """3D runs: the final state with trails in a 3D view."""
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection="3d")
    k = len(run.t) - 1
    colors = _colors(run.N)
    trails = np.unique(np.linspace(0, run.N - 1, min(run.N, MAX_TRAILS)).astype(int))
    for i in trails:
        ax.plot(run.x[:, i, 0], run.x[:, i, 1], run.x[:, i, 2], lw=0.6, color=colors[i])
    ax.scatter(run.x[k, :, 0], run.x[k, :, 1], run.x[k, :, 2], c=colors, s=8, depthshade=False)
    ax.scatter(run.goal[:, 0], run.goal[:, 1], run.goal[:, 2], c=colors, marker="x", s=8)
    if run.M:
        ax.scatter(*run.static_position.T, c="0.6", s=1, alpha=0.3)
    for set_lim in (ax.set_xlim, ax.set_ylim, ax.set_zlim):
        set_lim(-run.R, run.R)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(_title(run, "t = %.4g s, trails and goals (x)" % run.t[k]))
    return _save(fig, run, "view3d", formats)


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
