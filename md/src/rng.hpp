#pragma once
// Random streams of the MD engine: core's xoshiro256** variant
// (core/include/granular/core/rng.hpp), one generator per stream id of the
// registry (core/include/granular/core/streams.hpp: md.initial, md.forcing),
// with the engine's variates on top. The layout (four state words, then the
// cached normal and its flag) is what checkpoints store.
#include <cmath>
#include <cstdint>

#include "granular/core/rng.hpp"
#include "granular/core/streams.hpp"

namespace granular::md::detail {

using u128 = core::rng::uint128;

enum Stream : std::uint64_t {
  stream_initial = core::stream::md_initial,
  stream_forcing = core::stream::md_forcing
};

struct Rng : core::rng::Xoshiro256ss {
  double cached_normal = 0;  ///< second value of the last polar pair
  std::uint64_t has_cached = 0;

  using core::rng::Xoshiro256ss::Xoshiro256ss;  // Rng(seed, stream)

  std::uint64_t next() { return (*this)(); }
  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return core::rng::uniform01(next()); }
  /// Uniform in (0, 1].
  double uniform_open0() { return core::rng::uniform01_open0(next()); }
  /// Uniform integer in [0, n) (Lemire's multiply-shift; bias < n / 2^64).
  std::uint64_t below(std::uint64_t n) { return core::rng::uniform_index(next(), n); }
  /// Standard normal, Marsaglia polar method.
  double normal() {
    if (has_cached) {
      has_cached = 0;
      return cached_normal;
    }
    double u, v, q;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      q = u * u + v * v;
    } while (q >= 1.0 || q == 0.0);
    const double f = std::sqrt(-2.0 * std::log(q) / q);
    cached_normal = v * f;
    has_cached = 1;
    return u * f;
  }
  /// Exponential with mean 1.
  double exponential() { return -std::log(uniform_open0()); }
};
static_assert(sizeof(Rng) == 6 * sizeof(std::uint64_t), "checkpoints store Rng as 48 bytes");

}  // namespace granular::md::detail
