// Asymptotic high-energy tail of the white-noise heated hard-sphere gas
// (theory/tail.hpp; physics brief, "High-energy tail").
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "granular/theory/closed_forms.hpp"
#include "granular/theory/error.hpp"
#include "granular/theory/moment_equations.hpp"
#include "granular/theory/tail.hpp"

using namespace granular::theory;

TEST_CASE("tail amplitude at hand-computed points", "[theory][tail]") {
  // e = 0, a2 = 0: D = sqrt(2 pi)/6 = 0.41777137910516..., A = (2/3) sqrt(pi/D) = 1.82816055991844...
  CHECK(tail_diffusion(0.0, 0.0) == Approx(0.4177713791051667).epsilon(1e-14));
  CHECK(tail_amplitude(0.0, 0.0) == Approx(1.8281605599184483).epsilon(1e-14));
  // e = 1/2, a2 = 0.0256 (a2^HS(3, 1/2) = 4/156.25): D = sqrt(2 pi)(3/4)(1.0048)/6.
  CHECK(tail_diffusion(0.5, 0.0256) ==
        Approx(std::sqrt(2.0 * std::numbers::pi) * 0.75 * 1.0048 / 6.0).epsilon(1e-14));
  CHECK(tail_amplitude(0.5) == Approx(2.105929801822337).epsilon(1e-13));
  // e = 0.1 with a2^HS(3, 0.1) = 14.112/223.57 = 0.0631211701...
  CHECK(tail_amplitude(0.1) == Approx(1.8265932233602753).epsilon(1e-13));
  // Prefactor exponent kappa = -5/4 + 4/((1+e)(3-e)): 1/12 at e = 0, -1/4 at e = 1,
  // -5/4 + 4/3.75 = -0.18333... at e = 1/2.
  CHECK(tail_prefactor_exponent(0.0) == Approx(1.0 / 12.0).epsilon(1e-15));
  CHECK(tail_prefactor_exponent(1.0) == Approx(-0.25).epsilon(1e-15));
  CHECK(tail_prefactor_exponent(0.5) == Approx(-1.25 + 4.0 / 3.75).epsilon(1e-15));
  const TailAsymptote t = tail_asymptote(0.5);
  CHECK(t.b == 1.5);
  CHECK(t.a2 == a2_hard_spheres(3, 0.5));
  CHECK(t.A == tail_amplitude(0.5));
}

TEST_CASE("tail amplitude: e-dependence and limits", "[theory][tail]") {
  // A^2 (1 - e^2)(1 + 3a2/16) = (4/3) sqrt(2 pi) for every e: A diverges as
  // (1 - e^2)^{-1/2} towards the elastic limit (the tail moves out to c -> inf).
  const double k = 4.0 / 3.0 * std::sqrt(2.0 * std::numbers::pi);
  for (double e : {0.0, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99, 0.999999}) {
    const double a2 = a2_hard_spheres(3, e);
    const double A = tail_amplitude(e, a2);
    CHECK(A * A * (1.0 - e * e) * (1.0 + 3.0 * a2 / 16.0) == Approx(k).epsilon(1e-13));
  }
  CHECK(tail_amplitude(0.999999) > 1000.0);
  // A grows monotonically with e for fixed a2 (less dissipation, weaker heating at equal T).
  double last = 0;
  for (double e = 0.0; e < 0.99; e += 0.01) {
    const double A = tail_amplitude(e, 0.0);
    CHECK(A > last);
    last = A;
  }
  // A positive a2 enlarges mu_2 and D, so it lowers A; a negative one raises it.
  CHECK(tail_amplitude(0.3, 0.05) < tail_amplitude(0.3, 0.0));
  CHECK(tail_amplitude(0.3, -0.05) > tail_amplitude(0.3, 0.0));
  // kappa decreases monotonically from 1/12 (e = 0) to -1/4 (e = 1).
  CHECK(tail_prefactor_exponent(0.3) < tail_prefactor_exponent(0.2));
}

// tail diffusion equals F / (n chi (2T)^{3/2}) at the moment-equation steady state.
TEST_CASE("tail diffusion F / (n chi (2T)^{3/2}) at the steady state", "[theory][tail]") {
  // The scaled diffusion coefficient is fixed by the energy balance; at the
  // linear K = 2 steady state (T, a2) of the moment ODEs the two must agree to rounding.
  for (double e : {0.1, 0.5, 0.9}) {
    MomentParams p;
    p.e = e;
    p.F = 1.7;
    p.n = 0.4;
    p.chi = 1.3;
    p.order = 2;
    p.nonlinear = false;
    const SteadyState s = solve_steady(p);
    const double D = p.F / (p.n * p.chi * std::pow(2.0 * s.T, 1.5));
    CHECK(D == Approx(tail_diffusion(e, s.a.at(0))).epsilon(1e-12));
    CHECK(s.a.at(0) == Approx(a2_hard_spheres(3, e)).epsilon(1e-10));
  }
}

// tail functions reject out-of-range input, naming the parameter.
TEST_CASE("tail functions reject out-of-range input, naming it", "[theory][tail]") {
  CHECK_THROWS_AS(tail_amplitude(1.0), ParameterError);
  CHECK_THROWS_AS(tail_amplitude(-0.1, 0.0), ParameterError);
  CHECK_THROWS_AS(tail_amplitude(0.5, -6.0), ParameterError);
  CHECK_THROWS_AS(tail_diffusion(0.5, std::nan("")), ParameterError);
  CHECK_THROWS_AS(tail_prefactor_exponent(1.5), ParameterError);
  try {
    tail_amplitude(0.5, -6.0);
  } catch (const ParameterError& err) {
    CHECK(err.parameter() == "a2");
  }
}
