// Discrete kicks in the moment equations (docs/physics.md, "Discrete kicks"):
// the Gaussian kick coefficients c_{p,q}, the hard-sphere collision rate
// phi(a), the pair-kick jump generator (its p = 1 term, Jacobian, steady
// state, 1/R limit, the exact pseudo-Maxwell result) and the periodic orbit of
// synchronous kicks (fixed point of the period map, cycle average, 1/R^2 limit).
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "granular/theory/collisional_moments.hpp"
#include "granular/theory/discrete_forcing.hpp"
#include "granular/theory/error.hpp"
#include "granular/theory/moment_equations.hpp"
#include "granular/theory/sonine.hpp"
#include "quadrature.hpp"

using namespace granular::theory;

namespace {
MomentParams params(Model model, int K, bool nonlinear, double e, Forcing f, double R) {
  MomentParams p;
  p.model = model, p.order = K, p.nonlinear = nonlinear, p.e = e, p.F = 1.3, p.n = 0.4, p.chi = 1.7;
  p.forcing = f, p.kick_ratio = R;
  return p;
}
MomentParams white_of(MomentParams p) {
  p.forcing = Forcing::WhiteNoise;
  return p;
}
}  // namespace

// Kick coefficients: exact values, the white-noise term, and Gaussian moments by Monte Carlo.
TEST_CASE("Kick coefficients: exact values, Monte Carlo moments", "[theory][kicks]") {
  // E|v+w|^{2p} = sum_q c_{p,q} s^{2(p-q)} |v|^{2q}: by hand from the noncentral
  // chi-square moments (k = 3): E X = 3 + L, E X^2 = 15 + 10 L + L^2,
  // E X^3 = 105 + 105 L + 21 L^2 + L^3, L = |v|^2/s^2.
  CHECK(kick_coefficient(1, 0) == 3.0);
  CHECK(kick_coefficient(2, 0) == 15.0);
  CHECK(kick_coefficient(2, 1) == 10.0);
  CHECK(kick_coefficient(3, 0) == 105.0);
  CHECK(kick_coefficient(3, 1) == 105.0);
  CHECK(kick_coefficient(3, 2) == 21.0);
  for (int p = 0; p <= 12; ++p) {
    CHECK(kick_coefficient(p, p) == 1.0);
    // The q = p-1 term is the white-noise one: lambda s^2 c_{p,p-1} = 2F p(2p+1).
    if (p >= 1) CHECK(kick_coefficient(p, p - 1) == p * (2.0 * p + 1.0));
    // q = 0 is E|w|^{2p}/s^{2p} = (2p+1)!!.
    double dfact = 1.0;
    for (int i = 1; i <= p; ++i) dfact *= 2.0 * i + 1.0;
    CHECK(kick_coefficient(p, 0) == Approx(dfact).epsilon(1e-15));
  }
  CHECK_THROWS_AS(kick_coefficient(2, 3), ParameterError);

  // Monte Carlo with a fixed seed: 2e5 Gaussian kicks added to a fixed v;
  // tolerance 4 standard errors of the sample mean of |v+w|^{2p} (a relative
  // error of c_{p,q} of about 1 % for p <= 4 would be seen).
  std::mt19937_64 rng(20261218);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double v[3] = {0.7, -0.3, 1.1}, s = 0.8;
  const double v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
  const int n = 200000, pmax = 5;
  std::vector<double> sum(pmax + 1, 0.0), sum2(pmax + 1, 0.0);
  for (int i = 0; i < n; ++i) {
    double r2 = 0.0;
    for (double c : v) {
      const double x = c + s * gauss(rng);
      r2 += x * x;
    }
    double pw = 1.0;
    for (int p = 1; p <= pmax; ++p) {
      pw *= r2;
      sum[p] += pw, sum2[p] += pw * pw;
    }
  }
  for (int p = 1; p <= pmax; ++p) {
    double exact = 0.0;
    for (int q = 0; q <= p; ++q) exact += kick_coefficient(p, q) * std::pow(s * s, p - q) * std::pow(v2, q);
    const double mean = sum[p] / n, se = std::sqrt((sum2[p] / n - mean * mean) / (n - 1));
    INFO("p = " << p << ", MC " << mean << " +- " << se << ", exact " << exact);
    CHECK(std::abs(mean - exact) <= 4.0 * se);
  }
}

// The kick map: a Maxwellian stays Maxwellian at T + s^2, moments map by c_{p,q}.
TEST_CASE("Kick map: Maxwellian stays Maxwellian, moments by c_pq", "[theory][kicks]") {
  // A Gaussian convolved with a Gaussian is Gaussian: exact.
  const MomentState m{0.0, 1.3, std::vector<double>(5, 0.0)};
  const MomentState k = apply_kick(m, 0.4);
  CHECK(k.T == Approx(1.7).epsilon(1e-15));
  for (double a : k.a) CHECK(std::abs(a) <= 1e-14);
  // A non-Gaussian state: the unscaled M_2 = <v^4> maps to M_2 + 10 s^2 M_1 + 15 s^4.
  const MomentState g{0.0, 0.9, {0.05, -0.01, 0.02}};
  const double s2 = 0.3;
  const MomentState h = apply_kick(g, s2);
  const std::vector<double> a_in = {0.0, 0.05, -0.01, 0.02}, a_out = {0.0, h.a[0], h.a[1], h.a[2]};
  const std::vector<double> mi = moments_from_coefficients(a_in), mo = moments_from_coefficients(a_out);
  const double M1 = 2.0 * g.T * mi[1], M2 = 4.0 * g.T * g.T * mi[2];
  CHECK(4.0 * h.T * h.T * mo[2] == Approx(M2 + 10.0 * s2 * M1 + 15.0 * s2 * s2).epsilon(1e-14));
  CHECK(h.T == Approx(g.T + s2).epsilon(1e-15));
}

// Hard-sphere collision rate phi(a): -a2/16, exact quadrature, independent 1D/2D integrals.
TEST_CASE("Hard-sphere collision rate phi(a): -a2/16, quadrature", "[theory][kicks]") {
  // Brief, "Enskog theory": nu_coll = 4 sqrt(pi) n chi sqrt(T) (1 - a2/16).
  const int K = 6;
  const CollisionalMoments mu(Model::HardSpheres, K, 0.3);
  CHECK(mu.collision_rate_coefficient(0, 0) == 1.0);
  CHECK(mu.collision_rate_coefficient(2, 0) + mu.collision_rate_coefficient(0, 2) ==
        Approx(-1.0 / 16.0).epsilon(1e-13));
  // More nodes change nothing (the rules are exact for the degrees that occur).
  const std::vector<double> base = detail::hard_sphere_rate_coefficients(K),
                            more = detail::hard_sphere_rate_coefficients(K, 5);
  for (std::size_t i = 0; i < base.size(); ++i) CHECK(std::abs(base[i] - more[i]) <= 1e-13);
  // Independent route: psi_kl = int int f_MB f_MB S_k S_l <|c1 - c2|>_angles / <|c12|>_MB,
  // the angular average ((c1+c2)^3 - |c1-c2|^3)/(6 c1 c2), by Gauss-Legendre on
  // [0, 9]^2 split at the kink c2 = c1.
  const auto outer = detail::gauss_legendre(120, 0.0, 9.0);
  const double fnorm = 4.0 / std::sqrt(std::numbers::pi),
               mb = 2.0 * std::numbers::sqrt2 / std::sqrt(std::numbers::pi);
  std::vector<double> psi((K + 1) * (K + 1), 0.0), s1(K + 1), s2(K + 1);
  for (std::size_t i = 0; i < outer.x.size(); ++i) {
    const double c1 = outer.x[i];
    sonine_all(K, c1 * c1, s1);
    for (int part = 0; part < 2; ++part) {
      const auto inner =
          part == 0 ? detail::gauss_legendre(60, 0.0, c1) : detail::gauss_legendre(60, c1, 9.0);
      for (std::size_t j = 0; j < inner.x.size(); ++j) {
        const double c2 = inner.x[j];
        sonine_all(K, c2 * c2, s2);
        const double ang = (std::pow(c1 + c2, 3) - std::pow(std::abs(c1 - c2), 3)) / (6.0 * c1 * c2);
        const double w = outer.w[i] * inner.w[j] * fnorm * fnorm * c1 * c1 * c2 * c2 *
                         std::exp(-c1 * c1 - c2 * c2) * ang / mb;
        for (int k = 0; k <= K; ++k)
          for (int l = 0; l <= K; ++l) psi[k * (K + 1) + l] += w * s1[k] * s2[l];
      }
    }
  }
  for (int k = 0; k <= K; ++k)
    for (int l = 0; l <= K; ++l) {
      if (k == 1 || l == 1) continue;  // a_1 = 0: never used
      INFO("k = " << k << ", l = " << l);
      CHECK(std::abs(mu.collision_rate_coefficient(k, l) - psi[k * (K + 1) + l]) <= 1e-10);
    }
  // Pseudo-Maxwell: the rate does not depend on g.
  const CollisionalMoments mm(Model::PseudoMaxwell, K, 0.3);
  const std::vector<double> a = {0.1, -0.02, 0.03, 0.0, 0.01};
  CHECK(mm.collision_rate(a, true) == 1.0);
}

TEST_CASE("White noise is unchanged by the new fields, bit for bit", "[theory][kicks]") {
  for (Model m : {Model::HardSpheres, Model::PseudoMaxwell}) {
    MomentParams p = params(m, 5, true, 0.4, Forcing::WhiteNoise, 10.0), q = p;
    q.kick_ratio = 3.7;  // ignored for white noise
    const SteadyState a = solve_steady(p), b = solve_steady(q);
    CHECK(a.T == b.T);
    CHECK(a.a == b.a);
    CHECK(a.kick_interval == 0.0);
  }
}

// Pairs: energy equation is the white-noise one, the extra terms vanish as 1/R, analytic Jacobian.
TEST_CASE("Pairs: white-noise energy equation, extras vanish as 1/R", "[theory][kicks]") {
  for (Model m : {Model::HardSpheres, Model::PseudoMaxwell}) {
    const int K = 5;
    const std::vector<double> y = {std::log(0.8), 0.04, -0.01, 0.012, -0.004};
    const MomentSystem white(white_of(params(m, K, true, 0.3, Forcing::Pairs, 1.0)));
    std::vector<double> fw(K), f1(K), f2(K);
    white.rhs(y, fw);
    const MomentSystem pairs1(params(m, K, true, 0.3, Forcing::Pairs, 1e3));
    const MomentSystem pairs2(params(m, K, true, 0.3, Forcing::Pairs, 2e3));
    pairs1.rhs(y, f1);
    pairs2.rhs(y, f2);
    // p = 1: the jump generator gives exactly 6F = the white-noise energy input.
    CHECK(f1[0] == fw[0]);
    // p >= 2: the extra terms are O(eps) = O(1/R): doubling R halves them (to
    // O(1/R^2)). Except da3/dt: its O(eps) part is 12 eps F/T from a2 minus
    // 12 eps F/T from m3 (105 (3/2) eps F/T in dm3/dt), zero: one Gaussian
    // jump adds to the sixth cumulant only at O(s^6), so a3 is forced at
    // O(1/R^2) and doubling R quarters it.
    for (int k = 1; k < K; ++k) {
      const double d1 = f1[k] - fw[k], d2 = f2[k] - fw[k];
      INFO("row " << k);
      CHECK(d1 != 0.0);
      CHECK(d1 / d2 == Approx(k == 2 ? 4.0 : 2.0).epsilon(2e-3));
    }
    // Analytic Jacobian against central differences (pairs, and the
    // collisions-only flow of the synchronous scheme), R = 2 so that the
    // kick terms are large.
    for (Forcing f : {Forcing::Pairs, Forcing::Synchronous}) {
      const MomentSystem sys(params(m, K, true, 0.3, f, 2.0));
      std::vector<double> jac(K * K), fp(K), fm(K);
      sys.jacobian(y, jac);
      for (int j = 0; j < K; ++j) {
        std::vector<double> yp = y, ym = y;
        const double h = 1e-6;
        yp[j] += h, ym[j] -= h;
        sys.rhs(yp, fp);
        sys.rhs(ym, fm);
        for (int i = 0; i < K; ++i) {
          INFO("forcing " << forcing_name(f) << ", d f_" << i << "/d y_" << j);
          CHECK(jac[i * K + j] == Approx((fp[i] - fm[i]) / (2 * h)).epsilon(1e-7).margin(1e-8));
        }
      }
    }
  }
}

// Pairs: Newton steady state equals the long-time limit of the jump-generator ODE.
TEST_CASE("Pairs: Newton steady state is the jump ODE's limit", "[theory][kicks]") {
  for (Model m : {Model::HardSpheres, Model::PseudoMaxwell})
    for (double R : {1.0, 5.0}) {
      const MomentParams p = params(m, 4, true, 0.2, Forcing::Pairs, R);
      const SteadyState s = solve_steady(p);
      EvolveOptions o;
      o.rtol = 1e-11, o.atol = 1e-14, o.T0 = 0.5 * s.T;
      const SteadyState r = steady_by_relaxation(p, o);
      INFO(model_name(m) << ", R = " << R);
      CHECK(r.T == Approx(s.T).epsilon(1e-8));
      for (std::size_t k = 0; k < s.a.size(); ++k) CHECK(std::abs(r.a[k] - s.a[k]) <= 1e-9);
      CHECK(s.kick_interval == Approx(1.0 / (R * s.collision_frequency)).epsilon(1e-15));
    }
}

// Pseudo-Maxwell pairs: exact a2(R) from the independent degree-4 balance, K-independent.
TEST_CASE("Pseudo-Maxwell pairs: exact a2(R), K-independent", "[theory][kicks]") {
  // dsmc/README.md, "Exact pseudo-Maxwell moment balance": per collision
  // <d|v1|^4> = A m4 + B m2^2, A = (1+e)(e^3-e^2+9e-13)/24, B = 5(1+e)^2(e^2-2e+3)/72,
  // rate nu = 4 sqrt(pi) n chi sqrt(T). Pair kicks add 20F m2 + lambda E|w|^4 =
  // 20F m2 + 15 lambda (2F dt)^2 = 20F m2 + 60 F^2 dt to d m4/dt, dt = 1/(R nu),
  // and the energy balance gives F/(nu T) = (1-e^2)/8. So
  //   m4/m2^2 = -[(5/6)(1-e^2)(1 + (1-e^2)/(8R)) + B]/A,  a2 = (3/5) m4/m2^2 - 1.
  for (double e : {0.0, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99})
    for (double R : {0.5, 1.0, 2.0, 5.0, 10.0, 50.0}) {
      const double A = (1 + e) * (e * e * e - e * e + 9 * e - 13) / 24.0;
      const double B = 5 * (1 + e) * (1 + e) * (e * e - 2 * e + 3) / 72.0;
      const double x = 1 - e * e;
      const double a2 = 0.6 * (-((5.0 / 6.0) * x * (1 + x / (8 * R)) + B) / A) - 1.0;
      const SteadyState s2 = solve_steady(params(Model::PseudoMaxwell, 2, false, e, Forcing::Pairs, R));
      const SteadyState s6 = solve_steady(params(Model::PseudoMaxwell, 6, true, e, Forcing::Pairs, R));
      INFO("e = " << e << ", R = " << R);
      CHECK(std::abs(s2.a[0] - a2) <= 1e-13);
      CHECK(std::abs(s6.a[0] - a2) <= 1e-12);
    }
}

// Pairs: R -> infinity recovers white noise with R (a2(R) - a2(white)) -> b (analytic).
TEST_CASE("Pairs: R -> infinity recovers white noise, bias -> b/R", "[theory][kicks]") {
  for (Model m : {Model::HardSpheres, Model::PseudoMaxwell})
    for (double e : {0.1, 0.5, 0.9}) {
      const MomentParams p = params(m, 6, true, e, Forcing::Pairs, 1.0);
      const SteadyState w = solve_steady(white_of(p));
      const LeadingBias b = leading_bias(p);
      REQUIRE(b.power == 1);
      auto scaled = [&](double R, int k) {
        MomentParams q = p;
        q.kick_ratio = R;
        return R * (solve_steady(q).a[k] - w.a[k]);
      };
      // The remainder R d(R) - b is O(1/R): measured at R0 = 100, it must be
      // (R0/R) times smaller at R = 1e3, 1e4 (factor 1.5 for the next order;
      // a floor of 1e-9 for the Newton solution's rounding times R).
      for (int k : {0, 1}) {
        const double lead = k == 0 ? b.a2 : b.a3;
        const double r0 = std::abs(scaled(100.0, k) - lead);
        INFO(model_name(m) << ", e = " << e << ", a" << k + 2 << ", b = " << lead);
        CHECK(r0 < 0.5 * std::abs(lead));
        for (double R : {1e3, 1e4}) CHECK(std::abs(scaled(R, k) - lead) <= 1.5 * r0 * 100.0 / R + 1e-9);
      }
    }
}

// Sync: the orbit is a fixed point of one period, iterating the period map converges to it.
TEST_CASE("Sync: the orbit is a fixed point of one period", "[theory][kicks]") {
  for (Model m : {Model::HardSpheres, Model::PseudoMaxwell}) {
    const MomentParams p = params(m, 4, true, 0.3, Forcing::Synchronous, 2.0);
    const PeriodicOrbit o = solve_periodic_orbit(p);
    INFO(model_name(m));
    CHECK(o.kick_interval == Approx(1.0 / (2.0 * o.collision_frequency)).epsilon(1e-10));
    EvolveOptions eo;
    eo.rtol = 1e-12, eo.atol = 1e-15;
    // One period (flow, then the kick of variance 2F dt) maps the state after a kick to itself.
    const MomentState once = synchronous_period(p, o.after_kick, o.kick_interval, eo);
    CHECK(once.T == Approx(o.after_kick.T).epsilon(1e-10));
    for (std::size_t k = 0; k < once.a.size(); ++k) CHECK(std::abs(once.a[k] - o.after_kick.a[k]) <= 1e-10);
    // Iterating the map from the white-noise state, as a simulation would: the
    // slowest mode (temperature) decays by about exp(-(1-e^2)/(2R)) per period,
    // so 200 periods leave a transient below 1e-19.
    const SteadyState w = solve_steady(white_of(p));
    MomentState s{0.0, w.T, w.a};
    for (int i = 0; i < 200; ++i) s = synchronous_period(p, s, o.kick_interval, eo);
    CHECK(s.T == Approx(o.after_kick.T).epsilon(1e-9));
    for (std::size_t k = 0; k < s.a.size(); ++k) CHECK(std::abs(s.a[k] - o.after_kick.a[k]) <= 1e-9);
    // The kicked evolve() (dt of the orbit) reaches the same post-kick state.
    const double tk = 200 * o.kick_interval;
    EvolveOptions ev = eo;
    ev.T0 = w.T, ev.a0 = w.a;
    const Trajectory tr = evolve(p, ev, std::vector<double>{tk});
    CHECK(tr.states[0].T == Approx(o.after_kick.T).epsilon(1e-8));
    CHECK(std::abs(tr.states[0].a[0] - o.after_kick.a[0]) <= 1e-8);
  }
}

// Sync: the cycle average (Gauss-Legendre) against Simpson's rule on 2000 intervals.
TEST_CASE("Sync: Gauss-Legendre cycle average against Simpson", "[theory][kicks]") {
  for (Model m : {Model::HardSpheres, Model::PseudoMaxwell}) {
    const MomentParams p = params(m, 4, true, 0.1, Forcing::Synchronous, 1.0);
    const PeriodicOrbit o = solve_periodic_orbit(p);
    const int n = 2000;
    std::vector<double> times;
    for (int i = 0; i <= n; ++i) times.push_back(o.kick_interval * i / n);
    MomentParams flow = p;  // the kicked evolve starts with a flow of one full period
    EvolveOptions eo;
    eo.rtol = 1e-12, eo.atol = 1e-15, eo.T0 = o.after_kick.T, eo.a0 = o.after_kick.a;
    times.back() *= 1.0 - 1e-12;  // stay before the kick
    const Trajectory tr = evolve(flow, eo, times);
    double T = 0, a2 = 0, a3 = 0, coll = 0;
    for (int i = 0; i <= n; ++i) {
      const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
      const MomentState& s = tr.states[i];
      T += w * s.T, a2 += w * s.a[0], a3 += w * s.a[1];
      coll += w * collision_frequency(p, s.T, s.a);
    }
    const double h = o.kick_interval / n / 3.0;
    INFO(model_name(m));
    CHECK(T * h / o.kick_interval == Approx(o.T_mean).epsilon(1e-10));
    CHECK(std::abs(a2 * h / o.kick_interval - o.a_mean[0]) <= 1e-10);
    CHECK(std::abs(a3 * h / o.kick_interval - o.a_mean[1]) <= 1e-10);
    // R = 1: one collision per particle per period.
    CHECK(coll * h == Approx(1.0).epsilon(1e-9));
    // The state just before the kick is the end of the flow.
    CHECK(std::abs(tr.states.back().a[0] - o.before_kick.a[0]) <= 1e-9);
    // 48 phase nodes instead of 24 change nothing.
    OrbitOptions more;
    more.phase_nodes = 48;
    const PeriodicOrbit o48 = solve_periodic_orbit(p, more);
    CHECK(std::abs(o48.a_mean[0] - o.a_mean[0]) <= 1e-11);
  }
}

// Sync: no 1/R term, R^2 (a2(R) - a2(white)) converges to the Richardson coefficient.
TEST_CASE("Sync: no 1/R term, R^2 bias converges to Richardson b", "[theory][kicks]") {
  for (Model m : {Model::HardSpheres, Model::PseudoMaxwell})
    for (double e : {0.1, 0.7}) {
      const MomentParams p = params(m, 4, true, e, Forcing::Synchronous, 1.0);
      const SteadyState w = solve_steady(white_of(p));
      const LeadingBias b = leading_bias(p);
      REQUIRE(b.power == 2);
      auto d = [&](double R) {
        MomentParams q = p;
        q.kick_ratio = R;
        return solve_periodic_orbit(q).a_mean[0] - w.a[0];
      };
      const double d5 = d(5.0), d40 = d(40.0);
      INFO(model_name(m) << ", e = " << e << ", c = " << b.a2);
      // R d(R) -> 0: from R = 5 to 40 it falls by about 8 (1/R^2 behaviour), not
      // staying constant (a 1/R term would leave R d(R) unchanged).
      CHECK(std::abs(40.0 * d40) < 0.25 * std::abs(5.0 * d5));
      // R^2 d(R) = c + c'/R: at R = 40 the remainder is at most a quarter of
      // the Richardson estimate's own change from R = 5, plus the orbit's
      // precision (1e-10 in a2, times R^2).
      const double c5 = 25.0 * d5, c40 = 1600.0 * d40;
      CHECK(std::abs(c40 - b.a2) <= 0.25 * std::abs(c5 - b.a2) + 1600.0 * 1e-10);
    }
}

// Pseudo-Maxwell sync: the orbit's a2, a3 do not depend on K (closed hierarchy, triangular kicks).
TEST_CASE("Pseudo-Maxwell sync: orbit's a2, a3 do not depend on K", "[theory][kicks]") {
  for (double R : {1.0, 5.0}) {
    const PeriodicOrbit o3 =
        solve_periodic_orbit(params(Model::PseudoMaxwell, 3, false, 0.2, Forcing::Synchronous, R));
    const PeriodicOrbit o5 =
        solve_periodic_orbit(params(Model::PseudoMaxwell, 5, true, 0.2, Forcing::Synchronous, R));
    INFO("R = " << R);
    // The Newton update stops at 10 rtol = 1e-11 in each component.
    CHECK(std::abs(o3.a_mean[0] - o5.a_mean[0]) <= 1e-10);
    CHECK(std::abs(o3.a_mean[1] - o5.a_mean[1]) <= 1e-10);
    CHECK(o3.T_mean == Approx(o5.T_mean).epsilon(1e-10));
    CHECK(o3.kick_interval == Approx(o5.kick_interval).epsilon(1e-10));
  }
}
