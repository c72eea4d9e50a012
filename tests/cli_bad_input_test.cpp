// Bad input through the command line (docs/scenario-format.md): every rejected case exits 2
// with one line "error: <source>: <field>: <problem>" on stderr, and writes nothing: neither
// the --out directory nor the default out/ appears.
#include <gtest/gtest.h>

#include <algorithm>

#include <nlohmann/json.hpp>

#include "cli_test_util.hpp"

// AddressSanitizer's shadow memory is address space: GCC says so with __SANITIZE_ADDRESS__,
// clang with __has_feature(address_sanitizer)
#if defined(__SANITIZE_ADDRESS__)
#define FTNAV_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define FTNAV_ASAN 1
#endif
#endif
#ifndef FTNAV_ASAN
#define FTNAV_ASAN 0
#endif

namespace ftnav::test {
namespace {

using nlohmann::json;

// A small valid scenario: two agents crossing a disk of R = 10 m without a fence.
json valid_doc() {
  return json::parse(R"({
    "name": "bad", "R": 10, "dt": 0.01, "t_end": 0.05, "fence": false,
    "agents": [{"start": [-3, 0], "goal": [3, 0]}, {"start": [0, -3], "goal": [0, 3]}]
  })");
}

// Runs `ftnav run bad.json --out out/run --quiet EXTRA` on the given file text and checks the
// rejection: exit 2, exactly `expected_line` (without "error: " and the newline) on stderr,
// nothing on stdout, and the working directory holding only bad.json.
void expect_rejected(const std::string& file_text, const std::string& expected_line,
                     const std::string& extra = "") {
  TempDir dir("bad-input");
  write_text(dir.work() / "bad.json", file_text);
  const CliResult r = dir.ftnav("run bad.json --out out/run --quiet " + extra);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err, "error: " + expected_line + "\n");
  EXPECT_EQ(r.out, "");
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(dir.work())) left.push_back(e.path().filename().string());
  EXPECT_EQ(left, std::vector<std::string>{"bad.json"}) << "something was written";
}

void expect_rejected(const json& doc, const std::string& expected_line, const std::string& extra = "") {
  expect_rejected(doc.dump(2), expected_line, extra);
}

TEST(CliBadInput, ValidBaseDocumentRuns) {
  // the base of every case below is accepted: each rejection is caused by its one change
  TempDir dir("bad-input");
  write_text(dir.work() / "bad.json", valid_doc().dump());
  const CliResult r = dir.ftnav("run bad.json --out out/run --quiet");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir.work() / "out/run/summary.json"));
}

TEST(CliBadInput, AnEmptyOutIsRefusedNotTakenForTheDefault) {
  // `--out ''` used to write to the default out/<scenario>-<controller> without a word
  TempDir dir("bad-input");
  write_text(dir.work() / "bad.json", valid_doc().dump());
  for (const std::string cmd : {"run bad.json --quiet --out ''", "suite paper --out ''",
                                "compare bad.json --out ''", "bench --sizes 10 --out ''"}) {
    const CliResult r = dir.ftnav(cmd);
    EXPECT_EQ(r.exit_code, 2) << cmd;
    EXPECT_EQ(r.err, "error: command line: --out: must not be empty\n") << cmd;
    std::vector<std::string> left;
    for (const auto& e : fs::directory_iterator(dir.work())) left.push_back(e.path().filename().string());
    EXPECT_EQ(left, std::vector<std::string>{"bad.json"}) << cmd << ": something was written";
  }
}

// `ftnav bench --set` as `ftnav run --set`: applied to every case (and in the CSV), and a bad
// setting refused before anything is timed or written
TEST(CliBadInput, BenchTakesSetAsRunDoes) {
  TempDir dir("bad-input");
  const std::string bench = "bench --quiet --sizes 100 --steps 2 --warmup 0 --repeats 1 --threads 1 --controllers lbf,orca "
                            "--scenarios rvo2-circle,random ";
  CliResult r = dir.ftnav(bench + "--set max_speed=3 --set dt=0.01 --out b.csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string csv = read_text(dir.work() / "b.csv");
  EXPECT_NE(csv.find(",rvo2-circle-N,2,100,0,lbf,1,"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",random-N,2,100,0,orca,1,"), std::string::npos) << csv;
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5) << csv;
  EXPECT_NE(csv.find(",\"max_speed=3 dt=0.01\"\n"), std::string::npos) << csv;
  r = dir.ftnav(bench + "--set kapa=3 --out c.csv");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "error: --set: options.kapa: not an option of controller lbf (did you mean \"kappa\"?)\n");
  EXPECT_FALSE(fs::exists(dir.work() / "c.csv"));
  // a flat controller option on rvo2-circle, whose options are blocks ({"orca": {...}}): lbf's
  r = dir.ftnav("bench --quiet --sizes 100 --steps 2 --warmup 0 --repeats 1 --threads 1 --controllers lbf "
                "--scenarios rvo2-circle --set sidestep=0 --out d.csv");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(read_text(dir.work() / "d.csv").find(",\"sidestep=0\"\n"), std::string::npos);
}

TEST(CliBadInput, MalformedJsonNamesFileLineAndColumn) {
  TempDir dir("bad-input");
  write_text(dir.work() / "bad.json", "{\n  \"R\": 10,\n  \"dt\": 0.01,,\n}\n");
  const CliResult r = dir.ftnav("run bad.json --out out/run --quiet");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err.rfind("error: bad.json: malformed JSON: parse error at line 3, column 14:", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir.work() / "out"));
}

TEST(CliBadInput, ADocumentFollowedByANulAndGarbageIsRefused) {
  // bytes after a NUL used to be ignored: the document before it ran (issue 16, item 7)
  const std::string text = valid_doc().dump();
  expect_rejected(text + std::string(1, '\0') + "garbage",
                  "bad.json: not a JSON text: a NUL byte at offset " + std::to_string(text.size()));
}

TEST(CliBadInput, ADirectoryOrASpecialFileIsAFailedReadOrRefusedAtOnce) {
  TempDir dir("bad-input");
  fs::create_directory(dir.work() / "d.json");
  // a directory cannot be read: exit 1 (a failed read), not "malformed JSON" (exit 2)
  const CliResult r = dir.ftnav("run d.json --out out/run --quiet");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(r.err, "error: d.json: is a directory, not a scenario file\n");
  EXPECT_FALSE(fs::exists(dir.work() / "out"));
  // /dev/zero: refused at its first byte instead of read until memory runs out
  const CliResult z = dir.ftnav("run /dev/zero --out out/run --quiet");
  EXPECT_EQ(z.exit_code, 2) << z.err;
  EXPECT_EQ(z.err, "error: /dev/zero: not a JSON text: a NUL byte at offset 0\n");
}

TEST(CliBadInput, TruncatedJson) {
  const std::string text = valid_doc().dump();
  TempDir dir("bad-input");
  write_text(dir.work() / "bad.json", text.substr(0, text.size() / 2));
  const CliResult r = dir.ftnav("run bad.json --out out/run --quiet");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err.rfind("error: bad.json: malformed JSON: parse error at line 1, column ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir.work() / "out"));
}

TEST(CliBadInput, NotAnObject) {
  expect_rejected(std::string("[1, 2, 3]"), "bad.json: expected an object, got an array");
}

TEST(CliBadInput, UnknownTopLevelFieldSuggestsNearest) {
  json doc = valid_doc();
  doc["k_1"] = 5;
  expect_rejected(doc, "bad.json: k_1: unknown field (did you mean \"k1\"?)");
}

TEST(CliBadInput, UnknownFieldWithoutPlausibleName) {
  json doc = valid_doc();
  doc["wibble"] = 5;
  expect_rejected(doc, "bad.json: wibble: unknown field");
}

TEST(CliBadInput, ControlCharactersInAFieldNameStayOnOneLine) {
  // a key with a newline (JSON "wib\nble\u0001") once made a two-line message (found by fuzzing)
  json doc = valid_doc();
  doc["wib\nble\x01"] = 5;
  expect_rejected(doc, "bad.json: wib\\nble\\x01: unknown field");
}

TEST(CliBadInput, UnknownAgentFieldSuggestsNearest) {
  json doc = valid_doc();
  doc["agents"][1]["gaol"] = doc["agents"][1]["goal"];
  doc["agents"][1].erase("goal");
  expect_rejected(doc, "bad.json: agents[1].gaol: unknown field (did you mean \"goal\"?)");
}

TEST(CliBadInput, UnknownGeneratorFieldSuggestsNearest) {
  json doc = valid_doc();
  doc.erase("agents");
  doc["generator"] = {{"type", "circle"}, {"cuont", 4}};
  expect_rejected(doc, "bad.json: generator.cuont: unknown field (did you mean \"count\"?)");
}

TEST(CliBadInput, UnknownControllerOptionSuggestsNearest) {
  json doc = valid_doc();
  doc["controller"] = "lbf-paper";
  doc["options"] = {{"neighbour_velocity", "exact"}};
  expect_rejected(doc, "bad.json: options.neighbour_velocity: not an option of controller lbf-paper "
                       "(did you mean \"neighbor_velocity\"?)");
}

TEST(CliBadInput, LbfSpeedLimitGivenTwice) {
  json doc = valid_doc();
  doc["controller"] = "lbf";
  doc["options"] = {{"v_max", 5}, {"max_speed", 5}};
  expect_rejected(doc, "bad.json: options.max_speed: the same limit as options.v_max: give one of them");
}

TEST(CliBadInput, DimensionNotTwoOrThree) {
  json doc = valid_doc();
  doc["dimension"] = 4;
  expect_rejected(doc, "bad.json: dimension: must be 2 or 3");
}

TEST(CliBadInput, PointOfWrongDimension) {
  json doc = valid_doc();
  doc["dimension"] = 3;  // the points have 2 coordinates
  expect_rejected(doc, "bad.json: agents[0].start: expected 3 numbers, got 2");
}

TEST(CliBadInput, GoalOfWrongDimension) {
  json doc = valid_doc();
  doc["agents"][1]["goal"] = {0, 3, 1};
  expect_rejected(doc, "bad.json: agents[1].goal: expected 2 numbers, got 3");
}

TEST(CliBadInput, NanAsStringInFile) {
  json doc = valid_doc();
  doc["k1"] = "NaN";  // JSON has no NaN: the nearest a file can write
  expect_rejected(doc, "bad.json: k1: expected a number, got a string \"NaN\"");
}

TEST(CliBadInput, NanLiteralInFileIsMalformed) {
  TempDir dir("bad-input");
  write_text(dir.work() / "bad.json", "{\"name\": \"bad\", \"k1\": NaN}");
  const CliResult r = dir.ftnav("run bad.json --out out/run --quiet");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err.rfind("error: bad.json: malformed JSON: parse error at line 1, column 23:", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("\"k1\": N"), std::string::npos) << r.err;  // the text read so far
  EXPECT_FALSE(fs::exists(dir.work() / "out"));
}

TEST(CliBadInput, InfinityInFileIsBeyondADouble) {
  std::string text = valid_doc().dump();
  text.insert(1, "\"k1\": 1e999, ");
  expect_rejected(text, "bad.json: malformed JSON: number overflow parsing '1e999'");
}

TEST(CliBadInput, NanThroughSet) {
  // --set reads "nan" as a bare word, a string: the field is then not a number; the error
  // names the --set that gave it, not the file
  expect_rejected(valid_doc(), "--set: k1: expected a number, got a string \"nan\"", "--set k1=nan");
}

TEST(CliBadInput, InfinityThroughSet) {
  expect_rejected(valid_doc(), "--set: eps: 1e999 is not a finite number", "--set eps=1e999");
}

TEST(CliBadInput, InfinityInPointThroughSet) {
  expect_rejected(valid_doc(), "--set: R: -1e400 is not a finite number", "--set R=-1e400");
}

TEST(CliBadInput, AlphaOne) {
  json doc = valid_doc();
  doc["alpha"] = 1;
  expect_rejected(doc, "bad.json: alpha: must be in (0, 1), got 1");
}

TEST(CliBadInput, AlphaZero) {
  json doc = valid_doc();
  doc["alpha"] = 0;
  expect_rejected(doc, "bad.json: alpha: must be in (0, 1), got 0");
}

TEST(CliBadInput, AlphaNegative) {
  json doc = valid_doc();
  doc["alpha"] = -0.5;
  expect_rejected(doc, "bad.json: alpha: must be in (0, 1), got -0.5");
}

TEST(CliBadInput, AlphaAboveOne) {
  json doc = valid_doc();
  doc["alpha"] = 1.5;
  expect_rejected(doc, "bad.json: alpha: must be in (0, 1), got 1.5");
}

TEST(CliBadInput, EpsZero) {
  json doc = valid_doc();
  doc["eps"] = 0;
  expect_rejected(doc, "bad.json: eps: must be >= 1e-300 (1/eps must be finite), got 0");
}

TEST(CliBadInput, EpsNegative) {
  json doc = valid_doc();
  doc["eps"] = -1e4;
  expect_rejected(doc, "bad.json: eps: must be >= 1e-300 (1/eps must be finite), got -10000");
}

TEST(CliBadInput, K1Zero) {
  json doc = valid_doc();
  doc["k1"] = 0;
  expect_rejected(doc, "bad.json: k1: must be > 0, got 0");
}

TEST(CliBadInput, K1Negative) {
  json doc = valid_doc();
  doc["k1"] = -10;
  expect_rejected(doc, "bad.json: k1: must be > 0, got -10");
}

TEST(CliBadInput, DtZero) {
  json doc = valid_doc();
  doc["dt"] = 0;
  expect_rejected(doc, "bad.json: dt: must be > 0, got 0");
}

TEST(CliBadInput, DtNegative) {
  json doc = valid_doc();
  doc["dt"] = -0.001;
  expect_rejected(doc, "bad.json: dt: must be > 0, got -0.001");
}

TEST(CliBadInput, DtZeroOnCommandLine) {
  // checked once, where the scenario reads dt, and named as the flag that gave it
  expect_rejected(valid_doc(), "command line: --dt: must be > 0, got 0", "--dt 0");
  expect_rejected(valid_doc(), "command line: --t-end: must be > 0, got -5", "--t-end -5");
  expect_rejected(valid_doc(), "command line: --seed: must be >= 0", "--seed -1");
}

TEST(CliBadInput, DtNegativeThroughSet) {
  expect_rejected(valid_doc(), "--set: dt: must be > 0, got -1", "--set dt=-1");
}

TEST(CliBadInput, DcEqualToTwoRadii) {
  json doc = valid_doc();
  doc["r"] = 0.99;
  doc["d_c"] = 1.98;
  expect_rejected(doc, "bad.json: d_c: must be > 2 r = 1.98, got 1.98");
}

TEST(CliBadInput, DcBelowTwoRadii) {
  json doc = valid_doc();
  doc["d_c"] = 1;  // r = 0.99 by default
  expect_rejected(doc, "bad.json: d_c: must be > 2 r = 1.98, got 1");
}

TEST(CliBadInput, StartsCloserThanDc) {
  json doc = valid_doc();
  doc["agents"][1]["start"] = {-3, 1.5};  // 1.5 m from agent 0's start, d_c = 2
  expect_rejected(doc, "bad.json: agents[0].start: 1.5 m from agents[1].start, not more than d_c = 2");
}

TEST(CliBadInput, StartsExactlyDcApart) {
  json doc = valid_doc();
  doc["agents"][1]["start"] = {-3, 2};  // d_c itself: the check is "more than d_c"
  expect_rejected(doc, "bad.json: agents[0].start: 2 m from agents[1].start, not more than d_c = 2");
}

TEST(CliBadInput, GoalsCloserThanDc) {
  json doc = valid_doc();
  doc["agents"][0]["goal"] = {0.5, 3};  // 0.5 m from agent 1's goal
  expect_rejected(doc, "bad.json: agents[0].goal: 0.5 m from agents[1].goal, not more than d_c = 2");
}

TEST(CliBadInput, StartOutsideWorkspace) {
  json doc = valid_doc();
  doc["agents"][0]["start"] = {-12, 0};
  expect_rejected(doc, "bad.json: agents[0].start: outside the workspace (distance 12 from the centre, R = 10)");
}

TEST(CliBadInput, GoalOnTheBoundary) {
  json doc = valid_doc();
  doc["agents"][1]["goal"] = {6, 8};  // ||goal|| = R exactly: not strictly inside
  expect_rejected(doc, "bad.json: agents[1].goal: outside the workspace (distance 10 from the centre, R = 10)");
}

TEST(CliBadInput, StartCloserThanDcToTheFence) {
  json doc = valid_doc();
  doc["fence"] = {{"count", 4}};  // at (10, 0), (0, 10), (-10, 0), (0, -10)
  doc["agents"][0]["start"] = {-9, 0};
  expect_rejected(doc, "bad.json: agents[0].start: 1 m from static_agents[2] (fence), not more than d_c = 2");
}

TEST(CliBadInput, GoalCloserThanDcToAStaticAgent) {
  json doc = valid_doc();
  doc["static_agents"] = json::array({{{"position", {3, 1}}, {"label", "pillar"}}});
  expect_rejected(doc, "bad.json: agents[0].goal: 1 m from static_agents[0] (pillar), not more than d_c = 2");
}

TEST(CliBadInput, GeneratedStartsCloserThanDc) {
  json doc = valid_doc();
  doc.erase("agents");
  doc["generator"] = {{"type", "circle"}, {"count", 40}, {"radius", 5}};  // 0.79 m apart
  expect_rejected(doc, "bad.json: generator: agent 0 start: 0.784591 m from generator: agent 1 start, "
                       "not more than d_c = 2");
}

TEST(CliBadInput, FenceCountBeyondLimit) {
  json doc = valid_doc();
  doc["fence"] = {{"count", 1e15}};  // once: an attempt to allocate 16 PB, then a crash
  expect_rejected(doc, "bad.json: fence.count: at most 10^8 fence agents");
}

TEST(CliBadInput, AutomaticFenceBeyondLimit) {
  json doc = valid_doc();
  doc["R"] = 1e300;  // the default fence would need about 1.6e300 agents
  doc.erase("fence");
  expect_rejected(doc, "bad.json: R: the fence would need about 1.57869e+300 agents, more than 10^8: "
                       "give fence.count, or fence: false");
}

TEST(CliBadInput, UnknownControllerInFile) {
  json doc = valid_doc();
  doc["controller"] = "lbf-papr";
  expect_rejected(doc, "bad.json: controller: unknown controller \"lbf-papr\" (did you mean \"lbf-paper\"?)");
}

TEST(CliBadInput, UnknownControllerOnCommandLine) {
  expect_rejected(valid_doc(), "command line: controller: unknown controller \"ocra\" (did you mean \"orca\"?)",
                  "--controller ocra");
}

TEST(CliBadInput, UnknownScenarioName) {
  TempDir dir("bad-input");
  const CliResult r = dir.ftnav("run paper-exampel-1 --out out/run --quiet");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "error: paper-exampel-1: no such file or built-in scenario (did you mean \"paper-example-1\"?)\n");
  EXPECT_TRUE(fs::is_empty(dir.work()));
}

TEST(CliBadInput, UnknownScenarioNameWithoutSuggestion) {
  TempDir dir("bad-input");
  const CliResult r = dir.ftnav("run zzzzzzzzzzzz --out out/run --quiet");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "error: zzzzzzzzzzzz: no such file or built-in scenario (see: ftnav scenarios)\n");
  EXPECT_TRUE(fs::is_empty(dir.work()));
}

TEST(CliBadInput, UnknownGeneratorType) {
  json doc = valid_doc();
  doc.erase("agents");
  doc["generator"] = {{"type", "circel"}, {"count", 4}};
  expect_rejected(doc, "bad.json: generator.type: unknown generator \"circel\" (expected \"circle\" or "
                       "\"random\"), did you mean \"circle\"?");
}



// Out of memory is an error with one line and nothing left behind, never an abort (issue 16,
// item 3): a thread count beyond any machine, a scenario larger than the memory there is (or
// than --max-memory), and an allocation that fails halfway under ulimit -v.
TEST(CliResources, AThreadCountBeyondTheBoundIsRefused) {
  TempDir dir("resources");
  const CliResult r = dir.ftnav("run circle-4 --threads 100000000 --quiet --out o");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err, "error: command line: --threads: must be in [1, 1024] (0: adaptive)\n");
  EXPECT_FALSE(fs::exists(dir.work() / "o"));
}

TEST(CliResources, AScenarioLargerThanTheMemoryAllowedIsRefusedBeforeItsAgentsAreMade) {
#if FTNAV_ASAN
  GTEST_SKIP() << "--max-memory limits the address space, of which AddressSanitizer needs terabytes";
#endif
  TempDir dir("resources");
  write_text(dir.work() / "f.json", R"({"name": "f", "fence": {"count": 100000000},
                                        "generator": {"type": "circle", "count": 3}})");
  const CliResult r = dir.ftnav("run f.json --max-memory 1G --quiet --out o");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err.rfind("error: f.json: fence.count: a run of 0 agents and 100000000 static agents needs about ", 0), 0u)
      << r.err;
  EXPECT_FALSE(fs::exists(dir.work() / "o"));
  // a generator of 10^8 agents needs about 48 GB: more than a test machine has
  const CliResult g = dir.ftnav("run random-100000000 --max-memory 8G --quiet --out o");
  EXPECT_EQ(g.exit_code, 2) << g.err;
  EXPECT_NE(g.err.find("generator.count: a run of 100000000 agents"), std::string::npos) << g.err;
}

TEST(CliResources, UnderAnAddressSpaceLimitARunIsRefusedOrFailsWithOneLineNeverAborts) {
  // it aborted (exit 134) with temporary files left. Now the estimate refuses it (exit 2), or an
  // allocation that fails halfway is exit 1 (std::bad_alloc through every parallel region)
#if FTNAV_ASAN
  GTEST_SKIP() << "AddressSanitizer reserves terabytes of address space: no ulimit -v run under it";
#endif
  TempDir dir("resources");
  for (const char* args : {"random-200000 --t-end 0.002", "random-20000 --t-end 0.01", "random-60000 --t-end 0.01"})
    for (const char* limit : {"ulimit -v 175000 &&", "ulimit -v 120000 &&"}) {
      const CliResult r = dir.ftnav(std::string("run ") + args + " --quiet --out o", limit);
      EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 1 || r.exit_code == 2) << args << " " << limit << ": " << r.err;
      EXPECT_LE(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
      if (fs::exists(dir.work() / "o")) {
        for (const auto& e : fs::directory_iterator(dir.work() / "o"))
          EXPECT_NE(e.path().extension(), ".tmp") << e.path() << " left behind";
      }
      fs::remove_all(dir.work() / "o");
    }
}

}  // namespace
}  // namespace ftnav::test
