#include "random.hpp"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace granular::dsmc::detail {

namespace {

// The ziggurat of n = ziggurat_layers layers for a decreasing density f on
// [0, inf), f(0) = 1, with tail integral tail(r) = int_r^inf f (Marsaglia &
// Tsang 2000, section 2; the same construction for a general number of
// layers: Doornik, "An improved ziggurat method to generate normal random
// samples", Nuffield College, Oxford, 2005). Layer 0 is the rectangle
// [0, r] x [0, f(r)] with the tail beyond r, of area v = r f(r) + tail(r);
// layer i >= 1 the rectangle [0, x_i] x [f(x_i), f(x_{i+1})] of area v, i.e.
// f(x_{i+1}) = f(x_i) + v/x_i from x_1 = r, up to the top layer n - 1, which
// ends at f = 1 (x_n = 0). Its area x_{n-1} (1 - f(x_{n-1})) is v for one r
// only, found by bisection in r: the recurrence reaching f = 1 before layer
// n - 1, or a top layer smaller than v, means r is too small. Computed in long
// double (x86: 64-bit significand; the top layer then closes to ~1e-15
// relative, in double only to ~3e-12) and rounded. With n = 256 this gives
// Marsaglia & Tsang's r = 3.6541528853610088, v = 0.00492867323399 (normal)
// and r = 7.69711747013104972 (exponential).
template <class F, class Finv, class Tail>
ZigguratTables make_tables(F f, Finv finv, Tail tail, long double r_lo, long double r_hi) {
  constexpr unsigned n = ziggurat_layers;
  std::array<long double, n + 1> x{}, fx{};
  // The layers for the tail start r; returns the top layer's area minus v,
  // or -1 if the recurrence reaches f = 1 before the top layer.
  const auto layers = [&](long double r) -> long double {
    const long double v = r * f(r) + tail(r);
    x[0] = v / f(r);
    fx[0] = 0;
    x[1] = r;
    fx[1] = f(r);
    for (unsigned i = 1; i + 1 < n; ++i) {
      fx[i + 1] = fx[i] + v / x[i];
      if (fx[i + 1] >= 1) return -1;
      x[i + 1] = finv(fx[i + 1]);
    }
    x[n] = 0;
    fx[n] = 1;
    return x[n - 1] * (1 - fx[n - 1]) - v;
  };
  for (;;) {
    const long double mid = (r_lo + r_hi) / 2;
    if (mid <= r_lo || mid >= r_hi) break;
    (layers(mid) < 0 ? r_lo : r_hi) = mid;
  }
  layers(r_hi);
  ZigguratTables t;
  for (unsigned i = 0; i <= n; ++i) {
    t.x[i] = double(x[i]);
    t.f[i] = double(fx[i]);
  }
  return t;
}

}  // namespace

const ZigguratTables& normal_tables() {
  // Half-normal density exp(-x^2/2); tail sqrt(pi/2) erfc(r/sqrt 2).
  static const ZigguratTables t = make_tables(
      [](long double x) { return std::exp(-x * x / 2); },
      [](long double y) { return std::sqrt(-2 * std::log(y)); },
      [](long double r) { return std::sqrt(std::acos(-1.0L) / 2) * std::erfc(r / std::sqrt(2.0L)); }, 1.0L,
      20.0L);
  return t;
}

const ZigguratTables& exponential_tables() {
  // exp(-x); tail exp(-r).
  static const ZigguratTables t =
      make_tables([](long double x) { return std::exp(-x); }, [](long double y) { return -std::log(y); },
                  [](long double r) { return std::exp(-r); }, 1.0L, 40.0L);
  return t;
}

namespace {

// Four lanes in one 256-bit vector (GCC/Clang vector extensions; two SSE2
// registers when AVX2 is not enabled). Only used inside always-inlined
// bodies, never passed across a call.
typedef std::uint64_t u64x4 __attribute__((vector_size(32)));
typedef std::int64_t i64x4 __attribute__((vector_size(32)));
typedef double f64x4 __attribute__((vector_size(32)));

enum class Kind { Words, Normal, Exponential };

/// The lanes of the listed groups that failed the first attempt, redone by the
/// scalar algorithm from the same word (it repeats the first attempt's test).
template <Kind kind>
[[gnu::always_inline]] inline void finish(const std::size_t* redo, const u64x4* words, std::size_t n_redo,
                                          Xoshiro256pp& rng, const ZigguratTables* z, double* out) noexcept {
  for (std::size_t r = 0; r < n_redo; ++r)
    for (int L = 0; L < 4; ++L) {
      const std::uint64_t w = words[r][L];
      double& x = out[redo[r] + std::size_t(L)];
      const unsigned i = ziggurat_layer(w);
      const double u = kind == Kind::Normal ? signed_unit52(w) : unit52(w);
      if (!(std::fabs(u * z->x[i]) < z->x[i + 1]))
        x = kind == Kind::Normal ? normal_from(w, rng, *z) : exponential_from(w, rng, *z);
    }
}

template <Kind kind>
[[gnu::always_inline]] inline void bulk_body(Xoshiro256ppX4& bulk, Xoshiro256pp& rng, const ZigguratTables* z,
                                             void* out_raw, std::size_t n) noexcept {
  auto& s = bulk.lanes();
  u64x4 a, b, c, d;
  __builtin_memcpy(&a, s[0], sizeof a);
  __builtin_memcpy(&b, s[1], sizeof b);
  __builtin_memcpy(&c, s[2], sizeof c);
  __builtin_memcpy(&d, s[3], sizeof d);
  // Groups of four with a lane that failed the first attempt, appended without
  // a branch and finished after the loop (in order: the values do not change).
  std::size_t redo[256], n_redo = 0;
  u64x4 redo_words[256];
  static_assert(sizeof(redo) / sizeof(redo[0]) * 4 >= 1024);
  for (std::size_t k = 0; k < n; k += 4) {
    if constexpr (kind != Kind::Words)
      if (n_redo == 256) [[unlikely]] {  // only for blocks longer than 1024
        finish<kind>(redo, redo_words, n_redo, rng, z, static_cast<double*>(out_raw));
        n_redo = 0;
      }
    // xoshiro256++ on four lanes (Xoshiro256ppX4::fill).
    const u64x4 x0 = a + d;
    const u64x4 w = ((x0 << 23) | (x0 >> 41)) + a;
    const u64x4 t = b << 17;
    c ^= a;
    d ^= b;
    b ^= c;
    a ^= d;
    c ^= t;
    d = (d << 45) | (d >> 19);
    if constexpr (kind == Kind::Words) {
      __builtin_memcpy(static_cast<std::uint64_t*>(out_raw) + k, &w, sizeof w);
    } else {
      double* out = static_cast<double*>(out_raw) + k;
      // one_to_two(), unit52() and signed_unit52() of random.hpp, lane-wise.
      const u64x4 m = (w >> 12) | 0x3FF0000000000000ULL;
      f64x4 one_two;
      __builtin_memcpy(&one_two, &m, sizeof m);
      const f64x4 u = kind == Kind::Normal ? 2.0 * one_two - 3.0 : one_two - 1.0;
      const u64x4 layer = w & (ziggurat_layers - 1);  // ziggurat_layer()
      const f64x4 xi = {z->x[layer[0]], z->x[layer[1]], z->x[layer[2]], z->x[layer[3]]};
      const f64x4 xn = {z->x[layer[0] + 1], z->x[layer[1] + 1], z->x[layer[2] + 1], z->x[layer[3] + 1]};
      const f64x4 x = u * xi;
      f64x4 ax = x;
      if constexpr (kind == Kind::Normal) ax = x < 0.0 ? -x : x;
      const i64x4 ok = ax < xn;
      __builtin_memcpy(out, &x, sizeof x);
      redo[n_redo] = k;
      redo_words[n_redo] = w;
      n_redo += (ok[0] & ok[1] & ok[2] & ok[3]) == 0;
    }
  }
  if constexpr (kind != Kind::Words)
    finish<kind>(redo, redo_words, n_redo, rng, z, static_cast<double*>(out_raw));
  __builtin_memcpy(s[0], &a, sizeof a);
  __builtin_memcpy(s[1], &b, sizeof b);
  __builtin_memcpy(s[2], &c, sizeof c);
  __builtin_memcpy(s[3], &d, sizeof d);
}

#if defined(__x86_64__) || defined(__i386__)
template <Kind kind>
[[gnu::target("avx2")]] void bulk_avx2(Xoshiro256ppX4& bulk, Xoshiro256pp& rng, const ZigguratTables* z,
                                       void* out, std::size_t n) noexcept {
  bulk_body<kind>(bulk, rng, z, out, n);
}

/// One xoshiro256++ step of the four lanes with AVX-512VL's 64-bit rotates
/// (the operations of Xoshiro256ppX4::fill).
[[gnu::target("avx512f,avx512vl"), gnu::always_inline]] inline __m256i xoshiro_step(__m256i& a, __m256i& b,
                                                                                    __m256i& c,
                                                                                    __m256i& d) noexcept {
  const __m256i w = _mm256_add_epi64(_mm256_rol_epi64(_mm256_add_epi64(a, d), 23), a);
  const __m256i t = _mm256_slli_epi64(b, 17);
  c = _mm256_xor_si256(c, a);
  d = _mm256_xor_si256(d, b);
  b = _mm256_xor_si256(b, c);
  a = _mm256_xor_si256(a, d);
  c = _mm256_xor_si256(c, t);
  d = _mm256_rol_epi64(d, 45);
  return w;
}

/// x[i_L] and x[i_L + 1] of the eight lanes L, i_L = ziggurat_layer(words[L])
/// <= 1023 (x has 1025 entries): each lane's pair in one 16-byte load
/// (cheaper than two gathers), then the x[i] and the x[i + 1] into one vector
/// each.
[[gnu::target("avx512f,avx512vl"), gnu::always_inline]] inline void layer_bounds(const double* x,
                                                                                 const std::uint64_t* words,
                                                                                 __m512d& xi,
                                                                                 __m512d& xn) noexcept {
  __m256d q[4];
  for (int h = 0; h < 4; ++h)
    q[h] = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(x + ziggurat_layer(words[2 * h]))),
                                _mm_loadu_pd(x + ziggurat_layer(words[2 * h + 1])), 1);
  const __m512d lo =
      _mm512_insertf64x4(_mm512_castpd256_pd512(q[0]), q[1], 1);  // x[i_0], x[i_0 + 1], x[i_1], ...
  const __m512d hi = _mm512_insertf64x4(_mm512_castpd256_pd512(q[2]), q[3], 1);
  xi = _mm512_permutex2var_pd(lo, _mm512_setr_epi64(0, 2, 4, 6, 8, 10, 12, 14), hi);
  xn = _mm512_permutex2var_pd(lo, _mm512_setr_epi64(1, 3, 5, 7, 9, 11, 13, 15), hi);
}

/// The variates of bulk_avx512 whose first attempt failed: group r's lanes
/// in redo_mask[r], redone by the scalar algorithm from the same word (it
/// repeats the first attempt, which fails again, then draws from rng), in
/// output order. Out of line: the rare path stays out of the vector loop.
template <Kind kind>
[[gnu::noinline]] void finish_masked(const std::size_t* redo, const std::uint64_t (*words)[8],
                                     const unsigned* redo_mask, std::size_t n_redo, Xoshiro256pp& rng,
                                     const ZigguratTables* z, double* out) noexcept {
  for (std::size_t r = 0; r < n_redo; ++r)
    for (unsigned m = redo_mask[r]; m != 0; m &= m - 1) {
      const int L = __builtin_ctz(m);
      out[redo[r] + std::size_t(L)] =
          kind == Kind::Normal ? normal_from(words[r][L], rng, *z) : exponential_from(words[r][L], rng, *z);
    }
}

/// The bulk variates with AVX-512: the same four lanes and the same values as
/// bulk_body, eight values (two steps of the four lanes, in output order) per
/// iteration in one 512-bit vector, the first-attempt test into a mask
/// register. The variates whose first attempt failed are recorded
/// individually (the group's words and a mask of its failed lanes, appended
/// without a branch) and redone after the loop by finish_masked, in output
/// order, so `rng` is drawn from in the same order as by bulk_body. (Table
/// lookups by two 8-lane gathers were 15% slower than layer_bounds on the
/// AMD EPYC the figures in the README come from.)
template <Kind kind>
[[gnu::target("avx512f,avx512vl")]] void bulk_avx512(Xoshiro256ppX4& bulk, Xoshiro256pp& rng,
                                                     const ZigguratTables* z, void* out_raw,
                                                     std::size_t n) noexcept {
  auto& s = bulk.lanes();
  __m256i a = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(s[0]));
  __m256i b = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(s[1]));
  __m256i c = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(s[2]));
  __m256i d = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(s[3]));
  if constexpr (kind == Kind::Words) {
    auto* o = static_cast<std::uint64_t*>(out_raw);
    for (std::size_t k = 0; k < n; k += 4)
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(o + k), xoshiro_step(a, b, c, d));
  } else {
    double* const out = static_cast<double*>(out_raw);
    constexpr std::size_t cap = 128;  // groups of eight in a block of 1024
    std::size_t redo[cap], n_redo = 0;
    alignas(64) std::uint64_t redo_words[cap][8];
    unsigned redo_mask[cap];
    const auto finish = [&] {
      finish_masked<kind>(redo, redo_words, redo_mask, n_redo, rng, z, out);
      n_redo = 0;
    };
    const __m512i mantissa_one = _mm512_set1_epi64(0x3FF0000000000000LL);
    std::size_t k = 0;
    for (; k < n; k += 8) {
      if (n_redo == cap) [[unlikely]]
        finish();  // only for blocks longer than 1024
      const __m256i w0 = xoshiro_step(a, b, c, d);
      __m512i w;
      if (k + 8 <= n) [[likely]] {
        w = _mm512_inserti64x4(_mm512_castsi256_si512(w0), xoshiro_step(a, b, c, d), 1);
      } else {
        w = _mm512_zextsi256_si512(w0);  // n = 8q + 4: the last four values
      }
      // one_to_two(), unit52() and signed_unit52() of random.hpp, lane-wise.
      const __m512d one_two = _mm512_castsi512_pd(_mm512_or_si512(_mm512_srli_epi64(w, 12), mantissa_one));
      const __m512d u = kind == Kind::Normal
                            ? _mm512_sub_pd(_mm512_mul_pd(_mm512_set1_pd(2.0), one_two), _mm512_set1_pd(3.0))
                            : _mm512_sub_pd(one_two, _mm512_set1_pd(1.0));
      std::uint64_t* const words = redo_words[n_redo];
      _mm512_store_si512(words, w);
      __m512d xi, xn;
      layer_bounds(z->x.data(), words, xi, xn);
      const __m512d x = _mm512_mul_pd(u, xi);
      const __m512d ax = kind == Kind::Normal ? _mm512_abs_pd(x) : x;
      const unsigned fail = 0xFFu & ~unsigned(_mm512_cmp_pd_mask(ax, xn, _CMP_LT_OQ));
      if (k + 8 <= n) [[likely]] {
        _mm512_storeu_pd(out + k, x);
      } else {
        _mm256_storeu_pd(out + k, _mm512_castpd512_pd256(x));
      }
      redo[n_redo] = k;
      redo_mask[n_redo] = k + 8 <= n ? fail : fail & 0xFu;
      n_redo += redo_mask[n_redo] != 0;
    }
    finish();
  }
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(s[0]), a);
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(s[1]), b);
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(s[2]), c);
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(s[3]), d);
}
#endif
template <Kind kind>
void bulk_generic(Xoshiro256ppX4& bulk, Xoshiro256pp& rng, const ZigguratTables* z, void* out,
                  std::size_t n) noexcept {
  bulk_body<kind>(bulk, rng, z, out, n);
}

template <Kind kind>
void bulk(Xoshiro256ppX4& lanes, Xoshiro256pp& rng, const ZigguratTables* z, void* out, std::size_t n,
          BulkIsa isa) noexcept {
#if defined(__x86_64__) || defined(__i386__)
  if (isa == BulkIsa::Avx512) {
    bulk_avx512<kind>(lanes, rng, z, out, n);
    return;
  }
  if (isa == BulkIsa::Avx2) {
    bulk_avx2<kind>(lanes, rng, z, out, n);
    return;
  }
#else
  (void)isa;
#endif
  bulk_generic<kind>(lanes, rng, z, out, n);
}

}  // namespace

BulkIsa best_bulk_isa() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  static const BulkIsa best = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl")
                                  ? BulkIsa::Avx512
                              : __builtin_cpu_supports("avx2") ? BulkIsa::Avx2
                                                               : BulkIsa::Generic;
  return best;
#else
  return BulkIsa::Generic;
#endif
}

void fill_words(Xoshiro256ppX4& lanes, std::uint64_t* out, std::size_t n, BulkIsa isa) noexcept {
  Xoshiro256pp unused(0, 0);
  bulk<Kind::Words>(lanes, unused, nullptr, out, n, isa);
}
void fill_normals(Xoshiro256ppX4& lanes, Xoshiro256pp& rng, const ZigguratTables& z, double* out,
                  std::size_t n, BulkIsa isa) noexcept {
  bulk<Kind::Normal>(lanes, rng, &z, out, n, isa);
}
void fill_exponentials(Xoshiro256ppX4& lanes, Xoshiro256pp& rng, const ZigguratTables& z, double* out,
                       std::size_t n, BulkIsa isa) noexcept {
  bulk<Kind::Exponential>(lanes, rng, &z, out, n, isa);
}

}  // namespace granular::dsmc::detail
