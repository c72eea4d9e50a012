"""Reading a run directory written by ``ftnav run`` (numpy only).

A run directory holds scenario.json (the resolved scenario), trajectory.csv (one row per
recorded time and agent: t, agent, x, y[, z], vx, vy[, vz], B) or trajectory.npy (frames x N x
2 dim + 1: x, v, B) with trajectory_t.npy (frames: t), distances.csv (t,
min_distance and, for N <= 20, d_i_j for every kinetic pair) and summary.json.
"""

import collections
import json
import os
import sys

import numpy as np

from ftnav import _ftnav as _core  # None without the compiled module: numpy parses then


OBSTACLE_KINDS = ("polygon", "segment", "circle", "box", "sphere")

# One obstacle of scenario.json: kind (one of OBSTACLE_KINDS), points (k x dim) [m]: polygon
# vertices, segment ends, circle/sphere centre (1 x dim), box min and max (2 x dim); radius
# [m] (circle, sphere; else 0) and label ("" where none)
Obstacle = collections.namedtuple("Obstacle", "kind points radius label")


class RunError(Exception):
    """A run directory that cannot be read: the message names the file and the problem."""


def report_error(error, run_dir):
    """Prints the one-line message of a command's failure and returns its exit code, as the
    ftnav CLI does: 2 for bad input (RunError), 1 for an I/O error (OSError)."""
    if isinstance(error, RunError):
        print("error: %s" % error, file=sys.stderr)
        return 2
    print("error: %s: %s" % (getattr(error, "filename", None) or run_dir, error.strerror or error),
          file=sys.stderr)
    return 1


def _count_lines(path):
    n = 0
    with open(path, "rb") as f:
        while True:
            block = f.read(1 << 24)
            if not block:
                break
            n += block.count(b"\n")
    return n


def _parse(lines, path, ncols):
    """Rows of floats from CSV lines; an empty field (NaN in ftnav's CSV) reads as NaN."""
    if not lines:
        return np.empty((0, ncols))
    try:
        return np.loadtxt(lines, delimiter=",", ndmin=2, dtype=float)
    except ValueError:
        rows = [[float(c) if c else np.nan for c in ln.rstrip("\n").split(",")] for ln in lines]
        try:
            return np.array(rows, dtype=float).reshape(len(rows), ncols)
        except ValueError as e:
            raise RunError("%s: malformed row (%s)" % (path, e)) from None


def _points(value, dim, where):
    """(k x dim) float array of a list of points, or RunError naming `where`."""
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        a = np.full(1, np.nan)  # reported below
    if a.size == 0:  # [] (no waypoints)
        return np.empty((0, dim))
    if a.ndim != 2 or a.shape[1] != dim or not np.all(np.isfinite(a)):
        raise RunError("%s: expected a list of %dD points, got %s"
                       % (where, dim, json.dumps(value)))
    return a


def read_obstacle(doc, dim, where):
    """An Obstacle from its scenario.json object ({"polygon": [[x, y], ...]}, {"segment": ...},
    {"circle": {"center", "radius"}}, {"box": {"min", "max"}}, {"sphere": ...}, maybe "label")."""
    kinds = [k for k in OBSTACLE_KINDS if isinstance(doc, dict) and k in doc]
    if len(kinds) != 1:
        raise RunError("%s: expected one of %s" % (where, ", ".join(OBSTACLE_KINDS)))
    kind, body = kinds[0], doc[kinds[0]]
    label = str(doc.get("label", ""))
    try:
        if kind in ("polygon", "segment"):
            return Obstacle(kind, _points(body, 2, where), 0.0, label)
        if kind == "box":
            return Obstacle(kind, _points([body["min"], body["max"]], dim, where), 0.0, label)
        return Obstacle(kind, _points([body["center"]], dim, where), float(body["radius"]), label)
    except (KeyError, TypeError, ValueError):
        raise RunError("%s: malformed %s %s" % (where, kind, json.dumps(body))) from None


def pick_frames(count, max_frames):
    """Indices of at most max_frames frames of count, evenly spread, first and last kept."""
    if max_frames is None or count <= max_frames:
        return np.arange(count)
    return np.unique(np.round(np.linspace(0, count - 1, max(2, max_frames))).astype(int))


class Run:
    """A run directory, read into arrays.

    scenario    the scenario.json document (dict)
    summary     the summary.json document (dict), or None if missing
    N, M, dim   kinetic agents, static agents, dimension
    r, d_c, R   default agent radius, safety distance, workspace radius [m]
    radius      (N) each kinetic agent's radius [m] (r where it gives none)
    goal        (N x dim) goals [m]
    static_position (M x dim) [m], static_radius (M) [m], static_label (M)
    workspace   "disk" (radius R at the origin), "box" or "none"; box: (2 x dim) its min and
                max corners [m] (None unless a box)
    obstacles   [Obstacle] as scenario.json gives them
    waypoints   (N) each agent's waypoints (k x dim) [m], k = 0 where it has none
    routes      (N) each agent's route from summary.json (k x dim) [m]: the points it steered
                through before its goal (k = 0 without routing, waypoints or summary)
    frames      the recorded frames read (indices into the recorded frames): at most
                max_frames evenly spread ones, plus the frame nearest each of `times` [s]
    frame_count the number of recorded frames in trajectory.csv
    t           (F) times [s]
    x, v        (F x N x dim) positions [m] and the velocity applied from them [m/s]
    B           (F x N) barrier B_i [m], or None when the controller has none
    dist_t      (D) times of distances.csv [s], min_distance (D) [m],
    pair_names  ["d_0_1", ...] and pair_distance (D x P) [m] when N <= 20, else [] and None
    """

    def __init__(self, path, max_frames=None, times=None):
        self.dir = os.path.abspath(path)
        if not os.path.isdir(self.dir):
            raise RunError("%s: not a directory" % path)
        sc = os.path.join(self.dir, "scenario.json")
        try:
            with open(sc) as f:
                self.scenario = json.load(f)
        except OSError as e:
            raise RunError("%s: cannot read (%s); is this a directory made by `ftnav run`?"
                           % (sc, e.strerror)) from None
        except ValueError as e:
            raise RunError("%s: not JSON (%s)" % (sc, e)) from None
        sm = os.path.join(self.dir, "summary.json")
        self.summary = None
        if os.path.exists(sm):
            with open(sm) as f:
                self.summary = json.load(f)

        s = self.scenario
        self.name = s.get("name", "run")
        self.dim = int(s.get("dimension", 2))
        self.R = float(s.get("R", 98.0))
        self.r = float(s.get("r", 0.99))
        self.d_c = float(s.get("d_c", 2.0))
        self.dt = float(s.get("dt", 1e-3))
        agents = s.get("agents", [])
        self.N = len(agents)
        self.start = np.array([a["start"] for a in agents], dtype=float).reshape(self.N, self.dim)
        self.goal = np.array([a["goal"] for a in agents], dtype=float).reshape(self.N, self.dim)
        self.radius = np.array([a.get("radius", self.r) for a in agents], dtype=float)
        statics = s.get("static_agents", [])
        self.M = len(statics)
        self.static_position = np.array([a["position"] for a in statics],
                                        dtype=float).reshape(self.M, self.dim)
        self.static_radius = np.array([a.get("radius", self.r) for a in statics], dtype=float)
        self.static_label = [a.get("label", "static") for a in statics]
        self.controller = (self.summary or {}).get("controller", s.get("controller", "?"))
        self._read_world(sc)
        self._read_distances()
        self._read_trajectory(max_frames, times)

    def _read_world(self, path):
        s, d = self.scenario, self.dim
        ws = s.get("workspace") or {"disk": {}}
        self.workspace = next((k for k in ("disk", "box", "none") if k in ws), None)
        if self.workspace is None:
            raise RunError("%s: workspace: expected disk, box or none, got %s"
                           % (path, json.dumps(ws)))
        self.box = None
        if self.workspace == "box":
            b = ws["box"]
            self.box = _points([b.get("min"), b.get("max")], d, "%s: workspace.box" % path)
        self.obstacles = [read_obstacle(o, d, "%s: obstacles[%d]" % (path, k))
                          for k, o in enumerate(s.get("obstacles", []))]
        self.waypoints = [_points(a.get("waypoints", []), d,
                                  "%s: agents[%d].waypoints" % (path, i))
                          for i, a in enumerate(s.get("agents", []))]
        self._bounds = None  # bounds(), found once
        self.routes = [np.empty((0, d)) for _ in range(self.N)]
        for a in (self.summary or {}).get("per_agent", []):
            if a.get("route") and 0 <= int(a["agent"]) < self.N:
                self.routes[int(a["agent"])] = _points(
                    a["route"], d, "summary.json: per_agent[%d].route" % int(a["agent"]))

    def bounds(self):
        """(2 x dim) lowest and highest corner of what there is to see [m]: the disk's square
        (+-R); else the box and everything in the world: obstacles, and starts, goals,
        waypoints, routes and the positions read widened by the largest agent radius. Points
        beyond 10 R of the origin (a diverged run) are left out."""
        if self._bounds is None:
            self._bounds = self._find_bounds()
        return self._bounds.copy()

    def _find_bounds(self):
        d = self.dim
        disk = np.array([np.full(d, -self.R), np.full(d, self.R)])
        if self.workspace == "disk":
            return disk
        pad = float(np.max(self.radius, initial=self.r))
        agents = [self.start, self.goal, self.x.reshape(-1, d)] + self.waypoints + self.routes
        # (points, how far each reaches round them): a circle's or sphere's radius, else 0
        parts = [(q, pad) for q in agents] + [(o.points, o.radius) for o in self.obstacles]
        parts.append((self.static_position, self.static_radius[:, None]))
        if self.box is not None:
            parts.append((self.box, 0.0))
        lo, hi = np.full(d, np.inf), np.full(d, -np.inf)
        for q, r in parts:
            keep = np.all(np.isfinite(q) & (np.abs(q) <= 10 * self.R), axis=1)[:, None]
            r = np.broadcast_to(r, (len(q), 1))
            lo = np.minimum(lo, np.min(q - r, axis=0, where=keep, initial=np.inf))
            hi = np.maximum(hi, np.max(q + r, axis=0, where=keep, initial=-np.inf))
        return np.array([lo, hi]) if np.all(lo < hi) else disk  # nothing: the disk's square

    def _select(self, max_frames, times):
        """The frames to read: evenly spread ones plus the ones nearest the requested times."""
        frames = pick_frames(self.frame_count, max_frames)
        if times:
            # distances.csv has one row per recorded frame, so its t column times the frames
            ft = self.dist_t if len(self.dist_t) == self.frame_count else None
            for tq in times:
                if ft is not None:
                    k = int(np.argmin(np.abs(ft - tq)))
                else:  # no frame times known before reading: the nearest evenly spread frame
                    k = int(frames[np.argmin(np.abs(frames - tq / max(self.dt, 1e-300)))])
                frames = np.union1d(frames, [k])
        return frames

    def _read_trajectory(self, max_frames, times):
        ncols = 2 + 2 * self.dim + 1
        d = self.dim
        npy = os.path.join(self.dir, "trajectory.npy")
        path = os.path.join(self.dir, "trajectory.csv")
        # both may be there, one left by an earlier run: the newer one
        use_npy = os.path.exists(npy) and (
            not os.path.exists(path) or os.path.getmtime(npy) >= os.path.getmtime(path))
        if use_npy:
            # `ftnav run --format npy`: (frames x N x 2 dim + 1) float64 of x, v, B per agent,
            # and the times in trajectory_t.npy (frames)
            try:
                a = np.load(npy, mmap_mode="r")
                tfile = os.path.join(self.dir, "trajectory_t.npy")
                ta = np.load(tfile) if os.path.exists(tfile) else self.dist_t
            except (OSError, ValueError) as e:
                raise RunError("%s: not a numpy array file (%s)" % (npy, e)) from None
            if a.ndim != 3 or a.shape[1:] != (self.N, 2 * d + 1):
                raise RunError("%s: shape %s, expected (frames x %d x %d)"
                               % (npy, a.shape, self.N, 2 * d + 1))
            if len(ta) != a.shape[0]:
                raise RunError("%s: %d times for %d frames" % (npy, len(ta), a.shape[0]))
            self.frame_count = a.shape[0]
            self.frames = self._select(max_frames, times)
            data = np.empty((len(self.frames), self.N, ncols))
            data[:, :, 0] = np.asarray(ta, dtype=float)[self.frames, None]
            data[:, :, 1] = np.arange(self.N)
            data[:, :, 2:] = a[self.frames]
        else:
            if not os.path.exists(path):
                raise RunError("%s: missing (the run was made with --record-every 0?)" % path)
            rows = _count_lines(path) - 1
            if rows < self.N or self.N == 0 or rows % self.N:
                raise RunError("%s: %d rows is not a whole number of frames of %d agents"
                               % (path, rows, self.N))
            self.frame_count = rows // self.N
            self.frames = self._select(max_frames, times)
            keep = np.zeros(self.frame_count, dtype=bool)
            keep[self.frames] = True
            with open(path) as f:
                header = f.readline().strip().split(",")
            if len(header) != ncols or header[:2] != ["t", "agent"]:
                raise RunError("%s: unexpected header %s" % (path, ",".join(header)))
            if _core is not None:
                data = _core._read_csv(path, self.N, keep.astype(np.uint8).tolist())
            else:
                data = self._read_rows(path, keep, ncols)
            F, N = len(self.frames), self.N
            if data.shape != (F * N, ncols):
                raise RunError("%s: read %s values, expected %s"
                               % (path, data.shape, (F * N, ncols)))
            data = data.reshape(F, N, ncols)
        self.t = data[:, 0, 0].copy()
        self.x = data[:, :, 2:2 + d].copy()
        self.v = data[:, :, 2 + d:2 + 2 * d].copy()
        B = data[:, :, 2 + 2 * d]
        self.B = None if np.all(np.isnan(B)) else B.copy()

    def _read_rows(self, path, keep, ncols):
        data = np.empty((int(keep.sum()) * self.N, ncols))
        filled = 0
        with open(path) as f:
            f.readline()
            chunk = []
            for k in range(self.frame_count):
                if keep[k]:
                    for _ in range(self.N):
                        chunk.append(f.readline())
                    if len(chunk) >= 200000:
                        part = _parse(chunk, path, ncols)
                        data[filled:filled + len(part)] = part
                        filled += len(part)
                        chunk = []
                else:
                    for _ in range(self.N):
                        f.readline()
            part = _parse(chunk, path, ncols)
            data[filled:filled + len(part)] = part
        return data

    def _read_distances(self):
        path = os.path.join(self.dir, "distances.csv")
        self.pair_names, self.pair_distance = [], None
        if not os.path.exists(path):
            self.dist_t, self.min_distance = np.empty(0), np.empty(0)
            return
        with open(path) as f:
            header = f.readline().strip().split(",")
            if _core is None:
                data = _parse(f.readlines(), path, len(header))
        if _core is not None:
            data = _core._read_csv(path)
        self.dist_t = data[:, 0]
        self.min_distance = data[:, 1]
        if len(header) > 2:
            self.pair_names = header[2:]
            self.pair_distance = data[:, 2:]

    @property
    def speed(self):
        """(F x N) ||v_i|| [m/s]."""
        return np.linalg.norm(self.v, axis=2)

    def arrival_times(self):
        """(N) arrival time of each agent [s], NaN if it did not arrive (from summary.json)."""
        out = np.full(self.N, np.nan)
        for a in (self.summary or {}).get("per_agent", []):
            if a.get("arrival_time") is not None:
                out[int(a["agent"])] = float(a["arrival_time"])
        return out

    def frame_at(self, time):
        """Index (into the frames read) of the last frame at or before `time` [s]."""
        k = int(np.searchsorted(self.t, time + 1e-12, side="right")) - 1
        return min(max(k, 0), len(self.t) - 1)
