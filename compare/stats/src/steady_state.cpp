#include "granular/compare/stats/steady_state.hpp"

#include <gsl/gsl_cdf.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace granular::compare {

DriftTest drift_test(std::span<const double> x, std::uint64_t particles) {
  DriftTest d;
  const std::size_t n = x.size();
  d.snapshots = n;
  if (n == 0) return d;
  double mean = 0;
  for (double v : x) mean += v;
  mean /= double(n);
  d.mean = mean;
  if (n < min_drift_snapshots) return d;
  // Orthogonal polynomials on k = 0..n-1: p1 = k - kbar, p2 = p1^2 - Sxx/n
  // (orthogonal to 1 and p1 on the symmetric grid).
  const double kbar = 0.5 * double(n - 1);
  double sxx = 0;
  for (std::size_t k = 0; k < n; ++k) sxx += (double(k) - kbar) * (double(k) - kbar);
  double s1 = 0, s2 = 0, s22 = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double p1 = double(k) - kbar, p2 = p1 * p1 - sxx / double(n);
    s1 += p1 * (x[k] - mean);
    s2 += p2 * (x[k] - mean);
    s22 += p2 * p2;
  }
  d.slope = s1 / sxx;
  const double curvature = s2 / s22;
  // The noise (its variance and lag-1 autocorrelation) from the residuals of
  // the quadratic fit: a smooth trend (T heating without bound) then does not
  // pass for autocorrelated noise, which would hide it.
  double rss = 0, lag = 0, prev = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double p1 = double(k) - kbar, p2 = p1 * p1 - sxx / double(n);
    const double r = x[k] - mean - d.slope * p1 - curvature * p2;
    rss += r * r;
    if (k > 0) lag += r * prev;
    prev = r;
  }
  d.lag1 = rss > 0 ? std::clamp(lag / rss, 0.0, 0.99) : 0.0;
  const double n_eff = double(n) * (1 - d.lag1) / (1 + d.lag1);
  if (!(rss > 0)) return d;
  // Two tests of the slope, the more significant one counts (Bonferroni: its
  // p doubled). (a) The least-squares slope against the quadratic fit's
  // residuals with n_eff - 3 degrees of freedom (needs n_eff > 4). (b) The
  // mean of the increments x_{k+1} - x_k against their spread, Student t
  // with n - 2 degrees of freedom: the test for a gas that heats as a random
  // walk with drift, each interval adding an independent increment (a TC
  // model with tc too large), whose residuals of any smooth fit stay so
  // correlated that (a) has almost no degrees of freedom left.
  double best_p = 2.0;
  if (n_eff > 4) {
    const double dof = n_eff - 3, se = std::sqrt(rss / dof / sxx), t = d.slope / se;
    const double p = std::isfinite(t) ? 2 * gsl_cdf_tdist_Q(std::abs(t), dof) : 2.0;
    if (p < best_p) best_p = p, d.dof = dof, d.slope_se = se, d.t = t;
  }
  {
    const double inc_mean = (x[n - 1] - x[0]) / double(n - 1);
    double inc_ss = 0;
    for (std::size_t k = 0; k + 1 < n; ++k)
      inc_ss += (x[k + 1] - x[k] - inc_mean) * (x[k + 1] - x[k] - inc_mean);
    const double dof = double(n) - 2, se = std::sqrt(inc_ss / dof / double(n - 1)), t = inc_mean / se;
    const double p = inc_ss > 0 && std::isfinite(t) ? 2 * gsl_cdf_tdist_Q(std::abs(t), dof) : 2.0;
    if (p < best_p) best_p = p, d.dof = dof, d.slope_se = se, d.t = t;
  }
  if (!(best_p <= 1)) return d;
  d.p_value = std::min(1.0, 2 * best_p);
  // The fitted change over the run must also be large: beyond
  // drift_min_change of the mean and beyond 15 standard deviations of the T
  // of one Maxwellian snapshot of N particles, sqrt(2 / (3N)) T (the
  // variance of a chi^2 with 3N degrees of freedom over 3N), which a
  // stationary series, however correlated, does not reach by chance.
  d.change = d.slope * double(n - 1);
  d.min_change =
      std::abs(mean) *
      std::max(drift_min_change, particles > 0 ? 15 * std::sqrt(2.0 / (3.0 * double(particles))) : 0.0);
  d.drifting = d.p_value < drift_significance && std::abs(d.change) > d.min_change;
  return d;
}

std::string DriftTest::describe() const {
  std::ostringstream os;
  os.precision(3);
  const double first = mean - slope * 0.5 * double(snapshots - 1);
  const double last = mean + slope * 0.5 * double(snapshots - 1);
  os << "T drifts from " << first << " to " << last << " over " << snapshots << " snapshots (slope " << slope
     << " +- " << slope_se << " per snapshot, " << std::abs(t) << " standard errors, p = " << p_value << " < "
     << drift_significance << ", " << dof << " degrees of freedom; change " << change << " beyond "
     << min_change << ")";
  return os.str();
}

}  // namespace granular::compare
