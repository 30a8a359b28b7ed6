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

#include "granular/compare/collision_stats.hpp"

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
    if (gn >= 0) continue;  // approaching only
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
