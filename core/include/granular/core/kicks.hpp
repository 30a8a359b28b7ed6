#pragma once
// Discrete white-noise forcing ("kicks"): the laws that md/ and dsmc/ share.
//
// The white noise of docs/physics.md ("Forcing"), <Gamma_i(t) Gamma_j(t')> =
// 2F delta_ij delta(t - t'), integrated over a mean interval dt per particle,
// is replaced by kicks whose components are Gaussian with variance 2F dt, so
// that the energy injected per particle per unit time is 3F on average, as for
// the white noise. Three schemes:
//
// * random pairs (the reference study's): a pair (i, j), uniform over pairs,
//   gets +w / -w at the events of a Poisson process of rate N / (2 dt), so
//   each particle is kicked once per dt on average and momentum is conserved;
// * synchronous: every particle kicked at instants dt apart, the mean kick
//   removed (momentum conserved) and the variance restored by N / (N - 1);
// * subset (synchronous with N_k < N): N_k distinct random particles kicked
//   per step, steps dt N_k / N apart, the subset's mean removed and the
//   variance restored by N_k / (N_k - 1).
//
// The kick interval is set by the kick ratio R, kicks per collision time:
// dt = 1 / (R nu_coll).
//
// Pure inline functions without engine state. The random variates come from
// the caller (`normal()`: a standard normal variate; `below(n)`: a uniform
// integer in [0, n)), so either engine's generator feeds them. md/ and dsmc/
// both call them. The arithmetic is that of md's engine before these were
// factored out (the same operations in the same order), so that md's
// recorded trajectories (tests/md/test_md_trajectory.cpp) are unchanged;
// tests/core/test_kicks.cpp checks it against md's former expressions.
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "granular/core/error.hpp"

namespace granular::core::kicks {

/// Smallest kick ratio R (kicks per particle per collision time) md and dsmc
/// accept. In the steady state of the energy balance dT/dt = 2F - zeta T
/// (docs/physics.md, "Enskog theory") a kick interval dt injects 2F dt =
/// zeta T dt of temperature, a fraction zeta dt = zeta / (R nu_coll) =
/// (1 - e^2) / (3R) of T (zeta / nu_coll = (1 - e^2)/3 from the same
/// section). R >= 1 keeps every kick below a third of the thermal energy at
/// any e, so that T follows the energy balance between kicks instead of a
/// sawtooth of single kicks; far below it a run (or a coarse transient) is
/// a few huge kicks (R = 0.01: T = 70 +- 73 from two kicks; a transient at
/// R = 1e-15 ended at T = 2e6) and a tiny R overflows the kick interval
/// (R = 5e-324 crashed md).
inline constexpr double min_kick_ratio = 1.0;
/// Largest R: beyond 1e6 kicks per collision time a run is all kicks (2R
/// particle kicks per collision) and no longer ends (dsmc's synchronous
/// step at R = 1e300 never left its loop).
inline constexpr double max_kick_ratio = 1e6;
/// The accepted range, as ParameterError writes it.
inline constexpr const char* kick_ratio_range =
    "[1, 1e6] kicks per collision time (below 1 a kick carries up to a third of the thermal energy)";

/// Throws ParameterError(name, R, kick_ratio_range) unless R is in
/// [min_kick_ratio, max_kick_ratio]: the one check md's Params, md's
/// set_kick_frequency_ratio and dsmc's Params make (the CLI, the scenes and
/// Python all pass through them).
inline void require_kick_ratio(const char* name, double R) {
  require(R >= min_kick_ratio && R <= max_kick_ratio, name, R, kick_ratio_range);
}

/// Standard deviation per component of the kick that replaces the white noise
/// over a mean interval dt per particle: sqrt(2 F dt).
inline double kick_sd(double F, double dt) { return std::sqrt(2.0 * F * dt); }

/// Standard deviation per component of each of n kicks whose mean is then
/// removed: sqrt(2 F dt n / (n - 1)), so that w_i - mean(w) has variance
/// 2 F dt. n = N (synchronous step) or N_k (subset step), n >= 2.
inline double mean_removed_sd(double F, double dt, double n) {
  return std::sqrt(2.0 * F * dt * n / (n - 1.0));
}

/// The kick interval from the kick ratio R (kicks per collision time) and the
/// collision frequency per particle nu_coll: dt = 1 / (R nu_coll).
inline double kick_interval(double ratio, double nu_coll) { return 1.0 / (ratio * nu_coll); }

/// Collision frequency per particle measured over a window of length dt in
/// which `collisions` collisions happened among n particles: 2 collisions / (n dt).
inline double measured_collision_frequency(double collisions, double n, double dt) {
  return 2.0 * collisions / (n * dt);
}

/// Rate of the pair-kick events: n / (2 dt) (each kicks two particles, so each
/// particle is kicked once per dt on average).
inline double pair_kick_rate(double n, double dt) { return n / (2.0 * dt); }

/// Waiting time to the next pair kick from a unit exponential variate E:
/// E 2 dt / n (an exponential of rate pair_kick_rate(n, dt)).
inline double pair_kick_wait(double unit_exponential, double dt, double n) {
  return unit_exponential * 2.0 * dt / n;
}

/// A kick vector: three normal variates times sd, drawn in the order x, y, z.
template <class Normal>
inline void kick_vector(double sd, Normal&& normal, double& wx, double& wy, double& wz) {
  wx = sd * normal();
  wy = sd * normal();
  wz = sd * normal();
}

/// A uniform pair i != j of n particles: i = below(n), then j = below(n - 1),
/// shifted past i.
template <class Below>
inline void draw_pair(std::uint32_t n, Below&& below, std::uint32_t& i, std::uint32_t& j) {
  i = static_cast<std::uint32_t>(below(n));
  j = static_cast<std::uint32_t>(below(n - 1));
  if (j >= i) ++j;
}

/// The pair kick: +w to the first particle, -w to the second.
inline void apply_pair_kick(double& ax, double& ay, double& az, double& bx, double& by, double& bz, double wx,
                            double wy, double wz) {
  ax += wx, ay += wy, az += wz;
  bx -= wx, by -= wy, bz -= wz;
}

/// The synchronous step of n particles, first pass: for i = 0 .. n-1 a kick
/// vector w_i of standard deviation sd (= mean_removed_sd(F, dt, n)) is drawn
/// and handed to add(i, wx, wy, wz), which adds it to particle i. Returns the
/// mean kick, which the caller then subtracts from every particle (second
/// pass), so that particle i receives w_i - mean(w) in all.
template <class Normal, class Add>
inline std::array<double, 3> synchronous_kicks(std::uint32_t n, double sd, Normal&& normal, Add&& add) {
  double m[3] = {0, 0, 0};
  for (std::uint32_t i = 0; i < n; ++i) {
    double wx, wy, wz;
    kick_vector(sd, normal, wx, wy, wz);
    add(i, wx, wy, wz);
    m[0] += wx, m[1] += wy, m[2] += wz;
  }
  for (double& c : m) c /= n;
  return {m[0], m[1], m[2]};
}

/// Interval between subset steps: dt N_k / n, so that each particle is
/// kicked once per dt on average.
inline double subset_step_interval(double dt, double nk, double n) { return dt * nk / n; }

/// N_k distinct particles of n, uniform: indices drawn by below(n) and
/// rejected when already marked; when 2 N_k > n the n - N_k particles left out
/// are drawn instead and `chosen` is their complement in increasing order.
/// `mark` (n bytes, resized to n if needed) is all zero on entry and on exit;
/// `drawn` is scratch. On return `chosen` holds the N_k indices.
template <class Below>
inline void draw_subset(std::uint32_t n, std::uint32_t nk, Below&& below, std::vector<std::uint8_t>& mark,
                        std::vector<std::uint32_t>& drawn, std::vector<std::uint32_t>& chosen) {
  const bool complement = 2ull * nk > n;
  const std::uint32_t draw = complement ? n - nk : nk;
  if (mark.size() != n) mark.assign(n, 0);
  drawn.clear();
  while (drawn.size() < draw) {
    const auto i = static_cast<std::uint32_t>(below(n));
    if (!mark[i]) mark[i] = 1, drawn.push_back(i);
  }
  chosen.clear();
  if (complement) {
    for (std::uint32_t i = 0; i < n; ++i)
      if (!mark[i]) chosen.push_back(i);
  } else {
    chosen = drawn;
  }
  for (const std::uint32_t i : drawn) mark[i] = 0;  // O(draw), not O(n)
}

/// The subset step's kick vectors: N_k vectors of standard deviation sd
/// (= mean_removed_sd(F, dt, N_k)) into w (3 N_k values, x y z per particle).
/// Returns their mean; the k-th chosen particle receives w_k - mean.
template <class Normal>
inline std::array<double, 3> subset_kick_vectors(std::uint32_t nk, double sd, Normal&& normal,
                                                 std::vector<double>& w) {
  double m[3] = {0, 0, 0};
  w.resize(3 * static_cast<std::size_t>(nk));
  for (std::uint32_t k = 0; k < nk; ++k) {
    kick_vector(sd, normal, w[3 * k], w[3 * k + 1], w[3 * k + 2]);
    for (int c = 0; c < 3; ++c) m[c] += w[3 * k + c];
  }
  for (double& c : m) c /= nk;
  return {m[0], m[1], m[2]};
}

}  // namespace granular::core::kicks
