// Hydrodynamic fields and the split of a2 (compare/stats/fields.hpp,
// docs/physics.md "The split of a2 on cells"): the identity holds to rounding
// on random non-Maxwellian snapshots; the corrected estimators recover the
// known parts of synthetic fields at every grid whose cells hold >= 20
// particles; too fine a grid is refused.
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "granular/compare/stats/fields.hpp"
#include "granular/core/enskog.hpp"
#include "granular/core/error.hpp"

using namespace granular;

namespace {

using Vec = std::vector<std::array<double, 3>>;

struct Snapshot {
  Vec r, v;
};

// Uniform positions; velocity components N(flow(x), temperature(x)), times
// sqrt(scale) with scale drawn per particle from {1 - spread, 1 + spread} with
// equal odds: spread = 0 gives Maxwellians, spread > 0 a mixture of two
// Maxwellians in every cell (a2 = spread^2 everywhere, no field).
Snapshot synthetic(std::size_t n, double L, std::uint64_t seed,
                   const std::function<double(double)>& temperature,
                   const std::function<double(double)>& flow_y, double spread = 0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, L);
  std::normal_distribution<double> g(0.0, 1.0);
  Snapshot s{Vec(n), Vec(n)};
  for (std::size_t i = 0; i < n; ++i) {
    s.r[i] = {u(rng), u(rng), u(rng)};
    const double scale = spread == 0 ? 1.0 : (u(rng) < L / 2 ? 1 - spread : 1 + spread);
    const double sd = std::sqrt(temperature(s.r[i][0]) * scale);
    s.v[i] = {sd * g(rng), flow_y(s.r[i][0]) + sd * g(rng), sd * g(rng)};
  }
  return s;
}

struct Expected {
  double local, temperature, flow, coupling;
};

struct Stat {
  double sum = 0, sum2 = 0;
  int n = 0;
  void add(double x) {
    sum += x;
    sum2 += x * x;
    ++n;
  }
  double mean() const { return sum / n; }
  double se() const { return std::sqrt((sum2 / n - mean() * mean()) / (n - 1)); }
};

constexpr std::size_t n_particles = 100000;  // m = 16: 24.4 particles per cell
constexpr double box = 101.5;                // volume fraction 0.05
constexpr int replicas = 32;
const std::vector<int> grids = {1, 2, 4, 8, 16};

// The corrected parts over independent synthetic replicas (fixed seeds): each
// must lie within 2 SE of its known value, the SE the standard error of the
// mean over the replicas, plus m^3/N^2 for what the corrections leave (the
// constraint sum_c n_c (U_c - U) = 0 on the cell means: < 5e-7 here, against
// field parts of 1e-2). At 2 SE a check fails by chance with about 5 %
// probability, hence fixed seeds; leaving out the corrections moves the parts
// by 10 to 100 SE at m >= 8 (e.g. the local a2 by -2/(3n - 1) = -0.028 at
// 24 per cell, SE 3e-4).
void check_recovered(const std::function<double(double)>& temperature,
                     const std::function<double(double)>& flow_y,
                     const std::function<Expected(int)>& expected, std::uint64_t seed0, double spread = 0) {
  std::vector<std::array<Stat, 5>> st(grids.size());
  for (int k = 0; k < replicas; ++k) {
    const Snapshot s = synthetic(n_particles, box, seed0 + k, temperature, flow_y, spread);
    for (std::size_t j = 0; j < grids.size(); ++j) {
      const auto g = compare::hydro_fields(s.r, s.v, box, grids[j]);
      st[j][0].add(g.corrected.local);
      st[j][1].add(g.corrected.temperature);
      st[j][2].add(g.corrected.flow);
      st[j][3].add(g.corrected.coupling);
      st[j][4].add(g.var_n_over_n2);
    }
  }
  for (std::size_t j = 0; j < grids.size(); ++j) {
    const Expected e = expected(grids[j]);
    const std::array<double, 5> want = {e.local, e.temperature, e.flow, e.coupling, 0.0};
    const char* name[] = {"local", "temperature", "flow", "coupling", "var_n_over_n2"};
    for (int q = 0; q < 5; ++q) {
      INFO("m = " << grids[j] << ", " << name[q] << ": " << st[j][q].mean() << " +- " << st[j][q].se()
                  << ", expected " << want[q]);
      const double m3 = double(grids[j]) * grids[j] * grids[j];
      CHECK(std::abs(st[j][q].mean() - want[q]) <=
            2 * st[j][q].se() + m3 / (double(n_particles) * n_particles));
    }
  }
}

}  // namespace

TEST_CASE("Fields: the split adds up to a2 to rounding on random snapshots", "[compare][fields]") {
  // Non-Maxwellian velocities (exponential speeds, a position-dependent flow
  // and temperature) so that every term of the identity, the heat flux and the
  // stress anisotropy included, is non-zero.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::exponential_distribution<double> ex(1.0);
  const double L = 20;
  const std::size_t n = 20000;
  Vec r(n), v(n);
  for (std::size_t i = 0; i < n; ++i) {
    r[i] = {L * u(rng) - 3 * L, L * u(rng), L * u(rng) + 7 * L};  // any periodic image
    const double x = r[i][0] / L, y = r[i][1] / L;
    v[i] = {(1 + x * x) * (ex(rng) - 1), (y < 0.5 ? 1.5 : -1.5) + ex(rng) * ex(rng),
            (u(rng) - 0.5) * (2 + y)};
  }
  for (int m : {1, 2, 3, 4, 5, 7}) {
    const auto g = compare::hydro_fields(r, v, L, m);
    const auto& p = g.raw;
    INFO("m = " << m << ": " << p.global << " vs " << p.local << " + " << p.temperature << " + " << p.flow
                << " + " << p.coupling);
    CHECK(std::abs(p.global) > 0.1);
    CHECK(std::abs(p.local + p.temperature + p.flow + p.coupling - p.global) < 1e-12);
    if (m > 1) {
      CHECK(std::abs(p.flow) > 1e-5);
      CHECK(std::abs(p.coupling) > 1e-4);
    }
  }
}

TEST_CASE("Fields: one uniform temperature has zero field parts, local a2 0", "[compare][fields]") {
  check_recovered([](double) { return 1.0; }, [](double) { return 0.0; },
                  [](int) {
                    return Expected{0, 0, 0, 0};
                  },
                  100);
}

TEST_CASE("Fields: non-Gaussian cells without a field keep all of a2 local", "[compare][fields]") {
  // Each particle a Maxwellian of temperature 0.5 or 1.5 (equal odds), independent of its
  // position: a2 = 0.5^2 = 0.25 in every cell and no field. An estimator exact only for
  // Gaussian cells (E s4 = 15 T^2 (n-1)^2/n) leaves the local a2 about 0.041 low at 24 per
  // cell and puts it into the temperature field (about 130 SE here).
  check_recovered([](double) { return 1.0; }, [](double) { return 0.0; },
                  [](int) {
                    return Expected{0.25, 0, 0, 0};
                  },
                  300, 0.5);
  // The cell estimators alone: mu4/(15 T^2) - 1 of n = 5 samples, over many cells of the
  // same mixture, is a2 = 0.25 within 2 SE.
  std::mt19937_64 rng(17);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Stat m4, t2;
  for (int c = 0; c < 400000; ++c) {
    std::array<std::array<double, 3>, 5> x{};
    std::array<double, 3> mean{};
    for (auto& xi : x) {
      const double sd = std::sqrt(u(rng) < 0.5 ? 0.5 : 1.5);
      for (int a = 0; a < 3; ++a) mean[a] += (xi[a] = sd * g(rng)) / 5;
    }
    double s2 = 0, s4 = 0;
    for (const auto& xi : x) {
      double d2 = 0;
      for (int a = 0; a < 3; ++a) d2 += (xi[a] - mean[a]) * (xi[a] - mean[a]);
      s2 += d2;
      s4 += d2 * d2;
    }
    const auto um = compare::unbiased_moments(5, s2, s4);
    m4.add(um.m4);
    t2.add(um.t2);
  }
  // T = 1, T^2 = 1, mu4 = 15 T^2 (1 + a2) = 18.75.
  INFO("m4 " << m4.mean() << " +- " << m4.se() << ", t2 " << t2.mean() << " +- " << t2.se());
  CHECK(std::abs(m4.mean() - 18.75) <= 2 * m4.se());
  CHECK(std::abs(t2.mean() - 1) <= 2 * t2.se());
}

TEST_CASE("Fields: a sinusoidal T(x) is recovered on every grid", "[compare][fields]") {
  // T(x) = 1 + delta sin(2 pi x/L): a2 = delta^2/2 in all. On m cells along x the
  // cell's T_c is the mean of T over the cell and its velocities a mixture of
  // Maxwellians, a2_c = <T^2>_cell/<T>_cell^2 - 1, from the cell means of sin and
  // sin^2 (closed forms); the coupling is the product term a_T a2_local.
  const double delta = 0.5, k = 2 * std::numbers::pi / box;
  auto expected = [&](int m) {
    const double h = box / m;
    double tc2 = 0, sub = 0, s1sq = 0;
    for (int i = 0; i < m; ++i) {
      const double a = i * h, b = a + h;
      const double s1 = (std::cos(k * a) - std::cos(k * b)) / (k * h);
      const double s2 = 0.5 - (std::sin(2 * k * b) - std::sin(2 * k * a)) / (4 * k * h);
      tc2 += (1 + delta * s1) * (1 + delta * s1) / m;
      sub += delta * delta * (s2 - s1 * s1) / m;
      s1sq += s1 * s1 / m;
    }
    const double local = sub / tc2, temp = delta * delta * s1sq;
    return Expected{local, temp, 0, delta * delta / 2 - local - temp};
  };
  check_recovered([&](double x) { return 1 + delta * std::sin(k * x); }, [](double) { return 0.0; }, expected,
                  200);
  CHECK(expected(16).temperature > 0.12);  // most of delta^2/2 = 0.125 is resolved at m = 16
}

TEST_CASE("Fields: a flow field of two counter-moving slabs is recovered", "[compare][fields]") {
  // U_y = +A for x < L/2, -A above, T0 = 1: resolved on every m >= 2, where
  // T = T0 + A^2/3, a2_flow = (A^4 - 15 (A^2/3)^2)/(15 T^2) = -2 A^4/(45 T^2) and the
  // other parts are 0; on m = 1 the whole of it is local.
  const double A = 1, T = 1 + A * A / 3, a2 = -2 * A * A * A * A / (45 * T * T);
  check_recovered([](double) { return 1.0; }, [&](double x) { return x < box / 2 ? A : -A; },
                  [&](int m) {
                    return m == 1 ? Expected{a2, 0, 0, 0} : Expected{0, 0, a2, 0};
                  },
                  700);
}

TEST_CASE("Fields: local Enskog frequency of a uniform gas is Enskog's", "[compare][fields]") {
  // Uniform Maxwellian gas at T = 1: particle-weighted <nu_E>_ell from the other
  // n_c - 1 particles of each cell must equal Enskog's at n = (N-1)/L^3 within
  // 2 SE over replicas (the falling-factorial estimator of n chi(n) has no bias
  // from the cells' Poisson counts; the rest is O(1/N)).
  const double rho = (n_particles - 1) / (box * box * box);
  const double want =
      core::enskog_collision_frequency(rho, core::chi_carnahan_starling(std::numbers::pi * rho / 6), 1.0);
  for (int m : grids) {
    Stat s;
    for (int k = 0; k < 8; ++k) {
      const Snapshot snap = synthetic(
          n_particles, box, 400 + k, [](double) { return 1.0; }, [](double) { return 0.0; });
      s.add(compare::hydro_fields(snap.r, snap.v, box, m).local_enskog_frequency / want);
    }
    INFO("m = " << m << ": " << s.mean() << " +- " << s.se());
    CHECK(std::abs(s.mean() - 1) <= 2 * s.se());
  }
}

TEST_CASE("Fields: a grid of fewer than 20 particles per cell is refused", "[compare][fields]") {
  std::mt19937_64 rng(5);
  const Snapshot s = synthetic(
      1000, 10.0, 5, [](double) { return 1.0; }, [](double) { return 0.0; });
  CHECK_NOTHROW(compare::hydro_fields(s.r, s.v, 10.0, 3));  // 37 per cell
  try {
    compare::hydro_fields(s.r, s.v, 10.0, 4);  // 15.6 per cell
    FAIL("m = 4 accepted");
  } catch (const core::ParameterError& e) {
    const std::string what = e.what();
    INFO(what);
    CHECK(what.find("fields.cells = 4") != std::string::npos);
    CHECK(what.find("N = 1000") != std::string::npos);
    CHECK(what.find("[1, 3]") != std::string::npos);
  }
  CHECK_THROWS_AS(compare::hydro_fields(s.r, s.v, 10.0, 0), core::ParameterError);
  compare::HydroFieldsAccumulator acc(10.0, {1, 2, 5});
  CHECK_THROWS_AS(acc.add(s.r, s.v), core::ParameterError);
}
