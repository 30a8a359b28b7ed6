// Closed forms of the physics brief: a2^HS(d, e), a2^MM(e), Carnahan-Starling
// chi and the Enskog relations.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <numbers>

#include "granular/theory/closed_forms.hpp"
#include "granular/theory/enskog.hpp"
#include "granular/theory/error.hpp"

using namespace granular::theory;
using Catch::Matchers::Contains;

TEST_CASE("a2^HS at hand-computed points", "[theory][closed]") {
  // e = 0: 16 / (73 + 56 d)
  CHECK(a2_hard_spheres(3, 0.0) == Approx(16.0 / 241.0).epsilon(1e-15));
  CHECK(a2_hard_spheres(2, 0.0) == Approx(16.0 / 185.0).epsilon(1e-15));
  CHECK(a2_hard_spheres(1, 0.0) == Approx(16.0 / 129.0).epsilon(1e-15));
  // e = 1/2, d = 3: 16 (1/2)(1/2) / (73 + 168 - 36 - 52.5 + 3.75) = 4 / 156.25
  CHECK(a2_hard_spheres(3, 0.5) == Approx(0.0256).epsilon(1e-14));
  // e = 0.9, d = 3: 16(0.1)(1 - 1.62) / (73 + 168 - 64.8 - 94.5 + 30 (0.1)(0.81)) = -0.992 / 84.13
  CHECK(a2_hard_spheres(3, 0.9) == Approx(-0.992 / 84.13).epsilon(1e-14));
  // d = 2, e = 0.5: 4 / (73 + 112 - 24 - 52.5 + 3.75)
  CHECK(a2_hard_spheres(2, 0.5) == Approx(4.0 / 112.25).epsilon(1e-14));
}

TEST_CASE("a2^HS vanishes at e = 1/sqrt(2) for every d and at e = 1 for d >= 2", "[theory][closed]") {
  for (int d = 1; d <= 6; ++d) {
    CHECK(std::abs(a2_hard_spheres(d, 1.0 / std::numbers::sqrt2)) < 1e-16);
    if (d > 1) CHECK(a2_hard_spheres(d, 1.0) == 0.0);
    // Sign: positive below 1/sqrt(2), negative between 1/sqrt(2) and 1.
    CHECK(a2_hard_spheres(d, 0.5) > 0);
    CHECK(a2_hard_spheres(d, 0.85) < 0);
  }
}

// a2^HS follows from mu_4 = (d+2) mu_2 to 1e-12 (pins the (1-e) numerator).
TEST_CASE("a2^HS follows from mu_4 = (d+2) mu_2 to 1e-12", "[theory][closed]") {
  // The collisional moments of the brief are affine in a2; the steady condition
  // r(a2) = mu_4 - (d+2) mu_2 = 0 is solved from r(0) and r(1).
  for (int d = 1; d <= 5; ++d)
    for (int i = 0; i <= 100; ++i) {
      const double e = i / 100.0;
      auto r = [&](double a2) {
        const auto m = first_sonine_moments(d, e, a2);
        return m.mu4 - (d + 2.0) * m.mu2;
      };
      const double r0 = r(0.0), slope = r(1.0) - r0;
      // d = 1, e = 1 is degenerate (r vanishes identically); its limit is checked below.
      if (d == 1 && e == 1.0) continue;
      const double derived = -r0 / slope;
      INFO("d = " << d << ", e = " << e);
      CHECK(std::abs(a2_hard_spheres(d, e) - derived) <= 1e-12);
      // Both numerators transcribed here, independently of a2_hard_spheres, and
      // confronted with the derivation from the moments: the brief's (1 - e)
      // matches it, the reference paper's printed 16(1-e^2)(1-2e^2) does not
      // (wherever a2 != 0 and e > 0). Were the moments to give the printed form,
      // the second check would fail.
      const double denominator = 73 + 56.0 * d - 24.0 * d * e - 105 * e + 30 * (1 - e) * e * e;
      const double brief = 16 * (1 - e) * (1 - 2 * e * e) / denominator;
      const double printed = 16 * (1 - e * e) * (1 - 2 * e * e) / denominator;
      CHECK(std::abs(brief - derived) <= 1e-12);
      if (e > 0.01 && std::abs(derived) > 1e-6) CHECK(std::abs(printed - derived) > 1e-3 * std::abs(derived));
    }
}

TEST_CASE("a2^HS in d = 1 has the finite elastic limit -16/159", "[theory][closed]") {
  CHECK(a2_hard_spheres(1, 1.0) == Approx(-16.0 / 159.0).epsilon(1e-15));
  CHECK(a2_hard_spheres(1, 1.0 - 1e-9) == Approx(-16.0 / 159.0).epsilon(1e-8));
}

TEST_CASE("a2^HS in d = 3 near the elastic limit is linear in (1 - e)", "[theory][closed]") {
  // e = 1 - h: a2 ~ 16 h (1 - 2) / (73 + 168 - 72 - 105 + 0) = -16h/64 = -h/4.
  for (double h : {1e-4, 1e-6, 1e-8}) CHECK(a2_hard_spheres(3, 1.0 - h) / h == Approx(-0.25).epsilon(10 * h));
}

TEST_CASE("a2^MM is (1 - e^2)^2 / 4", "[theory][closed]") {
  CHECK(a2_pseudo_maxwell(0.0) == 0.25);
  CHECK(a2_pseudo_maxwell(1.0) == 0.0);
  CHECK(a2_pseudo_maxwell(0.5) == Approx(0.75 * 0.75 / 4).epsilon(1e-15));
  CHECK(a2_pseudo_maxwell(0.9) == Approx(0.19 * 0.19 / 4).epsilon(1e-14));
}

TEST_CASE("Carnahan-Starling chi", "[theory][enskog]") {
  CHECK(chi_carnahan_starling(0.0) == 1.0);
  // nu = 0.214: (1 - 0.107)/(0.786)^3
  CHECK(chi_carnahan_starling(0.214) == Approx(0.893 / (0.786 * 0.786 * 0.786)).epsilon(1e-14));
  CHECK(chi_carnahan_starling(0.5) == Approx(0.75 / 0.125).epsilon(1e-15));
  CHECK(number_density(0.0429) == Approx(6 * 0.0429 / std::numbers::pi).epsilon(1e-15));
}

TEST_CASE("Enskog rates and the steady temperature close the energy balance", "[theory][enskog]") {
  const double n = number_density(0.1), chi = chi_carnahan_starling(0.1);
  for (double e : {0.0, 0.1, 0.5, 0.9, 0.99})
    for (double F : {1e-3, 1.0, 7.0}) {
      const double a2 = a2_hard_spheres(3, e);
      const double T = steady_temperature(F, e, n, chi, a2);
      // dT/dt = 2F - zeta T = 0 at the steady state
      CHECK(enskog_cooling_rate(e, n, chi, T, a2) * T == Approx(2.0 * F).epsilon(1e-14));
    }
  const double T = 2.0;
  CHECK(enskog_collision_frequency(n, chi, T, 0.0) ==
        Approx(4.0 * std::sqrt(std::numbers::pi) * n * chi * std::sqrt(T)).epsilon(1e-15));
  CHECK(enskog_collision_frequency(n, chi, T, 0.16) / enskog_collision_frequency(n, chi, T, 0.0) ==
        Approx(0.99).epsilon(1e-15));
  CHECK(enskog_cooling_rate(1.0, n, chi, T, 0.0) == 0.0);
}

TEST_CASE("Out-of-range input is rejected naming parameter, value and range", "[theory][errors]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(a2_hard_spheres(3, 1.5), Contains("e = 1.5") && Contains("[0, 1]"));
  CHECK_THROWS_WITH(a2_hard_spheres(3, -0.1), Contains("e = -0.1"));
  CHECK_THROWS_WITH(a2_hard_spheres(3, nan), Contains("e = nan"));
  CHECK_THROWS_WITH(a2_hard_spheres(0, 0.5), Contains("d = 0") && Contains("[1, inf)"));
  CHECK_THROWS_WITH(a2_pseudo_maxwell(2.0), Contains("e = 2"));
  CHECK_THROWS_WITH(chi_carnahan_starling(0.74), Contains("nu = 0.74") && Contains("[0, 0.74)"));
  CHECK_THROWS_WITH(chi_carnahan_starling(-0.01), Contains("nu = -0.01"));
  CHECK_THROWS_WITH(chi_carnahan_starling(nan), Contains("nu = nan"));
  CHECK_THROWS_WITH(steady_temperature(1.0, 1.0, 1.0, 1.0, 0.0), Contains("e = 1") && Contains("[0, 1)"));
  CHECK_THROWS_WITH(steady_temperature(0.0, 0.5, 1.0, 1.0, 0.0), Contains("F = 0"));
  CHECK_THROWS_AS(enskog_collision_frequency(1.0, 1.0, -1.0, 0.0), ParameterError);
  try {
    chi_carnahan_starling(0.8);
    FAIL("no exception");
  } catch (const ParameterError& err) {
    CHECK(err.parameter() == "nu");
    CHECK(err.value() == 0.8);
    CHECK(err.range() == "[0, 0.74)");
  }
}
