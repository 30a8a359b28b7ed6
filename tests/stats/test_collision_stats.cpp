// Normal relative speed at collision versus molecular chaos: a sample drawn
// the way molecular chaos says collisions happen (Gaussian relative velocity,
// accepted with probability proportional to |g.n|) reproduces P(x) = 2x e^{-x^2}
// within 4 binomial standard errors per bin (fixed seed). The standard error
// is that of the hypothesis, sqrt(p(1-p)/N) with p the molecular-chaos
// fraction, and bins expecting fewer than 10 collisions (where the normal
// approximation fails) are left out.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>

#include "granular/compare/stats/collision_stats.hpp"
#include "sampling.hpp"

using namespace granular::compare;

TEST_CASE("Molecular-chaos collisions reproduce P(x) = 2x exp(-x^2)", "[compare][collisions]") {
  std::mt19937_64 rng(3);
  const double T = 0.7;
  std::normal_distribution<double> g(0.0, std::sqrt(2.0 * T));  // one component of g along n
  std::uniform_real_distribution<double> u(0.0, 1.0);
  CollisionStatistics stats;
  const double gmax = 12.0 * std::sqrt(T);
  while (stats.count() < 200000) {
    const double gn = g(rng);
    if (gn >= 0) continue;              // approaching only
    if (u(rng) * gmax > -gn) continue;  // rate proportional to |g.n|
    stats.add(-gn, T);
  }
  const double n = static_cast<double>(stats.count());
  int checked = 0;
  for (const auto& b : stats.table()) {
    if (b.chaos * n < 10) continue;
    const double se = std::sqrt(b.chaos * (1 - b.chaos) / n);
    INFO("x = " << b.x_mid << ": " << b.fraction << " +- " << se << " vs " << b.chaos);
    CHECK(std::abs(b.fraction - b.chaos) <= 4.0 * se);
    ++checked;
  }
  CHECK(checked >= 30);
  const auto m = stats.mean_scaled_speed();
  CHECK(std::abs(m.value - std::sqrt(std::numbers::pi) / 2) <= 4.0 * m.standard_error);
  CHECK_THROWS_AS(stats.add(-1.0, T), std::invalid_argument);
}

// The first-Sonine molecular-chaos prediction: its bin masses integrate the
// stated density (quadrature), sum to one, reduce to the Maxwellian ones at
// a2 = 0, and give the stated mean.
// Molecular-chaos normal-speed law with a2: masses and mean are consistent.
TEST_CASE("Molecular-chaos normal-speed law with a2: masses and mean", "[compare][collisions]") {
  for (double a2 : {0.0, 0.05, -0.03, 0.2}) {
    const double A = 0.25 * a2;
    const auto density = [&](double x) {
      return 2 * x * std::exp(-x * x) * (1 + A * (x * x * x * x - 3 * x * x + 0.75)) / (1 - A / 4);
    };
    // Simpson on [0, 8] with 4000 intervals (error ~1e-13 for this integrand).
    const int n = 4000;
    const double h = 8.0 / n;
    double mass = 0, mean = 0, first_bin = 0;
    for (int i = 0; i <= n; ++i) {
      const double x = i * h, w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
      mass += w * density(x);
      mean += w * x * density(x);
    }
    mass *= h / 3;
    mean *= h / 3;
    for (int i = 0; i <= 100; ++i) {
      const double x = 0.5 + i * 0.001, w = (i == 0 || i == 100) ? 1 : (i % 2 ? 4 : 2);
      first_bin += w * density(x);
    }
    first_bin *= 0.001 / 3;
    CHECK(mass == Approx(1.0).margin(1e-10));
    CHECK(chaos_collision_fraction(0, 1e3, a2) == Approx(1.0).margin(1e-14));
    CHECK(mean == Approx(chaos_mean_scaled_speed(a2)).epsilon(1e-10));
    CHECK(first_bin == Approx(chaos_collision_fraction(0.5, 0.6, a2)).epsilon(1e-10));
  }
  CHECK(chaos_collision_fraction(0.3, 0.4, 0.0) == Approx(std::exp(-0.09) - std::exp(-0.16)).epsilon(1e-14));
}

// Collisions drawn the way molecular chaos says they happen, from velocities
// with f = f_MB (1 + a2 S_2) (rejection sampler, tests/support): a pair is a
// collision with probability |g|/g_bound (g_bound = 12 sqrt(2T) bounds |g|,
// since the sampler keeps c < 6), and its impact direction has cos(theta) =
// sqrt(U), the density of |g.n| over the hemisphere, so |g.n| = |g| sqrt(U).
// Fresh velocities for every candidate make the collisions independent, so
// the windowed standard errors are those of independent counts. Every bin
// expecting at least 10 collisions, and the mean, agree with the first-Sonine
// prediction within 4 SE, and the mean is more than 4 SE away from the
// Maxwellian sqrt(pi)/2: the a2 part of the deviation is resolved. The
// first-Sonine law neglects terms of second order in a2: at a2 = 0.1 they
// shift bin masses by up to 1.1e-4 (measured against the reference below),
// less than the collisions' per-bin standard error (2-5e-4), and the mean by
// about 2e-4, below its standard error (5e-4). The reference for the
// measured f (add_reference, from the same velocity samples) is exact: the
// collisions agree with it within 4 combined standard errors (the shared
// samples correlate the two errors positively, so the combined error
// sqrt(se^2 + se_f^2) is conservative).
// Molecular-chaos collisions of a non-Maxwellian gas follow the first-Sonine law.
TEST_CASE("Molecular-chaos collisions, non-Maxwellian gas: first Sonine", "[compare][collisions]") {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double T = 1.3, a2 = 0.1;
  const double g_bound = 8.0 * std::sqrt(2.0 * T);
  CollisionStatistics stats;
  const std::uint64_t wanted = 600000;
  while (stats.count() < wanted) {
    const auto v = granular::test::sonine2_sample(20000, T, a2, rng);
    stats.add_reference(v, T, 20000, rng);
    for (std::size_t i = 0; i + 1 < v.size(); i += 2) {
      const double g = std::sqrt(std::pow(v[i][0] - v[i + 1][0], 2) + std::pow(v[i][1] - v[i + 1][1], 2) +
                                 std::pow(v[i][2] - v[i + 1][2], 2));
      REQUIRE(g < g_bound);
      if (u(rng) * g_bound > g) continue;
      stats.add(g * std::sqrt(u(rng)), T);
      if (stats.count() % 20000 == 0) stats.end_window();
    }
  }
  stats.end_window();
  const auto m = stats.mean_scaled_speed();
  CHECK(m.samples >= 30);
  INFO("mean " << m.value << " +- " << m.standard_error << " vs " << chaos_mean_scaled_speed(a2));
  CHECK(std::abs(m.value - chaos_mean_scaled_speed(a2)) <= 4.0 * m.standard_error);
  CHECK(std::abs(m.value - chaos_mean_scaled_speed(0)) > 4.0 * m.standard_error);
  const auto mf = stats.reference_mean_scaled_speed();
  INFO("reference mean " << mf.value << " +- " << mf.standard_error);
  CHECK(std::abs(mf.value - m.value) <= 4.0 * std::hypot(mf.standard_error, m.standard_error));
  const double n = static_cast<double>(stats.count());
  int checked = 0;
  for (const auto& b : stats.table(a2)) {
    if (b.chaos_a2 * n < 10) continue;
    INFO("x = " << b.x_mid << ": " << b.fraction << " +- " << b.fraction_se << " vs " << b.chaos_a2);
    CHECK(std::abs(b.fraction - b.chaos_a2) <= 4.0 * b.fraction_se);
    INFO("reference " << b.chaos_f << " +- " << b.chaos_f_se);
    CHECK(std::abs(b.fraction - b.chaos_f) <= 4.0 * std::hypot(b.fraction_se, b.chaos_f_se));
    ++checked;
  }
  CHECK(checked >= 30);
}

// The reference for the measured f against the first-Sonine law, where the
// neglected second-order terms (~1e-4 at a2 = 0.1, so ~1e-5 at a2 = 0.03)
// are below the reference's per-bin standard error (~2e-5 with 40 windows of
// 5e4 pairs): every bin within 4 SE of the first-Sonine mass, while the
// first-order a2 effect (A |x^4 - 3x^2 + 3/4| with A = a2/4: up to 1% of a
// bin's mass, ~5e-4) is resolved against the Maxwellian law in at least 10
// bins.
// The molecular-chaos reference from velocity snapshots matches the first-Sonine law.
TEST_CASE("Molecular-chaos reference from velocity snapshots: first Sonine", "[compare][collisions]") {
  std::mt19937_64 rng(5);
  const double T = 0.8, a2 = 0.03;
  CollisionStatistics stats;
  for (int w = 0; w < 40; ++w) {
    const auto v = granular::test::sonine2_sample(50000, T, a2, rng);
    stats.add(1.0, T);  // a window needs a collision to be kept
    stats.add_reference(v, T, 50000, rng);
    stats.end_window();
  }
  int resolved = 0, checked = 0;
  for (const auto& b : stats.table(a2)) {
    if (b.chaos_a2 < 1e-3) continue;
    INFO("x = " << b.x_mid << ": " << b.chaos_f << " +- " << b.chaos_f_se << " vs " << b.chaos_a2);
    CHECK(std::abs(b.chaos_f - b.chaos_a2) <= 4.0 * b.chaos_f_se);
    if (std::abs(b.chaos_f - b.chaos) > 4.0 * b.chaos_f_se) ++resolved;
    ++checked;
  }
  CHECK(checked >= 25);
  CHECK(resolved >= 10);
  const auto m = stats.reference_mean_scaled_speed();
  CHECK(std::abs(m.value - chaos_mean_scaled_speed(a2)) <= 4.0 * m.standard_error);
  CHECK(std::abs(m.value - chaos_mean_scaled_speed(0)) > 4.0 * m.standard_error);
}
