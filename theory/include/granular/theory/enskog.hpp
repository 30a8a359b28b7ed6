#pragma once
// Enskog relations of the homogeneous heated gas, d = 3, sigma = m = 1.
// Source: physics brief, section "Enskog theory (used by all three methods)".
// Each function checks its arguments (throws ParameterError naming the one
// out of range) and then evaluates core's formula (granular/core/enskog.hpp).
#include "granular/core/enskog.hpp"

namespace granular::theory {

/// Largest volume fraction accepted anywhere (random close packing is ~0.64;
/// the Carnahan-Starling form is used up to the brief's bound 0.74).
inline constexpr double max_volume_fraction = core::max_volume_fraction;

/// Carnahan-Starling pair correlation at contact: chi = (1 - nu/2)/(1 - nu)^3,
/// nu in [0, 0.74).
double chi_carnahan_starling(double nu);

/// Number density n = 6 nu / pi for sigma = 1.
double number_density(double nu);

/// Collision frequency per particle, first Sonine correction:
///   nu_coll = 4 sqrt(pi) n chi sqrt(T) (1 - a2/16).
double enskog_collision_frequency(double n, double chi, double T, double a2);

/// Cooling rate zeta = (4 sqrt(pi)/3)(1 - e^2) n chi sqrt(T) (1 + 3 a2/16);
/// the energy balance is dT/dt = 2F - zeta T.
double enskog_cooling_rate(double e, double n, double chi, double T, double a2);

/// Steady temperature of the energy balance 2F = zeta T:
///   T^{3/2} = 3F / (2 sqrt(pi)(1 - e^2) n chi (1 + 3 a2/16)).
/// F > 0 and e < 1 (for e = 1 there is no steady state: T grows as 2Ft, and
/// this function throws ParameterError naming e).
double steady_temperature(double F, double e, double n, double chi, double a2);

}  // namespace granular::theory
