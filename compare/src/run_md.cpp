// MD adaptor: a scene point -> md::Params, snapshots -> the shared
// observables (compare/observables.hpp), exactly as for DSMC.
#include <chrono>
#include <cmath>
#include <string>

#include "engines.hpp"
#include "granular/compare/observables.hpp"
#include "granular/md/params.hpp"
#include "granular/md/simulation.hpp"
#include "granular/theory/enskog.hpp"

namespace granular::compare::detail {

MethodResult run_md(const Scene& s, const Task& t) {
  const auto start = std::chrono::steady_clock::now();
  md::Params p;
  p.volume_fraction = t.point.nu;
  if (s.md.box) {
    // Reference geometry: the box is fixed and N follows from nu.
    p.box = *s.md.box;
    p.particles = static_cast<std::uint64_t>(
        std::llround(t.point.nu * 6.0 * p.box * p.box * p.box / 3.14159265358979323846));
  } else {
    p.particles = *s.md.particles;
  }
  p.restitution = t.point.e;
  p.forcing = s.forcing;
  p.kick_scheme = md::KickScheme::Synchronous;
  p.kick_interval = 0;  // automatic: re-estimated from the measured collision rate
  p.kick_frequency_ratio = 1.0 / s.md.kick_interval;
  p.tc = s.md.tc;
  p.seed = point_seed(s.seed, t.point.e, t.point.nu, t.method);
  md::Simulation sim(p);

  // Transient in collisions per particle; then the snapshot interval in mean
  // collision times, the collision time measured over the transient.
  const std::uint64_t N = p.particles;
  sim.run_collisions(static_cast<std::uint64_t>(s.sampling.transient * static_cast<double>(N) / 2.0));
  const md::Snapshot first = sim.snapshot();
  const double dt = s.sampling.interval / first.collision_frequency;
  const double t0 = sim.time();

  SnapshotObservables obs(s.max_order, s.wants("distribution") || s.wants("tail"));
  BatchMeans frequency, pressure;
  std::uint64_t collisions = 0, kicks = 0;
  double kick_interval = 0;
  for (int k = 1; k <= s.sampling.snapshots; ++k) {
    sim.run_until(t0 + k * dt);
    const md::Snapshot snap = sim.snapshot();
    obs.add(VelocityView(snap.vx, snap.vy, snap.vz, snap.particles, snap.stride));
    frequency.add(snap.collision_frequency);
    pressure.add(snap.pressure);
    collisions = snap.counters.collisions;
    kicks = snap.counters.kicks;
    kick_interval = snap.kick_interval;
  }

  MethodResult r;
  r.particles = N;
  r.temperature = obs.temperature();
  r.collision_frequency = frequency.estimate();
  r.a = obs.a();
  const double n = theory::number_density(t.point.nu), chi = theory::chi_carnahan_starling(t.point.nu);
  r.enskog_frequency = theory::enskog_collision_frequency(n, chi, r.temperature.value, r.a.at(0).value);
  r.collisions = collisions;
  if (const SpeedHistogram* h = obs.histogram()) r.distribution = compare::distribution_table(*h);
  const Estimate P = pressure.estimate();
  r.note = "event-driven MD, N = " + std::to_string(N) + ", L = " + format_double(sim.geometry().box) +
           ", synchronous kicks every " + format_double(kick_interval) + " t, " + std::to_string(kicks) +
           " kicks, tc = " + format_double(p.tc) + ", P = " + format_double(P.value) + " +- " +
           format_double(P.standard_error);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace granular::compare::detail
