// The built-in scenarios with obstacles (builtin.hpp): RVO2's Blocks and Roadmap, doorways,
// corridors, pillar fields and 3D box fields. Each document's note says where it comes from.
#include <cmath>
#include <functional>
#include <numbers>
#include <string>

#include "builtin_world.hpp"
#include "ftnav/generators.hpp"

namespace ftnav {

using nlohmann::json;

namespace {

// RVO2's Blocks and Roadmap examples (examples/Blocks.cc, examples/Roadmap.cc): four groups of
// 5 x 5 agents 10 m apart at (+-(55 + 10 i), +-(55 + 10 j)) and four 30 m square blocks, radius
// 2 m, max speed 2 m/s, time step 0.25 s, ORCA with neighbor_dist 15 m, max_neighbors 10,
// time horizons 5 s.
json rvo2_blocks_document(bool roadmap) {
  json agents = json::array();
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      for (const auto& [sx, sy] : {std::pair{1, 1}, {-1, 1}, {1, -1}, {-1, -1}}) {
        const double x = sx * (55.0 + 10.0 * i), y = sy * (55.0 + 10.0 * j);
        agents.push_back({{"start", {x, y}}, {"goal", {-x, -y}}});
      }
  auto block = [](std::vector<std::array<double, 2>> v) {
    json p = json::array();
    for (const auto& q : v) p.push_back({q[0], q[1]});
    return json{{"polygon", p}};
  };
  json doc{{"name", roadmap ? "rvo2-roadmap" : "rvo2-blocks"},
           {"dimension", 2},
           {"r", 1.9},
           {"d_c", 4.0},
           {"dt", 0.25},
           {"t_end", 400.0},
           {"goal_tolerance", 0.01},
           {"max_speed", 2.0},
           {"controller", "lbf"},
           {"workspace", {{"none", json::object()}}},
           {"options",
            {{"orca",
              {{"neighbor_dist", 15}, {"max_neighbors", 10}, {"time_horizon", 5}, {"time_horizon_obst", 5}, {"max_speed", 2}}}}},
           {"obstacles",
            {block({{-10, 40}, {-40, 40}, {-40, 10}, {-10, 10}}), block({{10, 40}, {10, 10}, {40, 10}, {40, 40}}),
             block({{10, -40}, {40, -40}, {40, -10}, {10, -10}}), block({{-10, -40}, {-10, -10}, {-40, -10}, {-40, -40}})}},
           {"agents", agents}};
  const std::string common =
      "four groups of 5 x 5 agents 10 m apart at (+-(55 + 10 i), +-(55 + 10 j)) and its four 30 m square blocks "
      "(the example's vertices), max speed 2 m/s, dt 0.25 s; orca gets the example's parameters (neighbor_dist 15 m, "
      "max_neighbors 10, time horizons 5 s). RVO2's radius 2 m is the half of ftnav's d_c = 4 m (centres kept 4 m apart, "
      "as the example keeps them), the physical radius r = 1.9 m, so an agent keeps d_c - r = 2.1 m from a block. "
      "Differences: each agent goes to its own mirrored point (-x, -y) instead of its group's shared corner (ftnav's "
      "goals must be apart), arrives within 0.01 m and holds it (the example stops all within 20 m), no random "
      "perturbation of the preferred velocity, no workspace bound.";
  if (roadmap) {
    doc["routing"] = "visibility";
    doc["waypoint_tolerance"] = 2.0;
    doc["note"] = "RVO2's Roadmap example (examples/Roadmap.cc): " + common +
                  " Instead of the example's hand-made roadmap (the blocks' corners offset by 2 m), each agent's route "
                  "is the shortest path on the visibility graph of the blocks inflated by its clearance "
                  "(routing: visibility); a route point is passed within 2 m.";
  } else {
    doc["note"] = "RVO2's Blocks example (examples/Blocks.cc): " + common +
                  " No routes: agents steer straight at their goals, as in the example.";
  }
  return doc;
}

// A polygon of the axis-aligned rectangle [x0, x1] x [y0, y1].
json rectangle(double x0, double y0, double x1, double y1) {
  return json{{"polygon", {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}}};
}

// doorway-N: a wall across a 60 x 50 m box with an 8 m door in its middle; N agents, half on
// each side in columns 3 m apart, each to its mirror image on the other side.
json doorway_document(long n) {
  const long per_side = (n + 1) / 2, rows = std::max<long>(1, std::min<long>(per_side, 13));
  const long cols = (per_side + rows - 1) / rows;
  const double width = std::max(60.0, 2.0 * (6.0 + 3.0 * static_cast<double>(cols)) + 10.0), height = 3.0 * rows + 14.0;
  const double half_w = 0.5 * width, half_h = std::max(25.0, 0.5 * height);
  json agents = json::array();
  for (long k = 0; k < n; ++k) {
    const long side = k % 2, q = k / 2, col = q / rows, r = q % rows;
    const double x = (side == 0 ? -1.0 : 1.0) * (half_w - 4.0 - 3.0 * static_cast<double>(col));
    const double y = 3.0 * (static_cast<double>(r) - 0.5 * static_cast<double>(rows - 1));
    agents.push_back({{"start", {x, y}}, {"goal", {-x, y}}});
  }
  return json{{"name", "doorway-" + std::to_string(n)},
              {"note", "Two groups of " + std::to_string(per_side) +
                           " agents swap sides through an 8 m door in a 1 m thick wall across a box of " +
                           std::to_string(static_cast<int>(width)) + " x " + std::to_string(static_cast<int>(2 * half_h)) +
                           " m (the doorway of the world issue, with the wall as two polygons instead of static agents); "
                           "each agent goes to its mirror image across the wall; max speed 2 m/s, routes by "
                           "visibility (through the door)."},
              {"dimension", 2},
              {"dt", 0.02},
              {"t_end", 300.0},
              {"max_speed", 2.0},
              {"controller", "lbf"},
              {"routing", "visibility"},
              {"workspace", {{"box", {{"min", {-half_w, -half_h}}, {"max", {half_w, half_h}}}}}},
              {"obstacles", {rectangle(-0.5, 4.0, 0.5, half_h), rectangle(-0.5, -half_h, 0.5, -4.0)}},
              {"agents", agents}};
}

// corridor-N: a 10 m wide, 120 m long corridor (a box workspace); two opposing streams of N / 2
// agents, 3 rows 3 m apart, each stream to the other's end.
json corridor_document(long n) {
  const long per_side = (n + 1) / 2, cols = (per_side + 2) / 3;
  const double length = std::max(120.0, 2.0 * (3.0 * static_cast<double>(cols) + 8.0) + 40.0), half = 0.5 * length;
  json agents = json::array();
  for (long k = 0; k < n; ++k) {
    const long side = k % 2, q = k / 2, col = q / 3, r = q % 3;
    const double x = (side == 0 ? -1.0 : 1.0) * (half - 4.0 - 3.0 * static_cast<double>(col)), y = 3.0 * (r - 1);
    agents.push_back({{"start", {x, y}}, {"goal", {-x, y}}});
  }
  return json{{"name", "corridor-" + std::to_string(n)},
              {"note", "Two opposing streams of " + std::to_string(per_side) + " agents in a corridor " +
                           std::to_string(static_cast<int>(length)) +
                           " m long and 10 m wide (a box workspace, its walls the corridor's), 3 rows 3 m apart, each "
                           "agent to the mirrored place at the other end; max speed 2 m/s."},
              {"dimension", 2},
              {"dt", 0.02},
              {"t_end", 300.0},
              {"max_speed", 2.0},
              {"controller", "lbf"},
              {"workspace", {{"box", {{"min", {-half, -5.0}}, {"max", {half, 5.0}}}}}},
              {"agents", agents}};
}

// Random places in the box [-L, L]^dim: `fits(p)` says whether p may be taken.
std::vector<double> place(Random& rng, int dim, double L, double margin, const std::function<bool(const double*)>& fits) {
  for (int tries = 0; tries < 100000; ++tries) {
    std::vector<double> p(dim);
    for (int k = 0; k < dim; ++k) p[k] = (2.0 * rng.uniform() - 1.0) * (L - margin);
    if (fits(p.data())) return p;
  }
  return {};
}

double dist(const std::vector<double>& a, const double* b) {
  double d2 = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) d2 += (a[k] - b[k]) * (a[k] - b[k]);
  return std::sqrt(d2);
}

// pillars-N-SEED and boxes-N-SEED: N agents of radii uniform in [0.3, 1.5] m among N / 5 random
// obstacles (circles of radii 1 to 5 m, or in 3D boxes of sides 2 to 8 m) in a box workspace,
// the obstacles at least 4 m apart, every start and goal at least its clearance (+ 0.5 m) from
// every obstacle, wall and other start (goal) by its safety distance (+ 0.5 m).
json field_document(long n, long seed, int dim) {
  Random rng(static_cast<std::uint64_t>(seed) * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(dim));
  const double d_c = 2.0, r = 0.99, m = d_c - 2.0 * r;
  const long count = std::max<long>(5, n / 5);
  const double L = dim == 2 ? std::max(30.0, 4.0 * std::sqrt(static_cast<double>(n)))
                            : std::max(20.0, 3.5 * std::cbrt(static_cast<double>(n) * 4.0));
  json obstacles = json::array();
  std::vector<std::vector<double>> centre;
  std::vector<double> size;  // circle radius, or half the box's largest side
  for (long k = 0; k < count; ++k) {
    const double a = dim == 2 ? 1.0 + 4.0 * rng.uniform() : 1.0 + 3.0 * rng.uniform();
    std::vector<double> half(dim, a);
    if (dim == 3)
      for (int q = 1; q < 3; ++q) half[q] = 1.0 + 3.0 * rng.uniform();
    const double reach = dim == 2 ? a : std::sqrt(half[0] * half[0] + half[1] * half[1] + half[2] * half[2]);
    const std::vector<double> p = place(rng, dim, L, reach + 4.0, [&](const double* q) {
      for (std::size_t o = 0; o < centre.size(); ++o)
        if (dist(centre[o], q) < reach + size[o] + 4.0) return false;
      return true;
    });
    if (p.empty()) break;
    centre.push_back(p);
    size.push_back(reach);
    if (dim == 2) {
      obstacles.push_back({{"circle", {{"center", p}, {"radius", a}}}});
    } else {
      std::vector<double> lo(3), hi(3);
      for (int q = 0; q < 3; ++q) {
        lo[q] = p[q] - half[q];
        hi[q] = p[q] + half[q];
      }
      obstacles.push_back({{"box", {{"min", lo}, {"max", hi}}}});
    }
  }
  // clearance of point q of an agent of radius ri from every obstacle (a circle exactly, a box
  // by its bounding sphere: a conservative test)
  auto clear = [&](const double* q, double ri) {
    for (std::size_t o = 0; o < centre.size(); ++o)
      if (dist(centre[o], q) - size[o] < ri + m + 0.5) return false;
    for (int k = 0; k < dim; ++k)
      if (L - std::abs(q[k]) < ri + m + 0.5) return false;
    return true;
  };
  std::vector<double> radius(n);
  for (double& ri : radius) ri = 0.3 + 1.2 * rng.uniform();
  std::vector<std::vector<double>> starts, goals;
  for (auto* set : {&starts, &goals})
    for (long i = 0; i < n; ++i) {
      const double ri = radius[i];
      const std::vector<double> p = place(rng, dim, L, ri + m, [&](const double* q) {
        if (!clear(q, ri)) return false;
        for (std::size_t j = 0; j < set->size(); ++j)
          if (dist((*set)[j], q) < ri + radius[j] + m + 0.5) return false;
        return true;
      });
      if (p.empty()) return json();  // too crowded: builtin_document reports it
      set->push_back(p);
    }
  json agents = json::array();
  for (long i = 0; i < n; ++i) agents.push_back({{"start", starts[i]}, {"goal", goals[i]}, {"radius", radius[i]}});
  const std::string kind = dim == 2 ? "pillars" : "boxes";
  const std::string side = std::to_string(static_cast<int>(2 * L));
  return json{{"name", kind + "-" + std::to_string(n) + "-" + std::to_string(seed)},
              {"note", std::to_string(n) + " agents of radii uniform in [0.3, 1.5] m, random starts and goals (seed " +
                           std::to_string(seed) + "), among " + std::to_string(centre.size()) +
                           (dim == 2 ? " random circular pillars of radii 1 to 5 m" : " random boxes of sides 2 to 8 m") +
                           " at least 4 m apart, in a box workspace of side " + side +
                           " m; every start and goal keeps its clearance + 0.5 m from obstacles and walls and its "
                           "safety distance + 0.5 m from the others; max speed 2 m/s."},
              {"dimension", dim},
              {"r", r},
              {"d_c", d_c},
              {"seed", seed},
              {"dt", 0.02},
              {"t_end", 300.0},
              {"max_speed", 2.0},
              {"controller", "lbf"},
              {"workspace", {{"box", {{"min", std::vector<double>(dim, -L)}, {"max", std::vector<double>(dim, L)}}}}},
              {"obstacles", obstacles},
              {"agents", agents}};
}

}  // namespace

std::optional<json> world_document(const std::string& family, long n, long seed) {
  if (family == "rvo2-blocks") return rvo2_blocks_document(false);
  if (family == "rvo2-roadmap") return rvo2_blocks_document(true);
  if (family == "doorway") return doorway_document(n);
  if (family == "corridor") return corridor_document(n);
  if (family == "pillars") return field_document(n, seed, 2);
  if (family == "boxes") return field_document(n, seed, 3);
  return std::nullopt;
}

}  // namespace ftnav
