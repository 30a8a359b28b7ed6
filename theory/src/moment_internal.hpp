#pragma once
// Helpers shared by the moment-equation sources (private).
#include <span>

#include "granular/theory/moment_equations.hpp"

namespace granular::theory::detail {

/// Throws ParameterError for any out-of-range field.
void validate(const MomentParams& p);
double binomial(int n, int k);
/// d<c^{2p}>/da_j (zero unless 2 <= j <= p).
double dmoment(int p, int j);
/// <c^{2p}>, p = 0..K, from a = (a_2..a_K) into m (size K+1).
void scaled_moments(int K, std::span<const double> a, std::span<double> m);
/// Integrates system's own right-hand side from options.T0, options.a0 at
/// t = 0 to each of times (for Synchronous: the flow between kicks only).
Trajectory integrate(const MomentSystem& system, const EvolveOptions& options, std::span<const double> times);

}  // namespace granular::theory::detail
