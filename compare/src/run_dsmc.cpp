// DSMC adaptor: a scene point -> dsmc::Params, snapshots -> the shared
// observables (compare/observables.hpp), exactly as for MD.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <string>

#include "engines.hpp"
#include "granular/compare/observables.hpp"
#include "granular/dsmc/gas.hpp"
#include "granular/dsmc/params.hpp"
#include "granular/theory/enskog.hpp"

namespace granular::compare::detail {

namespace {
dsmc::Params dsmc_params(const Scene& s, const Task& t) {
  dsmc::Params p;
  p.particles = s.dsmc.particles;
  p.restitution = t.point.e;
  p.volume_fraction = t.point.nu;
  p.kernel = t.method == Method::DsmcMm ? dsmc::Kernel::PseudoMaxwell : dsmc::Kernel::HardSpheres;
  if (t.method == Method::DsmcMatched) {
    // The forcing of the scene's MD (run_md.cpp): its kick scheme, R =
    // md.kick_ratio kicks per collision time (the interval re-estimated
    // from the measured collision rate, md's rule), and with
    // md.kicked_particles the same fraction N_k / N of this gas kicked per
    // step (so that each particle's kicks have the same statistics).
    p.forcing_scheme =
        s.md.random_pairs ? dsmc::ForcingScheme::RandomPairs : dsmc::ForcingScheme::Synchronous;
    p.kick_ratio = s.md.kick_ratio;
    if (s.md.kicked_particles != 0) {
      const double md_particles =
          s.md.box ? std::round(theory::number_density(t.point.nu) * *s.md.box * *s.md.box * *s.md.box)
                   : static_cast<double>(*s.md.particles);
      const double nk = std::round(static_cast<double>(s.md.kicked_particles) *
                                   static_cast<double>(p.particles) / md_particles);
      p.kicked_particles = static_cast<std::uint64_t>(std::clamp(nk, 2.0, static_cast<double>(p.particles)));
    }
  }
  p.forcing = s.forcing;
  p.transient = s.sampling.transient;
  p.interval = s.sampling.interval;
  p.snapshots = static_cast<std::size_t>(s.sampling.snapshots);
  p.seed = point_seed(s.seed, t.point.e, t.point.nu, t.method);
  p.stream = 0;
  return p;
}
}  // namespace

void validate_dsmc(const Scene& s, const Task& t) { dsmc::validate(dsmc_params(s, t)); }

MethodResult run_dsmc(const Scene& s, const Task& t) {
  const auto start = std::chrono::steady_clock::now();
  const dsmc::Params p = dsmc_params(s, t);

  SnapshotObservables obs(s.max_order, s.wants("distribution") || s.wants("tail"));
  BatchSeries frequency;  // collisions per particle per unit time, per interval between snapshots
  double last_time = 0;
  std::uint64_t last_collisions = 0, collisions = 0, violations = 0;
  dsmc::Gas gas(p);
  gas.set_stop_flag(stop_flag());  // SIGINT/SIGTERM end the run at the engine's next majorant refresh
  gas.run([&](const dsmc::Snapshot& snap) {
    obs.add(VelocityView(snap.vx, snap.vy, snap.vz, snap.count, snap.stride));
    if (snap.index > 0)
      frequency.add(2.0 * static_cast<double>(snap.collisions - last_collisions) /
                    (static_cast<double>(snap.count) * (snap.time - last_time)));
    last_time = snap.time;
    last_collisions = collisions = snap.collisions;
    violations = snap.majorant_violations;
  });
  if (gas.interrupted()) throw Interrupted("interrupted");

  obs.require_steady(method_name(t.method));
  MethodResult r = simulation_result(t, obs, frequency.estimate(), p.particles, collisions);
  r.note = std::string("event-driven DSMC, ") + dsmc::kernel_name(p.kernel) +
           " kernel, N = " + std::to_string(p.particles) + ", forcing " +
           dsmc::forcing_scheme_name(p.forcing_scheme) +
           (p.forcing_scheme == dsmc::ForcingScheme::Exact ? std::string()
                                                           : " (R = " + std::to_string(p.kick_ratio) + ")") +
           ", majorant violations " + std::to_string(violations);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

MethodResult simulation_result(const Task& t, const SnapshotObservables& obs,
                               const Estimate& collision_frequency, std::uint64_t particles,
                               std::uint64_t collisions) {
  MethodResult r;
  r.particles = particles;
  r.temperature = obs.temperature();
  r.collision_frequency = collision_frequency;
  r.a = obs.a();
  const double n = theory::number_density(t.point.nu), chi = theory::chi_carnahan_starling(t.point.nu);
  r.enskog_frequency = theory::enskog_collision_frequency(n, chi, r.temperature.value, r.a.at(0).value);
  r.collisions = collisions;
  if (const SpeedHistogram* h = obs.histogram()) r.distribution = compare::distribution_table(*h);
  return r;
}

}  // namespace granular::compare::detail
