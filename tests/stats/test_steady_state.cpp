// The steady-state (drift) test of granular/compare/stats/steady_state.hpp: its false-alarm
// rate on stationary series and its power on a heating one.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <vector>

#include "granular/compare/stats/steady_state.hpp"

using granular::compare::drift_test;

namespace {
// AR(1) Gaussian series T_k = 5 (1 + s v_k), v_k = rho v_{k-1} + sqrt(1 - rho^2) z_k
// (unit variance, started in the stationary distribution): s is the relative
// standard deviation of one snapshot's T.
std::vector<double> ar1(std::mt19937_64& rng, std::size_t n, double rho, double s) {
  std::normal_distribution<double> z;
  std::vector<double> x(n);
  double v = z(rng);
  for (auto& xk : x) {
    xk = 5.0 * (1 + s * v);
    v = rho * v + std::sqrt(1 - rho * rho) * z(rng);
  }
  return x;
}
// Relative standard deviation of the T of one Maxwellian snapshot of N particles.
double maxwellian_sd(double N) { return std::sqrt(2.0 / (3.0 * N)); }
}  // namespace

TEST_CASE("Drift test: a stationary series rarely fires", "[compare][steady_state]") {
  // Claim (steady_state.hpp): a false-alarm rate below 1e-4 for lag-1
  // correlations up to 0.95, with T fluctuations up to twice those of a
  // Maxwellian snapshot of N particles (N >= 100, where T is near Gaussian). With M series the alarms are ~
  // Poisson(M rate): the check allows the mean of that bound plus 4 of its standard deviations (2 + 4 sqrt(2)
  // = 7.7), so it fails if the true rate exceeds ~4e-4.
  std::mt19937_64 rng(20261218);
  const int M = 20000;
  const double bound = 1e-4 * M + 4 * std::sqrt(1e-4 * M);
  for (std::uint64_t N : {100, 2000, 100000})
    for (std::size_t n : {10, 20, 50, 100})
      for (double rho : {0.0, 0.5, 0.9, 0.95}) {
        int alarms = 0;
        for (int m = 0; m < M; ++m)
          alarms += drift_test(ar1(rng, n, rho, 2 * maxwellian_sd(double(N))), N).drifting;
        INFO("N = " << N << ", n = " << n << ", rho = " << rho << ": " << alarms << " alarms in " << M);
        CHECK(alarms <= bound);
      }
}

TEST_CASE("Drift test: a heating series fires, short and constant ones do not", "[compare][steady_state]") {
  std::mt19937_64 rng(7);
  // N = 2000: the least change that counts is 15 sqrt(2/(3N)) = 27 % of T.
  // T rising linearly by 60 % of its mean over 20 snapshots (noise of a
  // Maxwellian snapshot) is found in every series: the change is 33 noise
  // standard deviations, the test's t far above its threshold.
  const std::uint64_t N = 2000;
  int found = 0;
  for (int m = 0; m < 200; ++m) {
    auto x = ar1(rng, 20, 0.0, maxwellian_sd(N));
    for (std::size_t k = 0; k < x.size(); ++k) x[k] += 3.0 * double(k) / 19.0;
    const auto d = drift_test(x, N);
    if (!d.drifting) UNSCOPED_INFO("missed: " << d.describe() << ", lag1 " << d.lag1);
    found += d.drifting;
  }
  CHECK(found == 200);
  // A curved, accelerating heating (the TC-model runaway of issue 17: T
  // 6 -> 17 in 20 snapshots, noise 3 %) is found although a linear fit
  // leaves correlated residuals.
  {
    std::vector<double> x;
    std::normal_distribution<double> z;
    for (int k = 0; k < 20; ++k) x.push_back(6.0 * std::exp(0.055 * k) * (1 + 0.03 * z(rng)));
    const auto d = drift_test(x, N);
    INFO(d.describe());
    CHECK(d.drifting);
  }
  // Heating as a random walk with drift, T_k = 12 + sum of k increments of
  // mean 1.8 and SD 1 (the TC-model runaway of granular compare at
  // e = 0.5, nu = 0.2, N = 500, tc = 0.5: T 12 -> 47 in 20 snapshots). The
  // residuals of any smooth fit stay correlated (lag-1 often > 0.67, so
  // n_eff <= 4); the increments' t is ~1.8 sqrt(19) = 7.8, far above the
  // threshold (~4.0 at 18 degrees of freedom): every series must be found.
  {
    std::normal_distribution<double> z;
    int walks = 0;
    for (int m = 0; m < 200; ++m) {
      std::vector<double> x{12.0};
      for (int k = 1; k < 20; ++k) x.push_back(x.back() + 1.8 + z(rng));
      const auto d = drift_test(x, 500);
      if (!d.drifting) UNSCOPED_INFO("missed: " << d.describe() << ", lag1 " << d.lag1);
      walks += d.drifting;
    }
    CHECK(walks == 200);
  }
  // A significant but small trend (5 % of T over the run) is not a drift.
  {
    std::vector<double> x;
    for (int k = 0; k < 50; ++k) x.push_back(5.0 * (1 + 0.05 * k / 49.0) + 1e-4 * ((k * 7) % 3));
    const auto d = drift_test(x, N);
    INFO(d.describe());
    CHECK(d.p_value < granular::compare::drift_significance);
    CHECK_FALSE(d.drifting);
  }
  // Too few snapshots to tell, and an exactly constant series.
  CHECK_FALSE(drift_test(std::vector<double>{1, 2, 3, 4, 5}, N).drifting);
  CHECK_FALSE(drift_test(std::vector<double>(30, 1.5), N).drifting);
}
