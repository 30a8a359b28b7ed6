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

/// N positions uniform in the periodic cube [0, L)^3 (an ideal gas).
inline std::vector<std::array<double, 3>> uniform_positions(std::size_t n, double L, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, L);
  std::vector<std::array<double, 3>> p(n);
  for (auto& x : p) x = {u(rng), u(rng), u(rng)};
  return p;
}

/// N velocities with independent Gaussian components of variance T.
inline std::vector<std::array<double, 3>> maxwell_sample(std::size_t n, double T, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, std::sqrt(T));
  std::vector<std::array<double, 3>> v(n);
  for (auto& x : v) x = {g(rng), g(rng), g(rng)};
  return v;
}

/// N velocities whose scaled speed c = |v|/sqrt(2T) has density
/// f_MB(c) (1 + a S_2(c^2)), isotropic directions, for 0 <= a < 0.8 (where
/// 1 + a S_2 > 0). Exact rejection from the envelope f_MB (1 + a (x^2/2 +
/// 15/8)), x = c^2 (S_2(x) = x^2/2 - 5x/2 + 15/8 without its negative term):
/// a mixture of x ~ Gamma(3/2) (f_MB, weight 1 + 15a/8) and x ~ Gamma(7/2)
/// (f_MB x^2/2, weight <c^4>/2 = 15a/8), accepted with probability
/// (1 + a S_2(x)) / (1 + a (x^2/2 + 15/8)); mean acceptance 1/(1 + 15a/4).
inline std::vector<std::array<double, 3>> sonine2_sample(std::size_t n, double T, double a,
                                                         std::mt19937_64& rng) {
  std::gamma_distribution<double> mb(1.5, 1.0), heavy(3.5, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double p_mb = (1.0 + 15.0 * a / 8.0) / (1.0 + 15.0 * a / 4.0);
  const double scale = std::sqrt(2.0 * T);
  std::vector<std::array<double, 3>> v;
  v.reserve(n);
  while (v.size() < n) {
    const double x = u(rng) < p_mb ? mb(rng) : heavy(rng);
    if (u(rng) * (1.0 + a * (0.5 * x * x + 15.0 / 8.0)) > 1.0 + a * theory::sonine(2, x)) continue;
    // Isotropic direction: a normalised Gaussian vector.
    double d[3] = {g(rng), g(rng), g(rng)};
    const double norm = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    const double c = std::sqrt(x) * scale / norm;
    v.push_back({d[0] * c, d[1] * c, d[2] * c});
  }
  return v;
}

}  // namespace granular::test
