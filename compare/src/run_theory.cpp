// Theory adaptor: the kinetic-theory values of a point.
#include <chrono>
#include <cmath>
#include <limits>

#include "engines.hpp"
#include "granular/theory/closed_forms.hpp"
#include "granular/theory/enskog.hpp"

namespace granular::compare::detail {

MethodResult run_theory(const Scene& s, const Task& t) {
  const auto start = std::chrono::steady_clock::now();
  MethodResult r;
  r.method = t.method;
  r.point = t.point;
  const double e = t.point.e;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.a.assign(static_cast<std::size_t>(s.max_order - 1), Estimate{nan, nan, 0});
  double a2 = 0;
  if (t.method == Method::TheoryHs) {
    a2 = theory::a2_hard_spheres(3, e);
    r.note = "first Sonine approximation, linear in a2 (van Noije & Ernst 1998)";
  } else {
    a2 = theory::a2_pseudo_maxwell(e);
    r.note = "small-inelasticity result (1-e^2)^2/4 (Carrillo, Cercignani & Gamba 2000)";
  }
  r.a[0] = {a2, 0.0, 1};
  if (t.point.nu > 0) {
    const double n = theory::number_density(t.point.nu);
    const double chi = theory::chi_carnahan_starling(t.point.nu);
    const double T = theory::steady_temperature(s.forcing, e, n, chi, a2);
    r.temperature = {T, 0.0, 1};
    r.enskog_frequency = theory::enskog_collision_frequency(n, chi, T, a2);
    r.collision_frequency = {r.enskog_frequency, 0.0, 1};
  } else {
    r.temperature = {nan, nan, 0};
    r.collision_frequency = {nan, nan, 0};
    r.enskog_frequency = nan;
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace granular::compare::detail
