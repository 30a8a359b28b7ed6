// Structure factors (granular/compare/stats/structure_factors.hpp): an ideal gas gives
// S_nn = 1 and S_par = S_perp = T at every k; a planted transverse shear
// wave is recovered at its k with its amplitude; the single-precision
// recurrence agrees with a double-precision direct sum.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>

#include "granular/compare/stats/structure_factors.hpp"
#include "sampling.hpp"

using namespace granular;

using test::uniform_positions;

TEST_CASE("Structure factors: shells and wavevectors", "[compare][structure_factors]") {
  compare::StructureFactorAccumulator acc({.box = 20.0});
  std::mt19937_64 rng(3);
  acc.add(uniform_positions(50, 20.0, rng), test::maxwell_sample(50, 1.0, rng));
  const auto shells = acc.shells();
  // k <= 2 pi: rays reach j = 20 (axes), 14 (face: 20/sqrt 2), 11 (body: 20/sqrt 3).
  REQUIRE(shells.size() == 20 + 14 + 11);
  CHECK(acc.last_modes().m.size() == 3 * 20 + 6 * 14 + 4 * 11);
  CHECK(shells[0].m2 == 1);
  CHECK(shells[0].vectors == 3);
  CHECK(shells[1].m2 == 2);
  CHECK(shells[1].vectors == 6);
  CHECK(shells[2].m2 == 3);
  CHECK(shells[2].vectors == 4);
  CHECK(shells[0].k == Approx(2 * std::numbers::pi / 20.0));
  for (std::size_t s = 1; s < shells.size(); ++s) CHECK(shells[s].k > shells[s - 1].k);
  CHECK(shells.back().k <= 2 * std::numbers::pi + 1e-12);
  CHECK_THROWS_AS(compare::StructureFactorAccumulator({.box = -1.0}), std::invalid_argument);
  CHECK_THROWS_AS(compare::StructureFactorAccumulator({.box = 20.0, .k_max = 0.1}), std::invalid_argument);
}

TEST_CASE("Structure factors: recurrence agrees with the direct sum", "[compare][structure_factors]") {
  std::mt19937_64 rng(5);
  const double L = 17.0;
  const auto p = uniform_positions(4001, L, rng);  // not a multiple of the lane width
  const auto v = test::maxwell_sample(4001, 2.0, rng);
  compare::StructureFactorAccumulator acc({.box = L});
  acc.add(p, v);
  const auto& m = acc.last_modes();
  // Single precision: each term carries a relative error ~1e-6 after <= 17
  // recurrence steps, so |S_fast - S_direct| ~ 1e-6 sqrt(S); 1e-4 (1 + S) is
  // ample and would still catch a wrong sign, phase or normalisation (O(1)).
  for (std::size_t q = 0; q < m.m.size(); ++q) {
    const auto d = compare::structure_factor_direct(p, v, L, m.m[q]);
    CHECK(std::abs(m.s_nn[q] - d[0]) <= 1e-4 * (1 + d[0]));
    CHECK(std::abs(m.s_par[q] - d[1]) <= 1e-4 * (1 + d[1]));
    CHECK(std::abs(m.s_perp[q] - d[2]) <= 1e-4 * (1 + d[2]));
  }
}

TEST_CASE("Structure factors: ideal gas gives S_nn = 1, S_par = S_perp = T", "[compare][structure_factors]") {
  // 30 snapshots of N = 3000 independent uniform positions and Maxwellian
  // velocities at T = 1.5. Each shell value over the snapshots gives
  // t = (S - expected)/SE, Student's t with 29 dof (SE from the snapshot
  // spread). 3 x 45 shells: P(|t| > 4) = 4e-4 each, 0.05 expected outliers,
  // P(2 or more) = 1.4e-3, so at most one is allowed. The mean of t^2 over
  // all shells has mean 29/27 = 1.07 and SD sqrt(2.58/135) = 0.14; it must lie
  // within 4 SD. With SE ~ 0.1 S per shell, a common bias of ~7 % in any of
  // the three (e.g. a wrong 1/2 in S_perp or a missing mean-velocity
  // subtraction) would push the mean of t^2 out of range.
  const double T = 1.5, L = 20.0;
  const std::size_t n = 3000;
  std::mt19937_64 rng(11);
  compare::StructureFactorAccumulator acc({.box = L});
  for (int s = 0; s < 30; ++s) acc.add(uniform_positions(n, L, rng), test::maxwell_sample(n, T, rng));
  int outliers = 0, count = 0;
  double t2 = 0;
  auto check = [&](const compare::Estimate& e, double expected) {
    REQUIRE(e.samples == 30);
    const double t = (e.value - expected) / e.standard_error;
    outliers += std::abs(t) > 4.0;
    t2 += t * t;
    ++count;
  };
  for (const auto& sh : acc.shells()) {
    check(sh.s_nn, 1.0);
    check(sh.s_par, T);
    check(sh.s_perp, T);
  }
  CHECK(outliers <= 1);
  CHECK(t2 / count == Approx(29.0 / 27.0).margin(4 * 0.14));
}

TEST_CASE("Structure factors: a planted transverse shear wave is recovered", "[compare][structure_factors]") {
  // v_x = A cos(k0 z) + Maxwellian(T), k0 = 2 pi 3/L, uniform positions. On
  // the shell |m|^2 = 9 (the three axis vectors j = 3) the expected
  // per-snapshot S_perp is T + (N A^2/8 + A^2/8 + A^2/4)/3: mode (0,0,3)
  // carries |N A/2|^2 + N A^2/4 in j_x (the second term from the randomness
  // of the positions), mode (0,3,0) sees the wave with random phases (N A^2/2
  // in j_x), mode (3,0,0) does not see it transversally. The longitudinal
  // part of mode (3,0,0) gets A^2/2: S_par = T + A^2/6 on the shell. Tolerance
  // 4 SE of the mean over 12 snapshots (SE about 2 % of the signal), so an
  // amplitude error above ~4 % would fail; neighbouring shells must stay at T.
  const double T = 1.0, L = 30.0, A = 0.3;
  const std::size_t n = 20000;
  const double k0 = 2 * std::numbers::pi * 3 / L;
  std::mt19937_64 rng(17);
  compare::StructureFactorAccumulator acc({.box = L});
  for (int s = 0; s < 12; ++s) {
    const auto p = uniform_positions(n, L, rng);
    auto v = test::maxwell_sample(n, T, rng);
    for (std::size_t i = 0; i < n; ++i) v[i][0] += A * std::cos(k0 * p[i][2]);
    acc.add(p, v);
  }
  const double N = static_cast<double>(n);
  for (const auto& sh : acc.shells()) {
    if (sh.m2 == 9) {
      const double expected = T + (N * A * A / 8 + A * A / 8 + A * A / 4) / 3;
      CHECK(std::abs(sh.s_perp.value - expected) <= 4 * sh.s_perp.standard_error);
      CHECK(sh.s_perp.standard_error < 0.05 * (expected - T));
      // The amplitude read back from the shell.
      const double a_rec = std::sqrt(3 * (sh.s_perp.value - T) / (N / 8 + 3.0 / 8));
      CHECK(a_rec == Approx(A).epsilon(0.04));
      CHECK(std::abs(sh.s_par.value - (T + A * A / 6)) <= 4 * sh.s_par.standard_error);
    }
    if (sh.m2 == 8 || sh.m2 == 16 || sh.m2 == 4) {
      // Off the wave's k the wave adds A^2/4 (random phases) on a fraction of
      // the modes: well under the 4-SE band of ~0.2 T.
      CHECK(std::abs(sh.s_perp.value - T) <= 4 * sh.s_perp.standard_error + A * A / 4);
    }
  }
}

TEST_CASE("Structure factors: the SE follows the correlation of the snapshots",
          "[compare][structure_factors]") {
  // A shear wave v_x = A_t cos(k1 z) on the first shell whose amplitude is an
  // AR(1) series over the snapshots, A_t = phi A_{t-1} + sqrt(1 - phi^2) s G,
  // phi = 0.8: the shell's S_perp series then has an integrated
  // autocorrelation time near (1 + phi^2)/(1 - phi^2) = 4.6 snapshots (the
  // square of a Gaussian AR(1) has correlations phi^(2k)), as the small-k
  // transverse modes of a granular fluid do (docs/measurements/
  // structure-factors.md). Its mean is known: T + s^2 (N/8 + 3/8)/3 (the
  // planted-wave test above with E A^2 = s^2). Over 48 replicas of 512
  // snapshots, z = (mean - expected)/SE has E z^2 = 15/13 for an SE from 16
  // batches (Student t, 15 dof) with SD 1.84/sqrt(48) = 0.27 for the mean
  // of z^2; allowed: 4 SD. The SE of independent snapshots would give
  // E z^2 ~ 4.6 (13 SD away); an SE short by a factor 1.5 or more would fail.
  const double T = 1.0, L = 20.0, s = 0.4;
  const std::size_t n = 300;
  const double k1 = 2 * std::numbers::pi / L;
  const double expected = T + s * s * (n / 8.0 + 3.0 / 8) / 3;
  std::mt19937_64 rng(23);
  std::normal_distribution<double> g;
  auto run = [&](int snapshots, double phi, bool wave) {
    compare::StructureFactorAccumulator acc({.box = L, .k_max = 1.01 * k1});
    double a = s * g(rng);
    for (int t = 0; t < snapshots; ++t) {
      a = phi * a + std::sqrt(1 - phi * phi) * s * g(rng);
      const auto p = uniform_positions(n, L, rng);
      auto v = test::maxwell_sample(n, T, rng);
      if (wave)
        for (std::size_t i = 0; i < n; ++i) v[i][0] += a * std::cos(k1 * p[i][2]);
      acc.add(p, v);
    }
    const auto shells = acc.shells();
    REQUIRE(shells.size() == 1);
    return shells[0];
  };
  const int replicas = 48;
  double z2 = 0, tau = 0;
  for (int r = 0; r < replicas; ++r) {
    const auto sh = run(512, 0.8, true);
    CHECK(sh.se_resolved);
    const double d = sh.s_perp.value - expected;
    z2 += d * d / (sh.s_perp.standard_error * sh.s_perp.standard_error) / replicas;
    tau += sh.tau_perp / replicas;
  }
  CHECK(z2 == Approx(15.0 / 13.0).margin(4 * 0.27));
  // The measured correlation time is that of the wave's S_perp, diluted by
  // the parts that are independent between snapshots (the ideal-gas noise
  // and its cross term with the wave, ~10 % of the variance): about 4.2,
  // between 3 and 5.
  CHECK(tau > 3.0);
  CHECK(tau < 5.0);
  // 32 snapshots of a wave with phi = 0.95 (tau ~ 20): batches of at most 4
  // snapshots cannot resolve it, flagged. Independent snapshots: not flagged.
  CHECK_FALSE(run(32, 0.95, true).se_resolved);
  CHECK(run(32, 0.0, false).se_resolved);
}
