// Issue 32, second pass: the shared estimators on input they must refuse or
// handle. Each case failed before its fix: a non-finite position wrote
// outside the correlation cell grid (items 1, 14), huge speeds landed in the
// first histogram bin and a refused add kept half its counts (13), values near
// the double range gave NaN +- 0 and a temperature of rounding noise gave
// a2 = -0.4 (15).
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "granular/compare/stats/batch_means.hpp"
#include "granular/compare/stats/correlations.hpp"
#include "granular/compare/stats/distribution.hpp"
#include "granular/compare/stats/sonine_stats.hpp"
#include "sampling.hpp"

using namespace granular;

namespace {
constexpr double inf = std::numeric_limits<double>::infinity();
constexpr double not_a_number = std::numeric_limits<double>::quiet_NaN();

std::vector<double> radial(const compare::CorrelationAccumulator& acc) {
  std::vector<double> g;
  for (const auto& b : acc.radial_distribution()) g.push_back(b.value.value);
  return g;
}
}  // namespace

// Item 1: boxes 21, 23, 25.5 and 27 crashed (the cell index of NaN is
// garbage), box 20 moved g(r) at contact from 1.03 to 1.17 silently.
// Correlations: a non-finite position is refused, not binned
TEST_CASE("Correlations: a non-finite position is refused", "[compare][reliability]") {
  for (double L : {20.0, 21.0, 23.0, 25.5, 27.0})
    for (double bad : {inf, -inf, not_a_number})
      for (int component : {0, 1, 2}) {
        INFO("L = " << L << ", bad = " << bad << ", component " << component);
        std::mt19937_64 rng(7);
        auto p = test::uniform_positions(400, L, rng);
        const auto v = test::maxwell_sample(400, 1.0, rng);
        p[123][component] = bad;
        compare::CorrelationAccumulator acc({.box = L, .r_max = 8.0});
        CHECK_THROWS_AS(acc.add(p, v), std::invalid_argument);
        CHECK(acc.snapshots() == 0);  // the refused snapshot is not counted
      }
}

// Positions on any periodic image (and a tiny negative one, whose remainder
// plus L rounds to L) are binned as the same positions wrapped by hand.
// Correlations: positions on other images give the same bins
TEST_CASE("Correlations: periodic images give the same bins", "[compare][reliability]") {
  const double L = 21.0;
  std::mt19937_64 rng(11);
  auto p = test::uniform_positions(600, L, rng);
  const auto v = test::maxwell_sample(600, 1.0, rng);
  p[0] = {0.0, 0.5, 0.5};
  p[1] = {1.2, 0.5, 0.5};
  auto shifted = p;
  for (std::size_t i = 2; i < shifted.size(); ++i)
    for (int c = 0; c < 3; ++c) shifted[i][c] += (i % 2 ? 3.0 : -5.0) * L;
  shifted[0][0] = -1e-17;  // wraps to 0 (within rounding), not to L
  compare::CorrelationAccumulator a({.box = L, .r_max = 8.0}), b({.box = L, .r_max = 8.0});
  a.add(p, v);
  b.add(shifted, v);
  CHECK(radial(a) == radial(b));
}

// Item 14: every bin became NaN; sonine() already refused the same sample.
// Correlations: velocities without a finite temperature are refused
TEST_CASE("Correlations: velocities without finite T refused", "[compare][reliability]") {
  const double L = 21.0;
  std::mt19937_64 rng(3);
  const auto p = test::uniform_positions(300, L, rng);
  const auto good = test::maxwell_sample(300, 1.0, rng);
  std::vector<std::vector<std::array<double, 3>>> bad(3, good);
  bad[0][5][1] = not_a_number;
  bad[1][5][2] = inf;
  for (auto& x : bad[2]) x = {0.1, 0.2, 0.3};  // zero temperature (up to rounding of the mean)
  for (const auto& v : bad) {
    compare::CorrelationAccumulator acc({.box = L, .r_max = 8.0});
    CHECK_THROWS_AS(acc.add(p, v), std::invalid_argument);
    CHECK_THROWS_AS(compare::sonine_statistics(v), std::invalid_argument);
    CHECK(acc.snapshots() == 0);
  }
}

// Item 13: the conversion of x / w to size_t is undefined beyond its range;
// 1e18, 1e300 and inf fell into bin 0.
// Speed histogram: huge and infinite speeds go to the overflow
TEST_CASE("Speed histogram: huge and inf speeds overflow", "[compare][reliability]") {
  compare::SpeedHistogram h(0.1, 6.0);
  const std::vector<double> c{0.05, 5.95, 6.0, 1e17, 1e18, 1e19, 1e300, inf};
  h.add(c);
  CHECK(h.total() == c.size());
  CHECK(h.count(0) == 1);
  CHECK(h.count(h.bins() - 1) == 1);
  CHECK(h.overflow() == 6);
}

// Item 13: an add that throws on a NaN kept the counts before it but not the
// total, so the fractions then summed to 2.
TEST_CASE("Speed histogram: a refused add counts nothing", "[compare][reliability]") {
  compare::SpeedHistogram h(0.1, 6.0);
  h.add(std::vector<double>{0.5, 1.5});
  CHECK_THROWS_AS(h.add(std::vector<double>{0.5, 1.0, not_a_number, 2.0}), std::invalid_argument);
  CHECK_THROWS_AS(h.add(std::vector<double>{0.5, -1.0}), std::invalid_argument);
  CHECK(h.total() == 2);
  double sum = 0;
  for (const auto& b : compare::distribution_table(h)) sum += b.fraction;
  CHECK(sum + static_cast<double>(h.overflow()) / static_cast<double>(h.total()) == Approx(1.0));
}

// Item 15: [1e308, -1e308] x 20 gave NaN +- 0 (the Welford difference
// overflows). The fix scales by a power of two, which is exact, so a series
// scaled into the overflow range must give exactly the scaled estimates.
// Batch series: values near the double range give exact estimates
TEST_CASE("Batch series: values near the double range exact", "[compare][reliability]") {
  compare::BatchSeries alt;
  for (int i = 0; i < 20; ++i) alt.add(1e308), alt.add(-1e308);
  const auto naive = alt.naive_estimate();
  CHECK(std::abs(naive.value) < 1e-12 * 1e308);  // 0 but for the rounding of the running mean
  // s = 1e308 sqrt(40/39), SE = s / sqrt(40) = 1e308 / sqrt(39).
  CHECK(naive.standard_error == Approx(1e308 / std::sqrt(39.0)).epsilon(1e-12));
  const auto batch = alt.estimate();
  CHECK(batch.value == naive.value);
  CHECK(std::isfinite(batch.standard_error));
  CHECK(std::isfinite(alt.autocorrelation_time()));

  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  compare::BatchSeries small, big;
  double x = 0;
  for (int i = 0; i < 200; ++i) {
    x = 0.9 * x + g(rng);  // AR(1): correlated, so batching is in use
    small.add(x);
    big.add(std::ldexp(x, 1020));  // ~1e307: squares and sums overflow
  }
  REQUIRE(small.batch_length() > 1);
  CHECK(big.batch_length() == small.batch_length());
  CHECK(big.autocorrelation_time() == small.autocorrelation_time());
  for (const auto& [e_big, e_small] : {std::pair{big.estimate(), small.estimate()},
                                       std::pair{big.naive_estimate(), small.naive_estimate()}}) {
    CHECK(e_big.value == std::ldexp(e_small.value, 1020));
    CHECK(e_big.standard_error == std::ldexp(e_small.standard_error, 1020));
  }
}

// Item 15: a given temperature of 1e-300 gave a2 = inf.
TEST_CASE("Sonine: a temperature whose moments overflow is refused", "[compare][reliability]") {
  std::mt19937_64 rng(9);
  const auto v = test::maxwell_sample(1000, 1.0, rng);
  CHECK_THROWS_AS(compare::sonine_statistics(v, {.max_order = 2, .temperature = 1e-300}),
                  std::invalid_argument);
  const auto ok = compare::sonine_statistics(v, {.max_order = 2, .temperature = 0.5});
  CHECK(std::isfinite(ok.a_projection[1]));
}

// Item 15: ten identical velocities gave a2 = -0.4 from T = 1e-33, the
// rounding noise of their mean. A sample whose spread is resolved passes,
// even with a drift a million times its thermal speed.
TEST_CASE("Sonine: an own temperature of rounding noise is refused", "[compare][reliability]") {
  std::vector<std::array<double, 3>> same(10, {0.1, 0.2, 0.3});
  CHECK_THROWS_AS(compare::sonine_statistics(same), std::invalid_argument);
  CHECK_THROWS_AS(compare::thermal_mean_and_temperature(same), std::invalid_argument);
  // With a given temperature the sample needs no spread of its own.
  CHECK(
      std::isfinite(compare::sonine_statistics(same, {.max_order = 2, .temperature = 1.0}).a_projection[1]));
  same[3][0] = not_a_number;
  CHECK_THROWS_AS(compare::sonine_statistics(same, {.max_order = 2, .temperature = 1.0}),
                  std::invalid_argument);

  std::mt19937_64 rng(13);
  auto drift = test::maxwell_sample(1000, 1.0, rng);
  for (auto& x : drift) x[0] += 1e6;
  const auto s = compare::sonine_statistics(drift, {.max_order = 2});
  CHECK(s.temperature == Approx(1.0).epsilon(0.1));  // 1000 samples: SE of T ~ 4.5 %
}
