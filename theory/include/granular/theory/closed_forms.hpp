#pragma once
// Closed-form first-Sonine results for the steady white-noise heated gas.
// Source: physics brief, section "Closed forms to check against".

namespace granular::theory {

/// a2 of inelastic hard spheres in the first Sonine approximation, linear in a2
/// (van Noije & Ernst, Granular Matter 1, 57 (1998), white-noise steady state):
///   a2 = 16 (1-e)(1-2e^2) / (73 + 56d - 24de - 105e + 30(1-e)e^2).
/// Numerator (1-e), not the (1-e^2) printed by Moon, Shattuck & Swift (2001):
/// the derivation from mu_4 = (d+2) mu_2 decides (tests/theory pins it).
/// e in [0, 1], d >= 1.
double a2_hard_spheres(int d, double e);

/// a2 of pseudo-Maxwell molecules at small inelasticity (Carrillo, Cercignani &
/// Gamba, PRE 62, 7700 (2000)): a2 = 4 eps^2 = (1-e^2)^2/4, eps = (1-e^2)/4.
/// e in [0, 1]. Leading order only; the exact model value comes from the moment
/// hierarchy (theory ODE solver).
double a2_pseudo_maxwell(double e);

/// Collisional moments of the brief for f = f_MB (1 + a2 S_2), up to a common
/// positive factor that cancels in the steady condition mu_4 = (d+2) mu_2:
///   mu_2 ~ (1-e^2)(1 + 3 a2/16),
///   mu_4 ~ (1-e^2)(d + 3/2 + e^2) + a2 [(3/32)(1-e^2)(10d + 39 + 10e^2) + (d-1)(1+e)].
struct FirstSonineMoments {
  double mu2;
  double mu4;
};
FirstSonineMoments first_sonine_moments(int d, double e, double a2);

}  // namespace granular::theory
