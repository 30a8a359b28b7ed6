// Moment equations: steady states against the brief's closed forms, the
// pseudo-Maxwell closure and small-inelasticity limit, Newton against the
// long-time limit of both integrators, time scaling, e = 1, stiff starts.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "granular/theory/closed_forms.hpp"
#include "granular/theory/enskog.hpp"
#include "granular/theory/error.hpp"
#include "granular/theory/moment_equations.hpp"

using namespace granular::theory;

namespace {
MomentParams params(Model model, int K, bool nonlinear, double e, double F = 1.0, double n = 0.4,
                    double chi = 1.7) {
  MomentParams p;
  p.model = model, p.order = K, p.nonlinear = nonlinear, p.e = e, p.F = F, p.n = n, p.chi = chi;
  return p;
}
}  // namespace

// Hard spheres, K = 2, linear: steady a2 is a2^HS(3, e) to 1e-12 for e = 0 .. 0.99.
TEST_CASE("Hard spheres, K = 2, linear: steady a2 is a2^HS(3, e)", "[theory][ode]") {
  for (int i = 0; i < 100; ++i) {
    const double e = i / 100.0;
    const SteadyState s = solve_steady(params(Model::HardSpheres, 2, false, e));
    INFO("e = " << e);
    CHECK(std::abs(s.a[0] - a2_hard_spheres(3, e)) <= 1e-12);
  }
  // Close to elastic the value itself is ~ -(1-e)/4: compare relatively.
  for (double e : {1 - 1e-6, 1 - 1e-9}) {
    const SteadyState s = solve_steady(params(Model::HardSpheres, 2, false, e));
    CHECK(s.a[0] == Approx(a2_hard_spheres(3, e)).epsilon(1e-9));
  }
}

// Steady T obeys the energy balance of the brief (K = 2 linear) and of the model.
TEST_CASE("Steady T obeys the energy balance (brief and model)", "[theory][ode]") {
  for (double e : {0.0, 0.3, 0.7, 0.95}) {
    const MomentParams p = params(Model::HardSpheres, 2, false, e, 2.5, 0.3, 1.9);
    const SteadyState s = solve_steady(p);
    // Newton is exact to rounding; the brief's formula uses 1 - e^2 directly.
    CHECK(s.T == Approx(steady_temperature(p.F, e, p.n, p.chi, s.a[0])).epsilon(1e-13));
    // The long-time limit of CVODE reaches it to its tolerance.
    EvolveOptions o;
    o.rtol = 1e-10, o.atol = 1e-13, o.T0 = 3.0 * s.T;
    const SteadyState r = steady_by_relaxation(p, o);
    CHECK(r.T == Approx(steady_temperature(p.F, e, p.n, p.chi, r.a[0])).epsilon(1e-8));
  }
  // Nonlinear and K > 2: mu_2 also has a2^2 and a3.. terms; T follows the
  // model's own balance 6F = n chi (2T)^{3/2} mu_2(a).
  for (Model m : {Model::HardSpheres, Model::PseudoMaxwell}) {
    const MomentParams p = params(m, 4, true, 0.4);
    EvolveOptions o;
    o.rtol = 1e-10, o.atol = 1e-13;
    const SteadyState r = steady_by_relaxation(p, o);
    CHECK(r.T == Approx(energy_balance_temperature(p, r.a)).epsilon(1e-8));
  }
  // Pseudo-Maxwell: zeta = (3/4) zeta_HS(a2 = 0), independent of a.
  const MomentParams mm = params(Model::PseudoMaxwell, 3, true, 0.5);
  const SteadyState s = solve_steady(mm);
  CHECK(std::pow(s.T, 1.5) ==
        Approx((4.0 / 3.0) * std::pow(steady_temperature(1.0, 0.5, 0.4, 1.7, 0.0), 1.5)).epsilon(1e-13));
}

// Newton agrees with the long-time limit of CVODE and of the explicit method.
TEST_CASE("Newton agrees with long-time CVODE and explicit", "[theory][ode]") {
  for (Model m : {Model::HardSpheres, Model::PseudoMaxwell})
    for (int K : {2, 3, 6})
      for (bool nl : {false, true})
        for (double e : {0.1, 0.8}) {
          const MomentParams p = params(m, K, nl, e);
          const SteadyState s = solve_steady(p);
          for (Integrator integ : {Integrator::Cvode, Integrator::Explicit}) {
            EvolveOptions o;
            o.integrator = integ, o.rtol = 1e-11, o.atol = 1e-14, o.T0 = 0.2 * s.T;
            const SteadyState r = steady_by_relaxation(p, o);
            INFO(model_name(m) << " K = " << K << " nonlinear = " << nl << " e = " << e << " "
                               << integrator_name(integ));
            // Tolerance: the integrators' relative tolerance 1e-11 times the
            // number of steps' worth of error growth (~1e2), on O(1) variables.
            for (int k = 0; k < K - 1; ++k) CHECK(std::abs(r.a[k] - s.a[k]) <= 1e-9);
            CHECK(r.T == Approx(s.T).epsilon(1e-9));
          }
        }
}

// CVODE with difference-quotient Jacobians reaches the same steady state.
TEST_CASE("CVODE with difference-quotient Jacobians: same steady state", "[theory][ode]") {
  const MomentParams p = params(Model::HardSpheres, 5, true, 0.6);
  const SteadyState s = solve_steady(p);
  EvolveOptions o;
  o.analytic_jacobian = false, o.rtol = 1e-11, o.atol = 1e-14, o.T0 = 2 * s.T;
  const SteadyState r = steady_by_relaxation(p, o);
  // Same tolerance argument as for the analytic Jacobian above.
  for (int k = 0; k < 4; ++k) CHECK(std::abs(r.a[k] - s.a[k]) <= 1e-9);
  CHECK(r.stats.jac_evals > 0);
  CHECK(r.stats.rhs_evals > r.stats.steps);
}

// Pseudo-Maxwell: the hierarchy closes and a2 -> 4 eps^2 as e -> 1.
TEST_CASE("Pseudo-Maxwell: hierarchy closes, a2 -> 4 eps^2 as e -> 1", "[theory][ode]") {
  // Closure: a_k of a truncation K is exact, so it cannot change with K.
  for (double e : {0.0, 0.5, 0.9}) {
    const SteadyState s3 = solve_steady(params(Model::PseudoMaxwell, 3, true, e));
    const SteadyState s7 = solve_steady(params(Model::PseudoMaxwell, 7, true, e));
    CHECK(s7.a[0] == Approx(s3.a[0]).epsilon(1e-12));
    CHECK(s7.a[1] == Approx(s3.a[1]).epsilon(1e-11));
  }
  // Small inelasticity: a2 = 4 eps^2 (1 + O(eps)), eps = (1-e^2)/4. The
  // relative deviation must vanish linearly in eps.
  double prev_dev = 0.0, prev_eps = 0.0;
  for (double e : {0.99, 0.999, 0.9999}) {
    const double eps = (1 - e * e) / 4;
    const double ratio = solve_steady(params(Model::PseudoMaxwell, 2, true, e)).a[0] / (4 * eps * eps);
    const double dev = std::abs(ratio - 1);
    if (prev_eps > 0) CHECK(dev / prev_dev == Approx(eps / prev_eps).epsilon(0.05));
    prev_dev = dev, prev_eps = eps;
  }
  CHECK(prev_dev < 1e-3);
}

// Doubling F only rescales time: a_k(t) collapse in collision times.
TEST_CASE("Doubling F only rescales time (collapse in collision times)", "[theory][ode]") {
  // T -> lambda T, t -> t / sqrt(lambda), F -> lambda^{3/2} F leaves the
  // equations invariant; with T0 a fixed fraction of the steady T the
  // curves a_k(t nu_coll) coincide.
  std::vector<std::vector<double>> curves;
  for (double F : {1.0, 2.0}) {
    const MomentParams p = params(Model::HardSpheres, 4, true, 0.3, F);
    const double Ts = solve_steady(p).T;
    const double nu = collision_frequency(p, Ts);
    std::vector<double> times;
    for (int i = 0; i <= 20; ++i) times.push_back(i * 0.5 / nu);
    EvolveOptions o;
    o.rtol = 1e-11, o.atol = 1e-15, o.T0 = 0.01 * Ts;
    const Trajectory tr = evolve(p, o, times);
    std::vector<double> c;
    for (const auto& s : tr.states) {
      c.push_back(s.T / Ts);
      for (double a : s.a) c.push_back(a);
    }
    curves.push_back(c);
  }
  for (std::size_t i = 0; i < curves[0].size(); ++i) CHECK(std::abs(curves[0][i] - curves[1][i]) <= 1e-8);
}

TEST_CASE("e = 1: no steady state is reported, and T grows as T0 + 2Ft", "[theory][ode]") {
  const MomentParams p = params(Model::HardSpheres, 4, true, 1.0);
  CHECK_THROWS_AS(solve_steady(p), NoSteadyState);
  CHECK_THROWS_AS(steady_by_relaxation(p, EvolveOptions{}), NoSteadyState);
  // Elastic collisions conserve energy and the Maxwellian; white noise keeps
  // a Maxwellian Maxwellian: the state is exact.
  const std::vector<double> times = {0.0, 1.0, 10.0, 100.0};
  EvolveOptions o;
  o.T0 = 0.5, o.rtol = 1e-12;
  const Trajectory tr = evolve(p, o, times);
  for (const auto& s : tr.states) {
    CHECK(s.T == Approx(0.5 + 2.0 * p.F * s.t).epsilon(1e-9));
    for (double a : s.a) CHECK(std::abs(a) < 1e-12);
  }
}

// Stiff and extreme starts converge with CVODE, and the step cap stops the explicit method.
TEST_CASE("Stiff starts converge with CVODE, step cap stops explicit", "[theory][ode]") {
  const MomentParams p = params(Model::HardSpheres, 10, true, 0.0);
  const SteadyState s = solve_steady(p);
  struct Case {
    int K;
    double e, factor;
  };
  // T0 = 1e6 T_steady starts a cooling-dominated transient; at K = 10 that is
  // only bounded for moderate inelasticity (see the next test), so e = 0 is run at K = 6.
  for (const Case c : {Case{10, 0.0, 1e-6}, Case{6, 0.0, 1e6}, Case{10, 0.5, 1e6}, Case{6, 0.0, 1e-6}}) {
    const MomentParams pc = params(Model::HardSpheres, c.K, true, c.e);
    const SteadyState sc = solve_steady(pc);
    EvolveOptions o;
    o.rtol = 1e-10, o.atol = 1e-13, o.T0 = c.factor * sc.T;
    const SteadyState r = steady_by_relaxation(pc, o);
    INFO("K = " << c.K << ", e = " << c.e << ", T0 = " << c.factor << " T_steady");
    CHECK(r.a[0] == Approx(sc.a[0]).epsilon(1e-7));
    CHECK(r.T == Approx(sc.T).epsilon(1e-7));
  }
  EvolveOptions big;
  big.rtol = 1e-10, big.atol = 1e-13, big.T0 = s.T;
  big.a0.assign(9, 0.0);
  big.a0[0] = 0.5, big.a0[1] = -0.3;
  const SteadyState r = steady_by_relaxation(p, big);
  CHECK(r.a[0] == Approx(s.a[0]).epsilon(1e-7));
  // Nearly elastic: the temperature relaxes 1e9 times slower than a collision;
  // an explicit method needs far more steps than a small cap allows.
  const MomentParams slow = params(Model::HardSpheres, 3, true, 1 - 1e-9);
  EvolveOptions capped;
  capped.integrator = Integrator::Explicit, capped.max_steps = 2000;
  capped.T0 = 0.5 * solve_steady(slow).T;
  CHECK_THROWS_AS(steady_by_relaxation(slow, capped), SolverError);
  // ... while CVODE gets there.
  EvolveOptions bdf = capped;
  bdf.integrator = Integrator::Cvode, bdf.max_steps = 100000;
  const SteadyState rs = steady_by_relaxation(slow, bdf);
  CHECK(rs.T == Approx(solve_steady(slow).T).epsilon(1e-6));
}

// A truncation without bounded solution is reported, not integrated forever.
TEST_CASE("A truncation without bounded solution is reported", "[theory][ode]") {
  // K = 10, e = 0, T0 = 1e6 T_steady: while forcing is negligible the high
  // a_k of the truncated hierarchy grow without bound (the cooling term
  // p m_p zeta outgrows their collisional relaxation); the RHS becomes
  // non-finite and CVODE stops with an error.
  const MomentParams p = params(Model::HardSpheres, 10, true, 0.0);
  EvolveOptions o;
  o.T0 = 1e6 * solve_steady(p).T;
  CHECK_THROWS_AS(steady_by_relaxation(p, o), SolverError);
}

TEST_CASE("Analytic Jacobian matches central differences", "[theory][ode]") {
  for (Model m : {Model::HardSpheres, Model::PseudoMaxwell})
    for (bool nl : {false, true}) {
      const MomentSystem sys(params(m, 5, nl, 0.35, 1.3));
      const std::vector<double> y = {std::log(0.7), 0.05, -0.02, 0.01, 0.004};
      const int n = sys.size();
      std::vector<double> jac(n * n), fp(n), fm(n);
      sys.jacobian(y, jac);
      for (int j = 0; j < n; ++j) {
        const double h = 1e-6;
        std::vector<double> yp = y, ym = y;
        yp[j] += h, ym[j] -= h;
        sys.rhs(yp, fp), sys.rhs(ym, fm);
        for (int i = 0; i < n; ++i) {
          const double fd = (fp[i] - fm[i]) / (2 * h);
          // Central differences: error ~ h^2 f''' + eps f / h ~ 1e-9 here.
          CHECK(std::abs(jac[i * n + j] - fd) <= 1e-7 * (1.0 + std::abs(fd)));
        }
      }
    }
}

TEST_CASE("Invalid moment parameters are rejected", "[theory][ode]") {
  CHECK_THROWS_AS(solve_steady(params(Model::HardSpheres, 1, false, 0.5)), ParameterError);
  CHECK_THROWS_AS(solve_steady(params(Model::HardSpheres, 3, false, -0.1)), ParameterError);
  CHECK_THROWS_AS(solve_steady(params(Model::HardSpheres, 3, false, 0.5, 0.0)), ParameterError);
  CHECK_THROWS_AS(solve_steady(params(Model::HardSpheres, 3, false, 0.5, 1.0, -1.0)), ParameterError);
  EvolveOptions o;
  o.T0 = -1;
  const std::vector<double> t = {1.0};
  CHECK_THROWS_AS(evolve(params(Model::HardSpheres, 3, false, 0.5), o, t), ParameterError);
  o.T0 = 1;
  o.a0 = {0.1};
  CHECK_THROWS_AS(evolve(params(Model::HardSpheres, 3, false, 0.5), o, t), std::invalid_argument);
}
