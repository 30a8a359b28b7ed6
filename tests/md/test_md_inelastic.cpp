// MD at e <= 1 against references that do not come from the engine, for
// each kick scheme: the energy injected by the forcing (exact), every
// collision against the velocities and positions before and after it
// (exact, to rounding), and the virial pressure and collision rate of a
// dilute forced gas against Enskog (docs/physics.md, "Enskog theory").
// Every statistical tolerance is at most 4 standard errors; each check says
// which SE and what size of error it would miss.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "granular/compare/harness/snapshot_phase.hpp"
#include "granular/compare/stats/batch_means.hpp"
#include "granular/compare/stats/sonine_stats.hpp"
#include "granular/md/simulation.hpp"
#include "granular/theory/enskog.hpp"

using namespace granular;

namespace {

struct Scheme {
  md::KickScheme scheme;
  std::uint64_t kicked;  ///< Params::kicked_particles (0: all)
  const char* name;
};
// Random pairs, all particles synchronously, and the global time-stepped
// scheme (N_k = N/10 per step).
constexpr Scheme schemes[] = {{md::KickScheme::RandomPairs, 0, "random pairs"},
                              {md::KickScheme::Synchronous, 0, "synchronous"},
                              {md::KickScheme::Synchronous, 1, "time-stepped N/10"}};

std::uint64_t kicked_of(const Scheme& s, std::uint64_t N) { return s.kicked ? N / 10 : 0; }

}  // namespace

TEST_CASE("Elastic gas with forcing: <T>(t) = T0 + 2 F t for every kick scheme", "[md][forcing]") {
  // At e = 1 collisions conserve energy, so T(t) - T0 is the energy the
  // forcing injected: 2 F t exactly in expectation (docs/physics.md,
  // "Forcing"; every scheme conserves momentum and restores the variance of
  // the kicks it centres). Per replica T(t) - T0 fluctuates through the
  // martingale (2/3N) sum v.dW and the chi^2 spread of the kicks: measured
  // relative sd 1.6 - 2.5 % at N = 4000 (random pairs the largest, their
  // kick count is Poisson). Over R = 32 seeds the SE of the mean is
  // 0.2 - 0.32 %, so a 4-SE tolerance misses a forcing-power error below
  // ~1.3 % (the kick variance x 1.02 is 6 - 10 SE).
  // The synchronous schemes kick at discrete steps (kick_interval, or
  // kick_interval N_k/N apart): by t = 0.5025, half-way between two steps,
  // they have injected 2 F (steps done x step), i.e. 2 F x 0.5; the random
  // pairs kick at Poisson times and inject 2 F t.
  const double F = 1.0, t = 0.5025, T0 = 0.05, kick_interval = 0.05;
  const int R = 32;
  for (const Scheme& sc : schemes) {
    const double step = sc.kicked ? kick_interval / 10 : kick_interval;
    const double injected_time = sc.scheme == md::KickScheme::RandomPairs ? t : std::floor(t / step) * step;
    compare::BatchMeans ratio;
    for (int r = 0; r < R; ++r) {
      md::Params p{.particles = 4000,
                   .volume_fraction = 0.01,
                   .restitution = 1.0,
                   .forcing = F,
                   .kick_scheme = sc.scheme,
                   .kick_interval = kick_interval,
                   .kicked_particles = kicked_of(sc, 4000),
                   .initial_temperature = T0,
                   .fixed_run_time = true,
                   .seed = 100 + static_cast<std::uint64_t>(r)};
      md::Simulation sim(p);
      const double T_start = sim.snapshot().temperature;
      sim.run_until(t);
      const md::Snapshot s = sim.snapshot();
      if (sc.scheme == md::KickScheme::Synchronous)
        CHECK(s.counters.kick_events == static_cast<std::uint64_t>(std::llround(injected_time / step)));
      ratio.add((s.temperature - T_start) / (2 * F * injected_time));
    }
    const compare::Estimate m = ratio.estimate();
    INFO(sc.name << ": (T(t) - T0) / (2 F t_injected) = " << m.value << " +- " << m.standard_error);
    CHECK(std::abs(m.value - 1.0) < 4 * m.standard_error);
  }
}

namespace {
// Minimum-image separation r_i - r_j in a box of side L.
std::array<double, 3> separation(const md::Snapshot& s, std::uint32_t i, std::uint32_t j) {
  const double* r[3] = {s.x, s.y, s.z};
  std::array<double, 3> d{};
  for (int c = 0; c < 3; ++c) {
    double x = r[c][i * s.stride] - r[c][j * s.stride];
    x -= s.box * std::round(x / s.box);
    d[c] = x;
  }
  return d;
}
}  // namespace

// Every collision, from the velocities and positions before and after: momentum, e, energy loss.
TEST_CASE("Every collision: momentum, e and energy loss from before and after", "[md][hook][collision]") {
  // One collision at a time (run_collisions(1)); the hook names the pair, the
  // snapshots before and after give its velocities and the positions at
  // contact. Where no kick happened in between (kick events unchanged), the
  // velocities before are the pair's pre-collision velocities, and the
  // collision rule of docs/physics.md ("System") is checked against them with
  // the e given in Params, not the one the engine reports: total momentum to
  // rounding, g'.n = -e g.n, tangential g unchanged, energy lost
  // (1 - e^2)/4 (g.n)^2 (m = 1). Rounding tolerances: 1e-12 relative.
  struct Last {
    md::CollisionRecord record;
    int calls = 0;
    void on_collision(const md::CollisionRecord& r) {
      record = r;
      ++calls;
    }
  };
  const double e = 0.6;
  for (const Scheme& sc : schemes) {
    md::Params p{.particles = 400,
                 .volume_fraction = 0.1,
                 .restitution = e,
                 .forcing = 1.0,
                 .kick_scheme = sc.scheme,
                 .kick_frequency_ratio = 1,  // the fewest kicks per collision: most collisions are kick-free
                 .kicked_particles = kicked_of(sc, 400),
                 .spatial_sort = false,  // the hook's indices are the snapshot's
                 .seed = 17};
    md::Simulation sim(p);
    sim.run_collisions(2000);  // away from the lattice start
    Last last;
    sim.set_collision_hook(md::collision_hook(last));
    int checked = 0;
    double worst_contact = 0, worst_after = 0, worst_before = 0, worst_momentum = 0, worst_e = 0,
           worst_tangential = 0, worst_energy = 0;
    for (int k = 0; k < 1500; ++k) {
      const md::Snapshot s0 = sim.snapshot();
      const std::size_t span = (s0.particles - 1) * s0.stride + 1;  // component c of i at [i * stride]
      const std::vector<double> v0[3] = {{s0.vx, s0.vx + span}, {s0.vy, s0.vy + span}, {s0.vz, s0.vz + span}};
      const std::uint64_t kicks0 = s0.counters.kick_events;
      const int calls0 = last.calls;
      sim.run_collisions(1);
      REQUIRE(last.calls == calls0 + 1);
      const md::Snapshot s1 = sim.snapshot();
      const md::CollisionRecord& c = last.record;
      const std::size_t i = c.i * s1.stride, j = c.j * s1.stride;
      // Contact: |r_i - r_j| = sigma at the collision, along the reported normal.
      const auto d = separation(s1, c.i, c.j);
      const double dist = std::hypot(d[0], d[1], d[2]);
      worst_contact = std::max(worst_contact, std::abs(dist - 1.0));
      for (int a = 0; a < 3; ++a)
        worst_contact = std::max(worst_contact, std::abs(d[a] / dist - c.normal[a]));
      const double* v1[3] = {s1.vx, s1.vy, s1.vz};
      double g0[3], g1[3], gn0 = 0, gn1 = 0, scale = 0;
      for (int a = 0; a < 3; ++a) {
        g0[a] = v0[a][i] - v0[a][j];
        g1[a] = v1[a][i] - v1[a][j];
        gn0 += g0[a] * d[a] / dist;
        gn1 += g1[a] * d[a] / dist;
        scale += v0[a][i] * v0[a][i] + v0[a][j] * v0[a][j];
        worst_after = std::max(worst_after, std::abs(g1[a] - c.g_after[a]) / std::sqrt(scale + 1e-300));
      }
      if (s1.counters.kick_events != kicks0) continue;  // a kick changed velocities in between
      ++checked;
      const double vs = std::sqrt(scale);
      double E0 = 0, E1 = 0;
      for (int a = 0; a < 3; ++a) {
        worst_before = std::max(worst_before, std::abs(g0[a] - c.g_before[a]) / vs);
        worst_momentum =
            std::max(worst_momentum, std::abs((v1[a][i] + v1[a][j]) - (v0[a][i] + v0[a][j])) / vs);
        worst_tangential = std::max(worst_tangential,
                                    std::abs((g1[a] - gn1 * d[a] / dist) - (g0[a] - gn0 * d[a] / dist)) / vs);
        E0 += 0.5 * (v0[a][i] * v0[a][i] + v0[a][j] * v0[a][j]);
        E1 += 0.5 * (v1[a][i] * v1[a][i] + v1[a][j] * v1[a][j]);
      }
      CHECK(gn0 < 0);  // approaching
      worst_e = std::max(worst_e, std::abs(gn1 + e * gn0) / vs);
      worst_energy = std::max(worst_energy, std::abs((E0 - E1) - 0.25 * (1 - e * e) * gn0 * gn0) / (E0 + E1));
    }
    INFO(sc.name << ": " << checked << " kick-free collisions of 1500");
    CHECK(checked > 500);
    // Positions at contact to 1e-9 (the contact time is a root of a quadratic).
    CHECK(worst_contact < 1e-9);
    CHECK(worst_after < 1e-13);
    CHECK(worst_before < 1e-13);
    CHECK(worst_momentum < 1e-13);
    CHECK(worst_e < 1e-12);
    CHECK(worst_tangential < 1e-12);
    CHECK(worst_energy < 1e-12);
  }
}

namespace {
struct Forced {
  compare::Estimate T, a2, a3, Zc, nu_coll;
};

/// Transient of `transient` collisions per particle, then `snapshots`
/// windows of `interval` mean collision times; the estimates are batch means
/// over batches of `batch` consecutive windows (long enough to be
/// independent: see the caller).
Forced measure_forced(md::Simulation& sim, double transient, double interval, int snapshots, int batch) {
  const double N = static_cast<double>(sim.params().particles);
  sim.run_collisions(static_cast<std::uint64_t>(transient * N / 2));
  const double dt = interval / sim.snapshot().collision_frequency;
  const double n = sim.geometry().number_density;
  compare::BatchMeans T, a2, a3, Zc, nu, bT, ba2, ba3, bZ, bnu;
  auto flush = [batch](compare::BatchMeans& b, compare::BatchMeans& to) {
    if (b.count() == static_cast<std::size_t>(batch)) {
      to.add(b.mean());
      b = {};
    }
  };
  const double t0 = sim.time();
  for (int k = 1; k <= snapshots; ++k) {
    sim.run_until(compare::snapshot_time(t0, dt, k, compare::kick_step(sim.params(), sim.kick_interval()),
                                         sim.params().seed));  // uniform in the kick phase
    const md::Snapshot s = sim.snapshot();
    const auto st = compare::sonine_statistics(compare::VelocityView(s.vx, s.vy, s.vz, s.particles, s.stride),
                                               {.max_order = 3});
    bT.add(s.mean_temperature);
    ba2.add(st.a_projection[1]);
    ba3.add(st.a_projection[2]);
    bZ.add(s.collisional_pressure / (n * s.mean_temperature));
    bnu.add(s.collision_frequency / std::sqrt(s.mean_temperature));
    flush(bT, T), flush(ba2, a2), flush(ba3, a3), flush(bZ, Zc), flush(bnu, nu);
  }
  sim.validate_state();
  return {T.estimate(), a2.estimate(), a3.estimate(), Zc.estimate(), nu.estimate()};
}
}  // namespace

// Dilute forced inelastic gas: steady T, virial pressure with (1+e)/2, collision rate with (1 - a2/16).
TEST_CASE("Dilute forced inelastic gas: steady T, pressure, collision rate", "[md][forced][heavy]") {
  const double e = 0.8, F = 1.0, nu = 0.03;
  const double n = theory::number_density(nu), chi = theory::chi_carnahan_starling(nu);
  for (const Scheme& sc : schemes) {
    md::Params p{.particles = 1500,
                 .volume_fraction = nu,
                 .restitution = e,
                 .forcing = F,
                 .kick_scheme = sc.scheme,
                 .kicked_particles = kicked_of(sc, 1500),
                 // Start away from the answer so that reaching it is tested.
                 .initial_temperature = 0.5,
                 .seed = 3};
    md::Simulation sim(p);
    // Windows 5 collision times apart; T relaxes at 3 zeta / 2, i.e. in
    // 2/(1 - e^2) = 5.6 collision times at e = 0.8: neighbouring windows are
    // correlated (issue 22). Batches of 4 windows (20 collision times, 3.6
    // relaxation times) are independent to ~3 %: 40 windows give 10 batches.
    const Forced m = measure_forced(sim, 40, 5, 40, 4);
    INFO(sc.name << ": T = " << m.T.value << " +- " << m.T.standard_error << ", a2 = " << m.a2.value << " +- "
                 << m.a2.standard_error << ", a3 = " << m.a3.value << ", Zc = " << m.Zc.value << " +- "
                 << m.Zc.standard_error << ", nu/sqrt(T) = " << m.nu_coll.value << " +- "
                 << m.nu_coll.standard_error);
    // Energy balance (docs/physics.md): T^{3/2} = 3F / (2 sqrt(pi)(1-e^2) n chi (1 + 3 a2/16))
    // with the measured a2 (SE of T_theory from SE(a2): dT/da2 = -T/8).
    // SE(T) ~ 0.3 %: a 4-SE test misses a forcing-power error below ~2 %
    // (T ~ F^{2/3}); the e = 1 test above pins the injection itself to 1.4 %.
    const double T_theory = theory::steady_temperature(F, e, n, chi, m.a2.value);
    const double se_T = std::hypot(m.T.standard_error, T_theory / 8 * m.a2.standard_error);
    CHECK(std::abs(m.T.value - T_theory) < 4 * se_T);
    // Collisional pressure Zc = P_coll/(nT) = 2 (1 + e) nu chi: the momentum
    // transfer per collision is (1+e)/2 |g.n| and the collisional average
    // of (g.n)^2 is fixed by <g^2> = 6T for any f (molecular chaos; exact for
    // the Enskog equation). SE(Zc) ~ 0.3 %: a 4-SE test misses a virial
    // error below 1.2 % (dropping the (1+e)/2 = 0.9 factor is 11 %, 30 SE);
    // CS chi is exact to < 0.1 % at nu = 0.03.
    const double Zc = 2 * (1 + e) * nu * chi;
    CHECK(std::abs(m.Zc.value - Zc) < 4 * m.Zc.standard_error);
    // Collision rate 4 sqrt(pi) n chi sqrt(T) (1 - a2/16 - a3/64): the
    // linear Sonine corrections of <|g|> (coefficients by quadrature of
    // S_k against the Maxwellian mean relative speed), measured a2, a3;
    // a2^2 and a4 terms < 1e-4 here. SE 0.2 - 0.3 %: misses rate errors below
    // 1.2 %. At e = 0.8 a2/16 is only 5e-4 (below the SE): the a2 correction
    // itself is tested where a2 is large, in DSMC (test_gas.cpp).
    const double nu_E = 4 * std::sqrt(std::numbers::pi) * n * chi * (1 - m.a2.value / 16 - m.a3.value / 64);
    const double se_nu = std::hypot(m.nu_coll.standard_error, nu_E / 16 * m.a2.standard_error);
    CHECK(std::abs(m.nu_coll.value - nu_E) < 4 * se_nu);
  }
}
