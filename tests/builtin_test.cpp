// The built-in scenarios (src/builtin.cpp): the embedded files are the repository's files,
// the families give what their names say, and a name that is neither is refused with a hint.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "ftnav/builtin.hpp"
#include "ftnav/error.hpp"
#include "ftnav/scenario_io.hpp"

namespace ftnav {
namespace {

nlohmann::json read_file(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream text;
  text << in.rdbuf();
  return nlohmann::json::parse(text.str());
}

TEST(Builtin, EmbeddedScenariosAreTheRepositoryFiles) {
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(FTNAV_SOURCE_DIR) / "scenarios")) {
    if (e.path().extension() != ".json") continue;
    ++files;
    const auto doc = builtin_document(e.path().stem().string());
    ASSERT_TRUE(doc.has_value()) << e.path();
    EXPECT_EQ(*doc, read_file(e.path())) << e.path();
  }
  EXPECT_GE(files, 3);
}

TEST(Builtin, CircleFamilyPutsAgentsOnTheCircleGoingToTheAntipode) {
  for (const long n : {2L, 8L, 1000L}) {
    const Scenario s = resolve_scenario("circle-" + std::to_string(n));
    ASSERT_EQ(s.N(), static_cast<std::size_t>(n));
    const double radius = s.R / 2.0;
    for (std::size_t i = 0; i < s.N(); ++i) {
      const double x = s.start[2 * i], y = s.start[2 * i + 1];
      EXPECT_NEAR(std::hypot(x, y), radius, 1e-9 * radius) << n << " " << i;
      EXPECT_NEAR(s.goal[2 * i], -x, 1e-9 * radius);
      EXPECT_NEAR(s.goal[2 * i + 1], -y, 1e-9 * radius);
    }
    // neighbours on the ring at least 1.5 d_c apart (the circle grows beyond R = 98 for that)
    if (n > 1) {
      const double gap = std::hypot(s.start[0] - s.start[2], s.start[1] - s.start[3]);
      EXPECT_GE(gap, 1.5 * s.params.d_c * (1.0 - 1e-9)) << n;
    }
  }
}

TEST(Builtin, RandomFamilyNamesItsSeedAndGrowsTheDisk) {
  const Scenario a = resolve_scenario("random-20"), b = resolve_scenario("random-20-1"), c = resolve_scenario("random-20-2");
  EXPECT_EQ(a.name, "random-20");
  EXPECT_EQ(b.name, "random-20-1");
  EXPECT_EQ(a.start, b.start) << "random-N is seed 1";
  EXPECT_NE(b.start, c.start);
  EXPECT_EQ(c.seed, 2u);
  EXPECT_DOUBLE_EQ(a.R, 98.0);
  EXPECT_DOUBLE_EQ(resolve_scenario("random-10000").R, 2.5 * 2.0 * 100.0);
}

// rvo2-circle-N at RVO2's 250 agents is the rvo2-circle file: the same agents and parameters
// (the speed limit for every controller instead of orca's option); at other N the spacing holds
TEST(Builtin, Rvo2CircleFamilyAt250IsTheExample) {
  const Scenario family = resolve_scenario("rvo2-circle-250"), file = resolve_scenario("rvo2-circle");
  EXPECT_EQ(family.name, "rvo2-circle-250");
  EXPECT_EQ(family.start, file.start);
  EXPECT_EQ(family.goal, file.goal);
  EXPECT_EQ(family.params.dt, file.params.dt);
  EXPECT_EQ(family.params.d_c, file.params.d_c);
  EXPECT_EQ(family.params.r, file.params.r);
  EXPECT_EQ(family.params.goal_tolerance, file.params.goal_tolerance);
  EXPECT_EQ(family.speed_limit(0, 0.0), 2.0);
  for (const long n : {2L, 1000L, 100000L}) {
    const Scenario s = resolve_scenario("rvo2-circle-" + std::to_string(n));
    ASSERT_EQ(s.N(), static_cast<std::size_t>(n));
    EXPECT_NEAR(std::hypot(s.start[0], s.start[1]), 0.8 * static_cast<double>(n), 1e-9 * static_cast<double>(n));
    const double gap = std::hypot(s.start[0] - s.start[2], s.start[1] - s.start[3]);
    EXPECT_GT(gap, s.params.d_c) << n;
  }
}

TEST(Builtin, EveryListedBuiltinResolves) {
  for (const auto& b : builtin_scenarios()) {
    std::string name = b.name;
    if (name == "circle-N") name = "circle-4";
    if (name == "random-N") name = "random-4";
    if (name == "random-N-SEED") name = "random-4-9";
    // the families with obstacles: N agents (and a seed)
    if (name.ends_with("-N-SEED")) name = name.substr(0, name.size() - 7) + "-10-3";
    if (name.ends_with("-N")) name = name.substr(0, name.size() - 2) + "-10";
    EXPECT_NO_THROW(resolve_scenario(name)) << name;
    EXPECT_FALSE(b.summary.empty()) << name;
  }
}

TEST(Builtin, UnknownNameIsRefusedWithAHint) {
  std::string source;
  try {
    load_document("rvo2-circel", source);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "rvo2-circel: no such file or built-in scenario (did you mean \"rvo2-circle\"?)");
  }
  try {
    load_document("zzz", source);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "zzz: no such file or built-in scenario (see: ftnav scenarios)");
  }
  EXPECT_FALSE(builtin_document("circle-0").has_value());
  EXPECT_FALSE(builtin_document("random-5-").has_value());
  EXPECT_FALSE(builtin_document("random-1234567890").has_value()) << "N beyond 9 digits";
}

}  // namespace
}  // namespace ftnav
