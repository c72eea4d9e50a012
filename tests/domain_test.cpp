// One run split across processes (src/domain.hpp), without MPI: K threads talk through an
// in-process Comm, and every frame and the summary must equal one process's bit for bit. The
// boxes of the bisection are checked against a brute-force reading of their definition.
#include <barrier>
#include <cmath>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "domain.hpp"
#include "ftnav/error.hpp"
#include "ftnav/scenario_io.hpp"
#include "pack.hpp"

namespace ftnav {
namespace {

using split::Box;

TEST(Bisect, TilesSpaceWithEqualCounts) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 30.0);
  for (int dim : {2, 3})
    for (int parts : {1, 2, 3, 4, 5, 7}) {
      std::vector<double> x(1001 * static_cast<std::size_t>(dim));
      for (double& c : x) c = std::round(g(rng));  // many ties on the cut planes
      const std::vector<Box> boxes = split::bisect(dim, x, parts);
      ASSERT_EQ(boxes.size(), static_cast<std::size_t>(parts));
      std::vector<int> count(static_cast<std::size_t>(parts), 0);
      for (std::size_t i = 0; i < 1001; ++i) {
        int holders = 0;
        for (const Box& b : boxes) holders += b.contains(&x[i * static_cast<std::size_t>(dim)], dim);
        ASSERT_EQ(holders, 1) << "point " << i << " in " << holders << " boxes";
        ++count[static_cast<std::size_t>(split::owner_of(boxes, &x[i * static_cast<std::size_t>(dim)], dim))];
      }
      // equal counts up to the points that share a cut plane's coordinate
      for (const int c : count) EXPECT_NEAR(c, 1001.0 / parts, 1001.0 / parts * 0.2) << dim << "D, " << parts << " parts";
    }
}

TEST(Box, DistanceAndDepthAsDefined) {
  Box b{{-1.0, 2.0, -std::numeric_limits<double>::infinity()}, {3.0, 4.0, 5.0}};
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-6.0, 9.0);
  for (int k = 0; k < 2000; ++k) {
    const double x[3] = {u(rng), u(rng), u(rng)};
    // the nearest point of the box: each coordinate clamped
    double d2 = 0.0;
    for (int c = 0; c < 3; ++c) {
      const double q = std::clamp(x[c], b.lo[c], b.hi[c]);
      d2 += (x[c] - q) * (x[c] - q);
    }
    EXPECT_DOUBLE_EQ(b.distance(x, 3), std::sqrt(d2));
    if (b.contains(x, 3)) {
      EXPECT_DOUBLE_EQ(b.depth(x, 3), std::min({x[0] + 1.0, 3.0 - x[0], x[1] - 2.0, 4.0 - x[1], 5.0 - x[2]}));
    }
  }
}

// K threads as K processes: each collective is two barriers around shared slots
class Hub {
 public:
  explicit Hub(int k) : k_(k), sync_(k), slot_(static_cast<std::size_t>(k)), mail_(static_cast<std::size_t>(k)) {}
  int size() const { return k_; }
  std::vector<std::string> exchange(int me, const std::vector<std::string>& to) {
    mail_[static_cast<std::size_t>(me)] = to;
    sync_.arrive_and_wait();
    std::vector<std::string> from(static_cast<std::size_t>(k_));
    for (int r = 0; r < k_; ++r) from[static_cast<std::size_t>(r)] = mail_[static_cast<std::size_t>(r)][static_cast<std::size_t>(me)];
    sync_.arrive_and_wait();
    return from;
  }
  std::vector<std::string> allgather(int me, const std::string& mine) {
    slot_[static_cast<std::size_t>(me)] = mine;
    sync_.arrive_and_wait();
    std::vector<std::string> all = slot_;
    sync_.arrive_and_wait();
    return all;
  }

 private:
  int k_;
  std::barrier<> sync_;
  std::vector<std::string> slot_;
  std::vector<std::vector<std::string>> mail_;
};

class ThreadComm final : public split::Comm {
 public:
  ThreadComm(Hub& hub, int rank) : hub_(hub), rank_(rank) {}
  int rank() const override { return rank_; }
  int size() const override { return hub_.size(); }
  std::vector<std::string> exchange(const std::vector<std::string>& to) override { return hub_.exchange(rank_, to); }
  std::vector<std::string> allgather(const std::string& mine) override { return hub_.allgather(rank_, mine); }
  std::vector<std::string> gather(const std::string& mine) override {
    std::vector<std::string> all = hub_.allgather(rank_, mine);
    return rank_ == 0 ? all : std::vector<std::string>{};
  }

 private:
  Hub& hub_;
  int rank_;
};

// every frame's numbers, to compare bit for bit
struct Tape : Recorder {
  std::vector<double> numbers;
  void record(const Frame& f) override {
    numbers.insert(numbers.end(), {f.t, static_cast<double>(f.step), f.min_distance_now});
    numbers.insert(numbers.end(), f.x.begin(), f.x.end());
    numbers.insert(numbers.end(), f.v.begin(), f.v.end());
    numbers.insert(numbers.end(), f.B.begin(), f.B.end());
    for (const std::uint64_t id : f.id) numbers.push_back(static_cast<double>(id));
  }
};

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// the summary's bytes but its wall-clock fields
std::string summary_bytes(Summary s) {
  s.wall_seconds = 0.0;
  s.agent_steps_per_second = 0.0;
  return pack(s);
}

Scenario scenario_of(const std::string& name, std::vector<std::string> sets) {
  Overrides o;
  o.settings = std::move(sets);
  return resolve_scenario(name, o);
}

// Runs the model in one process and split over `ranks` threads, expects the same summary and
// frames, and returns each process's stats.
std::vector<split::SplitStats> split_as_one(const Model& model, int ranks, double rebalance = 1.25) {
  Tape one;
  Simulation sim(model);
  sim.run(&one, 5);
  const Summary expected = sim.summary();

  Hub hub(ranks);
  std::vector<Summary> got(static_cast<std::size_t>(ranks));
  std::vector<split::SplitStats> stats(static_cast<std::size_t>(ranks));
  Tape split_tape;
  std::vector<std::thread> threads;
  for (int r = 0; r < ranks; ++r)
    threads.emplace_back([&, r] {
      ThreadComm comm(hub, r);
      split::SplitOptions o;
      o.record_every = 5;
      o.recorder = r == 0 ? &split_tape : nullptr;
      o.rebalance = rebalance;
      got[static_cast<std::size_t>(r)] = split::run_split(model, comm, o, &stats[static_cast<std::size_t>(r)]);
    });
  for (std::thread& t : threads) t.join();
  const std::string what = model.scenario().name + " " + std::string(model.controller().name()) + " on " + std::to_string(ranks);
  EXPECT_EQ(summary_bytes(got[0]), summary_bytes(expected)) << what;
  EXPECT_TRUE(same_bits(split_tape.numbers, one.numbers)) << what;
  EXPECT_GT(expected.steps, 10);
  return stats;
}

// shared: no process held every agent at any step (false where a few agents may meet in one box)
void expect_split_as_one(const std::string& name, const std::string& controller, int ranks,
                         const std::vector<std::string>& sets, bool shared = true) {
  const Scenario scenario = scenario_of(name, sets);
  const std::vector<split::SplitStats> stats = split_as_one(Model(scenario, controller), ranks);
  if (!shared) return;
  for (const split::SplitStats& s : stats) EXPECT_LT(s.owned_max, scenario.N()) << name;
}

TEST(SplitRun, OrcaAsOneProcess) { expect_split_as_one("random-200", "orca", 3, {"t_end=3"}); }
TEST(SplitRun, CbfQpAsOneProcessIn3D) {
  expect_split_as_one("random-200", "cbf-qp", 4, {"t_end=3", "dimension=3"});
}
TEST(SplitRun, CertifiedStepsHalvedEverywhere) {
  // pairs that close across the boxes' borders: their check needs both velocities of the
  // step, the ghost's from its owner
  expect_split_as_one("random-100", "lbf-paper", 3, {"t_end=1", "certified=true"});  // 5040 halvings
  expect_split_as_one("random-200", "orca", 2, {"t_end=3", "certified=true"});        // 12091
}
TEST(SplitRun, NearestOnlyControllersAsOneProcess) {
  expect_split_as_one("random-100", "lbf-paper", 3, {"t_end=1"});
  expect_split_as_one("random-100", "gradient", 2, {"t_end=1"});
}
TEST(SplitRun, ObstaclesRadiiAndRoutes) {
  expect_split_as_one("pillars-60", "apf", 3, {"t_end=3"});
  expect_split_as_one("rvo2-roadmap", "orca", 2, {"t_end=3"});
}

// lbf solves an agent after its nearest: the chains that cross a border are solved on both
// sides, each ghost of a chain with its neighbours and memory
TEST(SplitRun, LbfChainsAcrossTheBorders) {
  expect_split_as_one("random-200", "lbf", 3, {"t_end=3"});
  expect_split_as_one("random-200", "lbf", 4, {"t_end=3", "max_speed=5"});
  expect_split_as_one("random-100", "lbf", 2, {"t_end=2", "dimension=3"});
  expect_split_as_one("pillars-60", "lbf", 3, {"t_end=3"});
}

// fewer agents than processes: some hold none (their frames and summaries add nothing; the
// frame's barrier column is the model's, not theirs)
TEST(SplitRun, ProcessesWithoutAgents) { expect_split_as_one("random-3", "lbf", 4, {"t_end=5"}, false); }

// Every goal in a corner of the disk: the regions cut from the starts empty on the left
// and fill on the right, so they are cut again on the way; the results stay one process's,
// and the busiest process holds fewer agents than without it.
TEST(SplitRun, RegionsCutAgainAsTheAgentsGather) {
  Scenario s = scenario_of("random-200", {"t_end=12", "dt=0.02", "max_speed=5"});
  for (std::size_t i = 0; i < s.N(); ++i) {  // a lattice of 3 m: x in [40, 85], y in [-24, 12] (R = 98 m)
    s.goal[2 * i] = 40.0 + 3.0 * static_cast<double>(i % 16);
    s.goal[2 * i + 1] = -24.0 + 3.0 * static_cast<double>(i / 16);
  }
  for (const char* controller : {"lbf", "orca"}) {
    SCOPED_TRACE(controller);
    const Model model(s, controller);
    const std::vector<split::SplitStats> fixed = split_as_one(model, 4, 0.0);
    const std::vector<split::SplitStats> cut = split_as_one(model, 4);
    EXPECT_EQ(fixed[0].rebalanced, 0);
    EXPECT_GT(cut[0].rebalanced, 0);
    EXPECT_EQ(cut[0].rebalanced, cut[3].rebalanced);  // every process alike
    EXPECT_LT(cut[0].owned_max, fixed[0].owned_max);  // (the stats are the busiest process's)
    EXPECT_LE(cut[0].owned_max, 200 / 4 * 1.25 + 10) << "after a step, no process far over its share";
  }
}

TEST(SplitRun, RefusesWhatCannotSplit) {
  const Model serial(scenario_of("random-20", {"neighbor_velocity=simultaneous"}), "lbf-paper");
  EXPECT_NE(split::why_not_split(serial).find("cannot run split"), std::string::npos);
  EXPECT_NE(split::why_not_split(Model(scenario_of("random-20", {"integrator=rk45"}), "orca")).find("rk45"),
            std::string::npos);
  EXPECT_EQ(split::why_not_split(Model(scenario_of("random-20", {}), "orca")), "");
  Hub hub(1);
  ThreadComm comm(hub, 0);
  EXPECT_THROW(split::run_split(serial, comm, {}), InputError);
}

}  // namespace
}  // namespace ftnav
