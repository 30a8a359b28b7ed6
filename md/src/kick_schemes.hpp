#pragma once
// The kick schemes (docs/physics.md, "Forcing"), inline part: the dispatch
// the event loop calls, and the random-pair scheme, which runs several times
// per collision and must inline into the loop. The kick laws themselves
// (kick scale, pair, Poisson wait, subset step) are core/kicks.hpp's, shared
// with the DSMC.
#include "engine.hpp"
#include "granular/core/kicks.hpp"

namespace granular::md {

/// The kick due now (next_kick), by the scheme in use; sets next_kick.
inline void Simulation::Impl::kick() {
  if (p.kick_scheme == KickScheme::Synchronous)
    synchronous_kick();  // all particles, or a subset (subset_kick)
  else
    pair_kick();
}

inline void Simulation::Impl::schedule_first_kick() {
  next_kick = p.kick_scheme == KickScheme::Synchronous ? now + kick_step() : now + pair_kick_wait();
}

inline double Simulation::Impl::pair_kick_wait() {
  return core::kicks::pair_kick_wait(rng_forcing.exponential(), kick_dt, N);
}

inline void Simulation::Impl::pair_kick() {
  // docs/physics.md, "Forcing": a random pair kicked +w / -w, w with
  // variance 2 F kick_dt per component.
  std::uint32_t i, j;
  draw_pair(rng_forcing, i, j);
  double wx, wy, wz;
  core::kicks::kick_vector(
      core::kicks::kick_sd(p.forcing, kick_dt), [&] { return rng_forcing.normal(); }, wx, wy, wz);
  Particle& a = part[i];
  Particle& b = part[j];
  advance(a);
  advance(b);
  const double before = a.vx * a.vx + a.vy * a.vy + a.vz * a.vz + b.vx * b.vx + b.vy * b.vy + b.vz * b.vz;
  core::kicks::apply_pair_kick(a.vx, a.vy, a.vz, b.vx, b.vy, b.vz, wx, wy, wz);
  const double after = a.vx * a.vx + a.vy * a.vy + a.vz * a.vz + b.vx * b.vx + b.vy * b.vy + b.vz * b.vz;
  note_kinetic_change(0.5 * (after - before));
  ++a.count;
  ++b.count;
  cnt.kicks += 2;
  ++cnt.kick_events;
  predict_pair(i, j);
  if (p.check_every_event) {
    check_local(i);
    check_local(j);
  }
  next_kick = now + pair_kick_wait();
  // The next kick's pair, drawn from a copy of the stream (the draws come
  // next in it: nothing else draws from it between pair kicks), so that
  // its records arrive while the events in between run.
  detail::Rng peek = rng_forcing;
  std::uint32_t ni, nj;
  draw_pair(peek, ni, nj);
  for (const std::uint32_t k : {ni, nj}) {
    __builtin_prefetch(&part[k]);
    __builtin_prefetch(&ev[k]);
  }
}

/// A random pair i != j, uniform (core::kicks::draw_pair on the stream rng).
inline void Simulation::Impl::draw_pair(detail::Rng& rng, std::uint32_t& i, std::uint32_t& j) const {
  core::kicks::draw_pair(
      N, [&](std::uint64_t n) { return rng.below(n); }, i, j);
}

/// Interval between synchronous kick instants: kick_dt, or kick_dt N_k / N
/// when only N_k particles are kicked per step.
inline double Simulation::Impl::kick_step() const {
  return subset_kicks()
             ? core::kicks::subset_step_interval(kick_dt, static_cast<double>(p.kicked_particles), N)
             : kick_dt;
}

inline bool Simulation::Impl::subset_kicks() const {
  return p.kicked_particles != 0 && p.kicked_particles < N;
}

}  // namespace granular::md
