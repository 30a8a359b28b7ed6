// The engine's private random numbers: ziggurat normal and exponential
// variates have the right moments and tails, streams are reproducible and
// distinct. Tolerances: 4 standard errors of the sample estimators (the
// tables and distribution tests at the end state theirs).
#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "random.hpp"

using namespace granular::dsmc::detail;

namespace {
constexpr int n_samples = 2'000'000;
}

TEST_CASE("Ziggurat normal variates: moments and tail beyond r", "[dsmc][random]") {
  Xoshiro256pp rng(12345, 0);
  const auto& z = normal_tables();
  double s1 = 0, s2 = 0, s4 = 0;
  long tail = 0, wedge_region = 0;
  for (int k = 0; k < n_samples; ++k) {
    const double x = normal(rng, z);
    s1 += x;
    s2 += x * x;
    s4 += x * x * x * x;
    tail += std::fabs(x) > z.x[1];
    wedge_region += std::fabs(x) > 1.0 && std::fabs(x) < 1.1;
  }
  const double n = n_samples;
  // SE of the mean 1/sqrt(n), of <x^2> sqrt(2/n), of <x^4> sqrt(96/n) for N(0,1).
  CHECK(std::fabs(s1 / n) < 4.0 / std::sqrt(n));
  CHECK(std::fabs(s2 / n - 1.0) < 4.0 * std::sqrt(2.0 / n));
  CHECK(std::fabs(s4 / n - 3.0) < 4.0 * std::sqrt(96.0 / n));
  // Tail |x| > r handled by Marsaglia's tail algorithm: P = erfc(r/sqrt 2);
  // binomial SE sqrt(n p (1-p)).
  const double p_tail = std::erfc(z.x[1] / std::sqrt(2.0));
  CHECK(std::fabs(double(tail) - n * p_tail) < 4.0 * std::sqrt(n * p_tail));
  const double p_band = std::erf(1.1 / std::sqrt(2.0)) - std::erf(1.0 / std::sqrt(2.0));
  CHECK(std::fabs(double(wedge_region) - n * p_band) < 4.0 * std::sqrt(n * p_band * (1 - p_band)));
}

TEST_CASE("Ziggurat exponential variates: moments and tail beyond r", "[dsmc][random]") {
  Xoshiro256pp rng(777, 3);
  const auto& z = exponential_tables();
  double s1 = 0, s2 = 0;
  long tail = 0;
  for (int k = 0; k < n_samples; ++k) {
    const double x = exponential(rng, z);
    REQUIRE(x >= 0.0);
    s1 += x;
    s2 += x * x;
    tail += x > z.x[1];
  }
  const double n = n_samples;
  // Exp(1): Var x = 1, Var x^2 = 20.
  CHECK(std::fabs(s1 / n - 1.0) < 4.0 / std::sqrt(n));
  CHECK(std::fabs(s2 / n - 2.0) < 4.0 * std::sqrt(20.0 / n));
  const double p_tail = std::exp(-z.x[1]);
  CHECK(std::fabs(double(tail) - n * p_tail) < 4.0 * std::sqrt(n * p_tail));
}

// Streams: same seed and stream repeat bit for bit, other streams differ.
TEST_CASE("Streams: same seed and stream repeat exactly, others differ", "[dsmc][random]") {
  Xoshiro256pp a(42, 5), b(42, 5), c(42, 6), d(43, 5);
  int same_c = 0, same_d = 0;
  for (int k = 0; k < 1000; ++k) {
    const auto x = a();
    REQUIRE(x == b());
    same_c += (x == c());
    same_d += (x == d());
  }
  CHECK(same_c == 0);
  CHECK(same_d == 0);
}

TEST_CASE("uniform_index covers 0 .. n-1 uniformly", "[dsmc][random]") {
  Xoshiro256pp rng(9, 0);
  const std::uint64_t n = 7;
  std::vector<long> counts(n, 0);
  const int m = 700000;
  for (int k = 0; k < m; ++k) {
    const auto i = uniform_index(rng(), n);
    REQUIRE(i < n);
    ++counts[i];
  }
  const double p = 1.0 / double(n);
  for (long c : counts) CHECK(std::fabs(double(c) - m * p) < 4.0 * std::sqrt(m * p * (1 - p)));
}

// Bulk blocks: the SIMD code gives the scalar algorithm's values bit for bit.
TEST_CASE("Bulk blocks: SIMD gives the scalar algorithm's values exactly", "[dsmc][random]") {
  const auto& zn = normal_tables();
  const auto& ze = exponential_tables();
  // Every instruction set the processor has (the engine takes the last), at
  // the engine's block length, at one that is not a multiple of 8 (AVX-512:
  // four values left over) and at one long enough for the list of variates
  // to redo to fill up and be finished early (its capacity covers a block of
  // 1024 with certainty; with 0.43% (normal) and 0.64% (exponential) of
  // first attempts failing it fills up after 20000 - 60000 values in
  // expectation, depending on kind and instruction set).
  for (int isa = 0; isa <= int(best_bulk_isa()); ++isa)
    for (std::size_t block : {std::size_t{1024}, std::size_t{1020}, std::size_t{131076}}) {
      CAPTURE(isa, block);
      Xoshiro256pp base(2718, 1), rng_a(99, 0), rng_b(99, 0);
      Xoshiro256ppX4 simd(base), scalar(base);
      std::vector<std::uint64_t> w(block), w_ref(block);
      std::vector<double> x(block);
      for (std::size_t rep = 0; rep < std::max<std::size_t>(4, 51200 / block); ++rep) {
        fill_words(simd, w.data(), block, BulkIsa(isa));
        scalar.fill(w_ref.data(), block);
        REQUIRE(w == w_ref);
        fill_normals(simd, rng_a, zn, x.data(), block, BulkIsa(isa));
        scalar.fill(w_ref.data(), block);
        for (std::size_t k = 0; k < block; ++k) REQUIRE(x[k] == normal_from(w_ref[k], rng_b, zn));
        fill_exponentials(simd, rng_a, ze, x.data(), block, BulkIsa(isa));
        scalar.fill(w_ref.data(), block);
        for (std::size_t k = 0; k < block; ++k) REQUIRE(x[k] == exponential_from(w_ref[k], rng_b, ze));
      }
      REQUIRE(rng_a() == rng_b());  // the further attempts drew the same numbers in the same order
    }
  constexpr std::size_t block = 1024;
  std::vector<std::uint64_t> w(block);
  // The four lanes and the scalar stream they were split from are distinct sequences.
  Xoshiro256pp s(2718, 1);
  Xoshiro256ppX4 fresh(s);
  fresh.fill(w.data(), block);
  int same = 0;
  for (std::size_t k = 0; k < block; k += 4) {
    const auto v = s();
    for (int L = 0; L < 4; ++L) same += (w[k + L] == v);
    same += (w[k] == w[k + 1]) + (w[k + 1] == w[k + 2]) + (w[k + 2] == w[k + 3]);
  }
  CHECK(same == 0);
}

TEST_CASE("Bulk normal and exponential blocks: moments and tails", "[dsmc][random]") {
  Xoshiro256pp rng(31415, 2);
  Xoshiro256ppX4 bulk(rng);
  const auto& zn = normal_tables();
  const auto& ze = exponential_tables();
  constexpr std::size_t block = 1024;
  std::vector<double> x(block);
  double s1 = 0, s2 = 0, s4 = 0, e1 = 0, e2 = 0;
  long tail = 0, etail = 0;
  const int blocks = n_samples / int(block);
  for (int b = 0; b < blocks; ++b) {
    fill_normals(bulk, rng, zn, x.data(), block);
    for (double v : x) {
      s1 += v;
      s2 += v * v;
      s4 += v * v * v * v;
      tail += std::fabs(v) > zn.x[1];
    }
    fill_exponentials(bulk, rng, ze, x.data(), block);
    for (double v : x) {
      REQUIRE(v >= 0.0);
      e1 += v;
      e2 += v * v;
      etail += v > ze.x[1];
    }
  }
  const double n = double(blocks) * double(block);
  CHECK(std::fabs(s1 / n) < 4.0 / std::sqrt(n));
  CHECK(std::fabs(s2 / n - 1.0) < 4.0 * std::sqrt(2.0 / n));
  CHECK(std::fabs(s4 / n - 3.0) < 4.0 * std::sqrt(96.0 / n));
  const double p_tail = std::erfc(zn.x[1] / std::sqrt(2.0));
  CHECK(std::fabs(double(tail) - n * p_tail) < 4.0 * std::sqrt(n * p_tail));
  CHECK(std::fabs(e1 / n - 1.0) < 4.0 / std::sqrt(n));
  CHECK(std::fabs(e2 / n - 2.0) < 4.0 * std::sqrt(20.0 / n));
  const double pe_tail = std::exp(-ze.x[1]);
  CHECK(std::fabs(double(etail) - n * pe_tail) < 4.0 * std::sqrt(n * pe_tail));
}

namespace {

/// int_r^inf exp(-x^2/2) dx.
long double normal_tail_area(long double r) {
  return std::sqrt(std::acos(-1.0L) / 2) * std::erfc(r / std::sqrt(2.0L));
}

/// The ziggurat's invariants (construction in random.cpp): every layer has
/// area v = r f(r) + tail(r), the base layer x[0] f(r) and layer i >= 1
/// x[i] (f[i+1] - f[i]), up to the top layer 1023, which ends at f = 1;
/// x decreasing from x[1] = r to x[1024] = 0, f = density(x) increasing.
template <class Density>
void check_tables(const ZigguratTables& z, Density density, long double tail, double r_expected) {
  constexpr unsigned n = ziggurat_layers;
  const long double r = z.x[1];
  CHECK(std::fabs(z.x[1] - r_expected) < 1e-15 * r_expected);  // the solver's root (random.hpp)
  const long double v = r * density(r) + tail;
  double worst_area = std::fabs(double((z.x[0] * (long double)z.f[1] - v) / v));
  double worst_f = 0;
  bool x_decreasing = true, f_increasing = true;
  for (unsigned i = 1; i < n; ++i) {
    const long double area = z.x[i] * ((long double)z.f[i + 1] - z.f[i]);
    worst_area = std::max(worst_area, std::fabs(double((area - v) / v)));
    worst_f = std::max(worst_f, std::fabs(double((z.f[i] - density(z.x[i])) / density(z.x[i]))));
  }
  for (unsigned i = 0; i < n; ++i) {
    x_decreasing = x_decreasing && z.x[i + 1] < z.x[i];
    f_increasing = f_increasing && z.f[i + 1] > z.f[i];
  }
  CAPTURE(worst_area, worst_f);
  CHECK(worst_area < 1e-12);  // layer n - 1 included: the top layer closes
  CHECK(worst_f < 1e-13);
  CHECK(x_decreasing);
  CHECK(f_increasing);
  CHECK(z.x[n] == 0.0);
  CHECK(z.f[0] == 0.0);
  CHECK(z.f[n] == 1.0);
}

/// Pearson's chi-square of a sample against exact bin probabilities, and the
/// largest standardised bin deviation |O - E| / sqrt(E). Fine bins between
/// `edges` (in any order; below the first and from the last edge one open
/// bin each), merged within the segments between the `hard` edges (which stay
/// bin edges) until each expects >= 20 counts (so that Pearson's statistic
/// is chi-square distributed); upper(x) = P(X > x).
class Histogram {
 public:
  Histogram(std::vector<double> edges, const std::vector<double>& hard) : edges_(std::move(edges)) {
    for (double h : hard) edges_.push_back(h);
    std::sort(edges_.begin(), edges_.end());
    edges_.erase(std::unique(edges_.begin(), edges_.end()), edges_.end());
    hard_ = hard;
    counts_.assign(edges_.size() + 1, 0);
  }
  void add(double x) { ++counts_[std::upper_bound(edges_.begin(), edges_.end(), x) - edges_.begin()]; }

  struct Result {
    double chi2 = 0, max_dev = 0;
    int bins = 0;
  };
  template <class Upper>
  Result test(Upper upper, double n) const {
    // Fine bin k is [edges_[k-1], edges_[k]) with edges_[-1] = -inf, edges_[m] = inf.
    const auto lower_edge = [&](std::size_t k) { return k == 0 ? -INFINITY : edges_[k - 1]; };
    const auto upper_edge = [&](std::size_t k) { return k == edges_.size() ? INFINITY : edges_[k]; };
    const auto is_hard = [&](double e) { return std::find(hard_.begin(), hard_.end(), e) != hard_.end(); };
    Result res;
    std::vector<std::array<double, 3>> merged;  // {lower edge, upper edge, count}
    for (std::size_t k = 0; k < counts_.size(); ++k) {
      const bool start = merged.empty() || is_hard(lower_edge(k)) ||
                         n * double(upper(merged.back()[0]) - upper(merged.back()[1])) >= 20.0;
      if (start) {
        merged.push_back({lower_edge(k), upper_edge(k), double(counts_[k])});
      } else {
        merged.back()[1] = upper_edge(k);
        merged.back()[2] += double(counts_[k]);
      }
      // A segment's last bin, if it expects too little, joins the one before.
      const bool segment_end = k + 1 == counts_.size() || is_hard(upper_edge(k));
      if (segment_end && merged.size() > 1 && !is_hard(merged.back()[0]) && merged.back()[0] != -INFINITY &&
          n * double(upper(merged.back()[0]) - upper(merged.back()[1])) < 20.0) {
        merged[merged.size() - 2][1] = merged.back()[1];
        merged[merged.size() - 2][2] += merged.back()[2];
        merged.pop_back();
      }
    }
    for (const auto& b : merged) {
      const double expected = n * double(upper(b[0]) - upper(b[1]));
      if (expected == 0.0) {  // a segment outside the support: any count fails
        if (b[2] > 0) res.chi2 = res.max_dev = INFINITY;
        continue;
      }
      res.chi2 += (b[2] - expected) * (b[2] - expected) / expected;
      res.max_dev = std::max(res.max_dev, std::fabs(b[2] - expected) / std::sqrt(expected));
      ++res.bins;
    }
    return res;
  }

 private:
  std::vector<double> edges_, hard_;
  std::vector<long> counts_;
};

/// Fine bins k h (h = 0.01) on [lo, hi).
std::vector<double> grid(double lo, double hi) {
  std::vector<double> e;
  for (long k = std::lround(lo / 0.01); k * 0.01 < hi; ++k) e.push_back(double(k) * 0.01);
  return e;
}

}  // namespace

TEST_CASE("Ziggurat tables: equal layer areas, monotone, closed top layer", "[dsmc][random]") {
  const auto& zn = normal_tables();
  const auto& ze = exponential_tables();
  check_tables(
      zn, [](long double x) { return std::exp(-x * x / 2); }, normal_tail_area(zn.x[1]), 4.038849846109505);
  check_tables(
      ze, [](long double x) { return std::exp(-x); }, std::exp((long double)-ze.x[1]), 9.256164544265544);
}

// Ziggurat variates: exact CDF in fine bins and the tail, four moments, first-attempt failures.
TEST_CASE("Ziggurat variates: exact CDF, tail, moments, first attempts", "[dsmc][random]") {
  // 10240 blocks of 1024 (>= 1e7 variates) by the engine's bulk path; the
  // same words from a copy of the lanes give the first-attempt failures.
  constexpr std::size_t block = 1024;
  constexpr int blocks = 10240;
  const double n = double(blocks) * double(block);
  for (const bool is_normal : {true, false}) {
    CAPTURE(is_normal);
    const auto& z = is_normal ? normal_tables() : exponential_tables();
    const double r = z.x[1];
    Xoshiro256pp rng(is_normal ? 1618 : 1414, 4);
    Xoshiro256ppX4 bulk(rng), copy(rng);
    // Bins of width 0.01, as wide as 1 - 5 layers where the layers are
    // narrowest (0.002 wide near |x| = 1, 0.003 near x = 1 for the
    // exponential); r (and 0 and -r) kept as bin edges so that the tail's
    // bins beyond r are tested apart from the base layer's rectangle. (A
    // wedge test that always accepts, tried: chi-square 1246 for 817 degrees
    // of freedom, a bin 6.2 SE off, the second and fourth moments 5.7 and
    // 9.6 SE off.)
    Histogram hist = is_normal ? Histogram(grid(-7.0, 7.0), {-r, 0.0, r}) : Histogram(grid(0.0, 25.0), {r});
    std::vector<double> x(block);
    std::vector<std::uint64_t> w(block);
    double m[5] = {};
    long failures = 0;
    for (int b = 0; b < blocks; ++b) {
      if (is_normal) {
        fill_normals(bulk, rng, z, x.data(), block);
      } else {
        fill_exponentials(bulk, rng, z, x.data(), block);
      }
      copy.fill(w.data(), block);
      for (std::size_t k = 0; k < block; ++k) {
        const double v = x[k];
        double p = 1.0;
        for (int j = 1; j <= 4; ++j) m[j] += (p *= v);
        hist.add(v);
        const unsigned i = ziggurat_layer(w[k]);
        const double u = is_normal ? std::fabs(signed_unit52(w[k])) : unit52(w[k]);
        failures += !(u * z.x[i] < z.x[i + 1]);  // the first-attempt test of normal_from / exponential_from
      }
    }
    // Moments: N(0,1) has E x^k = 0, 1, 0, 3 and Var x^k = E x^2k - (E x^k)^2
    // = 1, 2, 15, 96; Exp(1) has E x^k = k! and Var x^k = (2k)! - k!^2 = 1,
    // 20, 684, 39744. Within 4.5 standard errors sqrt(Var / n).
    const double mean[5] = {0, is_normal ? 0.0 : 1.0, is_normal ? 1.0 : 2.0, is_normal ? 0.0 : 6.0,
                            is_normal ? 3.0 : 24.0};
    const double var[5] = {0, 1.0, is_normal ? 2.0 : 20.0, is_normal ? 15.0 : 684.0,
                           is_normal ? 96.0 : 39744.0};
    for (int j = 1; j <= 4; ++j) {
      CAPTURE(j, m[j] / n);
      CHECK(std::fabs(m[j] / n - mean[j]) < 4.5 * std::sqrt(var[j] / n));
    }
    // Against the exact CDF (normal: erfc; exponential: exp). Pearson's
    // statistic with B bins has mean B - 1 and SD sqrt(2 (B - 1)): within 5
    // SD. Every bin within 5.5 SE sqrt(E) (for ~1400 bins all are with
    // probability 1 - 5e-5), which a wrong wedge or tail would break.
    const auto res =
        is_normal ? hist.test([](double t) { return 0.5L * std::erfc((long double)t / std::sqrt(2.0L)); }, n)
                  : hist.test([](double t) { return t < 0 ? 1.0L : std::exp(-(long double)t); }, n);
    const double dof = res.bins - 1;
    CAPTURE(res.bins, res.chi2, res.max_dev);
    CHECK(res.bins > 800);  // fine enough: the bins were not merged away
    CHECK(std::fabs(res.chi2 - dof) < 5.0 * std::sqrt(2.0 * dof));
    CHECK(res.max_dev < 5.5);
    // First-attempt failures: expected fraction p = 1 - sum_i x[i+1]/x[i] /
    // 1024 (0.43% normal, 0.64% exponential; 1.49% and 2.22% with 256
    // layers); binomial SE sqrt(n p (1 - p)), within 4.5 SE.
    double accept = 0;
    for (unsigned i = 0; i < ziggurat_layers; ++i) accept += z.x[i + 1] / z.x[i];
    const double p = 1.0 - accept / ziggurat_layers;
    CAPTURE(p, double(failures) / n);
    CHECK(std::fabs(double(failures) - n * p) < 4.5 * std::sqrt(n * p * (1 - p)));
  }
}

TEST_CASE("Ziggurat tails beyond r: conditional CDF in fine bins", "[dsmc][random]") {
  // 1e6 variates from first words forced into the tail: layer 0 (bits 0..9
  // clear) and a uniform of at least 1 - 2^-6 (bits 58..63 set), beyond
  // r/x[0] = 0.945 (normal) and 0.902 (exponential) of the base layer, so
  // the tail algorithm runs from `rng`. (Among the 1e7 variates above only
  // ~1000 fall beyond r: too few to see a wrong tail shape; a normal tail
  // without its rejection step, tried, passes there and fails here with
  // chi-square 21141.) Conditional
  // upper tails P(|X| > t | |X| > r) = erfc(t/sqrt 2)/erfc(r/sqrt 2) and
  // exp(-(t - r)); bins and limits as above.
  constexpr int n_tail = 1'000'000;
  constexpr std::uint64_t tail_word = 0xFC00000000000000ULL;
  for (const bool is_normal : {true, false}) {
    CAPTURE(is_normal);
    const auto& z = is_normal ? normal_tables() : exponential_tables();
    const long double r = z.x[1];
    Xoshiro256pp rng(is_normal ? 2024 : 2025, 7);
    Histogram hist(grid(double(r), double(r) + 6.0), {double(r)});
    long negative = 0;
    for (int k = 0; k < n_tail; ++k) {
      const std::uint64_t w = (rng() | tail_word) & ~std::uint64_t{ziggurat_layers - 1};
      const double x = is_normal ? normal_from(w, rng, z) : exponential_from(w, rng, z);
      negative += x < 0;
      hist.add(std::fabs(x));
    }
    // The sign is that of the first attempt's uniform: bits 58..63 set make it positive.
    CHECK(negative == 0);
    const auto res =
        is_normal
            ? hist.test(
                  [r](double t) {
                    return t < r ? 1.0L : std::erfc(t / std::sqrt(2.0L)) / std::erfc(r / std::sqrt(2.0L));
                  },
                  n_tail)
            : hist.test([r](double t) { return t < r ? 1.0L : std::exp(r - t); }, n_tail);
    const double dof = res.bins - 1;
    CAPTURE(res.bins, res.chi2, res.max_dev);
    CHECK(res.bins > 100);
    CHECK(std::fabs(res.chi2 - dof) < 5.0 * std::sqrt(2.0 * dof));
    CHECK(res.max_dev < 5.5);
  }
}
