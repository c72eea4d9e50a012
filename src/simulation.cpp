// The workspace, the model and the Simulation convenience over step.hpp's functions.
#include "ftnav/simulation.hpp"

#include <chrono>
#include <cmath>

#include "ftnav/controller_registry.hpp"
#include "parallel.hpp"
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

Workspace::Workspace(const Model&) : impl_(std::make_unique<Impl>()) {}
Workspace::~Workspace() = default;
Workspace::Workspace(Workspace&&) noexcept = default;
Workspace& Workspace::operator=(Workspace&&) noexcept = default;

void Workspace::set_threads(int threads) { impl_->threads = threads > 0 ? threads : hardware_threads(); }
int Workspace::threads() const { return impl_->threads; }

namespace {
template <class V>
std::size_t bytes(const V& v) {
  return v.capacity() * sizeof(v[0]);
}
std::size_t state_bytes(const State& st) {
  return bytes(st.x) + bytes(st.v) + bytes(st.arrived) + bytes(st.neighborhood.nearest) +
         bytes(st.neighborhood.distance) + bytes(st.velocity) + bytes(st.barrier) + bytes(st.barrier_prev) +
         bytes(st.arrival_time) + bytes(st.path_length) + bytes(st.left) + bytes(st.target) + bytes(st.leg) +
         bytes(st.neighborhood.obstacle);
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
  return Frame{model.scenario(), st.t, st.steps, st.x, st.velocity, st.barrier, st.min_distance_now};
}

Simulation::Simulation(Model model) : model_(std::move(model)), workspace_(model_) {
  init(model_, state_, workspace_);
}

Simulation::Simulation(Scenario scenario, const std::string& controller)
    : Simulation(Model(std::move(scenario), controller)) {}

void Simulation::run(Recorder* recorder, std::int64_t record_every,
                     const std::function<void(const Simulation&)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  std::int64_t last_recorded = -1;
  auto maybe_record = [&](bool force) {
    if (!recorder || record_every <= 0 || last_recorded == state_.steps) return;
    if (force || state_.steps % record_every == 0) {
      recorder->record(frame());
      last_recorded = state_.steps;
    }
  };
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  maybe_record(false);
  while (step()) {
    maybe_record(false);
    if (progress) progress(*this);
    if (interrupt_flag_ && interrupt_flag_->load(std::memory_order_relaxed)) stop(state_, "interrupted");
    state_.wall_seconds = elapsed();
  }
  maybe_record(true);
  state_.wall_seconds = elapsed();
}

}  // namespace ftnav
