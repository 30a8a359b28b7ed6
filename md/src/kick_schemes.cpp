// The synchronous kick schemes (docs/physics.md, "Forcing"): every particle
// at once, or a random subset of N_k < N particles.
#include "kick_schemes.hpp"

namespace granular::md {

/// The global time-stepped scheme with N_k < N (Params::kicked_particles):
/// N_k distinct particles drawn uniformly (rejection against a marker, or
/// the complement when N_k > N/2), each kicked with variance 2 F kick_dt
/// per component; the subset's mean kick is removed and the variance
/// restored by N_k/(N_k - 1). Only the kicked particles are re-predicted,
/// as for a pair kick.
void Simulation::Impl::subset_kick() {
  const std::uint32_t nk = static_cast<std::uint32_t>(p.kicked_particles);
  const bool complement = 2ull * nk > N;
  const std::uint32_t draw = complement ? N - nk : nk;
  if (kick_mark.size() != N) kick_mark.assign(N, 0);
  kick_drawn.clear();
  while (kick_drawn.size() < draw) {
    const auto i = static_cast<std::uint32_t>(rng_forcing.below(N));
    if (!kick_mark[i]) kick_mark[i] = 1, kick_drawn.push_back(i);
  }
  kick_chosen.clear();
  if (complement) {
    for (std::uint32_t i = 0; i < N; ++i)
      if (!kick_mark[i]) kick_chosen.push_back(i);
  } else {
    kick_chosen = kick_drawn;
  }
  for (const std::uint32_t i : kick_drawn) kick_mark[i] = 0;  // O(draw), not O(N)
  const double sd = forcing::mean_removed_kick_sd(p.forcing, kick_dt, nk);
  double m[3] = {0, 0, 0}, before = 0, after = 0;
  kick_w.resize(3 * static_cast<std::size_t>(nk));
  for (std::uint32_t k = 0; k < nk; ++k) {
    forcing::draw_kick(rng_forcing, sd, kick_w[3 * k], kick_w[3 * k + 1], kick_w[3 * k + 2]);
    for (int c = 0; c < 3; ++c) m[c] += kick_w[3 * k + c];
  }
  forcing::mean_kick(m, nk);
  for (std::uint32_t k = 0; k < nk; ++k) {
    Particle& q = part[kick_chosen[k]];
    advance(q);
    before += q.vx * q.vx + q.vy * q.vy + q.vz * q.vz;
    q.vx += kick_w[3 * k] - m[0], q.vy += kick_w[3 * k + 1] - m[1], q.vz += kick_w[3 * k + 2] - m[2];
    after += q.vx * q.vx + q.vy * q.vy + q.vz * q.vz;
    ++q.count;
  }
  note_kinetic_change(0.5 * (after - before));
  cnt.kicks += nk;
  ++cnt.kick_events;
  for (const std::uint32_t i : kick_chosen) predict(i);
  if (p.check_every_event)
    for (const std::uint32_t i : kick_chosen) check_local(i);
  next_kick = now + kick_step();
}

void Simulation::Impl::synchronous_kick() {
  if (subset_kicks()) return subset_kick();
  // Every particle kicked at once with w_i of variance 2 F kick_dt per
  // component; the mean kick is removed (momentum conserved) and the
  // kicks scaled by sqrt(N/(N-1)) so that each still has that variance.
  sync_all();
  const double sd = forcing::mean_removed_kick_sd(p.forcing, kick_dt, N);
  double m[3] = {0, 0, 0};
  for (auto& q : part) {
    double wx, wy, wz;
    forcing::draw_kick(rng_forcing, sd, wx, wy, wz);
    q.vx += wx, q.vy += wy, q.vz += wz;
    m[0] += wx, m[1] += wy, m[2] += wz;
    ++q.count;
  }
  forcing::mean_kick(m, N);
  for (auto& q : part) q.vx -= m[0], q.vy -= m[1], q.vz -= m[2];
  note_kinetic_change(recompute_kinetic() - kinetic);
  cnt.kicks += N;
  ++cnt.kick_events;
  next_kick = now + kick_dt;  // before the sweep, which looks no further
  predict_all();
}

}  // namespace granular::md
