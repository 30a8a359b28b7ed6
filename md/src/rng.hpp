#pragma once
// Random streams of the MD engine. Every stream is listed here:
//   stream 0: initial state (lattice-site choice, velocities)
//   stream 1: forcing (kick times, pairs, kick vectors)
// Generator: xoshiro256** (Blackman & Vigna, ACM TOMS 47, 36 (2021)), seeded
// through splitmix64 of (seed, stream) so that streams are independent and
// the state is four words that a checkpoint stores exactly.
#include <cmath>
#include <cstdint>

namespace granular::md::detail {

__extension__ typedef unsigned __int128 u128;

enum Stream : std::uint64_t { stream_initial = 0, stream_forcing = 1 };

inline std::uint64_t splitmix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

struct Rng {
  std::uint64_t s[4];
  double cached_normal = 0;  ///< second value of the last polar pair
  std::uint64_t has_cached = 0;

  Rng(std::uint64_t seed, std::uint64_t stream) {
    std::uint64_t x = seed ^ (0xd1b54a32d192ed03ull * (stream + 1));
    for (auto& w : s) w = splitmix64(x);
  }
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t next() {
    const std::uint64_t result = rotl(s[1] * 5, 7) * 9;
    const std::uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return result;
  }
  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform in (0, 1].
  double uniform_open0() { return (static_cast<double>(next() >> 11) + 1.0) * 0x1.0p-53; }
  /// Uniform integer in [0, n) (Lemire's multiply-shift; bias < n / 2^64).
  std::uint64_t below(std::uint64_t n) {
    return static_cast<std::uint64_t>((static_cast<u128>(next()) * n) >> 64);
  }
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

}  // namespace granular::md::detail
