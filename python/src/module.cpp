// _ftnav: the Python binding of the ftnav library (pybind11). The package python/ftnav wraps it.
//
// Arrays are numpy views of the C++ buffers, never copies: read-only, with the owning Python
// object (Scenario or Simulation) as their base, so the owner lives as long as any view.
// A Simulation view shows the buffer the simulation holds at the time it is taken; step() and
// run() may move positions (run(), from 20,000 agents, every per-agent array) to another
// buffer, so take the property again after stepping.
// run() releases the GIL while it steps.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <charconv>
#include <cmath>
#include <algorithm>
#include <cstdint>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "ftnav/ftnav.hpp"
#include "neighbors.hpp"  // private to the library: the grid, for nearest()

namespace py = pybind11;

namespace {

using ftnav::Scenario;
using ftnav::Simulation;

// A read-only numpy view of `count` rows of `cols` values starting at `data`, kept alive by
// `owner`. cols == 0 gives a 1-D array of `count` values.
template <typename T>
py::array view(const T* data, std::size_t count, std::size_t cols, py::handle owner) {
  std::vector<py::ssize_t> shape, strides;
  if (cols == 0) {
    shape = {static_cast<py::ssize_t>(count)};
    strides = {static_cast<py::ssize_t>(sizeof(T))};
  } else {
    shape = {static_cast<py::ssize_t>(count), static_cast<py::ssize_t>(cols)};
    strides = {static_cast<py::ssize_t>(cols * sizeof(T)), static_cast<py::ssize_t>(sizeof(T))};
  }
  // numpy wants a valid pointer even for an empty array
  static const T empty{};
  py::array a(py::dtype::of<T>(), shape, strides, count == 0 ? &empty : data, owner);
  a.attr("flags").attr("writeable") = false;
  return a;
}

py::array rows(const std::vector<double>& v, const Scenario& s, py::handle owner) {
  const auto dim = static_cast<std::size_t>(s.dimension);
  return view(v.data(), v.size() / dim, dim, owner);
}

// The JSON text of a document, parsed by Python's json module into dicts and lists.
py::object to_python(const nlohmann::ordered_json& doc) {
  return py::module_::import("json").attr("loads")(doc.dump());
}

py::dict params_dict(const ftnav::Params& p) {
  py::dict d;
  d["r"] = p.r;
  d["d_c"] = p.d_c;
  d["eps"] = p.eps;
  d["alpha"] = p.alpha;
  d["k1"] = p.k1;
  d["goal_tolerance"] = p.goal_tolerance;
  d["dt"] = p.dt;
  d["t_end"] = p.t_end;
  return d;
}

// A scenario document (a file or a built-in name) with "KEY=VALUE" settings applied in order.
Scenario load_scenario(const std::string& name_or_path, const std::vector<std::string>& settings) {
  ftnav::Overrides o;
  o.settings = settings;
  return ftnav::resolve_scenario(name_or_path, o);
}

Scenario scenario_from_json_text(const std::string& text, const std::string& source) {
  return ftnav::scenario_from_json(ftnav::parse_json(text, source), source);
}

// The Python-side Simulation: the C++ one made for a scenario and a controller name.
// A simulation with the run directory it may record into (record() / close()); the writer
// goes before the simulation it writes from.
struct PySimulation : Simulation {
  using Simulation::Simulation;
  std::unique_ptr<ftnav::RunWriter> writer;
  PySimulation(const PySimulation&) = delete;
  PySimulation& operator=(const PySimulation&) = delete;
  ~PySimulation() { writer.reset(); }
};

std::unique_ptr<PySimulation> make_simulation(const Scenario& scenario,
                                              const std::optional<std::string>& controller) {
  return std::make_unique<PySimulation>(
      ftnav::Model(scenario, controller.value_or(""), controller ? "controller" : scenario.name));
}

// Points given from Python (a sequence or an array of numbers): one point of `dim`
// coordinates (one), or an (n x dim) array; anything else is a ValueError naming `name`.
std::vector<double> points_arg(const char* method, const char* name, py::handle h, int dim, bool one) {
  if (h.is_none()) {
    if (one) throw ftnav::InputError(method, name, "missing");
    return {};
  }
  py::array_t<double, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(h);
  } catch (const py::error_already_set&) {
  }
  if (!a) throw ftnav::InputError(method, name, "expected numbers");
  const bool shape_ok = one ? (a.ndim() == 1 && a.shape(0) == dim)
                            : (a.ndim() == 2 && a.shape(1) == dim) || (a.ndim() == 1 && a.shape(0) == 0);
  if (!shape_ok)
    throw ftnav::InputError(method, name,
                            one ? "expected " + std::to_string(dim) + " coordinates"
                                : "expected an (n x " + std::to_string(dim) + ") array of points");
  return std::vector<double>(a.data(), a.data() + a.size());
}

std::uint64_t id_arg(const char* method, py::handle h) {
  if (!py::isinstance<py::int_>(h)) throw ftnav::InputError(method, "agent", "expected an agent id (an int >= 0)");
  const long long id = h.cast<long long>();
  if (id < 0) throw ftnav::InputError(method, "agent", "expected an agent id >= 0, got " + std::to_string(id));
  return static_cast<std::uint64_t>(id);
}

const char* type_name(ftnav::OptionSpec::Type t) {
  switch (t) {
    case ftnav::OptionSpec::Type::number: return "number";
    case ftnav::OptionSpec::Type::choice: return "choice";
    case ftnav::OptionSpec::Type::boolean: return "boolean";
  }
  return "";
}

// one controller option as a dict: key, type, default, doc, and range or choices
py::dict option_dict(const ftnav::OptionSpec& o) {
  py::dict d;
  d["key"] = o.key;
  d["type"] = type_name(o.type);
  d["default"] = o.default_text;
  d["doc"] = o.doc;
  if (o.type == ftnav::OptionSpec::Type::number) {
    d["range"] = py::make_tuple(o.lo, o.hi);  // the static bounds; range_text names a scenario's
    d["range_text"] = o.range_text();
  }
  if (o.type == ftnav::OptionSpec::Type::choice) d["choices"] = o.choices;
  return d;
}

// Steps until the run stops or max_steps more steps were taken (-1: no limit), without the GIL.
// Returns the number of steps taken. Ctrl-C is honoured every 1024 steps. As Simulation::run,
// from kSpatialOrderMin agents it keeps the slots in spatial order while it steps, and puts
// them back in id order before it returns (the caller's setting back on any way out).
std::int64_t run(Simulation& sim, std::int64_t max_steps) {
  struct Restore {
    Simulation& sim;
    bool spatial;
    ~Restore() { sim.set_spatial_order(spatial); }
  } restore{sim, sim.spatial_order()};
  if (sim.scenario().N() >= Simulation::kSpatialOrderMin) sim.set_spatial_order(true);
  std::int64_t taken = 0;
  while (max_steps < 0 || taken < max_steps) {
    bool more = true;
    {
      py::gil_scoped_release release;
      for (int k = 0; k < 1024 && (max_steps < 0 || taken < max_steps); ++k) {
        if (!sim.step()) {
          more = false;
          break;
        }
        ++taken;
      }
    }
    if (!more) break;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
  }
  return taken;
}

// For each point of `a` (n x dim), the nearest other point of a then b (m x dim) through the
// library's uniform grid: (index (n), distance (n)); index j >= n is point j - n of b.
py::tuple nearest(py::array_t<double, py::array::c_style | py::array::forcecast> a,
                  py::array_t<double, py::array::c_style | py::array::forcecast> b) {
  if (a.ndim() != 2 || (a.shape(1) != 2 && a.shape(1) != 3))
    throw ftnav::InputError("nearest", "points", "expected an (n x 2) or (n x 3) array");
  const int dim = static_cast<int>(a.shape(1));
  if (b.size() != 0 && (b.ndim() != 2 || b.shape(1) != dim))
    throw ftnav::InputError("nearest", "static_points", "expected an (m x " + std::to_string(dim) + ") array");
  const auto n = static_cast<std::size_t>(a.shape(0));
  py::array_t<std::int64_t> index(static_cast<py::ssize_t>(n));
  py::array_t<double> distance(static_cast<py::ssize_t>(n));
  std::span<const double> pa(a.data(), n * dim), pb(b.data(), static_cast<std::size_t>(b.size()));
  auto* idx = index.mutable_data();
  auto* dist = distance.mutable_data();
  {
    py::gil_scoped_release release;
    ftnav::UniformGrid grid;
    grid.build(dim, pa, pb);
    for (std::size_t i = 0; i < n; ++i) {
      const ftnav::Nearest nb = grid.nearest(i);
      idx[i] = nb.index == std::numeric_limits<std::size_t>::max() ? -1 : static_cast<std::int64_t>(nb.index);
      dist[i] = nb.distance;
    }
  }
  return py::make_tuple(index, distance);
}

// The numbers of a CSV file written by ftnav (header skipped), read with std::from_chars: the
// plots' fast path for files of 10^7 rows (ftnav.rundir falls back to numpy without it).
// Rows come in blocks of block_rows (one recorded frame); only the blocks with keep[b] != 0
// are parsed (all when keep is empty). An empty field is NaN. Returns (rows x cols).
py::array_t<double> read_csv(const std::string& path, std::size_t block_rows,
                             const std::vector<std::uint8_t>& keep) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ftnav::IoError(path + ": cannot open for reading");
  std::string line;
  std::getline(in, line);
  const std::size_t cols = static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1;
  std::vector<double> out;
  std::size_t row = 0;
  {
    py::gil_scoped_release release;
    while (std::getline(in, line)) {
      const std::size_t block = block_rows ? row / block_rows : 0;
      ++row;
      if (!keep.empty() && (block >= keep.size() || !keep[block])) continue;
      const char* p = line.data();
      const char* end = p + line.size();
      if (end > p && end[-1] == '\r') --end;
      for (std::size_t c = 0; c < cols; ++c) {
        const char* q = std::find(p, end, ',');
        double x = std::numeric_limits<double>::quiet_NaN();
        if (q > p) {
          const auto r = std::from_chars(p, q, x);
          if (r.ec != std::errc() || r.ptr != q)
            throw ftnav::IoError(path + ": row " + std::to_string(row) + ", column " +
                                 std::to_string(c + 1) + ": not a number");
        }
        out.push_back(x);
        if (q == end && c + 1 < cols)
          throw ftnav::IoError(path + ": row " + std::to_string(row) + ": " + std::to_string(c + 1) +
                               " fields, expected " + std::to_string(cols));
        p = q + 1;
      }
    }
  }
  const auto n = static_cast<py::ssize_t>(out.size() / cols);
  py::array_t<double> a({n, static_cast<py::ssize_t>(cols)});
  std::copy(out.begin(), out.end(), a.mutable_data());
  return a;
}

}  // namespace

// The runtime changes (edit.hpp) and the run directory of a driven simulation (RunWriter).
void bind_edits(py::class_<PySimulation>& c) {
  c.def_property_readonly(
       "ids",
       [](py::object self) {
         auto& sim = self.cast<const PySimulation&>();
         const auto& id = sim.state().id;
         return view(id.data(), id.size(), 0, self);
       },
       "(N) the stable id of each agent, row by row of x (ascending; ids are never reused); read-only view")
      .def(
          "set_goal",
          [](PySimulation& sim, py::handle agent, py::handle goal, py::handle waypoints) {
            const int dim = sim.scenario().dimension;
            const std::uint64_t id = id_arg("set_goal", agent);
            const std::vector<double> g = points_arg("set_goal", "goal", goal, dim, true);
            const std::vector<double> w = points_arg("set_goal", "waypoints", waypoints, dim, false);
            sim.set_goal(id, g, w);
          },
          py::arg("agent"), py::arg("goal"), py::arg("waypoints") = py::none(),
          "a new goal for agent `agent` (an id), with waypoints (W x dimension) before it; it moves again "
          "(arrival is per goal). ValueError, with nothing changed, for an unknown id or a bad goal")
      .def(
          "set_max_speed",
          [](PySimulation& sim, py::handle agent, double max_speed) {
            sim.set_max_speed(id_arg("set_max_speed", agent), max_speed);
          },
          py::arg("agent"), py::arg("max_speed"), "agent's own speed limit [m/s]; 0: the scenario's top-level max_speed, else none of its own")
      .def(
          "add_agent",
          [](PySimulation& sim, py::handle start, py::handle goal, std::optional<double> radius,
             std::optional<double> max_speed, py::handle waypoints) {
            const int dim = sim.scenario().dimension;
            ftnav::AgentSpec a;
            a.start = points_arg("add_agent", "start", start, dim, true);
            a.goal = points_arg("add_agent", "goal", goal, dim, true);
            a.waypoints = points_arg("add_agent", "waypoints", waypoints, dim, false);
            a.radius = radius.value_or(0.0);
            if (radius && !(*radius > 0.0)) throw ftnav::InputError("add_agent", "radius", "must be > 0");
            a.max_speed = max_speed.value_or(0.0);
            if (max_speed && !(*max_speed > 0.0)) throw ftnav::InputError("add_agent", "max_speed", "must be > 0");
            return sim.add_agent(a);
          },
          py::arg("start"), py::arg("goal"), py::arg("radius") = py::none(), py::arg("max_speed") = py::none(),
          py::arg("waypoints") = py::none(),
          "adds an agent now and returns its id; its start must keep its safety distance from every agent "
          "where it is now (ValueError otherwise, nothing changed)")
      .def(
          "remove_agent", [](PySimulation& sim, py::handle agent) { sim.remove_agent(id_arg("remove_agent", agent)); },
          py::arg("agent"), "removes agent `agent` (an id); the summary keeps its outcome with removed_at")
      .def(
          "set_nominal",
          [](PySimulation& sim, py::handle nominal) {
            const int dim = sim.scenario().dimension;
            const std::vector<double> v = points_arg("set_nominal", "nominal", nominal, dim, false);
            sim.set_nominal(v);
          },
          py::arg("nominal"),
          "the caller's nominal velocities (N x dimension) [m/s] at the current state, rows as x, for lbf "
          "with option nominal \"external\": the next step applies the nearest velocities that keep lbf's "
          "clearance rows (sim.v shows them)")
      .def_property_readonly(
          "events",
          [](const PySimulation& sim) {
            const nlohmann::ordered_json doc = ftnav::to_json(sim.recorded_scenario());
            return to_python(doc.contains("events") ? doc["events"] : nlohmann::ordered_json::array());
          },
          "the events applied so far and still to come, as scenario.json lists them")
      .def(
          "record",
          [](PySimulation& sim, const std::string& dir, std::int64_t record_every, const std::string& format) {
            if (sim.writer && !sim.writer->closed())
              throw ftnav::InputError("record", "dir", "already recording into " + sim.writer->dir().string() +
                                                           ": close() it first");
            sim.writer = std::make_unique<ftnav::RunWriter>(sim, dir, record_every, format);
          },
          py::arg("dir"), py::arg("record_every") = 1, py::arg("format") = "csv",
          "records from now on into run directory `dir`, as `ftnav run` writes it (plot, view and verify read "
          "it); close() puts it in place")
      .def(
          "close",
          [](PySimulation& sim) {
            if (!sim.writer) return;
            sim.writer->close();
            sim.writer.reset();
          },
          "records the final state and writes scenario.json (with every event) and summary.json");
}

void bind_safety_filter(pybind11::module_& m);  // safety_filter_binding.cpp
PYBIND11_MODULE(_ftnav, m) {
  m.doc() = "ftnav: finite-time motion planning of multi-agent systems (C++ core)";
  bind_safety_filter(m);

  // bad input: "source: field.path: problem", one line
  static py::exception<ftnav::InputError> input_error(m, "InputError", PyExc_ValueError);
  static py::exception<ftnav::IoError> io_error(m, "IoError", PyExc_OSError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ftnav::InputError& e) {
      input_error(e.what());
    } catch (const ftnav::IoError& e) {
      io_error(e.what());
    }
  });

  py::class_<Scenario, std::shared_ptr<Scenario>>(m, "Scenario",
                                                  "A constant scenario: agents, goals, static "
                                                  "agents (fence included) and parameters.")
      .def_property_readonly("name", [](const Scenario& s) { return s.name; })
      .def_property_readonly("note", [](const Scenario& s) { return s.note; })
      .def_property_readonly("dimension", [](const Scenario& s) { return s.dimension; })
      .def_property_readonly("R", [](const Scenario& s) { return s.R; }, "workspace radius [m]")
      .def_property_readonly("seed", [](const Scenario& s) { return s.seed; })
      .def_property_readonly("controller", [](const Scenario& s) { return s.controller; },
                             "the controller used when none is named")
      .def_property_readonly("N", &Scenario::N, "number of kinetic agents")
      .def_property_readonly("M", &Scenario::M, "number of static agents, fence included")
      .def_property_readonly("params", [](const Scenario& s) { return params_dict(s.params); },
                             "r, d_c, eps, alpha, k1, goal_tolerance, dt, t_end (a copy)")
      .def_property_readonly("options", [](const Scenario& s) { return to_python(s.options); })
      .def_property_readonly(
          "start", [](py::object self) { auto& s = self.cast<const Scenario&>(); return rows(s.start, s, self); },
          "(N x dimension) start positions x_i(0) [m], read-only view")
      .def_property_readonly(
          "goal", [](py::object self) { auto& s = self.cast<const Scenario&>(); return rows(s.goal, s, self); },
          "(N x dimension) goals tau_i [m], read-only view")
      .def_property_readonly(
          "static_position",
          [](py::object self) { auto& s = self.cast<const Scenario&>(); return rows(s.static_position, s, self); },
          "(M x dimension) centres of the static agents [m], read-only view")
      .def_property_readonly(
          "static_radius",
          [](py::object self) {
            auto& s = self.cast<const Scenario&>();
            return view(s.static_radius.data(), s.static_radius.size(), 0, self);
          },
          "(M) radii of the static agents [m], read-only view")
      .def_property_readonly(
          "radius",
          [](py::object self) {
            auto& s = self.cast<const Scenario&>();
            if (s.radius.empty()) return py::array(py::cast(std::vector<double>(s.N(), s.params.r)));
            return view(s.radius.data(), s.radius.size(), 0, self);
          },
          "(N) each kinetic agent's radius r_i [m] (r where it gives none)")
      .def_property_readonly(
          "max_speed",
          [](py::object self) {
            auto& s = self.cast<const Scenario&>();
            if (s.max_speed.empty()) return py::array(py::cast(std::vector<double>(s.N(), 0.0)));
            return view(s.max_speed.data(), s.max_speed.size(), 0, self);
          },
          "(N) each kinetic agent's speed limit [m/s], 0 where it gives none (the controller's own)")
      .def("safety_distance", &Scenario::safety_distance, py::arg("i"), py::arg("j"),
           "the safety distance of agents i and j (kinetic i < N, static N + s) [m]: r_i + r_j + d_c - 2 r")
      .def_property_readonly("static_label", [](const Scenario& s) { return s.static_label; })
      .def("to_json", [](const Scenario& s) { return to_python(ftnav::to_json(s)); },
           "the fully resolved scenario document, as written to scenario.json")
      .def("__repr__", [](const Scenario& s) {
        return "<ftnav.Scenario " + s.name + ": " + std::to_string(s.N()) + " agents, " +
               std::to_string(s.M()) + " static, " + std::to_string(s.dimension) + "D>";
      });

  m.def("_load_scenario", &load_scenario, py::arg("name_or_path"), py::arg("settings"));
  m.def("_scenario_from_json", &scenario_from_json_text, py::arg("text"), py::arg("source"));

  m.def("nearest", &nearest, py::arg("points"), py::arg("static_points"),
        "for each of the n points, the nearest other point (of points, then static_points) "
        "through the library's uniform grid: (index, distance); ties to the lowest index");

  m.def("_read_csv", &read_csv, py::arg("path"), py::arg("block_rows") = 0,
        py::arg("keep") = std::vector<std::uint8_t>{});

  m.def("controllers", [] {
    py::list out;
    for (const auto& c : ftnav::controllers()) {
      py::dict d;
      d["name"] = c.name;
      d["summary"] = c.summary;
      py::list keys, specs;
      for (const auto& o : c.options) {
        keys.append(o.key);
        specs.append(option_dict(o));
      }
      d["options"] = keys;
      d["option_specs"] = specs;
      out.append(d);
    }
    return out;
  }, "every controller: a list of {name, summary, options (keys), option_specs (key, type, default, doc, "
     "range or choices)}");

  m.def("scenarios", [] {
    py::list out;
    for (const auto& b : ftnav::builtin_scenarios()) out.append(py::make_tuple(b.name, b.summary));
    return out;
  }, "the built-in scenarios: a list of (name, summary)");

  auto sim_class = py::class_<PySimulation>(m, "Simulation",
                         "A run of one controller on one scenario (the scenario's integrator and dt; "
                         "certified steps where the scenario or controller asks). The state starts "
                         "at the scenario's starts, t = 0.")
      .def(py::init(&make_simulation), py::arg("scenario"), py::arg("controller") = py::none())
      .def("step", [](PySimulation& sim) { return sim.step(); },
           "one step of dt; False (and nothing done) once the run has stopped")
      .def(
          "run",
          [](PySimulation& sim, std::optional<std::int64_t> max_steps) {
            if (max_steps && *max_steps < 0)
              throw ftnav::InputError("run", "max_steps", "must be >= 0");
            return run(sim, max_steps.value_or(-1));
          },
          py::arg("max_steps") = py::none(),
          "steps until the run stops (all arrived, t_end, diverged) or max_steps more steps; "
          "returns the number of steps taken. Releases the GIL.")
      .def_property_readonly(
          "x",
          [](py::object self) {
            auto& sim = self.cast<const PySimulation&>();
            return rows(sim.state().x, sim.scenario(), self);
          },
          "(N x dimension) positions x_i(t) [m]; read-only view, valid until the next step")
      .def_property_readonly(
          "v",
          [](py::object self) {
            auto& sim = self.cast<PySimulation&>();
            sim.settle();  // after an edit: the velocity from the edited state
            const auto& v = sim.state().velocity;
            const auto dim = static_cast<std::size_t>(sim.scenario().dimension);
            return view(v.data(), v.size() / dim, dim, self);
          },
          "(N x dimension) velocity the next step applies from x [m/s]; read-only view")
      .def_property_readonly(
          "B",
          [](py::object self) -> py::object {
            auto& sim = self.cast<PySimulation&>();
            sim.settle();
            const auto& b = sim.state().barrier;
            if (!sim.controller().uses_barrier()) return py::none();
            return view(b.data(), b.size(), 0, self);
          },
          "(N) barrier B_i at x [m] (paper eq. 4); None if the controller has none; read-only view")
      .def_property_readonly(
          "arrived",
          [](py::object self) {
            auto& sim = self.cast<const PySimulation&>();
            const auto& a = sim.state().arrived;
            return view(a.data(), a.size(), 0, self).attr("view")("bool");
          },
          "(N) True once agent i is within goal_tolerance of its goal; read-only view")
      .def_property_readonly("t", [](const PySimulation& s) { return s.state().t; }, "time [s]")
      .def_property_readonly("steps", [](const PySimulation& s) { return s.state().steps; })
      .def_property_readonly("stopped", &Simulation::stopped)
      .def_property_readonly("arrived_count", [](const PySimulation& s) { return s.state().arrived_count; })
      .def_property_readonly("min_distance_now", [](const PySimulation& s) { return s.state().min_distance_now; },
                             "smallest distance between agent centres (kinetic-kinetic, kinetic-static) at the "
                             "current state x [m]")
      .def_property_readonly("min_distance", [](const PySimulation& s) { return s.state().min_distance; },
                             "smallest distance between agent centres over every state of the run so far [m], "
                             "as summary()['min_distance']")
      .def_property_readonly("controller", [](const PySimulation& s) { return std::string(s.controller().name()); })
      .def_property_readonly(
          "scenario", [](const PySimulation& s) { return std::make_shared<Scenario>(s.scenario()); },
          "a copy of the scenario being run")
      .def("summary", [](const PySimulation& s) { return to_python(ftnav::to_json(s.summary())); },
           "the summary so far, as in summary.json");
  bind_edits(sim_class);
}
