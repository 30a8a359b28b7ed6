#include "granular/theory/enskog.hpp"

#include <cmath>
#include <numbers>

#include "granular/theory/error.hpp"

namespace granular::theory {

namespace {
const double sqrt_pi = std::sqrt(std::numbers::pi);

void check_a2(double a2) {
  // 1 + 3a2/16 > 0 and 1 - a2/16 > 0 keep rates positive; any physical a2 is
  // far inside (|a2| < 1).
  require_in_half_open("a2", a2, -16.0 / 3.0, 16.0);
}
}  // namespace

double chi_carnahan_starling(double nu) {
  require_in_half_open("nu", nu, 0.0, max_volume_fraction);
  const double d = 1.0 - nu;
  return (1.0 - 0.5 * nu) / (d * d * d);
}

double number_density(double nu) {
  require_in_half_open("nu", nu, 0.0, max_volume_fraction);
  return 6.0 * nu / std::numbers::pi;
}

double enskog_collision_frequency(double n, double chi, double T, double a2) {
  require_non_negative("n", n);
  require_positive("chi", chi);
  require_non_negative("T", T);
  check_a2(a2);
  return 4.0 * sqrt_pi * n * chi * std::sqrt(T) * (1.0 - a2 / 16.0);
}

double enskog_cooling_rate(double e, double n, double chi, double T, double a2) {
  require_in_closed("e", e, 0.0, 1.0);
  require_non_negative("n", n);
  require_positive("chi", chi);
  require_non_negative("T", T);
  check_a2(a2);
  return (4.0 * sqrt_pi / 3.0) * (1.0 - e * e) * n * chi * std::sqrt(T) * (1.0 + 3.0 * a2 / 16.0);
}

double steady_temperature(double F, double e, double n, double chi, double a2) {
  require_positive("F", F);
  require_in_half_open("e", e, 0.0, 1.0);  // e = 1: no steady state
  require_positive("n", n);
  require_positive("chi", chi);
  check_a2(a2);
  const double t32 = 3.0 * F / (2.0 * sqrt_pi * (1.0 - e * e) * n * chi * (1.0 + 3.0 * a2 / 16.0));
  return std::cbrt(t32 * t32);
}

}  // namespace granular::theory
