#pragma once
// Is the sampled run a steady state? A trend of T across the snapshots
// beyond its standard error means it is not (e.g. a TC-model tc too large for
// the collision time, where the gas heats without bound). Shared by MD and
// DSMC, in the runner and in the `md` and `dsmc` commands.
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>

namespace granular::compare {

/// The run has no steady state; the CLI prints what() and exits with code 3.
class NoSteadyState : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Significance threshold of the slope (see drift_test for the false-alarm rate).
inline constexpr double drift_significance = 1e-3;
/// The least fitted change of T over the run, relative to its mean, that counts as a drift.
inline constexpr double drift_min_change = 0.1;

struct DriftTest {
  std::size_t snapshots = 0;
  double mean = 0;               ///< mean of the series
  double slope = 0;              ///< least-squares slope per snapshot
  double slope_se = 0;           ///< its standard error, corrected for lag-1 autocorrelation
  double lag1 = 0;               ///< lag-1 autocorrelation of the residuals, clamped to [0, 0.99]
  double dof = 0;                ///< effective degrees of freedom n_eff - 3
  double t = 0;                  ///< slope / slope_se
  double p_value = 1;            ///< two-sided, Student t with dof degrees of freedom
  double change = 0;             ///< fitted change over the run, slope (n - 1)
  double min_change = 0;         ///< the least |change| that counts as a drift
  bool drifting = false;         ///< p_value < drift_significance and |change| > min_change
  std::string describe() const;  ///< one line: slope, SE, t, p, first and last fitted T
};

/// Fewer snapshots cannot show a trend: drift_test never fires.
inline constexpr std::size_t min_drift_snapshots = 6;

/// Least-squares trend of x (T of each snapshot of N = `particles`
/// particles) against snapshot index k = 0..n-1. It is a drift when both
///  - the slope is significant: the noise is estimated from the residuals of
///    a quadratic fit (so that a smooth, curved heating is not taken for
///    autocorrelated noise), with the effective sample size
///    n_eff = n (1 - r1) / (1 + r1) of an AR(1) series, r1 the lag-1
///    autocorrelation of those residuals (Santer et al., J. Geophys. Res.
///    105, 7337 (2000), eqs. 3-6); t = slope / slope_se against Student's t
///    with n_eff - 3 degrees of freedom, p < 1e-3. For independent snapshots
///    that alone fires about once in 10^3 runs, and few snapshots with
///    strong correlation (e near 1, short intervals) defeat the estimate of
///    r1 (measured at p < 1e-4: 5 % at n = 20, r = 0.9), hence
///  - the fitted change over the run is large: beyond 10 % of the mean and
///    beyond 15 sqrt(2/(3N)) of it, 15 standard deviations of one
///    Maxwellian snapshot's T. With both, a true steady state fires far
///    less often than once in 10^4 runs: tests/stats/test_steady_state.cpp
///    finds no alarm in 960000 AR(1) series (N = 100 to 1e5, 10 to 100
///    snapshots, r up to 0.95, T fluctuations twice the Maxwellian ones;
///    with the factor 10 instead of 15 such series fired at ~5e-4).
/// The slope is also tested as the mean of the increments x_{k+1} - x_k
/// against their spread (Student t, n - 2 degrees of freedom): a gas that
/// heats as a random walk with drift (each interval adds an independent
/// increment, as under a TC model with tc too large) leaves residuals so
/// correlated that n_eff has almost no degrees of freedom left. The more
/// significant of the two tests counts, its p doubled (Bonferroni).
/// The change is what matters physically: a drift of less than 10 % of T
/// over the run is not reported. Fewer than min_drift_snapshots snapshots
/// cannot show a trend: never drifting.
DriftTest drift_test(std::span<const double> x, std::uint64_t particles);

}  // namespace granular::compare
