// The engine's private random numbers: ziggurat normal and exponential
// variates have the right moments and tails, streams are reproducible and
// distinct. Tolerances: 4 standard errors of the sample estimators.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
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

TEST_CASE("Streams: same seed and stream repeat bit for bit, other streams differ", "[dsmc][random]") {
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

TEST_CASE("Bulk blocks: the SIMD code gives the scalar algorithm's values bit for bit", "[dsmc][random]") {
  const auto& zn = normal_tables();
  const auto& ze = exponential_tables();
  // Every instruction set the processor has (the engine takes the last), at
  // the engine's block length, at one that is not a multiple of 8 (AVX-512:
  // four values left over) and at one long enough for the list of variates
  // to redo to fill up and be finished early (its capacity covers a block of
  // 1024 with certainty, ~5000 in expectation).
  for (int isa = 0; isa <= int(best_bulk_isa()); ++isa)
    for (std::size_t block : {std::size_t{1024}, std::size_t{1020}, std::size_t{32772}}) {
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
