#pragma once
// Samplers for the statistics tests: velocities drawn from Maxwell-Boltzmann
// and from f_MB (1 + a S_2) by rejection. Fixed seeds make every test
// deterministic; tolerances are in units of the estimators' standard errors.
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "granular/theory/sonine.hpp"

namespace granular::test {

/// N velocities with independent Gaussian components of variance T.
inline std::vector<std::array<double, 3>> maxwell_sample(std::size_t n, double T, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, std::sqrt(T));
  std::vector<std::array<double, 3>> v(n);
  for (auto& x : v) x = {g(rng), g(rng), g(rng)};
  return v;
}

/// N velocities whose scaled speed c = |v|/sqrt(2T) has density
/// f_MB(c) (1 + a S_2(c^2)), isotropic directions. Rejection from f_MB with
/// acceptance (1 + a S_2)/M on c < 6 (f_MB mass beyond 6 is ~1e-15). Valid
/// for 0 <= a < 0.8, where 1 + a S_2 > 0.
inline std::vector<std::array<double, 3>> sonine2_sample(std::size_t n, double T, double a,
                                                         std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, std::sqrt(0.5));  // components of c for f_MB
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double cmax = 6.0;
  const double M = 1.0 + a * theory::sonine(2, cmax * cmax);  // S_2 increases beyond x = 5/2
  const double scale = std::sqrt(2.0 * T);
  std::vector<std::array<double, 3>> v;
  v.reserve(n);
  while (v.size() < n) {
    const std::array<double, 3> c{g(rng), g(rng), g(rng)};
    const double x = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    if (x >= cmax * cmax) continue;
    if (u(rng) * M > 1.0 + a * theory::sonine(2, x)) continue;
    v.push_back({c[0] * scale, c[1] * scale, c[2] * scale});
  }
  return v;
}

}  // namespace granular::test
