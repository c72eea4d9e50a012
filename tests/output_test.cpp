// Run outputs (src/output.cpp):
//  - format_number: the text reads back (strtod) to the same bits, for 10^4 doubles of a
//    fixed-seed generator over every exponent and for the edge cases (zeros, denormals, the
//    largest doubles); it is the shortest such text (no %.{p}g with fewer digits reads back);
//    NaN is "";
//  - AtomicFile: nothing under the final name until commit(), an existing file untouched until
//    then, no temporary left behind after destruction without commit;
//  - CsvRecorder: trajectory.csv and distances.csv of a short run hold, row for row, the
//    states the Simulation went through (parsed back, compared exactly); the frames recorded
//    are step 0, every K-th and the last.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "csv_test_util.hpp"
#include "ftnav/error.hpp"
#include "ftnav/output.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/simulation.hpp"
#include "ftnav/summary.hpp"

namespace ftnav {
namespace {

namespace fs = std::filesystem;

// --- format_number ------------------------------------------------------------------------

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// printf's %.{p}g of x for the fewest significant digits p that read back to x.
std::string shortest_g(double x) {
  char buf[64];
  for (int p = 1; p <= 17; ++p) {
    std::snprintf(buf, sizeof buf, "%.*g", p, x);
    if (same_bits(std::strtod(buf, nullptr), x)) return buf;
  }
  return "";
}

// Significant digits of a decimal text: the mantissa without sign, point, leading and
// trailing zeros ("1.2500e+03" -> 3, "100" -> 1, "0.0012" -> 2).
int significant_digits(const std::string& text) {
  std::string m = text.substr(0, text.find_first_of("eE"));
  std::string digits;
  for (char c : m)
    if (c >= '0' && c <= '9') digits += c;
  const auto first = digits.find_first_not_of('0');
  if (first == std::string::npos) return 1;  // zero
  digits = digits.substr(first);
  return static_cast<int>(digits.find_last_not_of('0') + 1);
}

void expect_round_trip(double x) {
  const std::string s = format_number(x);
  ASSERT_FALSE(s.empty()) << x;
  char* end = nullptr;
  const double back = std::strtod(s.c_str(), &end);
  ASSERT_EQ(*end, '\0') << "not all of \"" << s << "\" was read";
  ASSERT_TRUE(same_bits(back, x)) << "\"" << s << "\" reads back as " << back;
  if (std::isfinite(x) && x != 0.0) {
    // the shortest text: no longer than printf's with the fewest digits, and in scientific form
    // (or with a fraction) of no more digits than that; a large integer may be written in
    // full when that is shorter than its exponent form ("44921182511588532224")
    const std::string g = shortest_g(x);
    ASSERT_LE(s.size(), g.size()) << "\"" << s << "\" is longer than \"" << g << "\"";
    if (s.find_first_of(".e") != std::string::npos) {
      ASSERT_EQ(significant_digits(s), significant_digits(g)) << "\"" << s << "\" against \"" << g << "\"";
    }
  }
}

TEST(FormatNumber, RandomDoublesReadBackToTheSameBits) {
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int tested = 0;
  for (int k = 0; k < 10000; ++k) {
    double x;
    switch (k % 3) {
      case 0: {  // any bit pattern: every exponent, subnormals included
        const std::uint64_t bits = rng();
        std::memcpy(&x, &bits, sizeof x);
        if (!std::isfinite(x)) continue;
        break;
      }
      case 1:  // the values of a run: positions, speeds, times
        x = (unit(rng) - 0.5) * 200.0;
        break;
      default:  // a uniform exponent between 1e-30 and 1e30
        x = std::pow(10.0, 60.0 * unit(rng) - 30.0) * (unit(rng) < 0.5 ? -1.0 : 1.0);
        break;
    }
    expect_round_trip(x);
    ++tested;
  }
  EXPECT_GT(tested, 9900);
}

TEST(FormatNumber, EdgeCases) {
  EXPECT_EQ(format_number(0.0), "0");
  EXPECT_EQ(format_number(-0.0), "-0");
  EXPECT_TRUE(std::signbit(std::strtod(format_number(-0.0).c_str(), nullptr)));
  const double edges[] = {0.0,
                          -0.0,
                          std::numeric_limits<double>::denorm_min(),   // 5e-324
                          -std::numeric_limits<double>::denorm_min(),
                          std::nextafter(DBL_MIN, 0.0),                // the largest subnormal
                          DBL_MIN,
                          1e308,
                          DBL_MAX,
                          -DBL_MAX,
                          1.0 / 3.0,
                          0.1 + 0.2,
                          9007199254740993.0,                          // 2^53 + 1 rounds to 2^53
                          123456789.0,
                          1e-7,
                          1e21,
                          1e22,
                          std::nextafter(1.0, 2.0),
                          std::nextafter(1.0, 0.0)};
  for (const double x : edges) expect_round_trip(x);
  EXPECT_EQ(format_number(std::numeric_limits<double>::denorm_min()), "5e-324");
  EXPECT_EQ(format_number(1e308), "1e+308");
  EXPECT_EQ(format_number(DBL_MAX), "1.7976931348623157e+308");
  EXPECT_EQ(format_number(0.1), "0.1");
  EXPECT_EQ(format_number(1.5), "1.5");
  EXPECT_EQ(format_number(100.0), "100");
  EXPECT_EQ(format_number(-2.5), "-2.5");
  EXPECT_EQ(format_number(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(format_number(std::nan("")), "");
  EXPECT_EQ(format_number(-std::nan("")), "");
  // infinities read back too
  EXPECT_EQ(std::strtod(format_number(INFINITY).c_str(), nullptr), INFINITY);
  EXPECT_EQ(std::strtod(format_number(-INFINITY).c_str(), nullptr), -INFINITY);
}

// --- AtomicFile ---------------------------------------------------------------------------------

class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    static int counter = 0;
    path_ = fs::temp_directory_path() /
            ("ftnav-output-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(path_)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }

 private:
  fs::path path_;
};

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(AtomicFile, AppearsOnlyOnCommit) {
  TempDir dir("commit");
  const fs::path target = dir.path() / "data.txt";
  {
    AtomicFile f(target);
    f.stream() << "hello\n" << 42 << '\n';
    f.stream().flush();
    EXPECT_FALSE(fs::exists(target)) << "visible before commit";
    EXPECT_EQ(dir.entries().size(), 1u);  // the temporary, under another name
    f.commit();
    EXPECT_TRUE(fs::exists(target));
  }
  EXPECT_EQ(read_text(target), "hello\n42\n");
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"data.txt"});  // no temporary left
}

TEST(AtomicFile, WithoutCommitLeavesNothing) {
  TempDir dir("abandon");
  {
    AtomicFile f(dir.path() / "data.txt");
    f.stream() << std::string(100000, 'x');
  }
  EXPECT_TRUE(dir.entries().empty());
}

TEST(AtomicFile, AnExistingFileIsReplacedOnlyOnCommit) {
  TempDir dir("replace");
  const fs::path target = dir.path() / "data.txt";
  std::ofstream(target) << "old";
  {
    AtomicFile f(target);
    f.stream() << "new";
    f.stream().flush();
    EXPECT_EQ(read_text(target), "old");
  }
  EXPECT_EQ(read_text(target), "old");  // abandoned: the old file stands
  {
    AtomicFile f(target);
    f.stream() << "new";
    f.commit();
  }
  EXPECT_EQ(read_text(target), "new");
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"data.txt"});
}

TEST(AtomicFile, AMissingDirectoryIsAnIoError) {
  TempDir dir("missing");
  EXPECT_THROW(AtomicFile(dir.path() / "no-such-dir" / "data.txt"), IoError);
}

TEST(WriteJsonFile, IndentedWithAFinalNewline) {
  TempDir dir("json");
  const nlohmann::ordered_json doc = {{"b", 1}, {"a", {1.5, 2}}};
  write_json_file(dir.path() / "x.json", doc);
  EXPECT_EQ(read_text(dir.path() / "x.json"), doc.dump(2) + "\n");
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"x.json"});
}

// Every place a streamed array can take: first, in the middle, last; empty, one element, many;
// elements that nest arrays and objects, empty ones, and strings with line breaks and quotes.
TEST(WriteJsonFile, StreamedArraysGiveTheWholeDocumentsBytes) {
  using json = nlohmann::ordered_json;
  const json rich = {{"a", json::array({1, json::array(), json::object()})},
                     {"b\n\"q\"", "line\nbreak \u00e9"},
                     {"c", {{"d", {1.5, -2e300, nullptr}}, {"e", true}}}};
  const std::vector<json> elements = {rich, 3, "x\ny", json::array({json::array({1, 2}), json::object()}), rich};
  for (const std::size_t n : {std::size_t{0}, std::size_t{1}, elements.size()}) {
    SCOPED_TRACE(n);
    const json many = std::vector<json>(elements.begin(), elements.begin() + static_cast<long>(n));
    const JsonArray stream{n, [&](std::size_t i) { return elements[i]; }};
    const json whole = {{"first", many}, {"name", "t"}, {"nested", rich}, {"middle", many}, {"last", many}};
    json head = whole;
    for (const char* key : {"first", "middle", "last"}) head[key] = nullptr;
    TempDir dir("json");
    write_json_file(dir.path() / "x.json", head, {{"first", stream}, {"middle", stream}, {"last", stream}});
    EXPECT_EQ(read_text(dir.path() / "x.json"), whole.dump(2) + "\n");
    // a member not streamed is written as it is
    write_json_file(dir.path() / "y.json", whole, {});
    EXPECT_EQ(read_text(dir.path() / "y.json"), whole.dump(2) + "\n");
  }
  TempDir dir("json");
  write_json_file(dir.path() / "e.json", json::object(), {});
  EXPECT_EQ(read_text(dir.path() / "e.json"), "{}\n");
}

// scenario.json and summary.json as run directories get them: to_json's document, byte for
// byte, for scenarios with every optional field (waypoints, routes, radii, limits, obstacles,
// events, a fence's static agents)
TEST(WriteJsonFile, ScenarioAndSummaryFilesAreTheirDocuments) {
  const std::string events = std::string(FTNAV_SOURCE_DIR) + "/scenarios/examples/events-2d.json";
  for (const std::string& name : {std::string("rvo2-roadmap"), std::string("pillars-20"), std::string("circle-8"),
                                  std::string("boxes-10"), events}) {
    SCOPED_TRACE(name);
    Overrides o;
    o.t_end = 0.5;
    const Scenario s = resolve_scenario(name, o);
    TempDir dir("json");
    write_scenario_file(dir.path() / "scenario.json", s);
    EXPECT_EQ(read_text(dir.path() / "scenario.json"), to_json(s).dump(2) + "\n");
    Simulation sim{Model(s)};
    sim.run();
    const Summary summary = sim.summary();
    write_summary_file(dir.path() / "summary.json", summary);
    EXPECT_EQ(read_text(dir.path() / "summary.json"), to_json(summary).dump(2) + "\n");
  }
}

// --- CsvRecorder -----------------------------------------------------------------------------

// A copy of what a recorder was shown.
struct Recorded {
  double t;
  std::int64_t step;
  std::vector<double> x, v, B;
  double min_distance_now;
};

// Passes every frame on to a CsvRecorder and keeps a copy.
class Tee final : public Recorder {
 public:
  explicit Tee(Recorder& next) : next_(next) {}
  void record(const Frame& f) override {
    frames.push_back({f.t, f.step, {f.x.begin(), f.x.end()}, {f.v.begin(), f.v.end()}, {f.B.begin(), f.B.end()},
                      f.min_distance_now});
    next_.record(f);
  }
  std::vector<Recorded> frames;

 private:
  Recorder& next_;
};

using test::lines_of;
using test::split;

double parse(const std::string& s) {
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  EXPECT_EQ(*end, '\0') << s;
  return x;
}

// Two agents in R = 10 crossing paths, 20 steps of 10 ms.
Scenario tiny() {
  return scenario_from_json(nlohmann::json::parse(R"({"name": "tiny", "R": 10, "fence": false, "dt": 0.01,
      "t_end": 0.2, "agents": [{"start": [-3, 0.5], "goal": [3, -0.2]}, {"start": [2, -2], "goal": [-2.5, 1]}]})"),
                            "t.json");
}

TEST(CsvRecorder, TrajectoryRowsAreTheStatesOfTheRun) {
  for (const char* controller : {"gradient", "orca"}) {  // with a barrier and without
    SCOPED_TRACE(controller);
    TempDir dir("csv");
    const Scenario s = tiny();
    Simulation sim(Model(s, controller));
    const bool has_barrier = sim.controller().uses_barrier();
    CsvRecorder csv(dir.path(), s, has_barrier);
    Tee tee(csv);
    sim.run(&tee, 1);
    csv.finish();
    ASSERT_EQ(sim.state().steps, 20);
    ASSERT_EQ(tee.frames.size(), 21u);  // x_0 .. x_20

    // the frames are the states a run stepped by hand goes through
    Simulation by_hand(Model(s, controller));
    for (std::size_t k = 0; k < tee.frames.size(); ++k) {
      const Recorded& f = tee.frames[k];
      EXPECT_EQ(f.step, static_cast<std::int64_t>(k));
      EXPECT_EQ(f.t, by_hand.state().t);
      EXPECT_EQ(f.x, by_hand.state().x);
      EXPECT_EQ(f.v, by_hand.state().velocity);  // the velocity applied from x_k
      EXPECT_EQ(f.B, by_hand.state().barrier);
      by_hand.step();
    }

    // trajectory.csv: t, agent, x, y, vx, vy, B; one row per agent and frame
    const std::vector<std::string> rows = lines_of(read_text(dir.path() / "trajectory.csv"));
    ASSERT_EQ(rows.size(), 1 + 2 * tee.frames.size());
    EXPECT_EQ(rows[0], "t,agent,x,y,vx,vy,B");
    for (std::size_t k = 0; k < tee.frames.size(); ++k)
      for (std::size_t i = 0; i < 2; ++i) {
        const Recorded& f = tee.frames[k];
        const std::vector<std::string> c = split(rows[1 + 2 * k + i]);
        ASSERT_EQ(c.size(), 7u) << rows[1 + 2 * k + i];
        EXPECT_TRUE(same_bits(parse(c[0]), f.t));
        EXPECT_EQ(c[1], std::to_string(i));
        EXPECT_TRUE(same_bits(parse(c[2]), f.x[2 * i]));
        EXPECT_TRUE(same_bits(parse(c[3]), f.x[2 * i + 1]));
        EXPECT_TRUE(same_bits(parse(c[4]), f.v[2 * i]));
        EXPECT_TRUE(same_bits(parse(c[5]), f.v[2 * i + 1]));
        if (has_barrier)
          EXPECT_TRUE(same_bits(parse(c[6]), f.B[i]));
        else
          EXPECT_EQ(c[6], "");
      }

    // distances.csv: t, the minimum distance, and the one pair's distance
    const std::vector<std::string> d = lines_of(read_text(dir.path() / "distances.csv"));
    ASSERT_EQ(d.size(), 1 + tee.frames.size());
    EXPECT_EQ(d[0], "t,min_distance,d_0_1");
    for (std::size_t k = 0; k < tee.frames.size(); ++k) {
      const Recorded& f = tee.frames[k];
      const std::vector<std::string> c = split(d[1 + k]);
      ASSERT_EQ(c.size(), 3u);
      EXPECT_TRUE(same_bits(parse(c[0]), f.t));
      EXPECT_TRUE(same_bits(parse(c[1]), f.min_distance_now));
      const double pair = std::hypot(f.x[0] - f.x[2], f.x[1] - f.x[3]);
      EXPECT_NEAR(parse(c[2]), pair, 1e-15 * pair);
      EXPECT_NEAR(f.min_distance_now, pair, 1e-15 * pair);  // two agents, no fence: the pair is the minimum
    }
    // finish() left no temporaries
    std::vector<std::string> names = dir.entries();
    EXPECT_EQ(names, (std::vector<std::string>{"distances.csv", "trajectory.csv"}));
  }
}

// record_every = 3 over 20 steps: steps 0, 3, ..., 18, then the final state 20.
TEST(CsvRecorder, RecordsStepZeroEveryKthAndTheLast) {
  TempDir dir("every");
  const Scenario s = tiny();
  Simulation sim(Model(s, "gradient"));
  CsvRecorder csv(dir.path(), s, true);
  Tee tee(csv);
  sim.run(&tee, 3);
  csv.finish();
  std::vector<std::int64_t> steps;
  for (const Recorded& f : tee.frames) steps.push_back(f.step);
  EXPECT_EQ(steps, (std::vector<std::int64_t>{0, 3, 6, 9, 12, 15, 18, 20}));
  EXPECT_EQ(lines_of(read_text(dir.path() / "trajectory.csv")).size(), 1 + 2 * steps.size());
}

// Unfinished recorders leave nothing behind (the run directory of a failed run stays clean).
TEST(CsvRecorder, WithoutFinishLeavesNothing) {
  TempDir dir("unfinished");
  {
    const Scenario s = tiny();
    Simulation sim(Model(s, "gradient"));
    CsvRecorder csv(dir.path(), s, true);
    sim.run(&csv, 1);
  }
  EXPECT_TRUE(dir.entries().empty());
}

}  // namespace
}  // namespace ftnav
