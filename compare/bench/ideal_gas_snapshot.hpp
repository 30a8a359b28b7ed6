#pragma once
// The snapshot the observable benchmarks time: n ideal-gas particles in a
// periodic box of side L, uniform positions and unit-variance Gaussian
// velocity components (mt19937_64, seed 1). The cost of an observable
// depends on n and the density, not on the structure.
#include <array>
#include <cstddef>
#include <random>
#include <vector>

namespace granular::compare::bench {

struct IdealGasSnapshot {
  std::vector<std::array<double, 3>> positions, velocities;
};

inline IdealGasSnapshot ideal_gas_snapshot(std::size_t n, double L) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0.0, L);
  std::normal_distribution<double> g(0.0, 1.0);
  IdealGasSnapshot s{std::vector<std::array<double, 3>>(n), std::vector<std::array<double, 3>>(n)};
  for (std::size_t i = 0; i < n; ++i) {
    s.positions[i] = {u(rng), u(rng), u(rng)};
    s.velocities[i] = {g(rng), g(rng), g(rng)};
  }
  return s;
}

}  // namespace granular::compare::bench
