// Benchmark: cost of the correlation observables on one snapshot of the
// reference size (N = 477,500, L = 105.3 sigma, r < 30 sigma, dr = 0.1053).
// Positions are uniform (the cost depends on the density, not on the
// structure); prints seconds per snapshot for several reference-subset sizes M.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "granular/compare/stats/correlations.hpp"
#include "ideal_gas_snapshot.hpp"

int main(int argc, char** argv) {
  const std::size_t n = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 477500;
  const double L = 105.3;
  const auto [p, v] = granular::compare::bench::ideal_gas_snapshot(n, L);
  std::printf("N = %zu, L = %.1f, r_max = 30, dr = 0.1053\n", n, L);
  std::printf("%10s %14s %18s\n", "M", "seconds", "pairs(r<30)/snap");
  for (std::size_t m : {500ul, 2000ul, 8000ul}) {
    granular::compare::CorrelationAccumulator acc({.box = L, .r_max = 30.0, .reference_particles = m});
    const auto t0 = std::chrono::steady_clock::now();
    acc.add(p, v);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    double pairs = 0;
    for (const auto& b : acc.parallel()) pairs += b.pairs;
    std::printf("%10zu %14.3f %18.3g\n", m, s, pairs);
  }
  return 0;
}
