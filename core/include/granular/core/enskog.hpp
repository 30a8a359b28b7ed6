#pragma once
// Enskog relations of the homogeneous heated gas of smooth inelastic hard
// spheres, d = 3, sigma = m = 1, with the first Sonine correction a2.
// Source: docs/physics.md, "Enskog theory (used by all three methods)" and
// "Energy balance". These are the bare formulae, for every engine: they do
// not check their arguments (theory/enskog.hpp wraps them with range checks
// that throw ParameterError).
#include <cmath>
#include <numbers>

namespace granular::core {

/// Largest volume fraction accepted anywhere (random close packing is ~0.64;
/// the Carnahan-Starling form is used up to the brief's bound 0.74).
inline constexpr double max_volume_fraction = 0.74;

/// Carnahan-Starling pair correlation at contact, chi = (1 - nu/2)/(1 - nu)^3
/// (N. F. Carnahan & K. E. Starling, J. Chem. Phys. 51, 635 (1969)).
inline double chi_carnahan_starling(double nu) noexcept {
  const double d = 1.0 - nu;
  return (1.0 - 0.5 * nu) / (d * d * d);
}

/// Number density n = 6 nu / pi of spheres of diameter 1 at volume fraction nu.
inline double number_density(double nu) noexcept { return 6.0 * nu / std::numbers::pi; }

/// Collision frequency per particle, nu_coll = 4 sqrt(pi) n chi sqrt(T) (1 - a2/16).
inline double enskog_collision_frequency(double n, double chi, double T, double a2 = 0.0) noexcept {
  return 4.0 * std::sqrt(std::numbers::pi) * n * chi * std::sqrt(T) * (1.0 - a2 / 16.0);
}

/// Cooling rate zeta = (4 sqrt(pi)/3)(1 - e^2) n chi sqrt(T) (1 + 3 a2/16);
/// the energy balance is dT/dt = 2F - zeta T.
inline double enskog_cooling_rate(double e, double n, double chi, double T, double a2 = 0.0) noexcept {
  return (4.0 * std::sqrt(std::numbers::pi) / 3.0) * (1.0 - e * e) * n * chi * std::sqrt(T) *
         (1.0 + 3.0 * a2 / 16.0);
}

/// T^{3/2} of the steady state of the energy balance 2F = zeta T:
///   T^{3/2} = 3F / (2 sqrt(pi)(1 - e^2) n chi (1 + 3 a2/16)),
/// for F > 0 and e < 1 (e = 1 has no steady state: T grows as 2Ft).
/// `kernel_factor` multiplies T^{3/2}: 1 for hard spheres, 4/3 for
/// pseudo-Maxwell molecules, whose loss is 3/4 of the hard spheres' at the
/// same T (dsmc/README.md).
inline double steady_temperature_three_halves(double F, double e, double n, double chi, double a2 = 0.0,
                                              double kernel_factor = 1.0) noexcept {
  return kernel_factor * 3.0 * F /
         (2.0 * std::sqrt(std::numbers::pi) * (1.0 - e * e) * n * chi * (1.0 + 3.0 * a2 / 16.0));
}

/// Steady temperature of the energy balance, T = (T^{3/2})^{2/3} taken as
/// cbrt(t32^2) (steady_temperature_three_halves), as dsmc/ and theory/ use
/// it. md's initial temperature takes pow(t32, 2/3) of the same t32 instead:
/// the two differ in the last bit for about 4 in 5 arguments (t32 log-uniform
/// over 1e-3 .. 1e3), so md keeps its pow to keep its trajectories bit for
/// bit (the case its recorded hashes pin happens to round alike).
inline double steady_temperature(double F, double e, double n, double chi, double a2 = 0.0,
                                 double kernel_factor = 1.0) noexcept {
  const double t32 = steady_temperature_three_halves(F, e, n, chi, a2, kernel_factor);
  return std::cbrt(t32 * t32);
}

}  // namespace granular::core
