#!/usr/bin/env bash
# RVO2 beside ftnav on RVO2's own Circle at N agents, on this machine (issue 17's anchor;
# docs/performance.md, "RVO2 on this host"). RVO2 is not part of ftnav: pass a checkout of
# https://github.com/snape/RVO2 (the issue used commit 1c25b27). Its sources are built with
# g++ -O3 -march=native -fopenmp next to a driver written here: Circle.cc with N agents on a
# circle of radius 0.8 N (Circle.cc: 250 on 200 m), dt 0.25 s, neighborDist 15, 10 neighbours,
# horizons 10 s, radius 1.5, max speed 2, preferred speed 1, 200 timed steps after 10. Each
# round runs RVO2 and `ftnav bench --scenarios rvo2-circle` (lbf and orca) for 1 and 2 threads,
# in turn. Usage: scripts/rvo2-anchor.sh RVO2_DIR [N=100000] [ROUNDS=2]
set -euo pipefail
rvo2=${1:?usage: scripts/rvo2-anchor.sh RVO2_DIR [N] [ROUNDS]}
n=${2:-100000}
rounds=${3:-2}
[ -f "$rvo2/src/RVOSimulator.cc" ] || { echo "rvo2-anchor: $rvo2/src/RVOSimulator.cc: not an RVO2 checkout" >&2; exit 2; }
cd "$(dirname "$0")/.."
ftnav=build/release/apps/ftnav
[ -x "$ftnav" ] || { echo "rvo2-anchor: $ftnav: build ftnav first (scripts/build.sh)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cat > "$tmp/circle_n.cc" <<'CC'
// RVO2's Circle example at N agents (radius 0.8 N), agent-steps per second over timed steps.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "RVO.h"

int main(int argc, char** argv) {
  const std::size_t n = std::strtoul(argv[1], nullptr, 10);
  const int warmup = 10, steps = 200;
  RVO::RVOSimulator sim;
  sim.setTimeStep(0.25F);
  sim.setAgentDefaults(15.0F, 10U, 10.0F, 10.0F, 1.5F, 2.0F);
  std::vector<RVO::Vector2> goals;
  const float radius = 0.8F * static_cast<float>(n), two_pi = 6.28318530717958647692F;
  for (std::size_t i = 0; i < n; ++i) {
    const float a = static_cast<float>(i) * two_pi / static_cast<float>(n);
    sim.addAgent(radius * RVO::Vector2(std::cos(a), std::sin(a)));
    goals.push_back(-sim.getAgentPosition(i));
  }
  auto preferred = [&] {  // unit speed towards the goal, slower within 1 m (Circle.cc)
#pragma omp parallel for
    for (std::size_t i = 0; i < n; ++i) {
      RVO::Vector2 g = goals[i] - sim.getAgentPosition(i);
      if (RVO::absSq(g) > 1.0F) g = RVO::normalize(g);
      sim.setAgentPrefVelocity(i, g);
    }
  };
  for (int k = 0; k < warmup; ++k) preferred(), sim.doStep();
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < steps; ++k) preferred(), sim.doStep();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%.3g\n", static_cast<double>(n) * steps / seconds);
}
CC
echo "rvo2-anchor: building RVO2 from $rvo2" >&2
g++ -std=c++17 -O3 -march=native -fopenmp -DNDEBUG -I"$rvo2/src" "$rvo2"/src/*.cc "$tmp/circle_n.cc" -o "$tmp/circle_n"
echo "| round | threads | RVO2 | ftnav orca | orca / RVO2 | ftnav lbf | lbf / RVO2 |"
echo "|---|---|---|---|---|---|---|"
for r in $(seq "$rounds"); do
  for t in 1 2; do
    rv=$(OMP_NUM_THREADS=$t "$tmp/circle_n" "$n")
    "$ftnav" bench --quiet --controllers lbf,orca --scenarios rvo2-circle --sizes "$n" --threads "$t" \
        --steps 20 --warmup 10 --repeats 3 --out "$tmp/ftnav.csv" > /dev/null
    /usr/bin/python3 - "$tmp/ftnav.csv" "$r" "$t" "$rv" <<'PY'
import csv, sys
rate = {row["controller"]: float(row["agent_steps_per_second"]) for row in csv.DictReader(open(sys.argv[1]))}
rv = float(sys.argv[4])
print("| %s | %s | %.3g | %.3g | %.2f | %.3g | %.2f |" % (sys.argv[2], sys.argv[3], rv, rate["orca"], rate["orca"] / rv,
                                                         rate["lbf"], rate["lbf"] / rv))
PY
  done
done
