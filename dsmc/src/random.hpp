#pragma once
// Random numbers of the DSMC engine: one xoshiro256++ generator per Gas
// (Blackman & Vigna, "Scrambled linear pseudorandom number generators", ACM
// TOMS 47 (2021)), seeded by splitmix64 and moved to its replica's stream by
// the generator's jump function (2^128 steps per stream, so replicas never
// overlap). Normal and exponential variates by the ziggurat method (Marsaglia
// & Tsang, J. Stat. Softw. 5 (2000)) with 1024 layers and 53-bit uniforms;
// the tables are computed once at start-up from the layer recurrence.
//
// Every stream the engine uses is listed here:
//   Xoshiro256pp(seed, stream): the scalar generator of one Gas; `stream` is
//   the replica id (stream jumps of 2^128 from splitmix64(seed)).
//   Xoshiro256ppX4(base): four lanes for bulk draws, lane L = base moved by
//   L + 1 long jumps of 2^192. A replica's scalar stream starts at
//   stream * 2^128 < 2^192 and its lanes at (L + 1) 2^192 + stream * 2^128, so
//   no two sequences of any replica overlap within 2^128 draws.
//   Within a Gas the draws are consumed in a fixed order (initial velocities,
//   then buffers refilled at fixed points of the event loop), so a seed and a
//   stream fix every number.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace granular::dsmc::detail {

inline std::uint64_t splitmix64(std::uint64_t& state) noexcept {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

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
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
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
  static std::uint64_t rotl(std::uint64_t x, int k) noexcept { return (x << k) | (x >> (64 - k)); }
  std::array<std::uint64_t, 4> s_{};
};

/// Four xoshiro256++ generators in lock step, state laid out lane-innermost.
/// Lane L starts from `base` moved by L + 1 long jumps (see the stream list at
/// the top). The engine draws from it through fill_words / fill_normals /
/// fill_exponentials below (SIMD code in random.cpp); fill() is the plain
/// scalar reference the tests compare them with.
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
        out[k + L] = ((x << 23) | (x >> 41)) + a[L];
        const std::uint64_t t = b[L] << 17;
        c[L] ^= a[L];
        d[L] ^= b[L];
        b[L] ^= c[L];
        a[L] ^= d[L];
        c[L] ^= t;
        d[L] = (d[L] << 45) | (d[L] >> 19);
      }
    for (int L = 0; L < 4; ++L) s_[0][L] = a[L], s_[1][L] = b[L], s_[2][L] = c[L], s_[3][L] = d[L];
  }

  /// State s[word][lane], for the bulk variate generators in random.cpp.
  std::uint64_t (&lanes() noexcept)[4][4] { return s_; }

 private:
  alignas(32) std::uint64_t s_[4][4];  ///< s_[word][lane]
};

/// Uniform double in [0, 1) from the top 53 bits. (Converted through a signed
/// integer: x86-64 has a single instruction for int64 -> double only.)
inline double uniform01(std::uint64_t bits) noexcept {
  return double(static_cast<std::int64_t>(bits >> 11)) * 0x1.0p-53;
}
/// The ziggurats' uniforms, from bits 12..63 (disjoint from the layer bits
/// 0..9, ziggurat_layer) by the exponent trick: the same values come out of the SIMD code in
/// random.cpp. unit52 is in [0, 1), signed_unit52 in [-1, 1), both exact.
inline double one_to_two(std::uint64_t bits) noexcept {
  const std::uint64_t u = (bits >> 12) | 0x3FF0000000000000ULL;
  double d;
  __builtin_memcpy(&d, &u, sizeof d);
  return d;  // in [1, 2)
}
inline double unit52(std::uint64_t bits) noexcept { return one_to_two(bits) - 1.0; }
inline double signed_unit52(std::uint64_t bits) noexcept { return 2.0 * one_to_two(bits) - 3.0; }
/// Uniform double in (0, 1]: safe argument of log.
inline double uniform01_open0(std::uint64_t bits) noexcept {
  return double(static_cast<std::int64_t>((bits >> 11) + 1)) * 0x1.0p-53;
}

/// Uniform integer in [0, n): the high word of a 64x64-bit product. Its
/// non-uniformity is at most n / 2^64 (below 1e-13 for n <= 1e6).
__extension__ typedef unsigned __int128 uint128;  // GCC/Clang extension (x86-64 MUL gives the high word)
inline std::uint64_t uniform_index(std::uint64_t bits, std::uint64_t n) noexcept {
  return static_cast<std::uint64_t>((static_cast<uint128>(bits) * n) >> 64);
}

/// Number of ziggurat layers: a word's bits 0..9 choose the layer.
inline constexpr unsigned ziggurat_layers = 1024;
inline unsigned ziggurat_layer(std::uint64_t bits) noexcept { return unsigned(bits) & (ziggurat_layers - 1); }

/// Ziggurat tables for a decreasing density f on [0, inf), f(0) = 1, with
/// ziggurat_layers layers of equal area v (construction in random.cpp):
/// x[0] = v/f(r) (the base layer's width including the tail), x[1] = r,
/// x[i+1] = f^{-1}(f(x[i]) + v/x[i]), x[1024] = 0.
struct ZigguratTables {
  std::array<double, ziggurat_layers + 1> x{};
  std::array<double, ziggurat_layers + 1> f{};  ///< f(x[i]); f[0] = 0, f[1024] = 1
};
const ZigguratTables& normal_tables();       ///< f(x) = exp(-x^2/2), r = 4.038849846109505
const ZigguratTables& exponential_tables();  ///< f(x) = exp(-x),     r = 9.256164544265544

/// Standard normal variate whose first ziggurat attempt uses `bits`; the rare
/// further attempts (wedges, tail, rejections) draw from `rng`. 99.57% of
/// variates take the first attempt and no transcendental function (the
/// fraction 1 - sum_i x[i+1]/x[i] / 1024 of the tables).
/// `z` must be normal_tables() (passed in so the hot loop holds it in a register).
template <class Rng>
inline double normal_from(std::uint64_t bits, Rng& rng, const ZigguratTables& z) noexcept {
  for (bool first = true;; first = false) {
    if (!first) bits = rng();
    const unsigned i = ziggurat_layer(bits);
    // Signed uniform in [-1, 1) from bits 12..63, disjoint from the layer
    // bits: no data-dependent branch for the sign.
    const double x = signed_unit52(bits) * z.x[i];
    if (std::fabs(x) < z.x[i + 1]) return x;
    const double sign = x < 0.0 ? -1.0 : 1.0;
    const double ax = std::fabs(x);
    if (i == 0) {
      // Tail beyond r (Marsaglia 1964): x = -ln(U1)/r, accept if -2 ln(U2) > x^2.
      const double r = z.x[1];
      for (;;) {
        const double xt = -std::log(uniform01_open0(rng())) / r;
        const double yt = -std::log(uniform01_open0(rng()));
        if (2.0 * yt > xt * xt) return sign * (r + xt);
      }
    }
    // Wedge between layers i and i+1.
    const double y = z.f[i] + uniform01(rng()) * (z.f[i + 1] - z.f[i]);
    if (y < std::exp(-0.5 * ax * ax)) return x;
  }
}

/// Exp(1) variate whose first ziggurat attempt uses `bits` (as normal_from;
/// 99.36% take the first attempt).
/// `z` must be exponential_tables().
template <class Rng>
inline double exponential_from(std::uint64_t bits, Rng& rng, const ZigguratTables& z) noexcept {
  double offset = 0.0;
  for (bool first = true;; first = false) {
    if (!first) bits = rng();
    const unsigned i = ziggurat_layer(bits);
    const double x = unit52(bits) * z.x[i];
    if (x < z.x[i + 1]) return offset + x;
    if (i == 0) {
      // Memoryless tail: beyond r the excess is again exponential.
      offset += z.x[1];
      continue;
    }
    const double y = z.f[i] + uniform01(rng()) * (z.f[i + 1] - z.f[i]);
    if (y < std::exp(-x)) return offset + x;
  }
}

/// `z` must be normal_tables().
template <class Rng>
inline double normal(Rng& rng, const ZigguratTables& z) noexcept {
  return normal_from(rng(), rng, z);
}

/// `z` must be exponential_tables().
template <class Rng>
inline double exponential(Rng& rng, const ZigguratTables& z) noexcept {
  return exponential_from(rng(), rng, z);
}

/// Instruction sets of the bulk generators' common path (random.cpp), each
/// needing the previous one's: AVX-512 (F and VL: 64-bit rotates, eight
/// variates per 512-bit vector, mask registers), AVX2 (four per 256-bit
/// vector), or the same operations as AVX2 on SSE2. The values do not depend
/// on the instruction set.
enum class BulkIsa { Generic, Avx2, Avx512 };
/// The most capable instruction set the processor has: the engine's choice.
BulkIsa best_bulk_isa() noexcept;

/// Bulk variates (random.cpp): out[0..n), n a multiple of 4. Each variate's
/// first ziggurat attempt takes a word of the four bulk lanes; the ~0.5% of
/// further attempts draw from `rng`. `isa` (the tests compare them) must be
/// supported by the processor.
void fill_words(Xoshiro256ppX4& bulk, std::uint64_t* out, std::size_t n,
                BulkIsa isa = best_bulk_isa()) noexcept;
void fill_normals(Xoshiro256ppX4& bulk, Xoshiro256pp& rng, const ZigguratTables& z, double* out,
                  std::size_t n, BulkIsa isa = best_bulk_isa()) noexcept;
void fill_exponentials(Xoshiro256ppX4& bulk, Xoshiro256pp& rng, const ZigguratTables& z, double* out,
                       std::size_t n, BulkIsa isa = best_bulk_isa()) noexcept;

}  // namespace granular::dsmc::detail
