"""Reading a run directory written by ``ftnav run`` (numpy only).

A run directory holds scenario.json (the resolved scenario), trajectory.csv (one row per
recorded time and agent: t, agent, x, y[, z], vx, vy[, vz], B) or trajectory.npy (frames x N x
2 dim + 1: x, v, B) with trajectory_t.npy (frames: t), distances.csv (t,
min_distance and, for N <= 20, d_i_j for every kinetic pair) and summary.json.

A scenario's "events" may add and remove agents while the run goes on: trajectory.csv's
`agent` column is then the agent's stable id, its rows grouped by frame (one t) in ascending
id, an agent having rows only while it exists. Run reads such a run into arrays over every id
(NaN where an agent does not exist at a frame, `present` saying where it does).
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


EVENT_KINDS = ("set_goal", "set_max_speed", "add", "remove")


def _events(scenario, where):
    """scenario.json's events as (t, form, body), in the order they apply: time, ties in the
    order given (docs/scenario-format.md, "events")."""
    out = []
    for k, e in enumerate(scenario.get("events") or []):
        forms = [f for f in EVENT_KINDS if isinstance(e, dict) and f in e]
        try:
            t = float(e["t"])
        except (KeyError, TypeError, ValueError):
            t = np.nan
        if len(forms) != 1 or not np.isfinite(t):
            raise RunError("%s: events[%d]: expected {\"t\": ..., one of %s}, got %s"
                           % (where, k, ", ".join(EVENT_KINDS), json.dumps(e)))
        out.append((t, k, forms[0], e[forms[0]]))
    out.sort(key=lambda a: (a[0], a[1]))
    return [(t, f, b) for t, _, f, b in out]


def changes_agents(scenario):
    """Whether the scenario's events add or remove agents (its runs then have a changing set of
    agents; set_goal and set_max_speed keep the set)."""
    return any(isinstance(e, dict) and ("add" in e or "remove" in e)
               for e in scenario.get("events") or [])


W_T, W_ID = 32, 18  # longest t and agent fields of trajectory.csv read (%.17g is <= 24)
_POW10 = 10 ** np.arange(W_ID - 1, -1, -1, dtype=np.int64)


def _row_text(buf, a, b):
    text = bytes(buf[a:b]).decode("utf-8", "replace")
    return text if len(text) <= 60 else text[:57] + "..."


def scan_frames(path):
    """One pass over trajectory.csv's bytes (numpy, in blocks): (first row of each frame, the
    frame's time, every row's agent id). A frame is a run of rows with the same t field. Raises
    RunError naming the file and line for a row without t and agent, an agent that is not an
    integer id, rows of a frame not in ascending id, or a frame whose t is not above the last
    frame's (rows not grouped by frame)."""
    starts, times, ids = [], [], []
    row0, prev_key, prev_id, prev_t = 0, None, -1, -np.inf
    ar_t, ar_id = np.arange(W_T), np.arange(W_ID)
    with open(path, "rb") as f:
        f.readline()
        tail = b""
        while True:
            block = f.read(1 << 23)
            data = tail + block
            if block:
                cut = data.rfind(b"\n") + 1
                data, tail = data[:cut], data[cut:]
                if not data:
                    continue
            elif not data:
                break
            elif not data.endswith(b"\n"):
                data += b"\n"
            buf = np.frombuffer(data, dtype=np.uint8)
            end = np.flatnonzero(buf == 10)
            beg = np.concatenate([[0], end[:-1] + 1])
            stop = end - ((end > beg) & (buf[np.maximum(end - 1, 0)] == 13))
            comma = np.append(np.flatnonzero(buf == 44), [len(buf), len(buf)])
            k = np.searchsorted(comma, beg)
            c1, c2 = comma[k], comma[k + 1]
            lt, lid = c1 - beg, c2 - c1 - 1

            def fail(bad, what):
                r = int(np.flatnonzero(bad)[0])
                raise RunError("%s: line %d: %s (%s)" % (path, row0 + r + 2, what,
                                                         _row_text(buf, beg[r], stop[r])))
            bad = (c2 >= stop) | (lt < 1) | (lt > W_T) | (lid < 1) | (lid > W_ID)
            if bad.any():
                fail(bad, "expected t, agent, then the state")
            w = int(lid.max())  # the id's digits, right-aligned, as many columns as the longest
            pos = c2[:, None] - w + ar_id[:w]
            digit = buf[np.maximum(pos, 0)] - np.uint8(48)  # wraps round below '0'
            inside = pos > c1[:, None]
            bad = np.any(inside & (digit > 9), axis=1)
            if bad.any():
                fail(bad, "agent: expected an integer id")
            digit[~inside] = 0
            agent = digit @ _POW10[W_ID - w:] if w > 9 else \
                (digit.astype(np.int32) @ _POW10[W_ID - w:].astype(np.int32)).astype(np.int64)
            w = -(-int(lt.max()) // 8) * 8  # the t field, zero-padded to whole 8-byte words
            key = buf[np.minimum(beg[:, None] + ar_t[:w], len(buf) - 1)]
            key[ar_t[:w] >= lt[:, None]] = 0
            key = np.pad(key, ((0, 0), (0, W_T - w))).view(np.uint64)
            new = np.empty(len(beg), dtype=bool)
            new[0] = prev_key is None or not np.array_equal(key[0], prev_key)
            new[1:] = np.any(key[1:] != key[:-1], axis=1)
            before = np.concatenate([[prev_id], agent[:-1]])
            bad = ~new & (agent <= before)
            if bad.any():
                r = int(np.flatnonzero(bad)[0])
                fail(bad, "agent %d after agent %d in the frame of t = %s: the rows of one frame "
                     "must come in ascending id" % (agent[r], before[r],
                                                    _row_text(buf, beg[r], c1[r])))
            first = np.flatnonzero(new)
            for r in first:
                try:
                    t = float(bytes(buf[beg[r]:c1[r]]))
                except ValueError:
                    t = np.nan
                if not t > prev_t:
                    fail(np.arange(len(beg)) == r,
                         "t = %s after t = %s: the rows must be grouped by frame, in increasing t"
                         % (_row_text(buf, beg[r], c1[r]), "%.17g" % prev_t))
                prev_t = t
                times.append(t)
            starts.append(row0 + first)
            ids.append(agent)
            prev_key, prev_id = key[-1].copy(), int(agent[-1])
            row0 += len(beg)
            if not block:
                break
    cat = lambda a, dt: np.concatenate(a).astype(dt) if a else np.empty(0, dt)  # noqa: E731
    return cat(starts, np.int64), np.array(times, dtype=float), cat(ids, np.int64)


class Run:
    """A run directory, read into arrays.

    scenario    the scenario.json document (dict)
    summary     the summary.json document (dict), or None if missing
    N, M, dim   kinetic agents (the columns of x: every id, below), static agents, dimension
    ids         (N) the stable id of each column: 0 to N-1 for a fixed set of agents; where the
                scenario's events add or remove agents, every id that ever existed (the
                scenario's, summary.json's per_agent and trajectory.csv's), ascending
    agents_change  whether the scenario's events add or remove agents
    present     (F x N) whether agent ids[i] exists at frame k (all True for a fixed set)
    r, d_c, R   default agent radius, safety distance, workspace radius [m]
    radius      (N) each kinetic agent's radius [m] (r where it gives none)
    start       (N x dim) where each agent starts (an added agent: where it was added) [m]
    goal        (N x dim) each agent's last goal [m] (events may change goals; goal_at())
    goals, goal_times  (N) each agent's goals in order (k x dim) [m] and when each was given
                (k) [s]: its first at 0 or when it was added, then one per set_goal event
                applied (at or before the end of the run)
    added_at, removed_at  (N) when each agent was added (0 for the scenario's) and removed
                (inf if never) [s]
    static_position (M x dim) [m], static_radius (M) [m], static_label (M)
    workspace   "disk" (radius R at the origin), "box" or "none"; box: (2 x dim) its min and
                max corners [m] (None unless a box)
    obstacles   [Obstacle] as scenario.json gives them
    waypoints   (N) each agent's waypoints before its last goal (k x dim) [m], k = 0 where none
    routes      (N) each agent's route from summary.json (k x dim) [m]: the points it steered
                through before its (last) goal (k = 0 without routing, waypoints or summary)
    route_origin  (N x dim) where each route begins [m]: the start, or where the agent was when
                an event gave it its last goal (NaN if not among the frames read)
    frames      the recorded frames read (indices into the recorded frames): at most
                max_frames evenly spread ones, plus the frame nearest each of `times` [s]
    frame_count the number of recorded frames in trajectory.csv
    t           (F) times [s]
    x, v        (F x N x dim) positions [m] and the velocity applied from them [m/s]; NaN where
                an agent does not exist
    B           (F x N) barrier B_i [m], or None when the controller has none
    dist_t      (D) times of distances.csv [s], min_distance (D) [m],
    pair_names  ["d_0_1", ...] and pair_distance (D x P) [m] when N <= 20, else [] and None;
                the pairs of the first frame's agents, NaN where one of them does not exist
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
        self._read_agents(sc)
        statics = s.get("static_agents", [])
        self.M = len(statics)
        self.static_position = np.array([a["position"] for a in statics],
                                        dtype=float).reshape(self.M, self.dim)
        self.static_radius = np.array([a.get("radius", self.r) for a in statics], dtype=float)
        self.static_label = [a.get("label", "static") for a in statics]
        self.controller = (self.summary or {}).get("controller", s.get("controller", "?"))
        self._read_distances()
        self._read_trajectory(max_frames, times)
        self._resolve_agents(sc)
        self._read_world(sc)

    def _read_agents(self, path):
        """The agents by id as they are created: the scenario's (ids 0..n-1), then those of the
        add events in the order they apply (ids n, n+1, ...)."""
        agents = self.scenario.get("agents", [])
        self.N = len(agents)  # until the trajectory is read: the scenario's agents
        self.events = _events(self.scenario, path)
        self.agents_change = changes_agents(self.scenario)
        self._created = {}  # id -> (time, agent document)
        for i, a in enumerate(agents):
            self._created[i] = (0.0, a)
        for t, form, body in self.events:
            if form == "add":
                self._created[len(self._created)] = (t, body)
        for i, (_, a) in self._created.items():
            if not isinstance(a, dict) or "start" not in a or "goal" not in a:
                raise RunError("%s: agent %d: expected an object with start and goal, got %s"
                               % (path, i, json.dumps(a)))

    def _resolve_agents(self, path):
        """Each column's start, radius, goals, waypoints and times of life, from the scenario,
        its events applied by the end of the run and summary.json."""
        d, N = self.dim, self.N
        where = lambda i, f: "%s: agent %d: %s" % (path, self.ids[i], f)  # noqa: E731
        docs = [self._created[int(i)][1] for i in self.ids]
        self.start = np.array([_points([a["start"]], d, where(i, "start"))[0]
                               for i, a in enumerate(docs)]).reshape(N, d)
        self.radius = np.array([a.get("radius", self.r) for a in docs], dtype=float)
        self.goals = [_points([a["goal"]], d, where(i, "goal")) for i, a in enumerate(docs)]
        self.goal_times = [np.array([self._created[int(i)][0]]) for i in self.ids]
        self._waypoint_docs = [(a.get("waypoints", []), "agents[%d].waypoints" % i)
                               for i, a in enumerate(docs)]
        self.added_at = np.array([self._created[int(i)][0] for i in self.ids])
        self.removed_at = np.full(N, np.inf)
        end = (self.summary or {}).get("t_final")
        end = float(end) if end is not None else (float(self.t[-1]) if len(self.t) else 0.0)
        column = {int(i): c for c, i in enumerate(self.ids)}
        for t, form, body in self.events:
            if t > end + 1e-9:
                break  # not applied
            if form == "remove" and isinstance(body, (int, float)) and int(body) in column:
                self.removed_at[column[int(body)]] = t
            if form == "set_goal" and isinstance(body, dict) and body.get("agent") in column:
                c = column[body["agent"]]
                g = _points([body.get("goal")], d, where(c, "set_goal at t = %g" % t))
                self.goals[c] = np.vstack([self.goals[c], g])
                self.goal_times[c] = np.append(self.goal_times[c], t)
                self._waypoint_docs[c] = (body.get("waypoints", []),
                                          "set_goal of agent %d at t = %g" % (self.ids[c], t))
        for a in (self.summary or {}).get("per_agent", []):
            c = column.get(int(a.get("agent", -1)))
            if c is not None and a.get("added_at") is not None:
                self.added_at[c] = float(a["added_at"])
            if c is not None and a.get("removed_at") is not None:
                self.removed_at[c] = float(a["removed_at"])
        self.goal = np.array([g[-1] for g in self.goals]).reshape(N, d)

    def goal_at(self, time):
        """(N x dim) the goal each agent has at `time` [s] (its first before it exists) [m]."""
        out = np.empty((self.N, self.dim))
        for i, (g, gt) in enumerate(zip(self.goals, self.goal_times)):
            out[i] = g[max(int(np.searchsorted(gt, time + 1e-9, side="right")) - 1, 0)]
        return out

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
        self.waypoints = [_points(w, d, "%s: %s" % (path, what)) for w, what in self._waypoint_docs]
        self._bounds = None  # bounds(), found once
        self.routes = [np.empty((0, d)) for _ in range(self.N)]
        column = {int(i): c for c, i in enumerate(self.ids)}
        for a in (self.summary or {}).get("per_agent", []):
            c = column.get(int(a["agent"]))
            if a.get("route") and c is not None:
                self.routes[c] = _points(
                    a["route"], d, "summary.json: per_agent[%d].route" % int(a["agent"]))
        # a route begins at the start, or for a goal given by set_goal where the agent was then
        self.route_origin = self.start.copy()
        for c, (gt, t0) in enumerate(zip(self.goal_times, self.added_at)):
            if len(gt) > 1:
                k = int(np.searchsorted(self.t, gt[-1] - 1e-9))
                at = k < len(self.t) and self.present[k, c]
                self.route_origin[c] = self.x[k, c] if at else np.nan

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
        agents = [self.start, self.x.reshape(-1, d)] + self.goals + self.waypoints + self.routes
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
            # the frames' times where the file was scanned, else distances.csv's t column (one
            # row per recorded frame)
            ft = self._frame_t if self._frame_t is not None else \
                self.dist_t if len(self.dist_t) == self.frame_count else None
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
        self._frame_t = None
        # both may be there, one left by an earlier run: the newer one
        use_npy = os.path.exists(npy) and (
            not os.path.exists(path) or os.path.getmtime(npy) >= os.path.getmtime(path))
        if use_npy:
            # `ftnav run --format npy`: (frames x N x 2 dim + 1) float64 of x, v, B per agent,
            # and the times in trajectory_t.npy (frames); a fixed set of agents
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
            with open(path) as f:
                header = f.readline().strip().split(",")
            if len(header) != ncols or header[:2] != ["t", "agent"]:
                raise RunError("%s: unexpected header %s" % (path, ",".join(header)))
            if self.agents_change:
                return self._read_changing(path, ncols, max_frames, times)
            rows = _count_lines(path) - 1
            if rows < self.N or self.N == 0 or rows % self.N:
                raise RunError("%s: %d rows is not a whole number of frames of %d agents"
                               % (path, rows, self.N))
            self.frame_count = rows // self.N
            self.frames = self._select(max_frames, times)
            keep = np.zeros(self.frame_count, dtype=bool)
            keep[self.frames] = True
            if _core is not None:
                data = _core._read_csv(path, self.N, keep.astype(np.uint8).tolist())
            else:
                data = self._read_rows(path, np.repeat(keep, self.N), ncols)
            F, N = len(self.frames), self.N
            if data.shape != (F * N, ncols):
                raise RunError("%s: read %s values, expected %s"
                               % (path, data.shape, (F * N, ncols)))
            data = data.reshape(F, N, ncols)
            self._check_fixed(path, data)
        self.ids = np.arange(self.N)
        self.present = np.ones(data.shape[:2], dtype=bool)
        self.t = data[:, 0, 0].copy()
        self.x = data[:, :, 2:2 + d].copy()
        self.v = data[:, :, 2 + d:2 + 2 * d].copy()
        B = data[:, :, 2 + 2 * d]
        self.B = None if np.all(np.isnan(B)) else B.copy()

    def _check_fixed(self, path, data):
        """The frames read of a fixed set of agents: each holds the N agents in ascending id at
        one t, later than the frame before."""
        F, N = data.shape[:2]
        line = lambda f, i: int(self.frames[f]) * N + i + 2  # noqa: E731
        bad = np.argwhere(data[:, :, 1] != np.arange(N))
        if len(bad):
            f, i = bad[0]
            raise RunError("%s: line %d: agent %.17g where agent %d was expected: each frame holds "
                           "the %d agents of scenario.json in ascending id (its events add or "
                           "remove none)" % (path, line(f, i), data[f, i, 1], i, N))
        bad = np.argwhere(data[:, :, 0] != data[:, :1, 0])
        if len(bad):
            f, i = bad[0]
            raise RunError("%s: line %d: t = %.17g in the frame of t = %.17g: each frame is %d "
                           "rows of one t" % (path, line(f, i), data[f, i, 0], data[f, 0, 0], N))
        bad = np.flatnonzero(~(np.diff(data[:, 0, 0]) > 0))
        if len(bad):
            f = bad[0] + 1
            raise RunError("%s: line %d: t = %.17g after t = %.17g: the rows must be grouped by "
                           "frame, in increasing t" % (path, line(f, 0), data[f, 0, 0],
                                                       data[f - 1, 0, 0]))

    def _read_changing(self, path, ncols, max_frames, times):
        """trajectory.csv of a run whose agents change: frames split where t changes, each
        agent's rows placed in its id's column, NaN where it does not exist."""
        d = self.dim
        starts, self._frame_t, row_id = scan_frames(path)
        if len(row_id) == 0:
            raise RunError("%s: no rows" % path)
        unknown = row_id[~np.isin(row_id, list(self._created))]
        if len(unknown):
            r = int(np.flatnonzero(row_id == unknown[0])[0])
            raise RunError("%s: line %d: agent %d is neither an agent of scenario.json nor one "
                           "added by its events" % (path, r + 2, unknown[0]))
        known = [int(a.get("agent", -1)) for a in (self.summary or {}).get("per_agent", [])]
        ids = np.union1d(np.union1d(np.arange(len(self.scenario.get("agents", []))),
                                    [i for i in known if i in self._created]), row_id)
        self.ids = ids.astype(np.int64)
        self.N = N = len(ids)
        self.frame_count = len(starts)
        self.frames = self._select(max_frames, times)
        sizes = np.diff(np.append(starts, len(row_id)))
        keep = np.zeros(self.frame_count, dtype=bool)
        keep[self.frames] = True
        keep_row = np.repeat(keep, sizes)
        if _core is not None:
            data = _core._read_csv(path, 1, keep_row.astype(np.uint8).tolist())
        else:
            data = self._read_rows(path, keep_row, ncols)
        F = len(self.frames)
        frame = np.repeat(np.arange(F), sizes[self.frames])
        if data.shape != (len(frame), ncols) or np.any(data[:, 1] != row_id[keep_row]) or \
                np.any(data[:, 0] != self._frame_t[self.frames][frame]):
            raise RunError("%s: read %s values, expected %s (did the file change while read?)"
                           % (path, data.shape, (len(frame), ncols)))
        col = np.searchsorted(ids, row_id[keep_row])
        self.present = np.zeros((F, N), dtype=bool)
        self.present[frame, col] = True
        self.t = self._frame_t[self.frames].copy()
        out = []
        for a, b in ((2, 2 + d), (2 + d, 2 + 2 * d), (2 + 2 * d, 3 + 2 * d)):
            q = np.full((F, N, b - a), np.nan)
            q[frame, col] = data[:, a:b]
            out.append(q)
        self.x, self.v = out[0], out[1]
        B = out[2][:, :, 0]
        self.B = None if np.all(np.isnan(B)) else B

    def _read_rows(self, path, keep_row, ncols):
        """The rows with keep_row[k] (k counted from the first row after the header)."""
        data = np.empty((int(keep_row.sum()), ncols))
        filled = 0
        with open(path) as f:
            f.readline()
            chunk = []
            for keep in keep_row:
                line = f.readline()
                if keep:
                    chunk.append(line)
                    if len(chunk) >= 200000:
                        part = _parse(chunk, path, ncols)
                        data[filled:filled + len(part)] = part
                        filled += len(part)
                        chunk = []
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
        """(F x N) ||v_i|| [m/s] (NaN where an agent does not exist)."""
        return np.linalg.norm(self.v, axis=2)

    def arrival_times(self):
        """(N) arrival time of each agent [s], NaN if it did not arrive (from summary.json)."""
        out = np.full(self.N, np.nan)
        column = {int(i): c for c, i in enumerate(self.ids)}
        for a in (self.summary or {}).get("per_agent", []):
            if a.get("arrival_time") is not None and int(a["agent"]) in column:
                out[column[int(a["agent"])]] = float(a["arrival_time"])
        return out

    def frame_at(self, time):
        """Index (into the frames read) of the last frame at or before `time` [s]."""
        k = int(np.searchsorted(self.t, time + 1e-12, side="right")) - 1
        return min(max(k, 0), len(self.t) - 1)
