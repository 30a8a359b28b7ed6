// Physics checks of the MD engine at small N with fixed seeds. Statistical
// tolerances are 4 standard errors, the SE from batch means over snapshots
// (compare::BatchMeans), plus, where the reference itself is approximate,
// its known accuracy (stated at each check). Builds without NDEBUG check
// every event for overlap (Params::check_every_event defaults to true there).
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "granular/compare/harness/snapshot_phase.hpp"
#include "granular/compare/stats/batch_means.hpp"
#include "granular/compare/stats/sonine_stats.hpp"
#include "granular/md/simulation.hpp"
#include "granular/theory/closed_forms.hpp"
#include "granular/theory/enskog.hpp"

using namespace granular;

namespace {

#if defined(__SANITIZE_ADDRESS__)
// The sanitizer build is ~30x slower (and checks every event for overlap):
// the conservation test runs 1e5 instead of 1e6 collisions there, and the
// statistical tests fewer snapshots (their tolerances follow their SE).
constexpr bool sanitized = true;
#else
constexpr bool sanitized = false;
#endif

compare::VelocityView velocities(const md::Snapshot& s) {
  return compare::VelocityView(s.vx, s.vy, s.vz, s.particles, s.stride);
}

double kinetic_energy(const md::Snapshot& s) {
  double k = 0;
  for (std::size_t i = 0; i < s.particles; ++i) {
    const double vx = s.vx[i * s.stride], vy = s.vy[i * s.stride], vz = s.vz[i * s.stride];
    k += 0.5 * (vx * vx + vy * vy + vz * vz);
  }
  return k;
}

struct Measured {
  compare::Estimate T, a2, Z, nu_coll;
};

/// Runs `transient` collisions per particle, then `snapshots` windows of
/// `interval` collisions per particle each (converted to time with the
/// transient's rate), and returns batch-mean estimates over the windows.
Measured measure(md::Simulation& sim, double transient, double interval, int snapshots) {
  const double N = static_cast<double>(sim.params().particles);
  sim.run_collisions(static_cast<std::uint64_t>(transient * N / 2));
  const double rate = sim.snapshot().collision_frequency;
  const double dt = interval / rate;
  compare::BatchMeans T, a2, Z, nu;
  const double n = sim.geometry().number_density;
  const double t0 = sim.time();
  for (int k = 1; k <= snapshots; ++k) {
    sim.run_until(compare::snapshot_time(t0, dt, k, compare::kick_step(sim.params(), sim.kick_interval()),
                                         sim.params().seed));  // uniform in the kick phase
    const md::Snapshot s = sim.snapshot();
    const auto st = compare::sonine_statistics(velocities(s), {.max_order = 2});
    T.add(s.mean_temperature);
    a2.add(st.a_projection[1]);
    Z.add(s.pressure / (n * s.mean_temperature));
    nu.add(s.collision_frequency / std::sqrt(s.mean_temperature));
  }
  sim.validate_state();
  return {T.estimate(), a2.estimate(), Z.estimate(), nu.estimate()};
}

}  // namespace

TEST_CASE("Elastic, unforced: energy and momentum conserved to 1e-10 relative", "[md][conservation]") {
  md::Params p{.particles = 1000, .volume_fraction = 0.2, .restitution = 1.0, .seed = 11};
  md::Simulation sim(p);
  md::Snapshot s0 = sim.snapshot();
  const double E0 = kinetic_energy(s0);
  const double p_scale = std::sqrt(2.0 * E0 * static_cast<double>(p.particles));  // sum |v| scale
  const std::uint64_t total = sanitized ? 100000 : 1000000;
  for (int block = 0; block < 10; ++block) {
    sim.run_collisions(total / 10);
    sim.validate_state();
  }
  const md::Snapshot s = sim.snapshot();
  CHECK(s.counters.collisions == total);
  CHECK(std::abs(kinetic_energy(s) - E0) <= 1e-10 * E0);
  for (double m : s.momentum) CHECK(std::abs(m) <= 1e-10 * p_scale);
}

// Elastic, unforced: Maxwellian a2, Carnahan-Starling pressure and Enskog collision rate.
TEST_CASE("Elastic, unforced: Maxwellian a2, CS pressure, Enskog rate", "[md][equilibrium]") {
  const int snapshots = sanitized ? 20 : 50;
  for (double nu : {0.1, 0.2, 0.3}) {
    md::Params p{.particles = 2000, .volume_fraction = nu, .restitution = 1.0, .seed = 7};
    md::Simulation sim(p);
    const Measured m = measure(sim, 20, 4, snapshots);
    INFO("nu = " << nu << "  Z = " << m.Z.value << " +- " << m.Z.standard_error << "  a2 = " << m.a2.value
                 << " +- " << m.a2.standard_error);
    // Fixed N and energy make a2 = O(1/N) = 5e-4, far below the SE (~0.006).
    CHECK(std::abs(m.a2.value) < 4 * m.a2.standard_error);
    // Temperature is conserved exactly (elastic): its window means agree.
    CHECK(m.T.standard_error < 1e-9 * m.T.value);
    const double chi = theory::chi_carnahan_starling(nu);
    // Pressure from the collision virial: Z = P/(nT) = 1 + 4 nu chi
    // (docs/physics.md, Enskog theory). Carnahan-Starling is accurate to
    // about 1 % up to nu = 0.3, so the tolerance is 1 % of Z plus 4 SE.
    const double Z_cs = 1 + 4 * nu * chi;
    CHECK(std::abs(m.Z.value - Z_cs) < 0.01 * Z_cs + 4 * m.Z.standard_error);
    // Enskog collision frequency per particle 4 sqrt(pi) n chi sqrt(T)
    // (exact in equilibrium with the true contact value; CS chi to ~1 %).
    const double n = theory::number_density(nu);
    const double enskog = 4 * std::sqrt(std::numbers::pi) * n * chi;  // per sqrt(T)
    CHECK(std::abs(m.nu_coll.value - enskog) < 0.01 * enskog + 4 * m.nu_coll.standard_error);
    // The virial and the collision rate measure the same contact value.
    CHECK(std::abs((m.Z.value - 1) / (4 * nu) - m.nu_coll.value / (4 * std::sqrt(std::numbers::pi) * n)) <
          0.005 * chi + 4 * (m.Z.standard_error / (4 * nu) +
                             m.nu_coll.standard_error / (4 * std::sqrt(std::numbers::pi) * n)));
  }
}

// The forced steady state (T, virial pressure, collision rate at e < 1) and
// the per-collision rule are checked in test_md_inelastic.cpp.

TEST_CASE("Inelastic collapse is detected, and the TC model prevents it", "[md][collapse]") {
  // Unforced, e = 0.05, dense: clusters collapse within a few collisions per
  // particle (McNamara & Young, Phys. Rev. E 50, R28 (1994)).
  md::Params p{.particles = 1000, .volume_fraction = 0.3, .restitution = 0.05, .seed = 9};
  md::Simulation sim(p);
  CHECK_THROWS_WITH(sim.run_collisions(400000), Catch::Contains("inelastic collapse"));
  p.tc = 1e-4;
  md::Simulation tc(p);
  tc.run_collisions(20000);
  tc.validate_state();
  const md::Snapshot s = tc.snapshot();
  CHECK(s.tc == 1e-4);
  CHECK(s.counters.collisions == 20000);
}
