#pragma once
// The kick laws of the white-noise forcing (docs/physics.md, "Forcing"), as
// small pure functions with no engine state: how one kick vector is drawn
// and scaled, the removal of the mean kick with its N/(N - 1) variance
// restoration, the Poisson waiting time of the random-pair scheme, and the
// step of the subset scheme. The schemes that apply them to the particles
// are in kick_schemes.hpp / kick_schemes.cpp.
//
// The same laws are to be shared with the DSMC (core/, later); until then
// these are md's copy. Each is written so that it rounds exactly as the
// engine did before they were factored out (the trajectory hashes of
// tests/md/test_md_trajectory.cpp pin that): keep the order of operations.
#include <cmath>

namespace granular::md::forcing {

/// Standard deviation per component of one kick over the mean kick interval
/// dt of a particle: the white noise of strength F integrated over dt has
/// variance 2 F dt per component (docs/physics.md, "Forcing").
inline double kick_sd(double forcing, double dt) { return std::sqrt(2.0 * forcing * dt); }

/// The same when the mean of n simultaneous kicks is removed afterwards
/// (momentum conserved): removing the mean scales each kick's variance by
/// (n - 1)/n, so the kicks are drawn with n/(n - 1) times the variance and
/// each still has 2 F dt per component. n >= 2.
inline double mean_removed_kick_sd(double forcing, double dt, double n) {
  return std::sqrt(2.0 * forcing * dt * n / (n - 1.0));
}

/// One kick vector: three independent normal deviates scaled by sd.
template <class Rng>
inline void draw_kick(Rng& rng, double sd, double& wx, double& wy, double& wz) {
  wx = sd * rng.normal();
  wy = sd * rng.normal();
  wz = sd * rng.normal();
}

/// The mean kick from the sum of n kicks, in place.
inline void mean_kick(double sum[3], double n) {
  for (int c = 0; c < 3; ++c) sum[c] /= n;
}

/// Waiting time to the next random-pair kick, from a unit-mean exponential
/// deviate: pair kicks form a Poisson process of rate n / (2 dt) (each kicks
/// two of the n particles, so each particle is kicked once per dt on average).
inline double pair_kick_wait(double unit_exponential, double dt, double n) {
  return unit_exponential * 2.0 * dt / n;
}

/// Interval between the steps of the subset scheme that kicks k of the n
/// particles per step, so that each is still kicked once per dt on average.
inline double subset_step(double dt, double k, double n) { return dt * k / n; }

}  // namespace granular::md::forcing
