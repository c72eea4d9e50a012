// Private to the library: a scenario's "events" (docs/scenario-format.md, "events").
#pragma once

#include <nlohmann/json.hpp>
#include <vector>

#include "ftnav/scenario.hpp"
#include "json_reader.hpp"

namespace ftnav {

/// The "events" array of a scenario document whose agents are read. Each event's form and
/// its ids are checked here, in the order the events apply (by time, ties in the order given):
/// an id must be one of the scenario's agents or one added before, and not removed. Where an
/// added agent or a new goal lies (workspace, obstacles, other agents) is checked when it is
/// applied (edit.hpp), against the agents where they are then.
std::vector<Event> read_events(const json_reader::ObjectReader& top, const Scenario& s);

/// The events as a scenario document gives them.
nlohmann::ordered_json events_to_json(const std::vector<Event>& events, int dimension);

}  // namespace ftnav
