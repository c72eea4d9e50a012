// The workspace, the model and the Simulation convenience over step.hpp's functions.
#include "ftnav/simulation.hpp"

#include <chrono>
#include <algorithm>
#include <cmath>

#include "ftnav/controller_registry.hpp"
#include "ftnav/error.hpp"
#include "parallel.hpp"
#include "renumber.hpp"
#include "step_stages.hpp"

namespace ftnav {

std::int64_t step_budget(const Params& p) {
  return static_cast<std::int64_t>(std::ceil(p.t_end / p.dt - 1e-9));
}

Model::Model(Scenario scenario, const std::string& controller, const std::string& source)
    : scenario_(std::move(scenario)) {
  const std::string name = controller.empty() ? scenario_.controller : controller;
  controller_ = make_controller(name, scenario_,
                                !source.empty() ? source : !scenario_.source.empty() ? scenario_.source : "scenario");
  scenario_.controller = name;
  certified_ = scenario_.certified.value_or(controller_->certified_by_default());
  max_steps_ = step_budget(scenario_.params);
  largest_excess_ = scenario_.largest_excess();
  radius_spread_ = scenario_.radius_spread();
  obstacles_ = std::make_shared<const ObstacleMap>(scenario_);
}

void Model::agents_changed() {
  // a controller may keep what it derives from the agents (the largest radius, say)
  controller_ = make_controller(scenario_.controller, scenario_, scenario_.source.empty() ? "scenario" : scenario_.source);
  largest_excess_ = scenario_.largest_excess();
  radius_spread_ = scenario_.radius_spread();
}

Workspace::Workspace(const Model&) : impl_(std::make_unique<Impl>()) {}
Workspace::~Workspace() = default;
Workspace::Workspace(Workspace&&) noexcept = default;
Workspace& Workspace::operator=(Workspace&&) noexcept = default;

void Workspace::set_threads(int threads) {
  if (threads > 0) {
    impl_->tuner.reset();
    impl_->threads = threads;
  } else {
    impl_->tuner.emplace(hardware_threads());
    impl_->threads = impl_->tuner->threads();
  }
}
int Workspace::threads() const { return impl_->threads; }
bool Workspace::adaptive_threads() const { return impl_->tuner.has_value(); }

namespace {
template <class V>
std::size_t bytes(const V& v) {
  return v.capacity() * sizeof(v[0]);
}
std::size_t state_bytes(const State& st) {
  return bytes(st.x) + bytes(st.v) + bytes(st.arrived) + bytes(st.neighborhood.nearest) +
         bytes(st.neighborhood.distance) + bytes(st.velocity) + bytes(st.barrier) + bytes(st.barrier_prev) +
         bytes(st.arrival_time) + bytes(st.path_length) + bytes(st.left) + bytes(st.target) + bytes(st.leg) +
         bytes(st.neighborhood.obstacle) + bytes(st.nominal) + bytes(st.id) + bytes(st.added_at) +
         bytes(st.goal_set_at) + bytes(st.goal_origin) + bytes(st.removed) +
         (st.controller.get() ? st.controller.get()->memory_bytes() : 0);
}
}  // namespace

std::size_t Workspace::memory_bytes() const {
  const Impl& w = *impl_;
  return bytes(w.x_new) + bytes(w.arrive_at) + bytes(w.rk_end) + state_bytes(w.stage) + bytes(w.first_partials) +
         bytes(w.pair_partials) + bytes(w.commit_partials) + bytes(w.count_partials) +
         bytes(w.step_check.length) + bytes(w.step_check.longest_partials) + bytes(w.step_check.first_partials) +
         w.grid.memory_bytes() + w.stage_grid.memory_bytes();
}

std::size_t memory_bytes(const Model& model, const State& state, const Workspace& ws) {
  const Scenario& s = model.scenario();
  return bytes(s.start) + bytes(s.goal) + bytes(s.static_position) + bytes(s.static_radius) + state_bytes(state) +
         model.obstacles().memory_bytes() +
         ws.memory_bytes();
}

Frame frame_of(const Model& model, const State& st) {
  return Frame{model.scenario(), st.t, st.steps, st.x, st.velocity, st.barrier, st.id, st.min_distance_now};
}

Simulation::Simulation(Model model) : model_(std::move(model)), workspace_(model_) {
  init(model_, state_, workspace_);
  const std::vector<Event>& events = model_.scenario().events;
  pending_index_.resize(events.size());
  for (std::size_t k = 0; k < events.size(); ++k) pending_index_[k] = k;
  std::stable_sort(pending_index_.begin(), pending_index_.end(),
                   [&](std::size_t a, std::size_t b) { return events[a].t < events[b].t; });
  for (const std::size_t k : pending_index_) pending_.push_back(events[k]);
}

Simulation::Simulation(Scenario scenario, const std::string& controller)
    : Simulation(Model(std::move(scenario), controller)) {}

void Simulation::before_edit() {
  if (!initial_) initial_ = std::make_shared<const Scenario>(model_.scenario());
}

void Simulation::log(Event e) { log_.push_back(std::move(e)); }

// Along a Morton curve of the positions, from the slots as they are, if that keeps clearly more
// nearest agents within kLocalSlots slots than the slots as they are (a ring generated in
// order, rvo2-circle-N, is better as it is: its neighbours are next to each other already).
void Simulation::sort_spatially() {
  sorted_at_ = state_.steps;
  const std::vector<std::size_t> order =
      morton_order(model_.scenario().dimension, state_.x, state_.id);
  const std::span<const std::size_t> nearest = state_.neighborhood.nearest;
  if (!(nearest_locality(nearest, order) > nearest_locality(nearest, {}) + kSpatialGain)) return;
  permute_agents(model_, state_, workspace_, order);
  if (spatial_from_.empty()) {
    spatial_from_ = order;
  } else {  // slot i now holds the slot order[i] was, which held id-order slot spatial_from_[order[i]]
    std::vector<std::size_t> from(order.size());
    for (std::size_t i = 0; i < order.size(); ++i) from[i] = spatial_from_[order[i]];
    spatial_from_.swap(from);
  }
}

void Simulation::to_id_order() {
  if (spatial_from_.empty()) return;
  permute_agents(model_, state_, workspace_, inverse_permutation(spatial_from_));
  spatial_from_.clear();
}

void Simulation::set_spatial_order(bool on) {
  spatial_ = on;
  if (!on) to_id_order();
}

void Simulation::apply_due_events() {
  if (next_event_ < pending_.size() && pending_[next_event_].t <= state_.t) to_id_order();  // edits see id order
  while (next_event_ < pending_.size() && pending_[next_event_].t <= state_.t) {
    const Event& ev = pending_[next_event_];
    before_edit();
    apply_event(model_, state_, workspace_, ev, "events[" + std::to_string(pending_index_[next_event_]) + "]");
    log(ev);
    ++next_event_;
  }
}

void Simulation::settle() {
  apply_due_events();
  if (events_due_after_arrival()) state_.stop_reason.clear();  // every agent waits for the next event
  if (nominal_source_ && nominal_step_ != state_.steps) {
    to_id_order();
    nominal_step_ = state_.steps;
    std::vector<double> nominal(state_.x.size(), 0.0);
    nominal_source_(state_, nominal);
    set_nominal(nominal);
  }
  refresh(model_, state_, workspace_);
}

void Simulation::set_nominal(std::span<const double> nominal) {
  to_id_order();  // the caller's rows are in id order
  if (nominal.size() != state_.x.size())
    throw InputError("set_nominal", "nominal", "expected " + std::to_string(state_.x.size()) + " numbers (N x dimension), got " +
                                                   std::to_string(nominal.size()));
  for (std::size_t k = 0; k < nominal.size(); ++k)
    if (!std::isfinite(nominal[k]))
      throw InputError("set_nominal", "nominal", "not finite at agent row " +
                                                     std::to_string(k / static_cast<std::size_t>(model_.scenario().dimension)));
  state_.nominal.assign(nominal.begin(), nominal.end());
  state_.nominal_stale = true;  // the velocity from the new nominal (the counters are not counted twice)
}

bool Simulation::step() {
  settle();
  // the state is left: its frame, with every edit made at it
  if (recorder_ && record_every_ > 0 && last_recorded_ != state_.steps && state_.steps % record_every_ == 0) {
    to_id_order();
    recorder_->record(frame());
    last_recorded_ = state_.steps;
  }
  // at most one sort per kSpatialResortSteps: a frame recorded in between puts the slots back
  // in id order, and they stay so until the next sort is due
  if (spatial_ && !state_.stopped() && state_.steps - sorted_at_ >= kSpatialResortSteps) sort_spatially();
  return ftnav::step(model_, state_, workspace_);
}

void Simulation::set_recorder(Recorder* recorder, std::int64_t every) {
  recorder_ = recorder;
  record_every_ = every;
  last_recorded_ = -1;
}

void Simulation::finish_recording() {
  settle();
  if (!spatial_) to_id_order();
  if (recorder_ && record_every_ > 0 && last_recorded_ != state_.steps) {
    to_id_order();
    recorder_->record(frame());
    last_recorded_ = state_.steps;
  }
}

std::uint64_t Simulation::add_agent(const AgentSpec& agent) {
  to_id_order();  // edits name slots by id (slot_of)
  apply_due_events();
  before_edit();
  const std::uint64_t id = ftnav::add_agent(model_, state_, workspace_, agent);
  Event e;
  e.t = state_.t;
  e.kind = Event::Kind::add;
  e.added = agent;
  // as applied: a rerun of the recorded scenario needs no default of this one's
  const std::size_t i = slot_of(state_, id);
  e.added.radius = model_.scenario().radius_of(i);
  e.added.max_speed = model_.scenario().speed_limit(i, 0.0);
  log(std::move(e));
  return id;
}

void Simulation::remove_agent(std::uint64_t id) {
  to_id_order();  // edits name slots by id (slot_of)
  apply_due_events();
  before_edit();
  ftnav::remove_agent(model_, state_, workspace_, id);
  Event e;
  e.t = state_.t;
  e.kind = Event::Kind::remove;
  e.agent = id;
  log(std::move(e));
}

void Simulation::set_goal(std::uint64_t id, std::span<const double> goal, std::span<const double> waypoints) {
  to_id_order();  // edits name slots by id (slot_of)
  apply_due_events();
  before_edit();
  ftnav::set_goal(model_, state_, workspace_, id, goal, waypoints);
  Event e;
  e.t = state_.t;
  e.kind = Event::Kind::set_goal;
  e.agent = id;
  e.goal.assign(goal.begin(), goal.end());
  e.waypoints.assign(waypoints.begin(), waypoints.end());
  log(std::move(e));
}

void Simulation::set_max_speed(std::uint64_t id, double max_speed) {
  to_id_order();  // edits name slots by id (slot_of)
  apply_due_events();
  before_edit();
  ftnav::set_max_speed(model_, state_, workspace_, id, max_speed);
  Event e;
  e.t = state_.t;
  e.kind = Event::Kind::set_max_speed;
  e.agent = id;
  e.max_speed = model_.scenario().speed_limit(slot_of(state_, id), 0.0);  // as applied
  log(std::move(e));
}

Scenario Simulation::recorded_scenario() const {
  Scenario s = initial_ ? *initial_ : model_.scenario();
  if (!initial_ && !spatial_from_.empty())  // the agents as given, in id order
    permute_scenario(s, inverse_permutation(spatial_from_));
  s.events = log_;
  s.events.insert(s.events.end(), pending_.begin() + static_cast<long>(next_event_), pending_.end());
  return s;
}

void Simulation::run(Recorder* recorder, std::int64_t record_every,
                     const std::function<void(const Simulation&)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  if (recorder) set_recorder(recorder, record_every);
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  // the flag is read before every step, the first included: a signal that came while the run
  // directory was being set up stops the run before it takes a step
  auto interrupted = [&] { return interrupt_flag_ && interrupt_flag_->load(std::memory_order_relaxed); };
  // spatial order for this run only; the caller's setting (and, with it off, id order) back on
  // any way out, an exception from a recorder or the progress callback included
  struct Restore {
    Simulation& sim;
    bool spatial;
    ~Restore() {
      sim.spatial_ = spatial;
      if (!spatial) sim.to_id_order();
    }
  } restore{*this, spatial_};
  if (model_.scenario().N() >= kSpatialOrderMin) spatial_ = true;
  for (;;) {
    if (interrupted() && !state_.stopped()) stop(state_, "interrupted");
    if (!step()) break;
    if (progress) progress(*this);
    state_.wall_seconds = elapsed();
  }
  spatial_ = restore.spatial;
  finish_recording();
  if (recorder) recorder_ = nullptr;  // it was lent for this run
  state_.wall_seconds = elapsed();
}

}  // namespace ftnav
