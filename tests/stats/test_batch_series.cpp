// compare::BatchSeries (the runner's standard error over snapshots) on
// synthetic series with a known variance of the mean: independent Gaussians
// and an AR(1) process x_t = phi x_{t-1} + sqrt(1 - phi^2) G, whose mean has
// variance (1/n)(1 + phi)/(1 - phi) for n >> 1/(1 - phi): nine times the
// naive s^2/n at phi = 0.8.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "granular/compare/stats/batch_means.hpp"

using granular::compare::BatchMeans;
using granular::compare::BatchSeries;

namespace {
double chi2_z(double x, double k) {  // Wilson-Hilferty normal deviate of chi^2(k)
  const double h = 2.0 / (9.0 * k);
  return (std::cbrt(x / k) - (1.0 - h)) / std::sqrt(h);
}

struct Calibration {
  double z = 0, z_naive = 0;
  int within = 0;
};

// R replicas of n values; the true mean is 0.
Calibration calibrate(double phi, int n, int R, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g;
  BatchMeans means;
  double se2 = 0, se2_naive = 0;
  Calibration c;
  for (int r = 0; r < R; ++r) {
    BatchSeries s;
    double x = g(rng);  // stationary start
    for (int t = 0; t < n; ++t) {
      s.add(x);
      x = phi * x + std::sqrt(1 - phi * phi) * g(rng);
    }
    const auto e = s.estimate();
    means.add(e.value);
    se2 += e.standard_error * e.standard_error / R;
    se2_naive += s.naive_estimate().standard_error * s.naive_estimate().standard_error / R;
    c.within += std::abs(e.value) < 2 * e.standard_error;
  }
  c.z = chi2_z((R - 1) * means.variance() / se2, R - 1);
  c.z_naive = chi2_z((R - 1) * means.variance() / se2_naive, R - 1);
  return c;
}
}  // namespace

// BatchSeries: calibrated standard errors for independent and for correlated values.
TEST_CASE("BatchSeries: calibrated SEs, independent and correlated values", "[compare][batch]") {
  // R = 400 replicas: the chi-square test (spread of the means against the
  // mean reported SE^2, 4 normal deviates) misses an SE error below ~15 %;
  // the binomial test (fraction within 2 SE, sd sqrt(R 0.95 0.05) = 4.4)
  // misses a coverage below 95 % by less than ~4 %.
  const int R = 400;
  SECTION("independent values: the batch SE is the naive SE, and calibrated") {
    const Calibration c = calibrate(0.0, 128, R, 1);
    INFO("z = " << c.z << ", within 2 SE: " << c.within);
    CHECK(std::abs(c.z) < 4);
    CHECK(c.within >= 0.95 * R - 4 * std::sqrt(R * 0.95 * 0.05));
  }
  SECTION("AR(1), phi = 0.8 (correlation time 9 values): batches calibrated, the naive SE 3x too small") {
    const Calibration c = calibrate(0.8, 1024, R, 2);
    INFO("z = " << c.z << ", naive z = " << c.z_naive << ", within 2 SE: " << c.within);
    CHECK(std::abs(c.z) < 4);
    CHECK(c.within >= 0.95 * R - 4 * std::sqrt(R * 0.95 * 0.05));
    CHECK(c.z_naive > 20);
  }
  SECTION("fewer than 16 values: no batching") {
    BatchSeries s;
    for (double x : {1.0, 2.0, 3.0, 4.0}) s.add(x);
    CHECK(s.batch_length() == 1);
    CHECK(s.estimate().value == 2.5);
    CHECK(s.estimate().standard_error == Approx(std::sqrt(5.0 / 3.0) / 2).epsilon(1e-15));
  }
}
