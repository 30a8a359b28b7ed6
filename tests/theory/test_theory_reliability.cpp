// Regression tests of issue 32, second pass, in the theory library: GSL
// failures are typed errors (never GSL's abort), the periodic orbit's
// failures name what was given, the step cap per period, the T0 bounds of
// evolve.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "granular/theory/discrete_forcing.hpp"
#include "granular/theory/error.hpp"
#include "granular/theory/moment_equations.hpp"
#include "quadrature.hpp"

using Catch::Matchers::Contains;
using namespace granular::theory;

namespace {
MomentParams sync_params(Model model, int order, double e, double R) {
  MomentParams p;
  p.model = model;
  p.order = order;
  p.e = e;
  p.forcing = Forcing::Synchronous;
  p.kick_ratio = R;
  return p;
}
}  // namespace

// 32.3: GSL's default handler aborted the process on a Gauss-Legendre rule
// over an interval below 2e-16 (legendre.c: "|b - a| too small"). The
// library switches it off and reports the failure as a SolverError.
// A Gauss rule GSL cannot build is a SolverError, not an abort (32.3)
TEST_CASE("GSL failure is a SolverError, not an abort", "[theory][reliability32]") {
  CHECK_THROWS_AS(detail::gauss_legendre(24, 0.0, 1e-17), SolverError);
  CHECK_THROWS_WITH(detail::gauss_legendre(24, 0.0, 1e-17), Contains("24 nodes"));
  CHECK_THROWS_AS(detail::gauss_legendre(24, 1.0, 1.0), SolverError);
  // The handler stays off for later calls, and good rules still build.
  CHECK(detail::gauss_legendre(4, 0.0, 1.0).x.size() == 4);
}

// 32.3: R = 1e16 gave a kick interval below rounding; the orbit is solved
// for R in [0.01, 1e6] only (ParameterError naming kick_ratio outside).
// solve_periodic_orbit: kick_ratio outside [0.01, 1e6] is a ParameterError (32.3)
TEST_CASE("Periodic orbit: R out of range is a ParameterError", "[theory][reliability32]") {
  for (double R : {1e16, 1.000001e6, 0.0099, 1e-300}) {
    INFO("R = " << R);
    CHECK_THROWS_AS(solve_periodic_orbit(sync_params(Model::HardSpheres, 2, 0.5, R)), ParameterError);
    CHECK_THROWS_WITH(solve_periodic_orbit(sync_params(Model::HardSpheres, 2, 0.5, R)),
                      Contains("kick_ratio") && Contains("[0.01, 1e+06]"));
  }
  const PeriodicOrbit o = solve_periodic_orbit(sync_params(Model::HardSpheres, 2, 0.5, 1e6));
  CHECK(std::isfinite(o.a_mean.at(0)));
}

// 32.18: a Newton iterate with T0 = exp(x) = inf made the integrator throw
// "T0 = inf is outside (0, inf)", a value nobody gave; and the old message
// printed R with std::to_string. Now the period map treats such a point as
// out of range and the failure names e and R in shortest form.
// Periodic orbit failures name e and kick_ratio, not inner values (32.18)
TEST_CASE("Periodic orbit failures name e and R as given", "[theory][reliability32]") {
  for (const auto& [model, order] : {std::pair{Model::HardSpheres, 2}, std::pair{Model::PseudoMaxwell, 4}}) {
    try {
      (void)solve_periodic_orbit(sync_params(model, order, 0.5, 0.01));
      FAIL("expected a SolverError");
    } catch (const SolverError& e) {
      const std::string what = e.what();
      CHECK_THAT(what, Contains("e = 0.5") && Contains("kick_ratio 0.01"));
      CHECK_THAT(what, !Contains("T0") && !Contains("0.010000") && !Contains("gsl"));
    }
  }
}

// 32.8: a trial point's flow took up to 2e6 CVODE steps per period, so one
// solve ran for minutes. The flow over one period is capped
// (OrbitOptions::max_steps_per_period); a point beyond the cap is out of
// range. hs at e = 0.5, R = 10 needs 48 steps per period: with a cap of 10
// not even the first period is computed, and the solve says so.
// The flow of one period is capped; beyond it the orbit fails with a message (32.8)
TEST_CASE("Periodic orbit: the flow per period is capped", "[theory][reliability32]") {
  OrbitOptions o;
  o.max_steps_per_period = 10;
  CHECK_THROWS_AS(solve_periodic_orbit(sync_params(Model::HardSpheres, 2, 0.5, 10), o), SolverError);
  CHECK_THROWS_WITH(solve_periodic_orbit(sync_params(Model::HardSpheres, 2, 0.5, 10), o),
                    Contains("white-noise state cannot be computed") && Contains("kick_ratio 10"));
  o.max_steps_per_period = 0;
  CHECK_THROWS_AS(solve_periodic_orbit(sync_params(Model::HardSpheres, 2, 0.5, 10), o), ParameterError);
  // The default cap leaves the orbit as it was.
  CHECK(solve_periodic_orbit(sync_params(Model::HardSpheres, 2, 0.5, 10)).residual < 1e-8);
}

// 32.18: evolve(T0 = 1e-300) failed inside CVODE with its raw flag message;
// T0 is bounded as on the command line.
// evolve and steady_by_relaxation take T0 in [1e-100, 1e100] (32.18)
TEST_CASE("evolve, relaxation: T0 range checked", "[theory][reliability32]") {
  MomentParams p;
  p.e = 0.5;
  const std::vector<double> times = {0.0, 1.0};
  for (double T0 : {1e-300, 1e300, 1e-101}) {
    EvolveOptions o;
    o.T0 = T0;
    INFO("T0 = " << T0);
    CHECK_THROWS_AS(evolve(p, o, times), ParameterError);
    CHECK_THROWS_WITH(evolve(p, o, times), Contains("T0 = ") && Contains("is outside [1e-100, 1e+100]"));
    CHECK_THROWS_AS(steady_by_relaxation(p, o), ParameterError);
  }
  // Inside the bounds a start the integrator cannot follow names T0 and e.
  EvolveOptions o;
  o.T0 = 1e-60;
  CHECK_THROWS_AS(evolve(p, o, times), SolverError);
  CHECK_THROWS_WITH(evolve(p, o, times), Contains("evolve from T0 = 1e-60 at e = 0.5: "));
  o.T0 = 1e-20;
  CHECK(std::isfinite(evolve(p, o, times).states.back().T));
}

// 32.18: Newton's message printed "kick_ratio 0.000000" (std::to_string).
// Newton's failure prints e and kick_ratio in shortest form (32.18)
TEST_CASE("Newton's failure prints e and R shortest", "[theory][reliability32]") {
  MomentParams p;
  p.e = 0.5;
  p.forcing = Forcing::Pairs;
  p.kick_ratio = 1e-8;
  CHECK_THROWS_AS(solve_steady(p), SolverError);
  CHECK_THROWS_WITH(solve_steady(p),
                    Contains("e = 0.5,") && Contains("kick_ratio 1e-08") && !Contains("0.000000"));
}
