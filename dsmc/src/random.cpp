#include "random.hpp"

namespace granular::dsmc::detail {

namespace {

// Layer recurrence of Marsaglia & Tsang (2000), section 2, with their 256-layer
// constants r (start of the tail) and v (area of every layer).
template <class F, class Finv>
ZigguratTables make_tables(double r, double v, F f, Finv finv) {
  ZigguratTables t;
  t.x[0] = v / f(r);
  t.f[0] = 0.0;
  t.x[1] = r;
  t.f[1] = f(r);
  for (int i = 1; i < 256; ++i) {
    const double fnext = t.f[i] + v / t.x[i];
    t.f[i + 1] = fnext < 1.0 ? fnext : 1.0;
    t.x[i + 1] = fnext < 1.0 ? finv(fnext) : 0.0;
  }
  t.x[256] = 0.0;
  t.f[256] = 1.0;
  return t;
}

}  // namespace

const ZigguratTables& normal_tables() {
  static const ZigguratTables t = make_tables(
      3.6541528853610088, 0.00492867323399, [](double x) { return std::exp(-0.5 * x * x); },
      [](double y) { return std::sqrt(-2.0 * std::log(y)); });
  return t;
}

const ZigguratTables& exponential_tables() {
  static const ZigguratTables t = make_tables(
      7.69711747013104972, 0.0039496598225815571993, [](double x) { return std::exp(-x); },
      [](double y) { return -std::log(y); });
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
      const unsigned i = w & 0xFF;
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
      const u64x4 layer = w & 0xFF;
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
  if constexpr (kind != Kind::Words) finish<kind>(redo, redo_words, n_redo, rng, z, static_cast<double*>(out_raw));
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
#endif
template <Kind kind>
void bulk_generic(Xoshiro256ppX4& bulk, Xoshiro256pp& rng, const ZigguratTables* z, void* out,
                  std::size_t n) noexcept {
  bulk_body<kind>(bulk, rng, z, out, n);
}

template <Kind kind>
void bulk(Xoshiro256ppX4& lanes, Xoshiro256pp& rng, const ZigguratTables* z, void* out, std::size_t n) noexcept {
#if defined(__x86_64__) || defined(__i386__)
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2) {
    bulk_avx2<kind>(lanes, rng, z, out, n);
    return;
  }
#endif
  bulk_generic<kind>(lanes, rng, z, out, n);
}

}  // namespace

void fill_words(Xoshiro256ppX4& lanes, std::uint64_t* out, std::size_t n) noexcept {
  Xoshiro256pp unused(0, 0);
  bulk<Kind::Words>(lanes, unused, nullptr, out, n);
}
void fill_normals(Xoshiro256ppX4& lanes, Xoshiro256pp& rng, const ZigguratTables& z, double* out,
                  std::size_t n) noexcept {
  bulk<Kind::Normal>(lanes, rng, &z, out, n);
}
void fill_exponentials(Xoshiro256ppX4& lanes, Xoshiro256pp& rng, const ZigguratTables& z, double* out,
                       std::size_t n) noexcept {
  bulk<Kind::Exponential>(lanes, rng, &z, out, n);
}

}  // namespace granular::dsmc::detail
