#pragma once
// The random-number family of every engine: xoshiro256 (Blackman & Vigna,
// "Scrambled linear pseudorandom number generators", ACM TOMS 47, 36 (2021))
// in two explicit variants, each with its own seeding, plus the conversions
// from 64-bit words to uniforms and bounded integers that both use. Every
// stream id of every engine is listed in streams.hpp.
//
//   Xoshiro256ss  xoshiro256** (MD). State: splitmix64 applied four times to
//                 seed ^ 0xd1b54a32d192ed03 (stream + 1): every (seed, stream)
//                 is a separately seeded generator. Four words, no padding,
//                 so that a checkpoint stores it exactly.
//   Xoshiro256pp  xoshiro256++ (DSMC). State: splitmix64 applied four times
//                 to seed, then `stream` jumps of 2^128 steps: the replicas
//                 of one seed are disjoint pieces of one sequence.
//   Xoshiro256ppX4  four xoshiro256++ lanes in lock step for bulk draws
//                 (DSMC), lane L = a base generator moved by L + 1 long jumps
//                 of 2^192 steps.
//
// The two variants are kept as they were written for each engine, so that a
// seed gives every engine the numbers it always gave.
#include <array>
#include <cstddef>
#include <cstdint>

namespace granular::core::rng {

/// splitmix64 (Steele, Lea & Flood, OOPSLA 2014): advances x, returns a word.
inline std::uint64_t splitmix64(std::uint64_t& x) noexcept {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

inline constexpr std::uint64_t rotl(std::uint64_t x, int k) noexcept { return (x << k) | (x >> (64 - k)); }

/// The linear engine shared by both scramblers: one step of the xoshiro256
/// state s[0..3].
inline void xoshiro256_step(std::uint64_t* s) noexcept {
  const std::uint64_t t = s[1] << 17;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= t;
  s[3] = rotl(s[3], 45);
}

/// xoshiro256** (MD's variant). Public state, four words and nothing else.
struct Xoshiro256ss {
  std::uint64_t s[4];

  /// splitmix64 of seed ^ 0xd1b54a32d192ed03 (stream + 1), four times.
  Xoshiro256ss(std::uint64_t seed, std::uint64_t stream) noexcept {
    std::uint64_t x = seed ^ (0xd1b54a32d192ed03ULL * (stream + 1));
    for (auto& w : s) w = splitmix64(x);
  }
  std::uint64_t operator()() noexcept {
    const std::uint64_t result = rotl(s[1] * 5, 7) * 9;
    xoshiro256_step(s);
    return result;
  }
};

/// xoshiro256++ (DSMC's variant).
class Xoshiro256pp {
 public:
  /// State from splitmix64(seed), then `stream` jumps of 2^128 steps.
  Xoshiro256pp(std::uint64_t seed, std::uint64_t stream) noexcept {
    std::uint64_t sm = seed;
    for (auto& x : s_) x = splitmix64(sm);
    for (std::uint64_t k = 0; k < stream; ++k) jump();
  }

  std::uint64_t operator()() noexcept {
    const std::uint64_t result = rotl(s_[0] + s_[3], 23) + s_[0];
    xoshiro256_step(s_.data());
    return result;
  }

  /// Advances the state by 2^128 draws (reference jump polynomial).
  void jump() noexcept {
    static constexpr std::uint64_t J[] = {0x180ec6d33cfd0abaULL, 0xd5a61266f0c9392cULL, 0xa9582618e03fc9aaULL,
                                          0x39abdc4529b1661cULL};
    jump_by(J);
  }
  /// Advances the state by 2^192 draws (reference long-jump polynomial).
  void long_jump() noexcept {
    static constexpr std::uint64_t J[] = {0x76e15d3efefdcbbfULL, 0xc5004e441c522fb3ULL, 0x77710069854ee241ULL,
                                          0x39109bb02acbe635ULL};
    jump_by(J);
  }
  const std::array<std::uint64_t, 4>& state() const noexcept { return s_; }

 private:
  void jump_by(const std::uint64_t (&J)[4]) noexcept {
    std::array<std::uint64_t, 4> t{};
    for (std::uint64_t j : J)
      for (int b = 0; b < 64; ++b) {
        if (j & (std::uint64_t{1} << b))
          for (int k = 0; k < 4; ++k) t[k] ^= s_[k];
        (*this)();
      }
    s_ = t;
  }
  std::array<std::uint64_t, 4> s_{};
};

/// Four xoshiro256++ generators in lock step, state laid out lane-innermost.
/// Lane L starts from `base` moved by L + 1 long jumps. fill() is the plain
/// scalar reference; dsmc/src/random.cpp has the SIMD bulk generators that
/// produce the same words.
class Xoshiro256ppX4 {
 public:
  explicit Xoshiro256ppX4(Xoshiro256pp base) noexcept {
    for (int L = 0; L < 4; ++L) {
      base.long_jump();
      for (int w = 0; w < 4; ++w) s_[w][L] = base.state()[w];
    }
  }
  /// out[4k + L] = k-th output of lane L, for 4k + L < n; n a multiple of 4.
  void fill(std::uint64_t* __restrict out, std::size_t n) noexcept {
    std::uint64_t a[4], b[4], c[4], d[4];
    for (int L = 0; L < 4; ++L) a[L] = s_[0][L], b[L] = s_[1][L], c[L] = s_[2][L], d[L] = s_[3][L];
    for (std::size_t k = 0; k < n; k += 4)
      for (int L = 0; L < 4; ++L) {
        const std::uint64_t x = a[L] + d[L];
        out[k + L] = rotl(x, 23) + a[L];
        const std::uint64_t t = b[L] << 17;
        c[L] ^= a[L];
        d[L] ^= b[L];
        b[L] ^= c[L];
        a[L] ^= d[L];
        c[L] ^= t;
        d[L] = rotl(d[L], 45);
      }
    for (int L = 0; L < 4; ++L) s_[0][L] = a[L], s_[1][L] = b[L], s_[2][L] = c[L], s_[3][L] = d[L];
  }

  /// State s[word][lane], for the bulk generators.
  std::uint64_t (&lanes() noexcept)[4][4] { return s_; }

 private:
  alignas(32) std::uint64_t s_[4][4];  ///< s_[word][lane]
};

// ----------------------------------------------------- words to numbers
// Exact conversions, the same for both variants. (Through a signed integer:
// x86-64 has a single instruction for int64 -> double only; the value is the
// same as through an unsigned one, since bits >> 11 < 2^53 is exact.)

/// Uniform double in [0, 1) from the top 53 bits.
inline double uniform01(std::uint64_t bits) noexcept {
  return double(static_cast<std::int64_t>(bits >> 11)) * 0x1.0p-53;
}
/// Uniform double in (0, 1] from the top 53 bits: a safe argument of log.
inline double uniform01_open0(std::uint64_t bits) noexcept {
  return double(static_cast<std::int64_t>((bits >> 11) + 1)) * 0x1.0p-53;
}

__extension__ typedef unsigned __int128 uint128;  // GCC/Clang extension (x86-64 MUL gives the high word)
/// Uniform integer in [0, n): the high word of a 64x64-bit product (Lemire's
/// multiply-shift). Its non-uniformity is at most n / 2^64.
inline std::uint64_t uniform_index(std::uint64_t bits, std::uint64_t n) noexcept {
  return static_cast<std::uint64_t>((static_cast<uint128>(bits) * n) >> 64);
}

}  // namespace granular::core::rng
