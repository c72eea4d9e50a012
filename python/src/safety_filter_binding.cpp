// _ftnav.safety_filter: the safety filter (include/ftnav/safety_filter.hpp) for numpy arrays.
//
//   v_safe = safety_filter(x, v_desired, dt, d_c=2.0, radius=None, static=None, obstacles=None,
//                          threads=0, r=0.99, kappa=5.0, return_flags=False)
//
// x, v_desired: float64 (N, dim), dim 2 or 3 [m], [m/s]; radius: float64 (N,) [m] or None (r);
// static: an (M, dim) array of static agents (radius r) or a (positions, radii) tuple;
// obstacles: a list of the dicts a scenario's "obstacles" takes (docs/scenario-format.md).
// Returns a new float64 (N, dim) array, with return_flags=True also the (N,) uint8 flags
// (0 the rows, 1 the fallback, 2 stopped by the step check). The GIL is released while it filters.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "ftnav/error.hpp"
#include "ftnav/safety_filter.hpp"

namespace py = pybind11;

namespace {

using Array = py::array_t<double, py::array::c_style>;

[[noreturn]] void value_error(const std::string& arg, const std::string& problem) {
  throw py::value_error("safety_filter: " + arg + ": " + problem);
}

std::string shape_of(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t k = 0; k < a.ndim(); ++k) {
    if (k > 0) s += ", ";
    s += std::to_string(a.shape(k));
  }
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// a float64 array of `ndim` dimensions (cols > 0: that many columns), C-contiguous
Array float64(const py::handle& obj, const std::string& arg, int ndim, py::ssize_t cols) {
  if (!py::isinstance<py::array>(obj)) value_error(arg, "expected a numpy float64 array, got " + std::string(py::str(obj.get_type())));
  const auto a = py::reinterpret_borrow<py::array>(obj);
  if (!a.dtype().is(py::dtype::of<double>())) value_error(arg, "expected dtype float64, got " + std::string(py::str(a.dtype())));
  if (a.ndim() != ndim || (cols > 0 && a.shape(1) != cols))
    value_error(arg, "expected shape " + std::string(ndim == 1 ? "(N,)" : cols > 0 ? "(N, " + std::to_string(cols) + ")" : "(N, 2) or (N, 3)") +
                         ", got " + shape_of(a));
  return Array::ensure(a);
}

std::vector<double> to_vector(const Array& a) { return {a.data(), a.data() + a.size()}; }

// static: None, an (M, dim) array, or (positions, radii)
void read_static(const py::object& st, int dim, std::vector<double>& position, std::vector<double>& radius) {
  if (st.is_none()) return;
  if (py::isinstance<py::tuple>(st)) {
    const auto t = py::reinterpret_borrow<py::tuple>(st);
    if (t.size() != 2) value_error("static", "expected (positions, radii), got a tuple of " + std::to_string(t.size()));
    position = to_vector(float64(t[0], "static[0] (positions)", 2, dim));
    radius = to_vector(float64(t[1], "static[1] (radii)", 1, 0));
    if (radius.size() * static_cast<std::size_t>(dim) != position.size())
      value_error("static", std::to_string(position.size() / dim) + " positions but " + std::to_string(radius.size()) + " radii");
    return;
  }
  position = to_vector(float64(st, "static", 2, dim));
}

// obstacles: a list of dicts, as JSON text (numpy values as lists) read as a scenario's
std::vector<ftnav::Obstacle> read_obstacles(const py::object& obs, int dim) {
  if (obs.is_none()) return {};
  if (!py::isinstance<py::list>(obs) && !py::isinstance<py::tuple>(obs))
    value_error("obstacles", "expected a list of obstacle dicts, got " + std::string(py::str(obs.get_type())));
  std::string text;
  try {
    const py::cpp_function as_list([](py::handle o) { return o.attr("tolist")(); });
    text = py::str(py::module_::import("json").attr("dumps")(obs, py::arg("default") = as_list, py::arg("allow_nan") = false));
  } catch (const py::error_already_set& e) {
    value_error("obstacles", std::string("not JSON: ") + e.what());
  }
  return ftnav::obstacles_from_json(nlohmann::json::parse(text), dim, "safety_filter: obstacles");
}

py::object safety_filter(const py::object& x_in, const py::object& v_in, double dt, double d_c, const py::object& radius_in,
                         const py::object& st, const py::object& obs, int threads, double r, double kappa, bool return_flags) {
  const Array x = float64(x_in, "x", 2, 0);
  const int dim = static_cast<int>(x.shape(1));
  if (dim != 2 && dim != 3) value_error("x", "expected shape (N, 2) or (N, 3), got " + shape_of(x));
  const Array v = float64(v_in, "v_desired", 2, dim);
  if (v.shape(0) != x.shape(0)) value_error("v_desired", "expected shape " + shape_of(x) + " (as x), got " + shape_of(v));
  const auto n = static_cast<std::size_t>(x.shape(0));
  std::optional<Array> radius;
  if (!radius_in.is_none()) {
    radius = float64(radius_in, "radius", 1, 0);
    if (static_cast<std::size_t>(radius->size()) != n) value_error("radius", "expected shape (" + std::to_string(n) + ",), got " + shape_of(*radius));
  }
  std::vector<double> st_position, st_radius;
  read_static(st, dim, st_position, st_radius);
  ftnav::SafetyFilterOptions o{.dimension = dim, .d_c = d_c, .r = r, .kappa = kappa, .threads = threads};
  ftnav::SafetyFilter f(o, std::move(st_position), std::move(st_radius), read_obstacles(obs, dim));
  Array out({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(dim)});
  py::array_t<std::uint8_t> flags(static_cast<py::ssize_t>(n));
  {
    py::gil_scoped_release release;
    const std::span<const double> rs = radius ? std::span<const double>(radius->data(), n) : std::span<const double>();
    f.filter({x.data(), n * dim}, {v.data(), n * dim}, dt, rs, {out.mutable_data(), n * dim}, {flags.mutable_data(), n});
  }
  if (return_flags) return py::make_tuple(out, flags);
  return out;
}

}  // namespace

void bind_safety_filter(py::module_& m) {
  m.def("safety_filter", &safety_filter, py::arg("x"), py::arg("v_desired"), py::arg("dt"), py::arg("d_c") = 2.0,
        py::arg("radius") = py::none(), py::arg("static") = py::none(), py::arg("obstacles") = py::none(),
        py::arg("threads") = 0, py::arg("r") = 0.99, py::arg("kappa") = 5.0, py::arg("return_flags") = false,
        "For every agent the velocity nearest to v_desired that keeps every pair at or above its safety\n"
        "distance over the step dt (docs/safety-filter.md). x, v_desired: float64 (N, dim) [m], [m/s];\n"
        "radius: (N,) [m] or None (r); static: (M, dim) or (positions, radii); obstacles: a list of the\n"
        "dicts a scenario's \"obstacles\" takes. Returns v_safe (N, dim), or (v_safe, flags) with\n"
        "return_flags=True: flags (N,) uint8, 0 the rows, 1 the fallback, 2 stopped by the step check.");
}
