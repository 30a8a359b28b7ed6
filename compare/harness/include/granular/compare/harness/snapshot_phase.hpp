#pragma once
// Snapshot times that sample the phase of periodic (synchronous) kicks
// uniformly. With synchronous kicks the state is periodic in the kick step,
// and the observables the moment theory predicts are its cycle averages
// (docs/physics.md, "Discrete kicks", "What a snapshot sees"). A grid
// t0 + k dt samples that phase uniformly only while dt / step stays away
// from an integer (it is ~100 at the default 10 collision times and R = 10,
// and drifts with the re-estimated kick interval); at an integer ratio every
// snapshot sees the same phase, and a2 is off by up to half its swing over a
// kick period (about 2e-3 at e = 0.1, R = 10: `granular theory --model hs
// --forcing-scheme sync` prints a2 just after and before a kick). So each
// snapshot is taken a uniform random fraction u_k of one kick step (at most
// dt) after t0 + k dt. u_k is a stateless hash of (seed, k), so a resumed
// run takes the same snapshots. Random-pair kicks come at Poisson times and
// need no offset.
#include <algorithm>
#include <cstdint>

#include "granular/core/kicks.hpp"
#include "granular/core/rng.hpp"
#include "granular/md/simulation.hpp"

namespace granular::compare {

/// u_k in [0, 1): splitmix64 of (seed, k), 53 bits.
inline double snapshot_phase_fraction(std::uint64_t seed, std::uint64_t k) noexcept {
  std::uint64_t x = seed ^ 0x736e617073686f74ULL ^ (k * 0x9e3779b97f4a7c15ULL);
  return static_cast<double>(core::rng::splitmix64(x) >> 11) * 0x1p-53;
}

/// The step between synchronous kick instants [t] (kick_interval, or
/// kick_interval N_k / N for subset kicks); 0 when there is no periodic kick
/// (unforced, or random pairs).
inline double kick_step(const md::Params& p, double kick_interval) noexcept {
  if (!(p.forcing > 0) || p.kick_scheme != md::KickScheme::Synchronous) return 0.0;
  if (p.kicked_particles != 0 && p.kicked_particles < p.particles)
    return core::kicks::subset_step_interval(kick_interval, static_cast<double>(p.kicked_particles),
                                             static_cast<double>(p.particles));
  return kick_interval;
}

/// Time of snapshot k >= 1: t0 + k dt + u_k min(step, dt) (increasing in k).
inline double snapshot_time(double t0, double dt, int k, double step, std::uint64_t seed) noexcept {
  const double offset =
      step > 0 ? snapshot_phase_fraction(seed, static_cast<std::uint64_t>(k)) * std::min(step, dt) : 0.0;
  return t0 + k * dt + offset;
}

}  // namespace granular::compare
