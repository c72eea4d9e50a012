// Errors (src/error.cpp): InputError's one line, and the did-you-mean of nearest_name against
// an edit distance computed by hand.
#include <gtest/gtest.h>

#include "ftnav/error.hpp"

namespace ftnav {
namespace {

TEST(InputError, OneLineOfSourceFieldAndProblem) {
  EXPECT_STREQ(InputError("a.json", "agents[2].start", "expected 2 numbers").what(),
               "a.json: agents[2].start: expected 2 numbers");
  EXPECT_STREQ(InputError("command line", "", "no such file").what(), "command line: no such file");
  // control characters are escaped: the message stays one line
  EXPECT_STREQ(InputError("a\nb.json", "k\t1", "bad\r\x01").what(), "a\\nb.json: k\\t1: bad\\r\\x01");
  const InputError e("s", "f", "p");
  EXPECT_EQ(e.source(), "s");
  EXPECT_EQ(e.field(), "f");
  EXPECT_EQ(e.problem(), "p");
}

TEST(NearestName, SuggestsOnlyPlausibleTypos) {
  const std::vector<std::string> names = {"kappa", "v_max", "max_speed", "deadlock_window"};
  EXPECT_EQ(nearest_name("kapa", names), "kappa");           // one deletion
  EXPECT_EQ(nearest_name("max_sped", names), "max_speed");   // one deletion
  EXPECT_EQ(nearest_name("v_mux", names), "v_max");          // one substitution
  EXPECT_EQ(nearest_name("deadlock_windwo", names), "deadlock_window");  // two edits, long word
  EXPECT_EQ(nearest_name("zzzzz", names), "");                // nothing close
  EXPECT_EQ(nearest_name("anything", {}), "");
  // the threshold: max(2, |word| / 3) edits at most
  EXPECT_EQ(nearest_name("ab", {"xy"}), "xy");                // 2 edits <= 2
  EXPECT_EQ(nearest_name("abc", {"xyz"}), "");              // 3 edits > 2
}

}  // namespace
}  // namespace ftnav
