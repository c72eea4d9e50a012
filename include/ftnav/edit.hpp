// Changes between steps (events.hpp): a new goal or speed limit, an agent added or removed.
//
// The model is constant during a step; between steps an edit changes its scenario's agents
// (as a MuJoCo user may change mjModel between calls of mj_step) and the state with it, slot
// by slot. Agents are named by stable ids: slot i holds id state.id[i], ids ascend with the
// slot, and an id is never reused. Each edit checks everything first and throws InputError
// naming `field` (the event or argument) with nothing changed; then it marks the state stale,
// so that the next step() (or refresh()) evaluates neighbours, B and velocities again. Edits
// are deterministic and independent of the thread count, as steps are.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "ftnav/events.hpp"
#include "ftnav/model.hpp"
#include "ftnav/state.hpp"
#include "ftnav/step.hpp"

namespace ftnav {

/// The slot of the agent with this id, kNoAgent if there is none (never was, or removed).
/// O(log N).
std::size_t slot_of(const State& state, std::uint64_t id);

/// Adds an agent at time state.t and returns its id. Its start must be inside the workspace,
/// farther than its safety distance from every agent where it is now and from every static
/// agent, and clear of the obstacles; its goal and waypoints as a scenario's (its goal farther
/// than the safety distance from every other goal). With routing "visibility" its route is
/// planned as a scenario's. Without a max_speed of its own it gets the document's top-level
/// one (Scenario::default_max_speed). O(N).
std::uint64_t add_agent(Model& model, State& state, Workspace& ws, const AgentSpec& agent,
                        const std::string& field = "add_agent");

/// Removes an agent; its outcome so far stays in the summary (removed_at = state.t). Refused
/// if it would leave fewer than two agents, kinetic and static (the barrier needs a nearest).
void remove_agent(Model& model, State& state, Workspace& ws, std::uint64_t id,
                  const std::string& field = "remove_agent");

/// A new goal (and the waypoints before it, (W x dimension), none by default): the agent is
/// moving again (arrival is per goal), its route starts from where it is, its settling bound
/// and its controller memory (deadlock windows) from now.
void set_goal(Model& model, State& state, Workspace& ws, std::uint64_t id, std::span<const double> goal,
              std::span<const double> waypoints = {}, const std::string& field = "set_goal");

/// A new speed limit of the agent's own [m/s], > 0; 0: the document's top-level max_speed
/// (Scenario::default_max_speed), else none of its own (the controller's).
void set_max_speed(Model& model, State& state, Workspace& ws, std::uint64_t id, double max_speed,
                   const std::string& field = "set_max_speed");

/// One event; `field` names it in errors ("events[3]").
void apply_event(Model& model, State& state, Workspace& ws, const Event& event, const std::string& field);

}  // namespace ftnav
