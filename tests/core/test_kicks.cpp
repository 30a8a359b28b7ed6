// The kick laws of core/kicks.hpp: their moments, and that they compute bit
// for bit what md/src/simulation.cpp computed (its expressions, transcribed
// below as of the commit that introduced kicks.hpp, with the same random
// variates).
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "granular/core/kicks.hpp"

namespace kicks = granular::core::kicks;

namespace {

/// A deterministic variate source; copies continue identically.
struct Source {
  std::mt19937_64 gen{12345};
  std::normal_distribution<double> g{0.0, 1.0};
  std::exponential_distribution<double> x{1.0};
  double normal() { return g(gen); }
  double exponential() { return x(gen); }
  std::uint64_t below(std::uint64_t n) { return std::uniform_int_distribution<std::uint64_t>(0, n - 1)(gen); }
};

}  // namespace

TEST_CASE("kick laws reproduce md's arithmetic bit for bit", "[core][kicks]") {
  const double F = 1.37, dt = 0.0123456;
  const std::uint32_t N = 1001, nk = 77;
  // md: std::sqrt(2.0 * p.forcing * kick_dt), and the synchronous / subset scales.
  CHECK(kicks::kick_sd(F, dt) == std::sqrt(2.0 * F * dt));
  CHECK(kicks::mean_removed_sd(F, dt, N) == std::sqrt(2.0 * F * dt * N / (N - 1.0)));
  CHECK(kicks::mean_removed_sd(F, dt, nk) == std::sqrt(2.0 * F * dt * nk / (nk - 1.0)));
  // md: rng_forcing.exponential() * 2.0 * kick_dt / N; kick_dt * double(N_k) / N.
  CHECK(kicks::pair_kick_wait(0.731, dt, N) == 0.731 * 2.0 * dt / N);
  CHECK(kicks::subset_step_interval(dt, static_cast<double>(nk), N) == dt * static_cast<double>(nk) / N);
  // md: 1.0 / (kick_frequency_ratio * nu); rate = 2.0 * coll / (N * dt).
  CHECK(kicks::kick_interval(10.0, 0.377) == 1.0 / (10.0 * 0.377));
  const double coll = 1001.0, window = 3.3;
  CHECK(kicks::measured_collision_frequency(coll, N, window) == 2.0 * coll / (N * window));

  // Pair kick: pair, kick vector, +w / -w.
  {
    Source a, b;
    std::uint32_t i, j, ri, rj;
    kicks::draw_pair(
        N, [&](std::uint64_t n) { return a.below(n); }, i, j);
    ri = static_cast<std::uint32_t>(b.below(N));
    rj = static_cast<std::uint32_t>(b.below(N - 1));
    if (rj >= ri) ++rj;
    CHECK(i == ri);
    CHECK(j == rj);
    const double sd = kicks::kick_sd(F, dt);
    double w[3], r[3];
    kicks::kick_vector(
        sd, [&] { return a.normal(); }, w[0], w[1], w[2]);
    r[0] = sd * b.normal();
    r[1] = sd * b.normal();
    r[2] = sd * b.normal();
    double va[3] = {0.1, -0.2, 0.3}, vb[3] = {1.5, 0.25, -0.75}, ua[3], ub[3];
    for (int c = 0; c < 3; ++c) ua[c] = va[c], ub[c] = vb[c];
    kicks::apply_pair_kick(va[0], va[1], va[2], vb[0], vb[1], vb[2], w[0], w[1], w[2]);
    for (int c = 0; c < 3; ++c) {
      CHECK(w[c] == r[c]);
      CHECK(va[c] == ua[c] + r[c]);
      CHECK(vb[c] == ub[c] - r[c]);
    }
  }
  // Synchronous step: md adds w_i as drawn, sums them, divides by N, subtracts.
  {
    Source a, b;
    std::vector<double> v(3 * N, 0.5), u = v;
    const double sd = kicks::mean_removed_sd(F, dt, N);
    const auto m = kicks::synchronous_kicks(
        N, sd, [&] { return a.normal(); },
        [&](std::uint32_t i, double wx, double wy, double wz) {
          v[3 * i] += wx, v[3 * i + 1] += wy, v[3 * i + 2] += wz;
        });
    for (std::uint32_t i = 0; i < N; ++i)
      for (int c = 0; c < 3; ++c) v[3 * i + c] -= m[c];
    double rm[3] = {0, 0, 0};
    for (std::uint32_t i = 0; i < N; ++i) {
      const double wx = sd * b.normal(), wy = sd * b.normal(), wz = sd * b.normal();
      u[3 * i] += wx, u[3 * i + 1] += wy, u[3 * i + 2] += wz;
      rm[0] += wx, rm[1] += wy, rm[2] += wz;
    }
    for (double& c : rm) c /= N;
    for (std::uint32_t i = 0; i < N; ++i)
      for (int c = 0; c < 3; ++c) u[3 * i + c] -= rm[c];
    CHECK(v == u);
  }
  // Subset step, both branches (drawn set, complement).
  for (const std::uint32_t k : {nk, N - 3}) {
    Source a, b;
    std::vector<std::uint8_t> mark;
    std::vector<std::uint32_t> drawn, chosen;
    kicks::draw_subset(
        N, k, [&](std::uint64_t n) { return a.below(n); }, mark, drawn, chosen);
    std::vector<double> w;
    const auto m = kicks::subset_kick_vectors(
        k, kicks::mean_removed_sd(F, dt, k), [&] { return a.normal(); }, w);
    // md's subset_kick, transcribed.
    const bool complement = 2ull * k > N;
    const std::uint32_t draw = complement ? N - k : k;
    std::vector<std::uint8_t> kick_mark(N, 0);
    std::vector<std::uint32_t> kick_drawn, kick_chosen;
    while (kick_drawn.size() < draw) {
      const auto i = static_cast<std::uint32_t>(b.below(N));
      if (!kick_mark[i]) kick_mark[i] = 1, kick_drawn.push_back(i);
    }
    if (complement) {
      for (std::uint32_t i = 0; i < N; ++i)
        if (!kick_mark[i]) kick_chosen.push_back(i);
    } else {
      kick_chosen = kick_drawn;
    }
    const double sd = std::sqrt(2.0 * F * dt * k / (k - 1.0));
    double rm[3] = {0, 0, 0};
    std::vector<double> kick_w(3 * static_cast<std::size_t>(k));
    for (std::uint32_t q = 0; q < k; ++q) {
      kick_w[3 * q] = sd * b.normal();
      kick_w[3 * q + 1] = sd * b.normal();
      kick_w[3 * q + 2] = sd * b.normal();
      for (int c = 0; c < 3; ++c) rm[c] += kick_w[3 * q + c];
    }
    for (double& c : rm) c /= k;
    CHECK(chosen == kick_chosen);
    CHECK(w == kick_w);
    for (int c = 0; c < 3; ++c) CHECK(m[c] == rm[c]);
    CHECK(std::count(mark.begin(), mark.end(), std::uint8_t{1}) == 0);
  }
}

// Moments of the laws. Every tolerance is 4 standard errors of the sample
// statistic (stated per check); a relative error of the variance above ~1%
// (pair kicks, synchronous, subset) or of the waiting-time mean above ~0.4%
// would be caught.
TEST_CASE("kick laws have the white noise's moments", "[core][kicks]") {
  const double F = 0.8, dt = 0.05;
  Source src;
  auto normal = [&] { return src.normal(); };
  auto below = [&](std::uint64_t n) { return src.below(n); };

  SECTION("pair kicks: variance 2F dt per component, rate N / (2 dt)") {
    const std::uint32_t N = 500;
    const int M = 100000;
    double s2 = 0, s4 = 0, wait = 0;
    for (int k = 0; k < M; ++k) {
      double w[3];
      kicks::kick_vector(kicks::kick_sd(F, dt), normal, w[0], w[1], w[2]);
      for (const double x : w) s2 += x * x, s4 += x * x * x * x;
      wait += kicks::pair_kick_wait(src.exponential(), dt, N);
    }
    const double var = s2 / (3.0 * M), target = 2.0 * F * dt;
    // SE of a variance estimate from 3M Gaussian values: var sqrt(2 / 3M).
    CHECK(std::abs(var - target) < 4.0 * target * std::sqrt(2.0 / (3.0 * M)));
    // Mean waiting time 1/rate = 2 dt / N; the exponential's SE is mean / sqrt(M).
    const double mean_wait = wait / M, expect = 1.0 / kicks::pair_kick_rate(N, dt);
    CHECK(expect == Approx(2.0 * dt / N).epsilon(1e-15));
    CHECK(std::abs(mean_wait - expect) < 4.0 * expect / std::sqrt(double(M)));
    // Pairs: i != j, both uniform: chi-square of the index counts against
    // N - 1 degrees of freedom, within 4 of its SE sqrt(2 (N - 1)).
    std::vector<int> hits(N, 0);
    const int P = 200000;
    for (int k = 0; k < P; ++k) {
      std::uint32_t i, j;
      kicks::draw_pair(N, below, i, j);
      REQUIRE(i != j);
      REQUIRE(j < N);
      ++hits[i], ++hits[j];
    }
    const double mean_hits = 2.0 * P / N;
    double chi2 = 0;
    for (const int h : hits) chi2 += (h - mean_hits) * (h - mean_hits) / mean_hits;
    CHECK(std::abs(chi2 - (N - 1.0)) < 4.0 * std::sqrt(2.0 * (N - 1.0)));
  }

  SECTION("synchronous step: mean removed, each kick variance 2F dt") {
    const std::uint32_t N = 50;
    const int steps = 4000;
    double s2 = 0;
    for (int k = 0; k < steps; ++k) {
      std::vector<double> w(3 * N, 0.0);
      const auto m = kicks::synchronous_kicks(N, kicks::mean_removed_sd(F, dt, N), normal,
                                              [&](std::uint32_t i, double x, double y, double z) {
                                                w[3 * i] += x, w[3 * i + 1] += y, w[3 * i + 2] += z;
                                              });
      double sum[3] = {0, 0, 0};
      for (std::uint32_t i = 0; i < N; ++i)
        for (int c = 0; c < 3; ++c) {
          const double d = w[3 * i + c] - m[c];
          sum[c] += d;
          s2 += d * d;
        }
      for (const double s : sum) REQUIRE(std::abs(s) < 1e-12);
    }
    // (N - 1) independent degrees of freedom per component and step.
    const double dof = 3.0 * steps * (N - 1.0), var = s2 / (3.0 * steps * N), target = 2.0 * F * dt;
    CHECK(std::abs(var - target) < 4.0 * target * std::sqrt(2.0 / dof));
  }

  SECTION("subset step: N_k distinct particles, mean removed, variance 2F dt, once per dt") {
    const std::uint32_t N = 40;
    std::vector<std::uint8_t> mark;
    std::vector<std::uint32_t> drawn, chosen;
    std::vector<double> w;
    for (const std::uint32_t nk : {5u, 31u}) {
      const int steps = 20000;
      std::vector<int> kicked(N, 0);
      double s2 = 0;
      for (int k = 0; k < steps; ++k) {
        kicks::draw_subset(N, nk, below, mark, drawn, chosen);
        REQUIRE(chosen.size() == nk);
        std::vector<std::uint8_t> seen(N, 0);
        for (const std::uint32_t i : chosen) {
          REQUIRE(i < N);
          REQUIRE(!seen[i]);
          seen[i] = 1;
          ++kicked[i];
        }
        const auto m = kicks::subset_kick_vectors(nk, kicks::mean_removed_sd(F, dt, nk), normal, w);
        for (std::uint32_t q = 0; q < nk; ++q)
          for (int c = 0; c < 3; ++c) s2 += (w[3 * q + c] - m[c]) * (w[3 * q + c] - m[c]);
      }
      const double dof = 3.0 * steps * (nk - 1.0), var = s2 / (3.0 * steps * nk), target = 2.0 * F * dt;
      CHECK(std::abs(var - target) < 4.0 * target * std::sqrt(2.0 / dof));
      // Kicks per particle per unit time: steps dt N_k/N apart, each particle
      // chosen with probability N_k/N (binomial SE), i.e. 1/dt.
      const double T = steps * kicks::subset_step_interval(dt, nk, N);
      const double p = double(nk) / N, se = std::sqrt(steps * p * (1 - p));
      for (const int c : kicked) CHECK(std::abs(c - T / dt) < 4.0 * se);
    }
  }
}
