// The correlation estimators of granular/compare/stats/correlations.hpp against a brute-force
// pair sum on a real MD snapshot with strong correlations (e = 0.1,
// nu = 0.214, N = 5000, forced steady state), where an ideal gas cannot tell
// a right estimator from a wrong one (every estimator gives 0 there).
// Exact definitions (all pairs): approaching/separating split, g(r), and the
// long-range C(r) with M = N are equal to rounding. The production subset
// estimator (M = 2000 reference particles per snapshot) is unbiased: its mean
// over independent subset draws agrees with the full sum within 4 SE.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <vector>

#include "granular/compare/stats/correlations.hpp"
#include "granular/compare/stats/sonine_stats.hpp"
#include "granular/md/simulation.hpp"

using namespace granular;

namespace {

struct Brute {
  std::vector<double> par_sum, par_n, app_sum, app_n, sep_sum, sep_n, abs_sum;
};

// Every pair i < j, minimum image, shells [1 + k dr, 1 + (k+1) dr), c scaled
// with the snapshot's own mean velocity and T (as correlations.hpp says).
Brute brute_force(const md::Snapshot& s, double r_max, double r_short, double dr) {
  const std::size_t N = s.particles, st = s.stride;
  const compare::VelocityView v(s.vx, s.vy, s.vz, N, st);
  const compare::MeanAndTemperature mt = compare::mean_and_temperature(v);
  const double scale = 1 / std::sqrt(2 * mt.temperature), L = s.box;
  const auto bins = static_cast<std::size_t>(std::floor((r_max - 1) / dr + 1e-9));
  const auto short_bins = static_cast<std::size_t>(std::floor((r_short - 1) / dr + 1e-9));
  Brute b{std::vector<double>(bins),       std::vector<double>(bins),       std::vector<double>(short_bins),
          std::vector<double>(short_bins), std::vector<double>(short_bins), std::vector<double>(short_bins),
          std::vector<double>(bins)};
  std::vector<double> c(3 * N);
  for (std::size_t i = 0; i < N; ++i)
    for (int a = 0; a < 3; ++a) c[3 * i + a] = (v(i, a) - mt.mean_velocity[a]) * scale;
  const double* r[3] = {s.x, s.y, s.z};
  for (std::size_t i = 0; i < N; ++i)
    for (std::size_t j = i + 1; j < N; ++j) {
      double d[3], r2 = 0;
      for (int a = 0; a < 3; ++a) {
        double x = r[a][i * st] - r[a][j * st];
        x -= L * std::round(x / L);
        d[a] = x;
        r2 += x * x;
      }
      if (r2 >= r_max * r_max) continue;
      const double rr = std::sqrt(r2);
      const auto k = static_cast<std::size_t>(std::max(0.0, (rr - 1) / dr));
      if (k >= bins) continue;
      double ci = 0, cj = 0;
      for (int a = 0; a < 3; ++a) ci += c[3 * i + a] * d[a] / rr, cj += c[3 * j + a] * d[a] / rr;
      b.par_sum[k] += ci * cj;
      b.par_n[k] += 1;
      b.abs_sum[k] += std::abs(ci * cj);
      if (k < short_bins && rr < r_short) {
        if (ci - cj < 0)
          b.app_sum[k] += ci * cj, b.app_n[k] += 1;
        else
          b.sep_sum[k] += ci * cj, b.sep_n[k] += 1;
      }
    }
  return b;
}

}  // namespace

// Correlations on a strongly correlated MD snapshot equal a brute-force pair sum.
TEST_CASE("Correlations of a strongly correlated snapshot equal a pair sum", "[md][correlations]") {
  md::Params p{.particles = 5000, .volume_fraction = 0.214, .restitution = 0.1, .forcing = 1.0, .seed = 31};
  md::Simulation sim(p);
  sim.run_collisions(5000 * 25);  // 50 collisions per particle: the forced steady state
  const md::Snapshot s = sim.snapshot();
  const double dr = 0.1053, r_max = 5.0, r_short = 2.0;
  const Brute b = brute_force(s, r_max, r_short, dr);
  const compare::PositionView pos(s.x, s.y, s.z, s.particles, s.stride);
  const compare::VelocityView vel(s.vx, s.vy, s.vz, s.particles, s.stride);

  // The data are strongly correlated: the first shell's parallel correlation
  // is many times its ideal-gas noise (product of two components of
  // variance 1/2: sd 1/(2 sqrt(N_r))).
  const double c1 = b.par_sum[0] / b.par_n[0];
  INFO("first shell C = " << c1 << " over " << b.par_n[0] << " pairs");
  CHECK(std::abs(c1) > 20 * 0.5 / std::sqrt(b.par_n[0]));

  // Exact definitions: all pairs, M = N; the same sums in another order.
  compare::CorrelationAccumulator all({.box = s.box, .r_max = r_max, .shell = dr, .r_short = r_short});
  all.add(pos, vel);
  const auto par = all.parallel(), app = all.approaching(), sep = all.separating(),
             rdf = all.radial_distribution();
  REQUIRE(par.size() == b.par_n.size());
  REQUIRE(app.size() == b.app_n.size());
  for (std::size_t k = 0; k < par.size(); ++k) {
    INFO("shell " << k);
    // Rounding of sums of ~1e3 - 1e5 products, relative to their mean |product|.
    const double tol = 1e-12 * b.abs_sum[k] / b.par_n[k];
    CHECK(std::abs(par[k].value.value - b.par_sum[k] / b.par_n[k]) <= tol);
    if (k < app.size()) {
      CHECK(std::abs(app[k].value.value - b.app_sum[k] / b.app_n[k]) <= tol);
      CHECK(std::abs(sep[k].value.value - b.sep_sum[k] / b.sep_n[k]) <= tol);
      CHECK(app[k].pairs == b.app_n[k]);
      CHECK(sep[k].pairs == b.sep_n[k]);
      // g(r): pairs over the ideal-gas count N(N-1)/2 V_shell / L^3.
      const double lo = 1 + k * dr, hi = lo + dr, N = static_cast<double>(s.particles);
      const double ideal = 0.5 * N * (N - 1) * 4 * std::numbers::pi / 3 * (hi * hi * hi - lo * lo * lo) /
                           (s.box * s.box * s.box);
      CHECK(rdf[k].value.value == Approx((b.app_n[k] + b.sep_n[k]) / ideal).epsilon(1e-14));
    }
  }
  // Contact is crowded and pre-collisional pairs are correlated (no molecular chaos).
  CHECK(rdf[0].value.value > 1.5);

  // The subset estimator: S = 30 independent draws of M = 2000 reference
  // particles on this snapshot (each add() draws anew). Per shell the mean
  // over draws has SE = spread/sqrt(S); 4 SE (t with 29 dof: P = 4e-4 per
  // shell, 1.5 % for the 37 shells) misses a bias below 4 SE (printed per
  // shell on failure).
  compare::CorrelationAccumulator subset({.box = s.box,
                                          .r_max = r_max,
                                          .shell = dr,
                                          .r_short = r_short,
                                          .reference_particles = 2000,
                                          .seed = 5});
  for (int k = 0; k < 30; ++k) subset.add(pos, vel);
  const auto sub = subset.parallel();
  for (std::size_t k = 0; k < sub.size(); ++k) {
    const double exact = b.par_sum[k] / b.par_n[k];
    INFO("shell " << k << ": subset " << sub[k].value.value << " +- " << sub[k].value.standard_error
                  << ", all pairs " << exact);
    CHECK(std::abs(sub[k].value.value - exact) < 4 * sub[k].value.standard_error);
  }
}
