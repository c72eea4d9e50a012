"""ftnav: finite-time motion planning of multi-agent systems with collision avoidance.

The simulation is the C++ library, through the compiled module ``_ftnav``::

    import ftnav
    sc = ftnav.load_scenario("paper-example-1", settings={"k1": 20})
    sim = ftnav.Simulation(sc)            # the scenario's controller ("lbf" unless it names one)
    sim.run()                             # releases the GIL
    print(sim.summary()["makespan"], sim.x)

Arrays (``Scenario.start``, ``Simulation.x``, ``.v``, ``.B``, ``.arrived``) are read-only
numpy views of the C++ buffers, kept alive by the object they came from. A Simulation view
is valid until the next ``step()``/``run()``: take the property again after stepping, and
``.copy()`` what you keep.

The figures (``ftnav.plot``) and the viewer (``ftnav.view``) read run directories written
by ``ftnav run`` and need only numpy and matplotlib, not the compiled module.
"""

import json as _json
import math as _math

try:
    import _ftnav
except ImportError as _e:  # the figures and the viewer work without it
    _ftnav = None
    _import_error = _e
else:
    from _ftnav import InputError, IoError, Scenario, Simulation, controllers, scenarios, nearest
    from _ftnav import safety_filter

__all__ = ["load_scenario", "scenario_from_arrays", "Scenario", "Simulation", "controllers",
           "scenarios", "nearest", "InputError", "IoError", "safety_filter"]

_NEEDS_MODULE = set(__all__) - {"load_scenario", "scenario_from_arrays"}


def __getattr__(name):
    if name in _NEEDS_MODULE and _ftnav is None:
        raise ImportError(
            "ftnav." + name + " needs the compiled module _ftnav, which was not found ("
            + str(_import_error) + "); build the project with pybind11-dev installed and put "
            "<build>/python on PYTHONPATH, or install it (docs/python.md, Install)")
    raise AttributeError("module 'ftnav' has no attribute " + repr(name))


def _module():
    if _ftnav is None:
        __getattr__("Scenario")
    return _ftnav


def _setting(key, value):
    """One "KEY=VALUE" setting; VALUE as JSON (strings quoted, so never misread)."""
    if not isinstance(key, str) or not key:
        raise TypeError("settings: keys must be non-empty strings, got " + repr(key))
    if hasattr(value, "tolist"):  # numpy scalars and arrays
        value = value.tolist()
    return key + "=" + _json.dumps(value, allow_nan=False)


def load_scenario(name_or_path, settings=None):
    """A scenario from a JSON file or a built-in name (``ftnav.scenarios()``).

    settings: {KEY: value} applied in order, as ``ftnav run --set KEY=VALUE``: a field of the
    document (``"k1"``, ``"dt"``), a dotted path (``"generator.count"``) or a controller option
    (``"neighbor_velocity"``). Bad input raises ftnav.InputError (a ValueError) with the
    one-line message of the command-line tool.
    """
    m = _module()
    items = [] if settings is None else [_setting(k, v) for k, v in dict(settings).items()]
    return m._load_scenario(str(name_or_path), items)


def _points(name, a, dim=None):
    import numpy as np

    arr = np.asarray(a, dtype=float)
    if arr.ndim != 2 or arr.shape[1] not in (2, 3) or (dim is not None and arr.shape[1] != dim):
        want = "(N x 2) or (N x 3)" if dim is None else "(N x %d)" % dim
        raise _module().InputError("arrays: %s: expected an %s array, got shape %s"
                                   % (name, want, arr.shape))
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        raise _module().InputError("arrays: %s[%d]: non-finite coordinate" % (name, bad[0][0]))
    return arr


def scenario_from_arrays(starts, goals, static_positions=None, static_radii=None, radii=None,
                         max_speeds=None, **params):
    """A scenario from numpy arrays of starts and goals, (N x 2) or (N x 3) [m].

    radii (N) and max_speeds (N) give each agent its own radius [m] and speed limit [m/s];
    static_positions (M x dim) and static_radii (M, default r) add static agents; params are
    fields of a scenario document: name, note, R, seed, r, d_c, eps, alpha, k1,
    goal_tolerance, dt, t_end, max_speed, controller, options, fence ({"count": M} or False
    for none).
    The document is checked as a scenario file is, so bad values raise ftnav.InputError.
    """
    m = _module()
    x0 = _points("starts", starts)
    tau = _points("goals", goals, x0.shape[1])
    if tau.shape[0] != x0.shape[0]:
        raise m.InputError("arrays: goals: %d goals for %d starts" % (tau.shape[0], x0.shape[0]))
    doc = {"name": "arrays", "dimension": int(x0.shape[1])}
    for k, v in params.items():
        doc[k] = v.tolist() if hasattr(v, "tolist") else v
    doc["agents"] = [{"start": s, "goal": g} for s, g in zip(x0.tolist(), tau.tolist())]
    for key, values in (("radius", radii), ("max_speed", max_speeds)):
        if values is None:
            continue
        values = list(map(float, values))
        if len(values) != len(doc["agents"]):
            raise m.InputError("arrays: %s: %d values for %d agents"
                               % ("radii" if key == "radius" else "max_speeds", len(values), len(doc["agents"])))
        for a, v in zip(doc["agents"], values):
            a[key] = v
    if static_positions is not None:
        p = _points("static_positions", static_positions, x0.shape[1])
        radii = [None] * len(p) if static_radii is None else list(map(float, static_radii))
        if len(radii) != len(p):
            raise m.InputError("arrays: static_radii: %d radii for %d static agents"
                               % (len(radii), len(p)))
        doc["static_agents"] = [
            {"position": q} if rad is None else {"position": q, "radius": rad}
            for q, rad in zip(p.tolist(), radii)]
    for k, v in doc.items():
        if isinstance(v, float) and not _math.isfinite(v):
            raise m.InputError("arrays: %s: must be finite, got %r" % (k, v))
    return m._scenario_from_json(_json.dumps(doc), "arrays")
