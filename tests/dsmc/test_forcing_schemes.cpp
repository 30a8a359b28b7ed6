// DSMC driven like MD (Params::forcing_scheme, core/kicks.hpp): the kick
// schemes against exact white noise. Hard spheres, e = 0.5, nu = 0.2145,
// N = 2000, snapshots one reference collision time apart after 10.
//
// Standard errors: batch means over 10 consecutive snapshots (lag-1
// autocorrelation of a2 ~0.33 at this spacing, negligible beyond a few lags,
// so batch means are close to independent); the SE of a difference of two
// independent runs is sqrt(se_1^2 + se_2^2). Fixed seeds.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "granular/compare/stats/batch_means.hpp"
#include "granular/compare/stats/sonine_stats.hpp"
#include "granular/dsmc/gas.hpp"
#include "granular/theory/moment_equations.hpp"

using granular::compare::BatchMeans;
using granular::compare::Estimate;
namespace dsmc = granular::dsmc;

namespace {

constexpr std::size_t batch = 10;

struct SchemeRun {
  Estimate a2, T;
  Estimate injection;   ///< energy injected per particle per unit time, per snapshot interval
  Estimate kick_ratio;  ///< 1 / (kick_interval * measured collision frequency), per interval
  double max_energy_mismatch = 0;
  dsmc::Snapshot last;
};

dsmc::Params params(dsmc::ForcingScheme s, double R, std::size_t snapshots, std::uint64_t seed) {
  dsmc::Params p;
  p.particles = 2000;
  p.restitution = 0.5;
  p.forcing = 1.0;
  p.transient = 10;
  p.interval = 1;
  p.snapshots = snapshots;
  p.seed = seed;
  p.forcing_scheme = s;
  p.kick_ratio = R;
  return p;
}

SchemeRun run(const dsmc::Params& p) {
  BatchMeans a2, T, inj, ratio, ba2, bT, binj, bratio;
  SchemeRun r;
  auto flush = [](BatchMeans& b, BatchMeans& to) {
    if (b.count() == batch) {
      to.add(b.mean());
      b = {};
    }
  };
  double t_prev = 0, in_prev = 0;
  std::uint64_t c_prev = 0;
  dsmc::Gas gas(p);
  gas.run([&](const dsmc::Snapshot& s) {
    const auto st = granular::compare::sonine_statistics(
        granular::compare::VelocityView(s.vx, s.vy, s.vz, s.count, s.stride), {.max_order = 2});
    ba2.add(st.a_projection[1]);
    bT.add(s.temperature);
    flush(ba2, a2);
    flush(bT, T);
    if (s.index > 0) {
      const double dt = s.time - t_prev, N = double(s.count);
      binj.add((s.energy_injected - in_prev) / (N * dt));
      flush(binj, inj);
      if (s.kick_interval > 0) {
        const double nu = 2.0 * double(s.collisions - c_prev) / (N * dt);
        bratio.add(1.0 / (s.kick_interval * nu));
        flush(bratio, ratio);
      }
    }
    t_prev = s.time;
    in_prev = s.energy_injected;
    c_prev = s.collisions;
    const double scale = s.initial_kinetic_energy + s.energy_injected + s.energy_dissipated;
    r.max_energy_mismatch = std::max(
        r.max_energy_mismatch,
        std::fabs(s.kinetic_energy - s.initial_kinetic_energy - s.energy_injected + s.energy_dissipated) /
            scale);
    r.last = s;
  });
  r.a2 = a2.estimate();
  r.T = T.estimate();
  r.injection = inj.estimate();
  r.kick_ratio = ratio.estimate();
  return r;
}

double nse(const Estimate& a, const Estimate& b) {
  return (a.value - b.value) / std::hypot(a.standard_error, b.standard_error);
}

/// The exact reference: 3000 snapshots (300 batches), SE(a2) ~4e-4, SE(T)/T ~4e-4.
const SchemeRun& exact() {
  static const SchemeRun r = run(params(dsmc::ForcingScheme::Exact, 10, 3000, 101));
  return r;
}

/// Energy bookkeeping closes to rounding, and the forcing injects 3F per
/// particle per unit time: each kick has variance 2F dt per component and
/// each particle is kicked once per dt on average (the exact scheme 3F(1 -
/// 1/N): white noise in the zero-momentum frame). The test would miss an
/// error of the injection rate below ~4 SE (stated per run in the INFO).
void check_injection(const SchemeRun& r, double expected) {
  INFO("injection " << r.injection.value << " +- " << r.injection.standard_error << ", expected "
                    << expected);
  CHECK(std::abs(r.injection.value - expected) < 4.0 * r.injection.standard_error);
  CHECK(r.max_energy_mismatch < 1e-12);
}

}  // namespace

// pair kicks at R = 1000 agree with exact white noise, at R = 1 they do not.
TEST_CASE("pair kicks: white noise at R = 1000, not at R = 1", "[dsmc][forcing][heavy]") {
  const SchemeRun& ex = exact();
  // 400 snapshots (40 batches): SE(a2) ~1.5e-3, of the difference ~1.6e-3, so
  // the 2-SE agreement would miss a bias below ~3e-3 (13% of a2 = 0.024); the
  // O(1/R) bias of pair kicks (about +0.01 at R = 10 here) is ~1e-4 at R = 1000.
  // (With the first 200 snapshots only, this seed gave 2.7 SE: the 2-SE
  // criterion of issue 19 fails in 5% of unbiased runs; six further seeds of
  // 200 snapshots gave a2 = 0.0248 +- 0.0008 together.)
  const SchemeRun fine = run(params(dsmc::ForcingScheme::RandomPairs, 1000, 400, 102));
  // 400 snapshots: SE(a2) ~1.3e-3; at R = 1 a2 is raised by ~0.06 (the kick
  // count per collision time is Poisson: compound-Poisson increments).
  const SchemeRun coarse = run(params(dsmc::ForcingScheme::RandomPairs, 1, 400, 103));
  INFO("exact a2 = " << ex.a2.value << " +- " << ex.a2.standard_error << ", T = " << ex.T.value << " +- "
                     << ex.T.standard_error);
  INFO("pairs R = 1000: a2 = " << fine.a2.value << " +- " << fine.a2.standard_error
                               << ", T = " << fine.T.value << " +- " << fine.T.standard_error);
  INFO("pairs R = 1: a2 = " << coarse.a2.value << " +- " << coarse.a2.standard_error);
  CHECK(std::abs(nse(fine.a2, ex.a2)) < 2.0);
  // T after scaling: kicks inject 3F per particle, exact forcing 3F(1 - 1/N),
  // and steady T^{3/2} is proportional to the injection.
  const double N = 2000;
  const Estimate ex_T_scaled{ex.T.value * std::pow(N / (N - 1.0), 2.0 / 3.0),
                             ex.T.standard_error * std::pow(N / (N - 1.0), 2.0 / 3.0), ex.T.samples};
  CHECK(std::abs(nse(fine.T, ex_T_scaled)) < 2.0);
  CHECK(nse(coarse.a2, ex.a2) > 10.0);
  check_injection(ex, 3.0 * (1.0 - 1.0 / N));
  check_injection(fine, 3.0);
  check_injection(coarse, 3.0);
  // md's rule for the kick interval: dt = 1/(R nu_coll), nu_coll re-estimated
  // from the measured collision rate every N collisions; per snapshot interval
  // (~1000 collisions, so a few windows) 1/(dt nu) is R to the rate's
  // fluctuation (~3% per window) and to the lag between window and interval.
  INFO("R from the kick interval: " << fine.kick_ratio.value << " +- " << fine.kick_ratio.standard_error);
  CHECK(fine.kick_ratio.value == Approx(1000).epsilon(0.01));
  CHECK(coarse.kick_ratio.value == Approx(1).epsilon(0.01));
  CHECK(fine.last.kick_events * 2 == fine.last.kicks);
}

TEST_CASE("synchronous kicks at R = 100 agree with exact white noise", "[dsmc][forcing][heavy]") {
  const SchemeRun& ex = exact();
  // 800 snapshots (80 batches): SE(a2) ~8e-4, of the difference ~9e-4: a
  // bias below ~1.8e-3 (7% of a2) is not resolved by the 2-SE check.
  const SchemeRun sync = run(params(dsmc::ForcingScheme::Synchronous, 100, 800, 104));
  INFO("exact a2 = " << ex.a2.value << " +- " << ex.a2.standard_error);
  INFO("sync R = 100: a2 = " << sync.a2.value << " +- " << sync.a2.standard_error << ", T = " << sync.T.value
                             << " +- " << sync.T.standard_error);
  CHECK(std::abs(nse(sync.a2, ex.a2)) < 2.0);
  const double N = 2000;
  const Estimate ex_T_scaled{ex.T.value * std::pow(N / (N - 1.0), 2.0 / 3.0),
                             ex.T.standard_error * std::pow(N / (N - 1.0), 2.0 / 3.0), ex.T.samples};
  CHECK(std::abs(nse(sync.T, ex_T_scaled)) < 2.0);
  check_injection(sync, 3.0);
  CHECK(sync.last.kicks == sync.last.kick_events * 2000);
}

// subset steps and pseudo-Maxwell kicks inject 3F per particle per unit time.
TEST_CASE("subset steps and pseudo-Maxwell kicks inject 3F per particle", "[dsmc][forcing]") {
  {
    dsmc::Params p = params(dsmc::ForcingScheme::Synchronous, 10, 400, 105);
    p.kicked_particles = 100;
    const SchemeRun r = run(p);
    check_injection(r, 3.0);
    CHECK(r.last.kicks == r.last.kick_events * 100);
  }
  for (const auto s : {dsmc::ForcingScheme::RandomPairs, dsmc::ForcingScheme::Synchronous}) {
    dsmc::Params p = params(s, 10, 400, 106);
    p.kernel = dsmc::Kernel::PseudoMaxwell;
    const SchemeRun r = run(p);
    INFO(dsmc::forcing_scheme_name(s));
    check_injection(r, 3.0);
  }
}

TEST_CASE("kick options are validated with typed errors", "[dsmc][forcing]") {
  auto message = [](const dsmc::Params& p) {
    try {
      dsmc::validate(p);
    } catch (const dsmc::ParameterError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  dsmc::Params p;
  p.forcing_scheme = dsmc::ForcingScheme::RandomPairs;
  p.kick_ratio = 0;
  CHECK(message(p) ==
        "kick_ratio = 0 is outside [1, 1e6] kicks per collision time (below 1 a kick carries up to "
        "a third of the thermal energy)");
  p.kick_ratio = 10;
  p.kicked_particles = 100;
  CHECK(message(p) ==
        "kicked_particles = 100 is outside {0} with forcing_scheme 'pairs' (a subset applies to the sync "
        "scheme)");
  p.forcing_scheme = dsmc::ForcingScheme::Synchronous;
  CHECK(message(p).empty());
  p.kicked_particles = 1;
  CHECK(message(p) == "kicked_particles = 1 is outside [2, N] (0: all particles)");
  p.kicked_particles = 0;
  p.forcing = 0;
  p.restitution = 1;
  CHECK(message(p) == "forcing_scheme = 'sync' is outside {exact} when F = 0 (kicks need forcing)");
  CHECK_THROWS_AS(dsmc::parse_forcing_scheme("poisson"), dsmc::ParameterError);
  CHECK(dsmc::parse_forcing_scheme("pairs") == dsmc::ForcingScheme::RandomPairs);
  CHECK(std::string(dsmc::forcing_scheme_name(dsmc::ForcingScheme::Synchronous)) == "sync");
}

// The moment theory of discrete forcing (theory/, docs/physics.md "Discrete
// kicks") against DSMC driven by the same kicks, at a few points of the grid
// whose full table is docs/measurements/forcing-bias.md. Pseudo-Maxwell
// molecules: the theory is exact (closed hierarchy), so the test is sharp;
// hard spheres at R = 5, where the Sonine truncation (K = 6) moves a2 by less
// than 4e-5 (docs/measurements/theory.md, "Truncation and R < 1"), well
// below the SE. N = 2e4 (DSMC's finite-N bias ~2.4/N = 1.2e-4 at e = 0.5,
// below the SE); 1200 snapshots one collision time apart after 10, batches
// of 10: SE(a2) ~3e-4. Within 3 SE: misses a theory or kick error below
// ~1e-3, about 8 % of the pair-kick bias at R = 2 and 1/12 of it at R = 5.
TEST_CASE("pair-kick a2(R) of DSMC equals the moment theory of discrete forcing",
          "[dsmc][forcing][theory][heavy]") {
  struct Point {
    dsmc::Kernel kernel;
    granular::theory::Model model;
    int order;
    double e, R;
  };
  for (const Point& q :
       {Point{dsmc::Kernel::PseudoMaxwell, granular::theory::Model::PseudoMaxwell, 4, 0.5, 2},
        Point{dsmc::Kernel::HardSpheres, granular::theory::Model::HardSpheres, 6, 0.5, 5},
        Point{dsmc::Kernel::HardSpheres, granular::theory::Model::HardSpheres, 6, 0.1, 5}}) {
    dsmc::Params p = params(dsmc::ForcingScheme::RandomPairs, q.R, 1200, 31);
    p.particles = 20000;
    p.kernel = q.kernel;
    p.restitution = q.e;
    const SchemeRun r = run(p);
    granular::theory::MomentParams m;
    m.model = q.model;
    m.order = q.order;
    m.nonlinear = true;
    m.e = q.e;
    m.forcing = granular::theory::Forcing::Pairs;
    m.kick_ratio = q.R;
    const double a2_theory = granular::theory::solve_steady(m).a[0];
    INFO("e = " << q.e << ", R = " << q.R << ": DSMC " << r.a2.value << " +- " << r.a2.standard_error
                << ", theory " << a2_theory);
    CHECK(std::abs(r.a2.value - a2_theory) < 3 * r.a2.standard_error);
  }
}
