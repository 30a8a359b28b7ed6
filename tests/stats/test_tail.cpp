// Tail statistics (granular/compare/stats/tail.hpp) on synthetic samples of known tails:
// stretched exponentials f~ ~ c^kappa exp(-A c^b) drawn exactly (x = A c^b is
// Gamma((3 + kappa)/b) distributed) and Maxwell-Boltzmann velocities scaled by
// their own temperature. Fixed seeds; tolerances are 4 of the SEs the fit reports.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "granular/compare/stats/sonine_stats.hpp"
#include "granular/compare/stats/tail.hpp"
#include "sampling.hpp"

using namespace granular;

namespace {

// Scaled speeds with density proportional to c^{2+kappa} exp(-A c^b).
std::vector<double> stretched_sample(std::size_t n, double A, double b, double kappa, std::mt19937_64& rng) {
  std::gamma_distribution<double> g((3.0 + kappa) / b, 1.0);
  std::vector<double> c(n);
  for (auto& x : c) x = std::pow(g(rng) / A, 1.0 / b);
  return c;
}

std::vector<compare::TailHistogram> stretched_batches(std::size_t batches, std::size_t per_batch, double A,
                                                      double b, double kappa, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  compare::TailSampler s(compare::TailHistogram(0.5, 1.05, 12.0), batches, batches);
  for (std::size_t i = 0; i < batches; ++i) s.add_snapshot(stretched_sample(per_batch, A, b, kappa, rng));
  return s.batches();
}

}  // namespace

TEST_CASE("tail histogram: geometric edges, counts, merge, subtract and reach", "[compare][tail]") {
  compare::TailHistogram h(0.5, 1.1, 2.0);
  // Edges 0, 0.5, 0.55, 0.605, ... up to the first edge >= 2.0 (0.5 * 1.1^15 = 2.0886).
  REQUIRE(h.bins() == 16);
  CHECK(h.lo(0) == 0.0);
  CHECK(h.lo(1) == 0.5);
  CHECK(h.hi(15) == Approx(0.5 * std::pow(1.1, 15)).epsilon(1e-14));
  const std::vector<double> c{0.1, 0.4999, 0.5, 0.54, 0.55, 1.0, 2.05, 2.5, 3.0};
  h.add(c);
  CHECK(h.count(0) == 2);
  CHECK(h.count(1) == 2);   // 0.5 and 0.54
  CHECK(h.count(2) == 1);   // 0.55 (edge 0.55 belongs to the bin above)
  CHECK(h.count(15) == 1);  // 2.05 in [1.8987, 2.0886)
  CHECK(h.overflow() == 2);
  CHECK(h.total() == 9);
  std::uint64_t sum = h.overflow();
  for (std::size_t k = 0; k < h.bins(); ++k) sum += h.count(k);
  CHECK(sum == h.total());
  // Reach with at least 3 samples at or beyond: 2.05, 2.5, 3.0 -> the bin of 2.05.
  CHECK(compare::tail_reach(h, 3) == Approx(h.lo(15)));
  CHECK(compare::tail_reach(h, 100) == 0.0);
  compare::TailHistogram g = h;
  g.merge(h);
  CHECK(g.total() == 18);
  g.subtract(h);
  CHECK(g.count(1) == 2);
  CHECK(g.total() == 9);
  CHECK_THROWS_AS(g.merge(compare::TailHistogram(0.5, 1.2, 2.0)), std::invalid_argument);
  const auto t = compare::tail_table(h);
  CHECK(t[1].beyond == 7);
  CHECK(t[1].f3 == Approx(2.0 / (9.0 * 4.0 * std::numbers::pi / 3.0 * (0.55 * 0.55 * 0.55 - 0.125))));
  CHECK(std::isinf(t[3].minus_log_f3));
}

TEST_CASE("tail fit recovers A and b of a stretched exponential within 4 SE", "[compare][tail]") {
  // 2e6 samples of f~ ~ exp(-2 c^{3/2}) in 20 batches; window [1.5, 5]. The
  // jackknife SE of b is about 0.006 here: a bias of 0.025 in b would fail.
  const auto batches = stretched_batches(20, 100000, 2.0, 1.5, 0.0, 2301);
  const compare::TailFit f = compare::fit_tail(batches, {.c_min = 1.5, .c_max = 5.0});
  INFO("A = " << f.A << " +- " << f.A_se << ", b = " << f.b << " +- " << f.b_se << ", Poisson SE "
              << f.A_se_poisson << ", " << f.b_se_poisson << ", deviance " << f.deviance << " / " << f.dof);
  CHECK(f.batches == 20);
  CHECK(f.se_method == "jackknife over 20 batches");
  CHECK(f.c_min >= 1.5);
  CHECK(f.c_max <= 5.0);
  CHECK(std::abs(f.b - 1.5) <= 4 * f.b_se);
  CHECK(std::abs(f.A - 2.0) <= 4 * f.A_se);
  CHECK(f.b_se < 0.05);
  // Independent samples: the jackknife and Poisson SE estimate the same thing.
  // The jackknife SE over 20 batches is itself uncertain by ~1/sqrt(2*19) = 16 %,
  // so a 4-SE band on the ratio is [0.35, 1.65].
  CHECK(f.b_se / f.b_se_poisson == Approx(1.0).margin(0.65));
  CHECK(f.A_se / f.A_se_poisson == Approx(1.0).margin(0.65));
  // Goodness of fit: the Poisson deviance is chi^2(dof) distributed, SD sqrt(2 dof).
  CHECK(std::abs(f.deviance - static_cast<double>(f.dof)) <= 4 * std::sqrt(2.0 * static_cast<double>(f.dof)));
  // The wrong exponent is rejected: b held at 2 leaves a deviance far above dof.
  const compare::TailFit g = compare::fit_tail(batches, {.c_min = 1.5, .c_max = 5.0, .b_fixed = 2.0});
  CHECK(g.deviance > static_cast<double>(g.dof) + 20 * std::sqrt(2.0 * static_cast<double>(g.dof)));
  // b held at the true 3/2: A alone, with a smaller SE.
  const compare::TailFit h = compare::fit_tail(batches, {.c_min = 1.5, .c_max = 5.0, .b_fixed = 1.5});
  CHECK(h.b == 1.5);
  CHECK(std::abs(h.A - 2.0) <= 4 * h.A_se);
  CHECK(h.A_se < f.A_se);
}

TEST_CASE("tail fit with a power-law prefactor c^kappa recovers A and b", "[compare][tail]") {
  // f~ ~ c^{-1/4} exp(-1.8 c^{3/2}) (the e = 1 value of kappa in theory/tail.hpp).
  const auto batches = stretched_batches(16, 100000, 1.8, 1.5, -0.25, 77);
  const compare::TailFit f = compare::fit_tail(batches, {.c_min = 2.0, .c_max = 6.0, .kappa = -0.25});
  INFO("A = " << f.A << " +- " << f.A_se << ", b = " << f.b << " +- " << f.b_se);
  CHECK(std::abs(f.b - 1.5) <= 4 * f.b_se);
  CHECK(std::abs(f.A - 1.8) <= 4 * f.A_se);
}

TEST_CASE("Maxwell-Boltzmann speeds give b = 2 and A = 1", "[compare][tail]") {
  // Velocities, each snapshot scaled by its own temperature as the engines do.
  std::mt19937_64 rng(4242);
  compare::TailSampler s(compare::TailHistogram(0.5, 1.04, 8.0), 10, 20);
  std::vector<double> c;
  for (int snap = 0; snap < 20; ++snap) {
    const auto v = test::maxwell_sample(50000, 1.7, rng);
    const auto st = compare::sonine_statistics(v, {.max_order = 2});
    c.resize(v.size());
    compare::scaled_speeds(v, st.mean_velocity, st.temperature, c);
    s.add_snapshot(c);
  }
  CHECK(s.snapshots_added() == 20);
  CHECK(s.total().total() == 1000000);
  const compare::TailFit f = compare::fit_tail(s.batches(), {.c_min = 1.0, .c_max = 3.5});
  INFO("A = " << f.A << " +- " << f.A_se << ", b = " << f.b << " +- " << f.b_se);
  CHECK(std::abs(f.b - 2.0) <= 4 * f.b_se);
  CHECK(std::abs(f.A - 1.0) <= 4 * f.A_se);
  // f~ = pi^{-3/2} exp(-c^2): B = (3/2) ln pi.
  CHECK(std::abs(f.B - 1.5 * std::log(std::numbers::pi)) <= 4 * f.B_se);
  // The samples reach c ~ 3.3 with >= 100 beyond (P(c > 3.4) ~ 1.3e-5 of 1e6).
  const double reach = compare::tail_reach(s.total(), 100);
  CHECK(reach > 3.0);
  CHECK(reach < 3.8);
}

// local exponent of a stretched exponential is b at every c within 4 SE.
TEST_CASE("local exponent of a stretched exponential is b within 4 SE", "[compare][tail]") {
  const auto batches = stretched_batches(20, 100000, 2.0, 1.5, 0.0, 991);
  const std::vector<double> centres{1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 6.0, 9.0};
  // Windows c e^{-0.25} .. c e^{0.25}; those with fewer than 1000 samples (c >= 4
  // here: 300 samples give SE(b) ~ 1.5) are left out, never reported as values.
  const auto b = compare::local_exponents(batches, centres, 0.25, 1000);
  REQUIRE(b.size() >= 6);
  for (const auto& x : b) {
    INFO("c = " << x.c << ": b = " << x.b << " +- " << x.b_se << " (" << x.samples << " samples)");
    CHECK(x.c < 4.0);
    CHECK(x.samples >= 1000);
    CHECK(std::abs(x.b - 1.5) <= 4 * x.b_se);
  }
}

TEST_CASE("tail fit rejects a window too small to fit", "[compare][tail]") {
  const auto batches = stretched_batches(2, 1000, 2.0, 1.5, 0.0, 5);
  CHECK_THROWS_AS(compare::fit_tail(batches, {.c_min = 2.0, .c_max = 2.1}), std::invalid_argument);
  CHECK_THROWS_AS(compare::fit_tail(batches, {.c_min = 3.0, .c_max = 2.0}), std::invalid_argument);
}
