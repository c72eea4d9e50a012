// Summary to bytes and back (pack.hpp). One function lists the fields for both directions,
// so that packing and unpacking cannot disagree on their order.
#include "pack.hpp"

#include <cstring>
#include <type_traits>

#include "ftnav/error.hpp"

namespace ftnav {

namespace {

struct Writer {
  std::string out;
  template <class T>
  void scalar(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  template <class T>
    requires std::is_arithmetic_v<T>
  void operator()(T& v) {
    scalar(v);
  }
  void operator()(std::string& v) {
    scalar(v.size());
    out.append(v);
  }
  void operator()(std::vector<double>& v) {
    scalar(v.size());
    if (!v.empty()) out.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
  }
  template <class T, class F>
  void list(std::vector<T>& v, F&& each) {
    scalar(v.size());
    for (T& x : v) each(x);
  }
};

struct Reader {
  std::string_view in;
  void take(void* to, std::size_t bytes) {
    if (in.size() < bytes) throw IoError("summary message: truncated (" + std::to_string(in.size()) + " bytes left, " +
                                         std::to_string(bytes) + " needed)");
    if (bytes == 0) return;  // an empty string's or vector's data() may be null
    std::memcpy(to, in.data(), bytes);
    in.remove_prefix(bytes);
  }
  template <class T>
  void scalar(T& v) {
    take(&v, sizeof v);
  }
  std::size_t count(std::size_t element) {
    std::size_t n = 0;
    scalar(n);
    if (element > 0 && n > in.size() / element) throw IoError("summary message: a length of " + std::to_string(n) + " past its end");
    return n;
  }
  template <class T>
    requires std::is_arithmetic_v<T>
  void operator()(T& v) {
    scalar(v);
  }
  void operator()(std::string& v) {
    v.resize(count(1));
    take(v.data(), v.size());
  }
  void operator()(std::vector<double>& v) {
    v.resize(count(sizeof(double)));
    take(v.data(), v.size() * sizeof(double));
  }
  template <class T, class F>
  void list(std::vector<T>& v, F&& each) {
    v.resize(count(1));
    for (T& x : v) each(x);
  }
};

// every field of Summary (summary.hpp), in its order; io is a Writer or a Reader
template <class IO>
void fields(IO& io, Summary& s) {
  io(s.scenario), io(s.controller), io(s.dimension), io(s.agents), io(s.static_agents), io(s.steps);
  io(s.dt), io(s.t_final), io(s.arrived), io(s.all_arrived), io(s.makespan), io(s.d_c);
  io(s.min_distance), io(s.min_clearance), io(s.max_speed);
  for (const auto& c : kRunCounters) io(s.counters.*c.member);
  for (const auto& c : kControlCounters) io(s.control.*c.member);
  io(s.diverged), io(s.divergence_reason), io(s.stop_reason), io(s.uncertifiable_reason);
  io(s.certified), io(s.interrupted), io(s.integrator), io(s.dt_min), io(s.wall_seconds);
  io(s.agent_steps_per_second);
  io.list(s.per_agent, [&](AgentOutcome& a) {
    io(a.arrival_time), io(a.path_length), io(a.final_error), io(a.radius), io(a.settling_bound);
    io(a.route);
    std::int64_t id = static_cast<std::int64_t>(a.id);
    io(id);
    a.id = static_cast<std::uint64_t>(id);
    io(a.added_at), io(a.removed_at), io(a.goal_set_at);
  });
  io(s.agents_changed), io(s.arrival_over_bound.median), io(s.arrival_over_bound.max);
}

}  // namespace

std::string pack(const Summary& s) {
  Writer w;
  Summary copy = s;  // fields() takes its fields by reference, for the reader's sake
  fields(w, copy);
  return std::move(w.out);
}

Summary unpack_summary(std::string_view bytes) {
  Reader r{bytes};
  Summary s;
  fields(r, s);
  if (!r.in.empty()) throw IoError("summary message: " + std::to_string(r.in.size()) + " bytes past its end");
  return s;
}

}  // namespace ftnav
