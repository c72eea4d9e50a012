// Scenario generators: fill a Scenario's kinetic agents (start, goal) from a few numbers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <random>

#include "ftnav/scenario.hpp"

namespace ftnav {

/// `count` agents evenly spread on the circle (2D) or sphere (3D, Fibonacci lattice) of radius
/// `radius` centred at the origin, each going to its antipode: exactly symmetric, every path
/// through the centre (the hardest standard case, docs/theory.md, section 'Standard ways to judge a planner').
void generate_circle(Scenario& s, std::size_t count, double radius);

/// `count` starts, then `count` goals, uniform in the ball of radius R - d_c - r_i (so they
/// clear the fence), each farther than its pair's safety distance from the others of its set
/// and from every static agent; drawn by rejection from a generator seeded with s.seed. With
/// radius_lo < radius_hi (or either other than r), each agent's radius is drawn first, uniform
/// in [radius_lo, radius_hi], into s.radius. Returns false if the workspace is too crowded (no
/// place found after many tries).
bool generate_random(Scenario& s, std::size_t count, double radius_lo, double radius_hi);
/// The same with every agent of radius r.
inline bool generate_random(Scenario& s, std::size_t count) {
  return generate_random(s, count, s.params.r, s.params.r);
}

/// The 64-bit generator behind every random choice in ftnav (std::mt19937_64 is specified
/// bit for bit by the standard; the double is formed by hand for the same reason).
class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}
  /// Uniform in [0, 1), 53 random bits.
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  std::uint64_t bits() { return engine_(); }

 private:
  std::mt19937_64 engine_;
};

}  // namespace ftnav
