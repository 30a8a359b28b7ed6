// Benchmarks of the Sonine-moment solver (not a test; prints figures):
//  1. the steady a2..a6 table for 101 values of e at K = 6, nonlinear, both
//     models: cold (including the one-off hard-sphere quadrature) and warm;
//  2. the stiff and extreme cases: steps, RHS and Jacobian evaluations, wall
//     time and final error of the long-time limit, CVODE BDF versus explicit ERK.
// Usage: bench_theory [max_steps]   (default 1e6 steps per run)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "granular/theory/enskog.hpp"
#include "granular/theory/moment_equations.hpp"

using namespace granular::theory;
using Clock = std::chrono::steady_clock;

namespace {
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

double table_seconds(Model model, int K) {
  const auto start = Clock::now();
  double sink = 0.0;
  for (int i = 0; i <= 100; ++i) {
    MomentParams p;
    p.model = model, p.order = K, p.nonlinear = true, p.e = i / 100.0;
    if (i == 100) break;  // e = 1: no steady state (reported by the CLI row)
    sink += solve_steady(p).a[0];
  }
  if (!std::isfinite(sink)) std::printf("non-finite a2\n");
  return seconds_since(start);
}

struct Case {
  std::string name;
  int K;
  double e;
  double T0_factor;  // T0 = factor * T_steady (1 when e = 1: T0 = 1)
  std::vector<double> a0;
};
}  // namespace

int main(int argc, char** argv) {
  const long max_steps = argc > 1 ? std::atol(argv[1]) : 1'000'000;
  std::printf("# 101-point steady table, nonlinear (e = 0, 0.01, ..., 1; e = 1 has no steady state)\n");
  std::printf("%-6s %3s %14s %14s\n", "model", "K", "cold_s", "warm_s");
  for (Model m : {Model::HardSpheres, Model::PseudoMaxwell})
    for (int K : {6, 10}) {
      const double cold = table_seconds(m, K);
      double warm = 1e9;
      for (int r = 0; r < 5; ++r) warm = std::min(warm, table_seconds(m, K));
      std::printf("%-6s %3d %14.6f %14.6f\n", model_name(m), K, cold, warm);
    }

  const double nu = 0.2145;
  const std::vector<Case> cases = {
      {"e=0", 6, 0.0, 1.0, {}},
      {"e=0", 10, 0.0, 1.0, {}},
      {"e=1e-6", 6, 1e-6, 1.0, {}},
      {"e=1-1e-9", 6, 1 - 1e-9, 0.5, {}},
      {"e=1", 6, 1.0, 1.0, {}},
      {"T0=1e-6Ts", 10, 0.0, 1e-6, {}},
      {"T0=1e6Ts", 10, 0.0, 1e6, {}},
      {"T0=1e6Ts", 6, 0.0, 1e6, {}},
      {"T0=1e-6Ts,e=.5", 10, 0.5, 1e-6, {}},
      {"T0=1e6Ts,e=.5", 10, 0.5, 1e6, {}},
      {"large a_k", 6, 0.5, 1.0, {0.5, -0.3, 0.2, -0.1, 0.05}},
  };
  std::printf(
      "\n# stiff and extreme cases: hard spheres, nonlinear, nu = %g, F = 1, rtol = 1e-10, atol = 1e-13,\n"
      "# long-time limit (steady_by_relaxation), step cap %ld; error = max(|a2 - a2_Newton|, |T/T_Newton - "
      "1|)\n",
      nu, max_steps);
  std::printf("%-16s %3s %-9s %9s %9s %6s %10s %10s  %s\n", "case", "K", "method", "steps", "rhs", "jacs",
              "seconds", "error", "outcome");
  for (const Case& c : cases) {
    MomentParams p;
    p.order = c.K, p.nonlinear = true, p.e = c.e;
    p.n = number_density(nu), p.chi = chi_carnahan_starling(nu);
    double Ts = 1.0, a2s = 0.0;
    bool steady = true;
    try {
      const SteadyState s = solve_steady(p);
      Ts = s.T, a2s = s.a[0];
    } catch (const NoSteadyState&) {
      steady = false;
    }
    for (Integrator integ : {Integrator::Cvode, Integrator::Explicit}) {
      EvolveOptions o;
      o.integrator = integ, o.rtol = 1e-10, o.atol = 1e-13, o.max_steps = max_steps;
      o.T0 = c.T0_factor * Ts, o.a0 = c.a0;
      const auto start = Clock::now();
      try {
        const SteadyState r = steady_by_relaxation(p, o);
        const double err = std::max(std::abs(r.a[0] - a2s), std::abs(r.T / Ts - 1));
        std::printf("%-16s %3d %-9s %9ld %9ld %6ld %10.4f %10.2e  %s\n", c.name.c_str(), c.K,
                    integrator_name(integ), r.stats.steps, r.stats.rhs_evals, r.stats.jac_evals,
                    r.stats.seconds, err, "steady");
      } catch (const std::exception& ex) {
        std::printf("%-16s %3d %-9s %9s %9s %6s %10.4f %10s  %s%s\n", c.name.c_str(), c.K,
                    integrator_name(integ), "-", "-", "-", seconds_since(start), "-",
                    steady ? "failed: " : "reported: ", ex.what());
      }
    }
  }
  return 0;
}
