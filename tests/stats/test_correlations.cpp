// Spatial correlations (brief items 6, 7): an ideal gas has none; the
// reference-subset estimator equals the full pair sum when M = N; pairs are
// classified as approaching/separating across periodic images; the fits
// recover exact polynomials and power laws. Statistical checks use fixed
// seeds and 5 SE per bin, the SE being that of the mean over 40 snapshots: the
// ratio then follows Student's t with 39 degrees of freedom, P(|t| > 5) =
// 1.3e-5 per bin, about 2e-3 for the ~170 bins checked.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "granular/compare/stats/correlations.hpp"
#include "granular/compare/stats/sonine_stats.hpp"
#include "sampling.hpp"

using namespace granular;
using compare::CorrelationBin;

using test::uniform_positions;

TEST_CASE("Ideal gas: no velocity correlation, g(r) = 1", "[compare][correlations]") {
  std::mt19937_64 rng(42);
  const double L = 24.0;
  compare::CorrelationAccumulator acc({.box = L, .r_max = 8.0, .reference_particles = 0});
  for (int s = 0; s < 40; ++s) {
    const auto p = uniform_positions(1500, L, rng);
    const auto v = test::maxwell_sample(1500, 1.0, rng);
    acc.add(p, v);
  }
  CHECK(acc.snapshots() == 40);
  const auto par = acc.parallel();
  REQUIRE(par.size() == 66);  // (8 - 1)/0.1053
  CHECK(par.front().r_mid == Approx(1.05265));
  for (const auto& b : par) {
    INFO("r = " << b.r_mid << ": C = " << b.value.value << " +- " << b.value.standard_error);
    CHECK(std::abs(b.value.value) <= 5.0 * b.value.standard_error);
  }
  for (const auto& bins : {acc.approaching(), acc.separating()})
    for (const auto& b : bins) {
      INFO("r = " << b.r_mid << ": C = " << b.value.value << " +- " << b.value.standard_error);
      CHECK(std::abs(b.value.value) <= 5.0 * b.value.standard_error);
    }
  for (const auto& b : acc.radial_distribution()) {
    INFO("r = " << b.r_mid << ": g = " << b.value.value << " +- " << b.value.standard_error);
    CHECK(std::abs(b.value.value - 1.0) <= 5.0 * b.value.standard_error);
  }
}

TEST_CASE("Cell-list sums equal a brute-force pair sum", "[compare][correlations]") {
  std::mt19937_64 rng(7);
  const double L = 12.0, rmax = 6.0, dr = 0.1053;
  const auto p = uniform_positions(400, L, rng);
  const auto v = test::maxwell_sample(400, 2.0, rng);
  compare::CorrelationAccumulator acc({.box = L, .r_max = rmax, .shell = dr});
  acc.add(p, v);
  const auto mt = compare::mean_and_temperature(v);
  const std::size_t nb = acc.parallel().size();
  std::vector<double> sum(nb, 0), cnt(nb, 0);
  const double s = 1.0 / std::sqrt(2.0 * mt.temperature);
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = 0; j < p.size(); ++j) {
      if (i == j) continue;
      double d[3], r2 = 0;
      for (int c = 0; c < 3; ++c) {
        d[c] = p[i][c] - p[j][c];
        d[c] -= L * std::round(d[c] / L);
        r2 += d[c] * d[c];
      }
      const double r = std::sqrt(r2);
      if (r >= rmax || r < 1.0) continue;
      const auto k = static_cast<std::size_t>((r - 1.0) / dr);
      if (k >= nb) continue;
      double a = 0, b = 0;
      for (int c = 0; c < 3; ++c) {
        a += (v[i][c] - mt.mean_velocity[c]) * s * d[c] / r;
        b += (v[j][c] - mt.mean_velocity[c]) * s * d[c] / r;
      }
      sum[k] += a * b;
      cnt[k] += 1;
    }
  const auto par = acc.parallel();
  for (std::size_t k = 0; k < nb; ++k) {
    INFO("bin " << k);
    CHECK(par[k].pairs == cnt[k]);
    if (cnt[k] > 0) CHECK(par[k].value.value == Approx(sum[k] / cnt[k]).epsilon(1e-12).margin(1e-14));
  }
  // A reference subset of M particles sees about M/N of the pairs.
  compare::CorrelationAccumulator sub({.box = L, .r_max = rmax, .shell = dr, .reference_particles = 100});
  sub.add(p, v);
  double full_pairs = 0, sub_pairs = 0;
  for (std::size_t k = 0; k < nb; ++k) {
    full_pairs += par[k].pairs;
    sub_pairs += sub.parallel()[k].pairs;
  }
  CHECK(sub_pairs / full_pairs == Approx(0.25).epsilon(0.05));
}

TEST_CASE("Approaching and separating pairs, across the periodic boundary", "[compare][correlations]") {
  const double L = 10.0;
  // Particle 0 near x = 0, particle 1 near x = L: their separation (1.5) crosses the boundary.
  std::vector<std::array<double, 3>> p = {{0.75, 5, 5}, {L - 0.75, 5, 5}};
  // r12 = r0 - r1 = +1.5 x (minimum image). Moving apart: v0 = +x, v1 = -x.
  std::vector<std::array<double, 3>> apart = {{1, 0, 0}, {-1, 0, 0}};
  compare::CorrelationAccumulator a({.box = L, .r_max = 3.0});
  a.add(p, apart);
  const std::size_t k = static_cast<std::size_t>(0.5 / 0.1053);  // r = 1.5
  // T = 1/3, c = v / sqrt(2/3): (c0.r^)(c1.r^) = -1.5
  CHECK(a.separating()[k].value.value == Approx(-1.5).epsilon(1e-12));
  CHECK(a.separating()[k].pairs == 1);
  CHECK(a.approaching()[k].pairs == 0);
  std::vector<std::array<double, 3>> towards = {{-1, 0, 0}, {1, 0, 0}};
  compare::CorrelationAccumulator b({.box = L, .r_max = 3.0});
  b.add(p, towards);
  CHECK(b.approaching()[k].value.value == Approx(-1.5).epsilon(1e-12));
  CHECK(b.approaching()[k].pairs == 1);
  CHECK(b.separating()[k].pairs == 0);
  CHECK(b.parallel()[k].pairs == 2);  // each particle is a reference: both orders
}

TEST_CASE("Polynomial extrapolation and power-law fit recover exact data", "[compare][correlations]") {
  std::vector<CorrelationBin> poly, power;
  for (int k = 0; k < 9; ++k) {
    const double lo = 1.0 + 0.1053 * k, mid = lo + 0.05265;
    const double t = mid - 1.0;
    const double y =
        0.3 - 0.2 * t + 0.5 * t * t - 0.1 * t * t * t + 0.05 * std::pow(t, 4) - 0.02 * std::pow(t, 5);
    poly.push_back({lo, mid, lo + 0.1053, {y, 0.01, 10}, 100});
  }
  const auto ex = compare::extrapolate_polynomial(poly, 1.0, 5, 1.0, 2.0);
  CHECK(ex.points == 9);
  CHECK(ex.value.value == Approx(0.3).epsilon(1e-9));
  CHECK(ex.value.standard_error > 0);
  for (int k = 0; k < 60; ++k) {
    const double lo = 1.0 + 0.5 * k, mid = lo + 0.25;
    const double y = 2.0 * std::pow(mid, -1.5);
    power.push_back({lo, mid, lo + 0.5, {y, 0.001 * y, 10}, 100});
  }
  const auto fit = compare::fit_power_law(power, 3.0, 20.0);
  CHECK(fit.alpha == Approx(1.5).epsilon(1e-10));
  CHECK(fit.amplitude == Approx(2.0).epsilon(1e-9));
  CHECK(fit.r_from >= 3.0);
  CHECK(fit.r_to <= 20.0);
  CHECK(fit.points == 34);
  CHECK_THROWS_AS(compare::fit_power_law(power, 100.0, 200.0), std::invalid_argument);
  CHECK_THROWS_AS(compare::CorrelationAccumulator({.box = 10.0, .r_max = 6.0}), std::invalid_argument);
}
