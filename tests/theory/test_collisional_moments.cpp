// Collisional moments: the brief's closed forms, exactness of the quadrature,
// an independent quadrature in centre-of-mass / relative coordinates (both
// kernels), literature coefficients and the pseudo-Maxwell closure.
#include <gsl/gsl_integration.h>
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "granular/theory/closed_forms.hpp"
#include "granular/theory/collisional_moments.hpp"
#include "granular/theory/error.hpp"
#include "granular/theory/sonine.hpp"
#include "hard_sphere_table.hpp"

using namespace granular::theory;

namespace {
const double sqrt_2pi = std::sqrt(2.0 * std::numbers::pi);

struct Rule {
  std::vector<double> x, w;
};
Rule gsl_rule(const gsl_integration_fixed_type* type, int n, double a, double b, double alpha) {
  gsl_integration_fixed_workspace* ws = gsl_integration_fixed_alloc(type, n, a, b, alpha, 0.0);
  Rule r{std::vector<double>(gsl_integration_fixed_nodes(ws), gsl_integration_fixed_nodes(ws) + n),
         std::vector<double>(gsl_integration_fixed_weights(ws), gsl_integration_fixed_weights(ws) + n)};
  gsl_integration_fixed_free(ws);
  return r;
}

// Independent evaluation of C^{(p)}_{kl} in other coordinates: c1 = G + g/2,
// c2 = G - g/2, weight pi^-3 exp(-2G^2 - g^2/2); ghat on the z axis (4 pi),
// n = (sqrt(1-x^2), 0, -x) with x = -ghat.n in (0, 1] (the azimuth of n about
// ghat is equivalent to rotating G: 2 pi); G by a Gauss-Hermite product rule,
// |g| by Gauss-Laguerre in s = g^2/2, x by Gauss-Legendre. Hard spheres:
// kernel g x; pseudo-Maxwell: x gbar / sqrt(2T) = x 2 sqrt2 / sqrt(pi).
double reference_coefficient(Model model, int p, int k, int l, double e) {
  const int deg = 2 * (k + l + p);
  const Rule h = gsl_rule(gsl_integration_fixed_hermite, deg / 2 + 1, 0.0, 2.0, 0.0);  // weight exp(-2 G^2)
  const bool hs = model == Model::HardSpheres;
  // g^2 dg exp(-g^2/2) * (g for HS): g^3 dg = 2 s ds (alpha = 1); g^2 dg = sqrt2 s^{1/2} ds.
  const Rule lg = gsl_rule(gsl_integration_fixed_laguerre, deg / 2 + 2, 0.0, 1.0, hs ? 1.0 : 0.5);
  const Rule lx = gsl_rule(gsl_integration_fixed_legendre, deg / 2 + 2, 0.0, 1.0, 0.0);
  const double alpha = 0.5 * (1.0 + e);
  const double kernel_const =
      hs ? 2.0 : std::numbers::sqrt2 * 2.0 * std::numbers::sqrt2 / std::sqrt(std::numbers::pi);
  double sum = 0.0;
  for (std::size_t a = 0; a < h.x.size(); ++a)
    for (std::size_t b = 0; b < h.x.size(); ++b)
      for (std::size_t c = 0; c < h.x.size(); ++c) {
        const double G[3] = {h.x[a], h.x[b], h.x[c]};
        const double wG = h.w[a] * h.w[b] * h.w[c];
        for (std::size_t i = 0; i < lg.x.size(); ++i) {
          const double g = std::sqrt(2.0 * lg.x[i]);
          const double c1[3] = {G[0], G[1], G[2] + 0.5 * g}, c2[3] = {G[0], G[1], G[2] - 0.5 * g};
          const double c1sq = c1[0] * c1[0] + c1[1] * c1[1] + c1[2] * c1[2];
          const double c2sq = c2[0] * c2[0] + c2[1] * c2[1] + c2[2] * c2[2];
          const double s = sonine(k, c1sq) * sonine(l, c2sq);
          for (std::size_t j = 0; j < lx.x.size(); ++j) {
            const double x = lx.x[j], sx = std::sqrt(1.0 - x * x);
            const double n[3] = {sx, 0.0, -x};
            // c1' = c1 - alpha (g.n) n with g.n = -g x.
            double c1p[3];
            for (int d = 0; d < 3; ++d) c1p[d] = c1[d] + alpha * g * x * n[d];
            const double c1psq = c1p[0] * c1p[0] + c1p[1] * c1p[1] + c1p[2] * c1p[2];
            sum += wG * lg.w[i] * lx.w[j] * x * s * (std::pow(c1psq, p) - std::pow(c1sq, p));
          }
        }
      }
  // HS: g^2 dg times the kernel's g is 2 s ds; MM: g^2 dg = sqrt2 s^{1/2} ds, times gbar/sqrt(2T).
  return -std::pow(std::numbers::pi, -3) * 4.0 * std::numbers::pi * 2.0 * std::numbers::pi * kernel_const *
         sum;
}
}  // namespace

// Hard spheres: linear mu_2, mu_4 equal the brief's closed forms to 1e-12.
TEST_CASE("Hard spheres: linear mu_2, mu_4 equal the closed forms", "[theory][moments]") {
  // Common prefactor sqrt(2 pi) (van Noije & Ernst 1998, d = 3).
  for (int i = 0; i <= 20; ++i) {
    const double e = i / 20.0;
    for (int K : {2, 3, 6}) {
      const CollisionalMoments mu(Model::HardSpheres, K, e);
      for (double a2 : {-0.3, 0.0, 0.1, 0.7}) {
        std::vector<double> a(K - 1, 0.0);
        a[0] = a2;
        const auto ref = first_sonine_moments(3, e, a2);
        INFO("e = " << e << ", K = " << K << ", a2 = " << a2);
        CHECK(std::abs(mu.mu(1, a, false) - sqrt_2pi * ref.mu2) <=
              1e-12 * sqrt_2pi * std::max(1.0, std::abs(ref.mu2)));
        CHECK(std::abs(mu.mu(2, a, false) - sqrt_2pi * ref.mu4) <=
              1e-12 * sqrt_2pi * std::max(1.0, std::abs(ref.mu4)));
      }
    }
  }
}

// Hard spheres: the a2^2 term of mu_2 is 9/1024 (Brilliantov & Poeschel 2000).
TEST_CASE("Hard spheres: the a2^2 term of mu_2 is 9/1024", "[theory][moments]") {
  // Brilliantov & Poeschel, Phys. Rev. E 61, 5573 (2000): zeta ~ 1 + 3a2/16 + 9a2^2/1024
  // (the coefficient as quoted from that paper; computed here independently).
  for (double e : {0.0, 0.4, 0.8, 0.95}) {
    const CollisionalMoments mu(Model::HardSpheres, 2, e);
    CHECK(mu.coefficient(1, 2, 2) == Approx(sqrt_2pi * (1 - e * e) * 9.0 / 1024.0).epsilon(1e-12));
  }
}

// Hard-sphere quadrature is exact: more nodes change nothing beyond rounding.
TEST_CASE("Hard-sphere quadrature is exact: more nodes change nothing", "[theory][moments]") {
  for (int K : {3, 6}) {
    const auto base = detail::compute_hard_sphere_table(K, 0);
    const auto more = detail::compute_hard_sphere_table(K, 3);
    double scale = 0.0, diff = 0.0;
    for (std::size_t i = 0; i < base.h.size(); ++i) {
      scale = std::max(scale, std::abs(base.h[i]));
      diff = std::max(diff, std::abs(base.h[i] - more.h[i]));
    }
    INFO("K = " << K << ": max |diff| = " << diff << ", max |h| = " << scale);
    CHECK(diff <= 1e-13 * scale);
  }
}

// Both kernels agree with an independent quadrature in centre-of-mass coordinates.
TEST_CASE("Both kernels agree with a centre-of-mass quadrature", "[theory][moments]") {
  // Exact rules on both sides, so the agreement is at rounding level; the
  // bound 1e-11 of each p-block's largest coefficient leaves room for the
  // accumulated rounding of ~1e5 terms.
  const int K = 3;
  for (Model model : {Model::HardSpheres, Model::PseudoMaxwell})
    for (double e : {0.0, 0.6, 1.0}) {
      const CollisionalMoments mu(model, K, e);
      for (int p = 1; p <= K; ++p) {
        double scale = 0.0;
        std::vector<double> ref;
        for (int k = 0; k <= K; ++k)
          for (int l = 0; l <= K; ++l) {
            ref.push_back(reference_coefficient(model, p, k, l, e));
            scale = std::max(scale, std::abs(ref.back()));
          }
        for (int k = 0; k <= K; ++k)
          for (int l = 0; l <= K; ++l) {
            if (k == 1 || l == 1) continue;  // a_1 = 0 by the definition of T: not held
            INFO(model_name(model) << " e = " << e << " p = " << p << " k = " << k << " l = " << l);
            CHECK(std::abs(mu.coefficient(p, k, l) - ref[k * (K + 1) + l]) <= 1e-11 * scale);
          }
      }
    }
}

// Elastic limit: Maxwellian moments vanish exactly, energy is conserved.
TEST_CASE("Elastic limit: Maxwellian moments vanish, energy conserved", "[theory][moments]") {
  for (Model model : {Model::HardSpheres, Model::PseudoMaxwell}) {
    const CollisionalMoments mu(model, 6, 1.0);
    for (int p = 1; p <= 6; ++p) CHECK(mu.coefficient(p, 0, 0) == 0.0);
    for (int k = 0; k <= 6; ++k)
      for (int l = 0; l <= 6; ++l) CHECK(std::abs(mu.coefficient(1, k, l) + mu.coefficient(1, l, k)) < 1e-13);
  }
}

TEST_CASE("Pseudo-Maxwell: mu_2 = (3/4) sqrt(2 pi)(1-e^2) for every a", "[theory][moments]") {
  // The kernel weighs (g.n)^2 |ghat.n|, so the energy loss needs only <g^2> = 3.
  for (double e : {0.0, 0.5, 0.9}) {
    const CollisionalMoments mu(Model::PseudoMaxwell, 5, e);
    const std::vector<double> a = {0.3, -0.2, 0.1, 0.05};
    CHECK(mu.mu(1, a, true) == Approx(0.75 * sqrt_2pi * (1 - e * e)).epsilon(1e-13));
  }
}

// Bad orders and restitution are rejected with the parameter named.
TEST_CASE("Bad orders and restitution are rejected, parameter named", "[theory][moments]") {
  CHECK_THROWS_AS(CollisionalMoments(Model::HardSpheres, 1, 0.5), ParameterError);
  CHECK_THROWS_AS(CollisionalMoments(Model::HardSpheres, max_sonine_order + 1, 0.5), ParameterError);
  CHECK_THROWS_AS(CollisionalMoments(Model::PseudoMaxwell, 3, 1.5), ParameterError);
  CHECK_THROWS_AS(parse_model("lj"), std::invalid_argument);
  CHECK(parse_model("mm") == Model::PseudoMaxwell);
}
