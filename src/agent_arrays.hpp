// Private to the library: every per-agent array of a State with its row width, in one list,
// for what moves agents between slots (src/edit.cpp's remove_agent, src/renumber.cpp): a new
// array added here is moved by both. Arrays left empty (no barrier, no edits yet) have no rows.
#pragma once

#include <cstddef>

#include "ftnav/state.hpp"

namespace ftnav {

/// f(array, width) for each: width dim for positions and velocities, 1 for the rest.
/// neighborhood.nearest is among them: its values are slots, which the caller maps.
template <class F>
void for_each_agent_array(State& st, std::size_t dim, F&& f) {
  for (auto* v : {&st.x, &st.v, &st.velocity, &st.target, &st.goal_origin, &st.nominal}) f(*v, dim);
  for (auto* v : {&st.barrier, &st.barrier_prev, &st.arrival_time, &st.path_length, &st.added_at, &st.goal_set_at,
                  &st.neighborhood.distance})
    f(*v, 1);
  f(st.arrived, 1);
  f(st.left, 1);
  f(st.leg, 1);
  f(st.id, 1);
  f(st.neighborhood.obstacle, 1);
  f(st.neighborhood.nearest, 1);
}

}  // namespace ftnav
