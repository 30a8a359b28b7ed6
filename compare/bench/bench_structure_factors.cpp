// Benchmark: cost of the structure factors (granular/compare/stats/structure_factors.hpp) on
// one snapshot of the reference size (N = 477,500 by default, L = 105.3 sigma,
// k from 2 pi/L to 2 pi/sigma on the 13 lattice rays). Positions are uniform:
// the cost depends only on N and the number of wavevectors. Prints seconds per
// snapshot (best and median of `repeats` snapshots) and the number of modes.
//   bench_structure_factors [N] [repeats]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "granular/compare/stats/structure_factors.hpp"
#include "ideal_gas_snapshot.hpp"

int main(int argc, char** argv) {
  const std::size_t n = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 477500;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 5;
  const double L = 105.3;
  const auto [p, v] = granular::compare::bench::ideal_gas_snapshot(n, L);
  granular::compare::StructureFactorAccumulator acc({.box = L});
  std::vector<double> t;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    acc.add(p, v);
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(t.begin(), t.end());
  const auto shells = acc.shells();
  std::printf("N = %zu, L = %.1f, k = 2 pi/L .. 2 pi: %zu wavevectors in %zu shells\n", n, L,
              acc.last_modes().m.size(), shells.size());
  std::printf("seconds per snapshot: best %.3f, median %.3f (%d snapshots)\n", t.front(), t[t.size() / 2],
              repeats);
  return 0;
}
