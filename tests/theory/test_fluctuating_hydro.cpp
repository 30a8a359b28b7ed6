// Fluctuating hydrodynamics (theory/fluctuating_hydro.hpp, docs/physics.md
// "Fluctuating hydrodynamics"): the elastic limit is equilibrium; the
// small-k asymptotics of the Lyapunov solution match the closed forms; the
// Lyapunov solution satisfies its equation to rounding; the elastic Enskog
// coefficients match the Chapman-Cowling values; the periodic-box sum of a
// Lorentzian reproduces the (smoothed) Yukawa function in real space.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>

#include "granular/theory/enskog.hpp"
#include "granular/theory/error.hpp"
#include "granular/theory/fluctuating_hydro.hpp"

using namespace granular::theory;

namespace {
double cs_compressibility(double nu) {
  const double a = 1 - nu;
  return a * a * a * a / (1 + 4 * nu + 4 * nu * nu - 4 * nu * nu * nu + nu * nu * nu * nu);
}
}  // namespace

TEST_CASE("Fluctuating hydrodynamics: elastic limit is equilibrium", "[theory][hydro]") {
  for (double nu : {0.02, 0.0428, 0.214, 0.4})
    for (double k : {0.05, 0.6, 3.0}) {
      const double T = 1.7;
      const FluctuatingHydro h({.e = 1.0, .nu = nu, .T = T});
      const auto l = h.longitudinal(k);
      CHECK(h.s_perp(k) == Approx(T).epsilon(1e-12));
      CHECK(l.s_par == Approx(T).epsilon(1e-10));
      CHECK(l.s_nn == Approx(cs_compressibility(nu)).epsilon(1e-10));
      // Canonical temperature fluctuations: <dT^2> = 2 T^2 / (3 N).
      const double n = number_density(nu);
      CHECK(l.s_tt == Approx(2 * T * T / (3 * n * n)).epsilon(1e-10));
      CHECK(l.residual < 1e-13);
      CHECK(std::isinf(h.xi_perp()));
    }
}

TEST_CASE("Fluctuating hydrodynamics: small-k asymptotics", "[theory][hydro]") {
  for (double e : {0.1, 0.5, 0.9})
    for (double nu : {0.0428, 0.214}) {
      const FluctuatingHydro h({.e = e, .nu = nu, .T = 1.0, .a2 = 0.02});
      // The closed transverse form: S_perp = 2T at k = 1/xi_perp.
      CHECK(h.s_perp(1.0 / h.xi_perp()) == Approx(2.0).epsilon(1e-12));
      // k^2 S -> limit with corrections O((k xi)^2): at k xi_par = 1e-3 the
      // relative deviation is ~1e-6 times O(1) ratios of rates; 1e-4 allows a
      // factor 100 there and would catch a wrong slaving or noise (O(1)).
      const double k = 1e-3 / h.xi_par();
      const auto l = h.longitudinal(k);
      CHECK(k * k * l.s_par == Approx(h.s_par_k2_limit()).epsilon(1e-4));
      CHECK(k * k * l.s_nn == Approx(h.s_nn_k2_limit()).epsilon(1e-4));
      // ... and the deviation shrinks as k^2.
      const auto l2 = h.longitudinal(10 * k);
      const double d1 = std::abs(k * k * l.s_par / h.s_par_k2_limit() - 1);
      const double d2 = std::abs(100 * k * k * l2.s_par / h.s_par_k2_limit() - 1);
      CHECK(d2 > 30 * d1);
      // Large k: local equilibrium values.
      const auto big = h.longitudinal(2000.0);
      CHECK(big.s_par == Approx(1.0).epsilon(1e-3));
      CHECK(h.s_perp(2000.0) == Approx(1.0).epsilon(1e-3));
    }
}

// Fluctuating hydrodynamics: the Lyapunov solution satisfies its equation.
TEST_CASE("Fluctuating hydro: Lyapunov solution satisfies its equation", "[theory][hydro]") {
  for (double e : {0.0, 0.1, 0.5, 0.9, 0.99})
    for (double k : {1e-3, 0.01, 0.1, 1.0, 6.0}) {
      const FluctuatingHydro h({.e = e, .nu = 0.214, .T = 2.0});
      const auto l = h.longitudinal(k);
      CHECK(l.residual < 1e-12);
      CHECK(l.s_nn > 0);
      CHECK(l.s_par > 0);
    }
  // A random stable A and a symmetric positive X: Q = -(A X + X A^T) is recovered.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g;
  std::array<double, 9> A, X, Q;
  for (auto& a : A) a = g(rng);
  for (int i = 0; i < 3; ++i) A[4 * i] -= 4.0;  // shift the spectrum to the left
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j <= i; ++j) X[3 * i + j] = X[3 * j + i] = (i == j ? 3.0 : 0.0) + 0.3 * g(rng);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double s = 0;
      for (int l = 0; l < 3; ++l) s += A[3 * i + l] * X[3 * l + j] + X[3 * i + l] * A[3 * j + l];
      Q[3 * i + j] = -s;
    }
  const auto Y = solve_lyapunov3(A, Q);
  for (int i = 0; i < 9; ++i) CHECK(Y[i] == Approx(X[i]).margin(1e-12));
}

TEST_CASE("Enskog transport: elastic values against Chapman-Cowling", "[theory][hydro]") {
  // Chapman & Cowling (3rd ed., sec. 16.5), y = 4 nu chi:
  //   eta/eta0 = 4 nu (1/y + 0.8 + 0.7614 y), lambda/lambda0 = 4 nu (1/y + 1.2 + 0.7575 y),
  //   kappa/eta0 = 1.002 (4 nu)^2 chi.
  // Those include higher Sonine terms; the first Sonine forms used here differ
  // by up to 1.7 % (bulk viscosity); 2 % would still catch a wrong factor.
  for (double nu : {0.0428, 0.214, 0.35}) {
    const double chi = chi_carnahan_starling(nu), y = 4 * nu * chi, T = 1.3;
    const double eta0 = 5.0 / 16.0 * std::sqrt(T / std::numbers::pi);
    const double lambda0 = 75.0 / 64.0 * std::sqrt(T / std::numbers::pi);
    const auto c = enskog_transport_driven(1.0, nu, T);
    CHECK(c.eta / eta0 == Approx(4 * nu * (1 / y + 0.8 + 0.7614 * y)).epsilon(0.02));
    CHECK(c.lambda / lambda0 == Approx(4 * nu * (1 / y + 1.2 + 0.7575 * y)).epsilon(0.02));
    CHECK(c.kappa / eta0 == Approx(1.002 * 16 * nu * nu * chi).epsilon(0.02));
    CHECK(c.mu == 0.0);
  }
  CHECK_THROWS_AS(enskog_transport_driven(1.2, 0.1, 1.0), ParameterError);
  CHECK_THROWS_AS(FluctuatingHydro({.e = 0.5, .nu = 0.8}), ParameterError);
}

TEST_CASE("Box sum: a Lorentzian gives the smoothed Yukawa function", "[theory][hydro]") {
  // S_par - T = S_perp - T = A/(k^2 + q^2): the tensor is isotropic and the
  // box sum is (1/V) sum_{m != 0} w(k) A/(k^2+q^2) j0(kr). By Poisson summation
  // it equals Y_a(r) + images - A/(q^2 V), Y_a the Yukawa A e^{-qr}/(4 pi r)
  // convolved with the Gaussian of width a. With q L = 30 the images are
  // e^{-30}; the cut at w = e^{-18} is below the tolerance 1e-6 relative.
  const double L = 30.0, q = 1.0, A = 0.7, a = 0.3, n = 0.4, T = 1.1;
  auto yukawa_a = [&](double r) {
    const double s = std::sqrt(2.0) * a;
    return A / (8 * std::numbers::pi * r) * std::exp(q * q * a * a / 2) *
           (std::exp(-q * r) * std::erfc((q * a * a - r) / s) -
            std::exp(q * r) * std::erfc((q * a * a + r) / s));
  };
  std::vector<std::array<double, 2>> shells;
  for (double r : {1.0, 2.0, 4.0, 8.0, 12.0}) shells.push_back({r, r});
  auto f = [&](double k) { return A / (k * k + q * q); };
  const auto c = box_parallel_correlation(f, f, shells, {.box = L, .n = n, .T = T, .smoothing = a});
  const double V = L * L * L;
  for (std::size_t i = 0; i < shells.size(); ++i) {
    const double r = shells[i][0];
    const double expected = (yukawa_a(r) - (A / (q * q) + T) / V) / (2 * T * n);
    CHECK(c[i] == Approx(expected).epsilon(1e-6).margin(1e-12));
  }
}
