// The high-energy tail of DSMC (hard spheres) against the asymptotic theory
// (theory/tail.hpp; docs/physics.md, "High-energy tail"), at a size CI can
// afford: 4e6 particle samples per e (about 1.5 CPU s each in a release
// build), which reach c ~ 3.6-3.9 with 100 samples beyond. The issue's
// acceptance (b within 2 SE of 3/2 and A within 5 % of A_inf in the far
// window) needs the full-scale run of docs/measurements/tail.md (1e9
// samples, c ~ 5); here the *approach* is tested in windows a few-second run
// reaches. Tolerances: 4 jackknife SE (over 20 batches of consecutive
// snapshots) unless stated; the 5 % on A is the criterion, not a
// statistical tolerance (the SE of A_asym is ~0.2 % here).
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "granular/compare/stats/sonine_stats.hpp"
#include "granular/compare/stats/tail.hpp"
#include "granular/dsmc/gas.hpp"
#include "granular/theory/tail.hpp"

namespace compare = granular::compare;
namespace dsmc = granular::dsmc;
namespace theory = granular::theory;

namespace {

struct TailRun {
  std::vector<compare::TailHistogram> batches;
  std::uint64_t violations = 0;
};

TailRun tail_run(double e, std::uint64_t seed) {
  dsmc::Params p;
  p.particles = 20000;
  p.restitution = e;
  p.volume_fraction = 0.2145;
  p.transient = 20;
  p.interval = 3;  // reference collision times: a particle at c ~ 3 collides ~3x as often as the mean
  p.snapshots = 200;
  p.majorant = 12;  // above the fastest relative speeds of the tail (granular tail --help)
  p.seed = seed;
  compare::TailSampler s(compare::TailHistogram(0.5, 1.04, 14.0), 20, p.snapshots);
  std::vector<double> c(p.particles);
  TailRun r;
  dsmc::Gas gas(p);
  gas.run([&](const dsmc::Snapshot& snap) {
    const compare::VelocityView v(snap.vx, snap.vy, snap.vz, snap.count, snap.stride);
    const auto st = compare::sonine_statistics(v, {.max_order = 2});
    compare::scaled_speeds(v, st.mean_velocity, st.temperature, c);
    s.add_snapshot(c);
    r.violations = snap.majorant_violations;
  });
  r.batches = s.batches();
  return r;
}

}  // namespace

// DSMC tail at e = 0.1: not Maxwellian, b -> 3/2 and A -> A_inf within 5 % by c ~ 3.5.
TEST_CASE("DSMC tail at e = 0.1: b -> 3/2 and A -> A_inf within 5 %", "[dsmc][tail][heavy]") {
  const theory::TailAsymptote th = theory::tail_asymptote(0.1);
  const TailRun r = tail_run(0.1, 2023);
  CHECK(r.violations == 0);
  // Near window: the Maxwellian exponent 2 is rejected (measured b ~ 1.61 +- 0.015).
  const compare::TailFit near = compare::fit_tail(r.batches, {.c_min = 1.5, .c_max = 3.0});
  INFO("[1.5, 3]: b = " << near.b << " +- " << near.b_se);
  CHECK(near.b < 2.0 - 4 * near.b_se);
  // Far window [2.5, 4]: b within 3 SE of 3/2 (3 rather than the 2 keeps the test robust
  // to a change of random stream). SE ~ 0.11 here, so this only says |b - 3/2| < ~0.33: at full
  // scale (1e9 samples, docs/measurements/tail.md) b = 1.542 +- 0.006 in this window, still above 3/2.
  const compare::TailFit far = compare::fit_tail(r.batches, {.c_min = 2.5, .c_max = 4.0});
  INFO("[2.5, 4]: b = " << far.b << " +- " << far.b_se << " (" << far.samples << " samples)");
  CHECK(std::abs(far.b - 1.5) < 3 * far.b_se);
  CHECK(far.b_se < 0.2);
  // Amplitude with b = 3/2 and the theory's prefactor c^kappa held: within 5 % of A_inf in
  // [2, 3.5], and approaching from below (the gain term and the Maxwellian core lower it).
  const compare::TailFit a =
      compare::fit_tail(r.batches, {.c_min = 2.0, .c_max = 3.5, .b_fixed = 1.5, .kappa = th.kappa});
  INFO("[2, 3.5]: A_asym = " << a.A << " +- " << a.A_se << ", A_inf = " << th.A);
  CHECK(std::abs(a.A / th.A - 1.0) < 0.05);
  CHECK(a.A < th.A + 4 * a.A_se);
}

// DSMC tail at e = 0.5: not Maxwellian, A_asym grows towards A_inf with c.
TEST_CASE("DSMC tail at e = 0.5: not Maxwellian, A_asym grows to A_inf", "[dsmc][tail][heavy]") {
  const theory::TailAsymptote th = theory::tail_asymptote(0.5);
  const TailRun r = tail_run(0.5, 2024);
  CHECK(r.violations == 0);
  const compare::TailFit near = compare::fit_tail(r.batches, {.c_min = 1.5, .c_max = 3.0});
  INFO("[1.5, 3]: b = " << near.b << " +- " << near.b_se);
  CHECK(near.b < 2.0 - 4 * near.b_se);
  // The crossover lies further out than at e = 0.1: in these windows A_asym is 85-94 % of A_inf
  // (full scale: docs/measurements/tail.md). Tested here: it rises with the window, by more than
  // 4 SE of the difference, and stays below A_inf (+4 SE).
  const compare::TailFitOptions lo{.c_min = 1.5, .c_max = 3.0, .b_fixed = 1.5, .kappa = th.kappa};
  const compare::TailFitOptions hi{.c_min = 2.5, .c_max = 4.0, .b_fixed = 1.5, .kappa = th.kappa};
  const compare::TailFit a_lo = compare::fit_tail(r.batches, lo), a_hi = compare::fit_tail(r.batches, hi);
  INFO("A_asym [1.5, 3] = " << a_lo.A << " +- " << a_lo.A_se << ", [2.5, 4] = " << a_hi.A << " +- "
                            << a_hi.A_se << ", A_inf = " << th.A);
  CHECK(a_hi.A - a_lo.A > 4 * std::hypot(a_lo.A_se, a_hi.A_se));
  CHECK(a_hi.A < th.A + 4 * a_hi.A_se);
}
