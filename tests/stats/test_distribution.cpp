// Speed histogram, g(c) and the normalised tail on Maxwell-Boltzmann samples.
#include <gsl/gsl_integration.h>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>

#include "granular/compare/stats/distribution.hpp"
#include "granular/compare/stats/sonine_stats.hpp"
#include "sampling.hpp"

using namespace granular;

TEST_CASE("Maxwell speed CDF matches quadrature of f_MB", "[compare][distribution]") {
  gsl_integration_workspace* w = gsl_integration_workspace_alloc(1000);
  for (double c : {0.1, 0.5, 1.0, 2.0, 3.5}) {
    auto f = [](double x, void*) { return 4.0 / std::sqrt(std::numbers::pi) * x * x * std::exp(-x * x); };
    gsl_function gf{f, nullptr};
    double r = 0, err = 0;
    gsl_integration_qag(&gf, 0.0, c, 1e-15, 1e-13, 1000, GSL_INTEG_GAUSS61, w, &r, &err);
    CHECK(compare::maxwell_speed_cdf(c) == Approx(r).epsilon(1e-12));
  }
  gsl_integration_workspace_free(w);
  CHECK(compare::maxwell_speed_cdf(0.0) == 0.0);
  CHECK(compare::maxwell_speed_cdf(10.0) == Approx(1.0).epsilon(1e-15));
}

// g(c) of a Maxwell-Boltzmann sample is zero within 4 SE in every populated bin.
TEST_CASE("g(c) of a Maxwell-Boltzmann sample is zero within 4 SE per bin", "[compare][distribution]") {
  std::mt19937_64 rng(99);
  compare::SpeedHistogram h(0.1, 4.0);
  for (int snap = 0; snap < 5; ++snap) {
    const auto v = test::maxwell_sample(40000, 1.0, rng);
    const auto s = compare::sonine_statistics(v, {.max_order = 2});
    std::vector<double> c(v.size());
    compare::scaled_speeds(v, s.mean_velocity, s.temperature, c);
    h.add(c);
  }
  REQUIRE(h.bins() == 40);
  CHECK(h.total() == 200000);
  const auto rows = compare::distribution_table(h);
  double frac = 0;
  for (const auto& b : rows) {
    frac += b.fraction;
    if (h.count(static_cast<std::size_t>(std::lround(b.c_lo / 0.1))) < 100) continue;
    INFO("c = " << b.c_mid << ": g = " << b.g << " +- " << b.g_se);
    CHECK(std::abs(b.g) <= 4.0 * b.g_se);
    // tail and its Maxwellian value agree within the same relative error
    CHECK(std::abs(b.tail / b.tail_mb - 1.0) <= 4.0 * b.g_se);
    CHECK(b.f_mb > 0);
  }
  CHECK(frac + static_cast<double>(h.overflow()) / h.total() == Approx(1.0).epsilon(1e-12));
  // The MB tail value is close to exp(-c^2) at the bin centre for narrow bins.
  CHECK(rows[20].tail_mb == Approx(std::exp(-rows[20].c_mid * rows[20].c_mid)).epsilon(0.01));
}

TEST_CASE("g(c) detects a Sonine deviation of the expected shape", "[compare][distribution]") {
  // For f = f_MB (1 + a S_2) the exact bin value is
  //   g = a * int_bin f_MB S_2(c^2) dc / int_bin f_MB dc,
  // computed here by quadrature; the measured g must agree within 4 SE.
  std::mt19937_64 rng(5);
  const double a = 0.3;
  compare::SpeedHistogram h(0.1, 4.0);
  const auto v = test::sonine2_sample(400000, 1.0, a, rng);
  std::vector<double> c(v.size());
  // Scale with the known temperature (T = 1, mean 0) so the shape is exact.
  compare::scaled_speeds(v, {0, 0, 0}, 1.0, c);
  h.add(c);
  const auto rows = compare::distribution_table(h);
  gsl_integration_workspace* w = gsl_integration_workspace_alloc(1000);
  auto integrate = [&](double lo, double hi, bool weighted) {
    auto f = [](double x, void* p) {
      const double mb = 4.0 / std::sqrt(std::numbers::pi) * x * x * std::exp(-x * x);
      return *static_cast<bool*>(p) ? mb * granular::theory::sonine(2, x * x) : mb;
    };
    gsl_function gf{f, &weighted};
    double r = 0, err = 0;
    gsl_integration_qag(&gf, lo, hi, 1e-15, 1e-12, 1000, GSL_INTEG_GAUSS61, w, &r, &err);
    return r;
  };
  for (int k : {3, 8, 15, 22}) {
    const auto& b = rows[k];
    const double expected = a * integrate(b.c_lo, b.c_hi, true) / integrate(b.c_lo, b.c_hi, false);
    INFO("c = " << b.c_mid << ": g = " << b.g << " +- " << b.g_se << ", expected " << expected);
    CHECK(std::abs(b.g - expected) <= 4.0 * b.g_se);
    CHECK(std::abs(expected) > 4.0 * b.g_se);  // the deviation is resolved
  }
  gsl_integration_workspace_free(w);
}

TEST_CASE("Histogram binning, overflow, merging and errors", "[compare][distribution]") {
  compare::SpeedHistogram h(0.5, 2.0);
  CHECK(h.bins() == 4);
  const std::vector<double> c = {0.0, 0.49, 0.5, 1.99, 2.0, 7.0};
  h.add(c);
  CHECK(h.count(0) == 2);
  CHECK(h.count(1) == 1);
  CHECK(h.count(3) == 1);
  CHECK(h.overflow() == 2);
  compare::SpeedHistogram g(0.5, 2.0);
  g.add(c);
  h.merge(g);
  CHECK(h.count(0) == 4);
  CHECK(h.total() == 12);
  compare::SpeedHistogram other(0.1, 2.0);
  CHECK_THROWS_AS(h.merge(other), std::invalid_argument);
  CHECK_THROWS_AS(compare::SpeedHistogram(0.0), std::invalid_argument);
  const std::vector<double> bad = {-1.0};
  CHECK_THROWS_AS(h.add(bad), std::invalid_argument);
}
