// Summary to bytes and back (pack.hpp). One function lists the fields for both directions,
// so that packing and unpacking cannot disagree on their order.
#include "pack.hpp"

#include <cstring>
#include <type_traits>

#include "ftnav/error.hpp"

namespace ftnav {

namespace {

using Writer = ByteWriter;
using Reader = ByteReader;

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
    io(a.id);
    io(a.added_at), io(a.removed_at), io(a.goal_set_at);
  });
  io(s.agents_changed), io(s.arrival_over_bound.median), io(s.arrival_over_bound.max);
}

}  // namespace

std::string pack(const Summary& s) {
  Writer w;
  w.out.reserve(1024 + s.per_agent.size() * 96);  // an agent's row is 80 bytes without a route
  // fields() takes its fields by reference, for the reader's sake; a Writer only reads them
  fields(w, const_cast<Summary&>(s));
  return std::move(w.out);
}

Summary unpack_summary(std::string_view bytes) {
  Reader r{bytes, "summary message"};
  Summary s;
  fields(r, s);
  if (!r.in.empty()) throw IoError("summary message: " + std::to_string(r.in.size()) + " bytes past its end");
  return s;
}

}  // namespace ftnav
