#include "ftnav/suite.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <sstream>
#include <thread>

#include "ftnav/builtin.hpp"
#include "ftnav/model.hpp"
#include "ftnav/output.hpp"
#include "ftnav/error.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/simulation.hpp"
#include "parallel.hpp"

namespace ftnav {

namespace {

// a case with these --set settings
SuiteCase with(std::string group, std::string scenario, std::vector<std::string> settings = {}) {
  Overrides o;
  o.settings = std::move(settings);
  return {std::move(group), std::move(scenario), std::move(o)};
}

std::vector<SuiteCase> seeds(const std::string& group, const std::string& family, int count,
                             std::vector<std::string> settings = {}) {
  std::vector<SuiteCase> out;
  for (int s = 1; s <= count; ++s) out.push_back(with(group, family + "-" + std::to_string(s), settings));
  return out;
}

// The matched suite's cases at the speed limit v [m/s] for every agent. At 5 m/s they are the
// scenarios' own t_end and dt; at a lower limit both grow by 5 / v, so that a case takes as many
// steps and every agent moves as far per step (at most 1 cm on random-N) at every speed.
std::vector<SuiteCase> matched_at(double v) {
  const double f = 5.0 / v;
  std::ostringstream speed;
  speed << v;
  const std::string at = ", " + speed.str() + " m/s";
  // the settings of a case whose t_end and dt are t_end5 and dt5 at 5 m/s (the scenario's own
  // t_end is 60 s, its dt dt5), after `more`
  auto limited = [&](double t_end5, double dt5, std::vector<std::string> more) {
    auto text = [](double x) {
      std::ostringstream o;
      o.precision(15);
      o << x;
      return o.str();
    };
    if (t_end5 * f != 60.0) more.push_back("t_end=" + text(t_end5 * f));
    more.push_back("max_speed=" + speed.str());
    if (v != 5.0) more.push_back("dt=" + text(dt5 * f));
    return more;
  };
  std::vector<SuiteCase> c = seeds("random-20" + at, "random-20", 100, limited(60, 2e-3, {}));
  for (int n : {8, 16, 32, 64, 128, 256}) {
    // circle-N's radius: 49 m, or more where N agents need it (builtin.cpp); t_end grows with it
    const std::string name = "circle-" + std::to_string(n);
    const double radius = builtin_document(name)->at("generator").at("radius").get<double>();
    const double t_end5 = std::ceil(60.0 * radius / 49.0);
    c.push_back(with(name + at, name, limited(t_end5, 1e-3, {})));
  }
  for (auto& x : seeds("dense-200" + at, "random-200", 10, limited(120, 2e-3, {"R=98"}))) c.push_back(std::move(x));
  for (auto& x : seeds("dense-400" + at, "random-400", 5, limited(180, 2e-3, {"R=98"}))) c.push_back(std::move(x));
  for (auto& x : seeds("random-3d-20" + at, "random-20", 20, limited(60, 2e-3, {"dimension=3"}))) c.push_back(std::move(x));
  return c;
}

struct SuiteDef {
  const char* name;
  const char* summary;
  std::function<std::vector<SuiteCase>()> cases;
};

const std::vector<SuiteDef>& definitions() {
  static const std::vector<SuiteDef> all = {
      {"core", "both paper examples and random-20 over seeds 1-20 (the README's first table)",
       [] {
         std::vector<SuiteCase> c = {with("paper-example-1", "paper-example-1"),
                                     with("paper-example-2", "paper-example-2")};
         for (auto& x : seeds("random-20 (20 seeds)", "random-20", 20)) c.push_back(x);
         return c;
       }},
      {"paper", "both paper examples",
       [] {
         return std::vector<SuiteCase>{with("paper-example-1", "paper-example-1"),
                                       with("paper-example-2", "paper-example-2")};
       }},
      {"random-20", "20 random agents, paper parameters, seeds 1-100",
       [] { return seeds("random-20", "random-20", 100); }},
      {"circle", "antipodal swap on a circle, N = 4, 8, 16, 32, 64",
       [] {
         std::vector<SuiteCase> c;
         for (int n : {4, 8, 16, 32, 64})
           c.push_back(with("circle-" + std::to_string(n), "circle-" + std::to_string(n)));
         return c;
       }},
      {"dense", "200 random agents in the paper's disk (R = 98), seeds 1-10",
       [] { return seeds("dense-200", "random-200", 10, {"R=98", "t_end=120"}); }},
      {"random-3d", "20 random agents in a ball of radius 98 (3D), seeds 1-50",
       [] { return seeds("random-3d-20", "random-20", 50, {"dimension=3"}); }},
      {"matched", "one speed limit for all, at 5, 2 and 1 m/s: random-20 (seeds 1-100), circle-8..256, "
                  "dense-200 (seeds 1-10), dense-400 (seeds 1-5) and random-3d-20 (seeds 1-20); for lbf, "
                  "orca, cbf-qp and apf (the paper's laws have none)",
       [] {
         std::vector<SuiteCase> c;
         for (double v : {5.0, 2.0, 1.0})
           for (auto& x : matched_at(v)) c.push_back(std::move(x));
         return c;
       }},
      {"obstacles", "among obstacles: rvo2-blocks, rvo2-roadmap, doorway-10, doorway-40, corridor-40, "
                    "pillars-100 (seeds 1-20) and boxes-50 (3D), every one with max_speed 2 m/s",
       [] {
         std::vector<SuiteCase> c;
         for (const char* name : {"rvo2-blocks", "rvo2-roadmap", "doorway-10", "doorway-40", "corridor-40"})
           c.push_back(with(name, name));
         for (auto& x : seeds("pillars-100 (20 seeds)", "pillars-100", 20)) c.push_back(x);
         c.push_back(with("boxes-50", "boxes-50"));
         return c;
       }},
      {"all", "paper, random-20, circle, dense and random-3d together (the README's table)",
       [] {
         std::vector<SuiteCase> c;
         for (const char* name : {"paper", "random-20", "circle", "dense", "random-3d"})
           for (auto& x : suite_cases(name)) c.push_back(std::move(x));
         return c;
       }},
  };
  return all;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

std::string num(double x, int precision = 4) {
  if (std::isnan(x)) return "";
  std::ostringstream o;
  o.precision(precision);
  o << x;
  return o.str();
}

}  // namespace

CaseResult run_case(const SuiteCase& c, const std::string& controller) {
  Scenario scenario = resolve_scenario(c.scenario, c.overrides);
  CaseResult r{c, controller, {}, {}};
  const std::size_t dim = static_cast<std::size_t>(scenario.dimension);
  for (std::size_t i = 0; i < scenario.N(); ++i) {
    double e2 = 0.0;
    for (std::size_t k = 0; k < dim; ++k)
      e2 += std::pow(scenario.start[i * dim + k] - scenario.goal[i * dim + k], 2);
    r.straight_line_of.push_back(std::sqrt(e2));
  }
  Simulation sim(Model(std::move(scenario), controller, "command line"));
  sim.run(nullptr, 0);
  r.summary = sim.summary();
  return r;
}


std::vector<SuiteInfo> suites() {
  std::vector<SuiteInfo> out;
  for (const auto& d : definitions()) out.push_back({d.name, d.summary});
  return out;
}

std::vector<SuiteCase> suite_cases(const std::string& name) {
  std::vector<std::string> names;
  for (const auto& d : definitions()) {
    if (name == d.name) return d.cases();
    names.push_back(d.name);
  }
  const std::string hint = nearest_name(name, names);
  throw InputError("command line", "suite",
                   "unknown suite \"" + name + "\"" +
                       (hint.empty() ? " (see: ftnav suite --list)" : " (did you mean \"" + hint + "\"?)"));
}

std::vector<std::size_t> check_suite(const std::vector<SuiteCase>& cases, const std::vector<std::string>& controllers) {
  std::vector<double> work(cases.size());  // agents x step budget, the run's size at most
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const Scenario sc = resolve_scenario(cases[c].scenario, cases[c].overrides);
    for (const auto& name : controllers) Model(sc, name, "command line");
    work[c] = static_cast<double>(sc.N() + sc.M()) * static_cast<double>(step_budget(sc.params));
  }
  // the largest cases first, so that the last ones to finish are small (a pool that takes the
  // runs in this order ends about together); a case's controllers together, in their order
  std::vector<std::size_t> by_work(cases.size()), order;
  for (std::size_t c = 0; c < cases.size(); ++c) by_work[c] = c;
  std::stable_sort(by_work.begin(), by_work.end(), [&](std::size_t a, std::size_t b) { return work[a] > work[b]; });
  for (const std::size_t c : by_work)
    for (std::size_t k = 0; k < controllers.size(); ++k) order.push_back(c * controllers.size() + k);
  return order;
}

std::vector<CaseResult> run_suite(const std::vector<SuiteCase>& cases,
                                  const std::vector<std::string>& controllers, unsigned jobs,
                                  const std::function<void(std::size_t, std::size_t, const CaseResult&)>& progress) {
  const std::vector<std::size_t> order = check_suite(cases, controllers);
  const std::size_t total = order.size();
  std::vector<CaseResult> results(total);
  // the cores this process may run on (OpenMP's count follows the affinity mask; the machine's
  // count would start a job per core of cores it is not allowed to use)
  if (jobs == 0) jobs = static_cast<unsigned>(hardware_threads());
  std::atomic<std::size_t> next{0};
  std::size_t done = 0;
  std::mutex m;
  std::exception_ptr error;
  auto worker = [&] {
    for (std::size_t q; (q = next++) < total;) {
      const std::size_t k = order[q];
      try {
        results[k] = run_case(cases[k / controllers.size()], controllers[k % controllers.size()]);
      } catch (...) {
        std::lock_guard lock(m);
        if (!error) error = std::current_exception();
        next = total;
        return;
      }
      std::lock_guard lock(m);
      ++done;
      if (progress) progress(done, total, results[k]);
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < std::min<std::size_t>(jobs, total); ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  return results;
}

std::vector<GroupRow> summarize(const std::vector<CaseResult>& results) {
  std::vector<GroupRow> rows;
  std::vector<std::vector<double>> makespans;
  std::vector<double> path, straight;
  std::vector<std::vector<AgentOutcome>> arrivals;  // every agent of the group's cases
  for (const CaseResult& r : results) {
    auto it = std::find_if(rows.begin(), rows.end(), [&](const GroupRow& g) {
      return g.controller == r.controller && g.group == r.spec.group;
    });
    if (it == rows.end()) {
      GroupRow row;
      row.controller = r.controller;
      row.group = r.spec.group;
      row.min_distance = std::numeric_limits<double>::infinity();
      rows.push_back(std::move(row));
      makespans.emplace_back();
      arrivals.emplace_back();
      path.push_back(0.0);
      straight.push_back(0.0);
      it = rows.end() - 1;
    }
    const std::size_t g = static_cast<std::size_t>(it - rows.begin());
    const Summary& s = r.summary;
    GroupRow& row = *it;
    ++row.cases;
    row.successes += r.success();
    row.all_arrived += s.all_arrived;
    row.diverged += s.diverged;
    row.left_workspace += s.counters.left_workspace > 0;
    row.uncertifiable += s.stop_reason == "uncertifiable step";
    row.counters += s.counters;
    row.control += s.control;
    row.min_distance = std::min(row.min_distance, s.min_distance);
    row.max_speed = std::max(row.max_speed, s.max_speed);
    row.wall_seconds += s.wall_seconds;
    if (s.all_arrived) makespans[g].push_back(s.makespan);
    for (const AgentOutcome& a : s.per_agent)
      if (!std::isnan(a.arrival_time)) path[g] += a.path_length;
    arrivals[g].insert(arrivals[g].end(), s.per_agent.begin(), s.per_agent.end());
    for (std::size_t i = 0; i < s.per_agent.size(); ++i)
      if (!std::isnan(s.per_agent[i].arrival_time)) straight[g] += r.straight_line_of[i];
  }
  for (std::size_t g = 0; g < rows.size(); ++g) {
    rows[g].median_makespan = median(makespans[g]);
    rows[g].max_makespan = makespans[g].empty() ? std::numeric_limits<double>::quiet_NaN()
                                                : *std::max_element(makespans[g].begin(), makespans[g].end());
    rows[g].path_ratio = straight[g] > 0.0 ? path[g] / straight[g] : std::numeric_limits<double>::quiet_NaN();
    rows[g].arrival_over_bound = arrival_over_bound(arrivals[g]).median;
  }
  return rows;
}

std::string describe(const Overrides& o) {
  std::string out;
  auto add = [&](const std::string& x) { out += (out.empty() ? "" : " ") + x; };
  if (o.dt) add("dt=" + format_number(*o.dt));
  if (o.t_end) add("t_end=" + format_number(*o.t_end));
  if (o.seed) add("seed=" + std::to_string(*o.seed));
  for (const auto& s : o.settings) add(s);
  return out;
}

namespace {
// a CSV field: quoted (RFC 4180) where it holds a comma, a quote or a line break, as the
// matched suite's groups do ("random-20, 5 m/s")
std::string csv(const std::string& field) {
  if (field.find_first_of(",\"\n\r") == std::string::npos) return field;
  std::string q = "\"";
  for (const char c : field) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// the counters' columns of a CSV header, and of a row (counters.hpp's tables)
std::string counter_header() {
  std::string h;
  for (const auto& c : kRunCounters) h += std::string(",") + c.name;
  for (const auto& c : kControlCounters) h += std::string(",") + c.name;
  return h;
}
std::string counter_values(const RunCounters& run, const ControlStats& control) {
  std::string v;
  for (const auto& c : kRunCounters) v += "," + std::to_string(run.*c.member);
  for (const auto& c : kControlCounters) v += "," + std::to_string(control.*c.member);
  return v;
}
}  // namespace

std::string rows_csv(const std::vector<GroupRow>& rows) {
  std::ostringstream o;
  o << "controller,group,cases,success_rate,all_arrived,diverged,cases_left_workspace,uncertifiable"
    << counter_header()
    << ",median_makespan,max_makespan,min_distance,path_ratio,arrival_over_bound,max_speed,wall_seconds\n";
  for (const GroupRow& r : rows)
    o << csv(r.controller) << ',' << csv(r.group) << ',' << r.cases << ','
      << num(static_cast<double>(r.successes) / static_cast<double>(r.cases), 6) << ',' << r.all_arrived << ','
      << r.diverged << ',' << r.left_workspace << ',' << r.uncertifiable << counter_values(r.counters, r.control)
      << ',' << num(r.median_makespan, 8) << ',' << num(r.max_makespan, 8) << ',' << num(r.min_distance, 8) << ','
      << num(r.path_ratio, 6) << ',' << num(r.arrival_over_bound, 6) << ',' << num(r.max_speed, 6) << ','
      << num(r.wall_seconds, 4) << '\n';
  return o.str();
}

std::string rows_markdown(const std::vector<GroupRow>& rows) {
  std::ostringstream o;
  o << "| controller | cases | success | all arrived | safety viol. (pair-steps) | collisions "
       "(pair-steps) | diverged | left workspace | singular / infeasible | deadlocks (resolved) | "
       "rejected steps | makespan median / max [s] | arrival / bound (median) | min distance [m] | "
       "path / straight | max speed [m/s] | wall [s] |\n"
       "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const GroupRow& r : rows) {
    o << "| " << r.controller << " — " << r.group << " | " << r.cases << " | "
      << num(100.0 * static_cast<double>(r.successes) / static_cast<double>(r.cases), 3) << "% | "
      << r.all_arrived << " | " << r.counters.safety_violations << " | " << r.counters.collisions << " | "
      << r.diverged << " | " << r.left_workspace << " | " << r.control.singular_events << " / "
      << r.control.infeasible_events << " | " << r.control.deadlocks_detected << " ("
      << r.control.deadlocks_resolved << ") | " << r.counters.rejected_steps << " | "
      << (std::isnan(r.median_makespan) ? "—" : num(r.median_makespan) + " / " + num(r.max_makespan))
      << " | " << (std::isnan(r.arrival_over_bound) ? "—" : num(r.arrival_over_bound, 3)) << " | "
      << num(r.min_distance, 3) << " | " << (std::isnan(r.path_ratio) ? "—" : num(r.path_ratio, 3))
      << " | " << num(r.max_speed, 3) << " | " << num(r.wall_seconds, 3) << " |\n";
  }
  return o.str();
}

std::string cases_csv(const std::vector<CaseResult>& results) {
  std::ostringstream o;
  o << "controller,group,scenario,settings,success,all_arrived,arrived,agents,makespan,min_distance,diverged,"
       "stop_reason"
    << counter_header() << ",arrival_over_bound_median,arrival_over_bound_max,dt_min,max_speed,steps,wall_seconds\n";
  for (const CaseResult& r : results) {
    const Summary& s = r.summary;
    o << csv(r.controller) << ',' << csv(r.spec.group) << ',' << csv(r.spec.scenario) << ','
      << csv(describe(r.spec.overrides)) << ','
      << r.success() << ',' << s.all_arrived << ',' << s.arrived << ',' << s.agents << ',' << num(s.makespan, 8)
      << ',' << num(s.min_distance, 8) << ',' << s.diverged << ',' << s.stop_reason
      << counter_values(s.counters, s.control) << ',' << num(s.arrival_over_bound.median, 6) << ','
      << num(s.arrival_over_bound.max, 6) << ',' << num(s.dt_min, 6) << ',' << num(s.max_speed, 6) << ','
      << s.steps << ',' << num(s.wall_seconds, 4) << '\n';
  }
  return o.str();
}

}  // namespace ftnav
