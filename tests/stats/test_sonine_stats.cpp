// Sonine estimators of compare/: projection and moment recursion on samples
// with known a_k. Every statistical assertion uses a fixed seed and a
// tolerance of 4 standard errors, the standard error estimated from the
// spread of independent batches (BatchMeans), as the reports do.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>

#include "granular/compare/stats/batch_means.hpp"
#include "granular/compare/stats/sonine_stats.hpp"
#include "granular/theory/sonine.hpp"
#include "sampling.hpp"

using namespace granular;
using compare::BatchMeansVector;
using compare::SonineOptions;
using compare::VelocityView;

namespace {
constexpr int K = 6;

// Rounding bound for the difference of the two estimators of a_k: both are
// sums of N terms of size up to ~ max <c^{2k}>/M_k times binomials 2^k.
double rounding_bound(const compare::SonineSample& s, int k) {
  const double eps = std::numeric_limits<double>::epsilon();
  return 256.0 * eps * std::pow(2.0, k) * (1.0 + s.moments[k] / theory::maxwell_moment(k));
}
}  // namespace

// Maxwell-Boltzmann sample: every a_k within 4 SE of 0, estimators agree.
TEST_CASE("Maxwell-Boltzmann sample: every a_k within 4 SE of 0", "[compare][sonine]") {
  std::mt19937_64 rng(20261213);
  BatchMeansVector proj(K);
  const int batches = 40;
  for (int b = 0; b < batches; ++b) {
    const auto v = test::maxwell_sample(20000, 1.7, rng);
    const auto s = compare::sonine_statistics(v, {.max_order = K});
    // Own temperature: <c^2> = 3/2 and a_1 = 0 to rounding.
    CHECK(std::abs(s.a_projection[0]) < 1e-13);
    CHECK(s.moments[1] == Approx(1.5).epsilon(1e-13));
    CHECK(s.scaling_temperature == s.temperature);
    for (int k = 1; k <= K; ++k)
      CHECK(std::abs(s.a_projection[k - 1] - s.a_recursion[k - 1]) <= rounding_bound(s, k));
    proj.add(s.a_projection);
  }
  const auto est = proj.estimates();
  for (int k = 2; k <= K; ++k) {
    INFO("k = " << k << ": a_k = " << est[k - 1].value << " +- " << est[k - 1].standard_error);
    CHECK(est[k - 1].samples == static_cast<std::size_t>(batches));
    CHECK(std::abs(est[k - 1].value) <= 4.0 * est[k - 1].standard_error);
    CHECK(est[k - 1].standard_error > 0);
  }
}

TEST_CASE("Sample from f_MB (1 + a S_2) recovers a to its standard error", "[compare][sonine]") {
  const double a = 0.12;
  std::mt19937_64 rng(7);
  BatchMeansVector proj(K);
  for (int b = 0; b < 40; ++b) {
    const auto v = test::sonine2_sample(20000, 0.3, a, rng);
    const auto s = compare::sonine_statistics(v, {.max_order = K});
    for (int k = 1; k <= K; ++k)
      CHECK(std::abs(s.a_projection[k - 1] - s.a_recursion[k - 1]) <= rounding_bound(s, k));
    proj.add(s.a_projection);
  }
  const auto est = proj.estimates();
  INFO("a2 = " << est[1].value << " +- " << est[1].standard_error);
  CHECK(std::abs(est[1].value - a) <= 4.0 * est[1].standard_error);
  // The test has power: a = 0.12 is many standard errors from 0.
  CHECK(est[1].value > 10.0 * est[1].standard_error);
  for (int k = 3; k <= K; ++k) {
    INFO("k = " << k << ": a_k = " << est[k - 1].value << " +- " << est[k - 1].standard_error);
    CHECK(std::abs(est[k - 1].value) <= 4.0 * est[k - 1].standard_error);
  }
}

TEST_CASE("A given scaling temperature shows up as a_1 = 1 - T_sample/T", "[compare][sonine]") {
  std::mt19937_64 rng(3);
  const auto v = test::maxwell_sample(5000, 1.0, rng);
  const auto own = compare::sonine_statistics(v, {.max_order = 3});
  const double Tgiven = 1.25;
  const auto s = compare::sonine_statistics(v, {.max_order = 3, .temperature = Tgiven});
  CHECK(s.scaling_temperature == Tgiven);
  CHECK(s.temperature == own.temperature);
  CHECK(s.a_projection[0] == Approx(1.0 - own.temperature / Tgiven).epsilon(1e-12));
  CHECK(s.a_recursion[0] == Approx(s.a_projection[0]).epsilon(1e-12));
}

// Views over array-of-structs and struct-of-arrays give identical statistics.
TEST_CASE("AoS and SoA views give identical statistics", "[compare][sonine]") {
  std::mt19937_64 rng(11);
  const auto v = test::maxwell_sample(1000, 2.0, rng);
  std::vector<double> x, y, z;
  for (const auto& p : v) {
    x.push_back(p[0]);
    y.push_back(p[1]);
    z.push_back(p[2]);
  }
  const auto a = compare::sonine_statistics(VelocityView(v), {.max_order = 4});
  const auto b =
      compare::sonine_statistics(VelocityView(x.data(), y.data(), z.data(), x.size()), {.max_order = 4});
  const auto c = compare::sonine_statistics(VelocityView::interleaved(&v[0][0], v.size()), {.max_order = 4});
  CHECK(a.a_projection == b.a_projection);
  CHECK(a.a_projection == c.a_projection);
  CHECK(a.mean_velocity == b.mean_velocity);
  std::vector<double> speeds(v.size());
  compare::scaled_speeds(v, a.mean_velocity, a.temperature, speeds);
  double sum = 0;
  for (double s : speeds) sum += s * s;
  CHECK(sum / speeds.size() == Approx(1.5).epsilon(1e-13));
}

TEST_CASE("Mean velocity and temperature of a drifting sample", "[compare][sonine]") {
  std::vector<std::array<double, 3>> v = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}};
  for (auto& p : v) p[2] += 5.0;  // drift along z
  const auto mt = compare::mean_and_temperature(v);
  CHECK(mt.mean_velocity[2] == 5.0);
  CHECK(mt.temperature == Approx(4.0 / 12.0).epsilon(1e-15));
}

TEST_CASE("Statistics reject empty samples and bad orders", "[compare][sonine][errors]") {
  std::vector<std::array<double, 3>> none;
  CHECK_THROWS_AS(compare::sonine_statistics(none), std::invalid_argument);
  std::vector<std::array<double, 3>> one = {{1, 2, 3}, {0, 0, 0}};
  CHECK_THROWS_AS(compare::sonine_statistics(one, {.max_order = 0}), std::invalid_argument);
  CHECK_THROWS_AS(compare::sonine_statistics(one, {.max_order = 2, .temperature = -1.0}),
                  std::invalid_argument);
}

TEST_CASE("Batch means: mean, standard error and merging", "[compare][batch]") {
  compare::BatchMeans a, b, all;
  const double xs[] = {1.0, 2.0, 4.0, 8.0, 16.0, 3.0};
  for (int i = 0; i < 6; ++i) {
    (i < 3 ? a : b).add(xs[i]);
    all.add(xs[i]);
  }
  // mean 34/6; sample variance sum (x - mean)^2 / 5
  const double mean = 34.0 / 6.0;
  double ss = 0;
  for (double x : xs) ss += (x - mean) * (x - mean);
  CHECK(all.mean() == Approx(mean).epsilon(1e-15));
  CHECK(all.variance() == Approx(ss / 5).epsilon(1e-14));
  CHECK(all.estimate().standard_error == Approx(std::sqrt(ss / 5 / 6)).epsilon(1e-14));
  a.merge(b);
  CHECK(a.count() == 6);
  CHECK(a.mean() == Approx(all.mean()).epsilon(1e-15));
  CHECK(a.variance() == Approx(all.variance()).epsilon(1e-14));
  compare::BatchMeans single;
  single.add(1.0);
  CHECK(std::isnan(single.estimate().standard_error));
}
