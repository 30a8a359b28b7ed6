#pragma once
// Random numbers of the DSMC engine: core's xoshiro256++ variant
// (core/include/granular/core/rng.hpp), one scalar generator per Gas, moved
// to its replica's stream by jumps of 2^128, and four bulk lanes at long
// jumps of 2^192 from it. Every stream is listed, with its id, in
// core/include/granular/core/streams.hpp (dsmc.scalar, dsmc.bulk.lane0..3);
// within a Gas the draws are consumed in a fixed order (initial velocities,
// then buffers refilled at fixed points of the event loop), so a seed and a
// stream fix every number.
//
// On top of core's generators, this engine's variates: normal and
// exponential by the ziggurat method (Marsaglia & Tsang, J. Stat. Softw. 5
// (2000)) with 1024 layers and 53-bit uniforms, the tables computed once at
// start-up from the layer recurrence, and the SIMD bulk generators
// (random.cpp).
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "granular/core/rng.hpp"
#include "granular/core/streams.hpp"

namespace granular::dsmc::detail {

using core::rng::splitmix64;
using core::rng::Xoshiro256pp;
using core::rng::Xoshiro256ppX4;
// Xoshiro256ppX4(base) puts lane L at L + 1 long jumps: the registry's ids.
static_assert(core::stream::dsmc_bulk_lane0 == 1 && core::stream::dsmc_bulk_lanes == 4);

using core::rng::uniform01;
using core::rng::uniform01_open0;
using core::rng::uniform_index;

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
