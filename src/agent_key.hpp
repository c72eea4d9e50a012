// Private to the library: the order of agents wherever a rule needs one (ties of distance, a
// pair's orientation, the order of rows and of sums). Kinetic agents come by id (State::id),
// then the static ones (numbered N + s) by index, then anything numbered past them (lbf's
// obstacle contacts, N + M + q). In a run whose slots hold ids 0 .. N-1 in order it is the
// order of the numbers themselves; for any numbering of the slots (src/renumber.hpp) it is the
// same order of the same agents, so a run gives every agent the same bits.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace ftnav {

/// The key of agent (or number) k, kinetic k < id.size() (= N).
inline std::uint64_t agent_key(std::span<const std::uint64_t> id, std::size_t k) {
  return k < id.size() ? id[k] : (std::uint64_t{1} << 62) + (k - id.size());
}

/// k before l in that order.
inline bool agent_before(std::span<const std::uint64_t> id, std::size_t k, std::size_t l) {
  return agent_key(id, k) < agent_key(id, l);
}

}  // namespace ftnav
