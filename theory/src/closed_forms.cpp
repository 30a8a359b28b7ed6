#include "granular/theory/closed_forms.hpp"

#include "granular/theory/error.hpp"

namespace granular::theory {

namespace {
void check(int d, double e) {
  if (d < 1) throw ParameterError("d", d, "[1, inf) (integer)");
  require_in_closed("e", e, 0.0, 1.0);
}
}  // namespace

double a2_hard_spheres(int d, double e) {
  check(d, e);
  // The denominator 73 + 56d - 24de - 105e + 30(1-e)e^2 equals
  // 32(d-1) + (1-e)(105 + 24d + 30e^2); for d = 1 the factor (1-e) cancels
  // with the numerator's, which keeps the elastic limit finite (-16/159).
  if (d == 1) return 16.0 * (1.0 - 2.0 * e * e) / (129.0 + 30.0 * e * e);
  const double num = 16.0 * (1.0 - e) * (1.0 - 2.0 * e * e);
  const double den = 32.0 * (d - 1.0) + (1.0 - e) * (105.0 + 24.0 * d + 30.0 * e * e);
  return num / den;
}

double a2_pseudo_maxwell(double e) {
  require_in_closed("e", e, 0.0, 1.0);
  const double q = 1.0 - e * e;
  return 0.25 * q * q;
}

FirstSonineMoments first_sonine_moments(int d, double e, double a2) {
  check(d, e);
  const double q = 1.0 - e * e;
  const double mu2 = q * (1.0 + 3.0 * a2 / 16.0);
  const double mu4 = q * (d + 1.5 + e * e) +
                     a2 * ((3.0 / 32.0) * q * (10.0 * d + 39.0 + 10.0 * e * e) + (d - 1.0) * (1.0 + e));
  return {mu2, mu4};
}

}  // namespace granular::theory
