// The headline columns of the comparison table, and the per-snapshot
// observables behind them, on synthetic inputs whose answers are known by
// hand: differences, standard errors in quadrature, n-SE, ratios, the
// power-law exponent and the contact extrapolation. No engine runs.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "granular/compare/analysis/tables.hpp"
#include "granular/compare/harness/runner.hpp"
#include "granular/compare/harness/scene.hpp"
#include "granular/compare/stats/correlations.hpp"
#include "granular/compare/stats/observables.hpp"
#include "granular/theory/enskog.hpp"

using namespace granular::compare;

namespace {

Scene headline_scene() {
  return parse_scene(
      "[scene]\nmethods = theory-hs, theory-mm, dsmc-hs, dsmc-mm, md\ne = 0.5\nnu = 0.1\n"
      "observables = a_k, correlations\n",
      "synthetic");
}

MethodResult result(Method m, double a2, double a2_se) {
  MethodResult r;
  r.method = m;
  r.point = Point{0, 0.5, 0.1};
  r.a = {Estimate{a2, a2_se, 50}};
  r.seconds = 1.5;
  return r;
}

double cell(const Table& t, const std::string& column, std::size_t row = 0) {
  const auto& cols = t.columns();
  for (std::size_t k = 0; k < cols.size(); ++k)
    if (cols[k].name == column) return std::get<double>(t.rows().at(row).at(k));
  FAIL("no column " << column);
  return 0;
}

}  // namespace

// comparison_table: md - dsmc, its n-SE from SEs in quadrature, ratios and the chaos columns.
TEST_CASE("comparison_table: md - dsmc, n-SE, ratios and chaos columns", "[compare][runner][table]") {
  const Scene s = headline_scene();
  std::vector<MethodResult> rs = {result(Method::TheoryHs, 0.025, 0), result(Method::TheoryMm, 0.0870, 0),
                                  result(Method::DsmcHs, 0.020, 0.003), result(Method::DsmcMm, 0.0900, 0.001),
                                  result(Method::Md, 0.028, 0.004)};
  MethodResult& md = rs.back();
  md.collision_frequency = Estimate{2.2, 0.01, 50};
  md.enskog_frequency = 2.0;
  md.chaos.measured = true;
  md.chaos.pre_contact = Estimate{-0.02, 0.005, 50};
  md.chaos.post_contact = Estimate{0.03, 0.006, 50};
  md.chaos.decay_exponent = 1.7;
  md.chaos.decay_exponent_se = 0.1;
  md.chaos.g_contact = Estimate{1.5, 0.01, 50};
  md.chaos.chi = 1.2;
  const Table t = comparison_table(s, rs);
  REQUIRE(t.rows().size() == 1);
  CHECK(cell(t, "a2_md") == 0.028);
  CHECK(cell(t, "a2_md_se") == 0.004);
  CHECK(cell(t, "md_minus_dsmc") == Approx(0.008).epsilon(1e-14));
  CHECK(cell(t, "md_minus_dsmc_pct") == Approx(40.0).epsilon(1e-14));  // 100 x 0.008 / 0.020
  // SEs in quadrature: sqrt(0.003^2 + 0.004^2) = 0.005, so 0.008 is 1.6 SE.
  CHECK(cell(t, "md_minus_dsmc_nse") == Approx(1.6).epsilon(1e-14));
  CHECK(cell(t, "dsmc_minus_theory_hs") == Approx(-0.005).epsilon(1e-13));
  CHECK(cell(t, "dsmc_minus_theory_mm") == Approx(0.003).epsilon(1e-12));
  CHECK(cell(t, "nu_coll_ratio_md") == Approx(1.1).epsilon(1e-15));
  CHECK(cell(t, "pre_contact") == -0.02);
  CHECK(cell(t, "pre_contact_se") == 0.005);
  CHECK(cell(t, "post_contact") == 0.03);
  CHECK(cell(t, "decay_exponent") == 1.7);
  CHECK(cell(t, "decay_exponent_se") == 0.1);
  CHECK(cell(t, "g_sigma_over_chi") == Approx(1.25).epsilon(1e-15));
  CHECK(cell(t, "seconds_md") == 1.5);
  // A negative dsmc a2 keeps the sign of the difference in the percentage.
  rs[2].a.at(0).value = -0.020;
  CHECK(cell(comparison_table(s, rs), "md_minus_dsmc_pct") == Approx(240.0).epsilon(1e-14));
}

// The Enskog collision frequency at the measured T and a2 carries (1 - a2/16).
TEST_CASE("Enskog collision frequency at measured T and a2: (1 - a2/16)", "[compare][runner]") {
  // docs/physics.md, "Enskog theory": 4 sqrt(pi) n chi sqrt(T) (1 - a2/16).
  const double nu = 0.1, n = granular::theory::number_density(nu),
               chi = granular::theory::chi_carnahan_starling(nu);
  CHECK(n == Approx(6 * nu / std::numbers::pi).epsilon(1e-15));
  CHECK(chi == Approx((1 - nu / 2) / std::pow(1 - nu, 3)).epsilon(1e-15));
  CHECK(granular::theory::enskog_collision_frequency(n, chi, 4.0, 0.16) ==
        Approx(4 * std::sqrt(std::numbers::pi) * n * chi * 2.0 * 0.99).epsilon(1e-15));
}

// SnapshotObservables: T and a_k over snapshots, their means and standard errors.
TEST_CASE("SnapshotObservables: T and a_k over snapshots, means and SEs", "[compare][observables]") {
  // One velocity sample scaled by sqrt(k), k = 1..4: the snapshots' own T are
  // k T1 (mean 2.5 T1, SE of the mean sd/sqrt(4) = sqrt(5/3)/2 T1), and their
  // a_k are identical (scale-free): SE 0.
  std::vector<double> vx = {0.3, -1.2, 0.8, 0.1, -0.4, 1.5, -0.9, 0.2};
  std::vector<double> vy = {1.1, 0.2, -0.7, -0.3, 0.9, -1.4, 0.5, -0.1};
  std::vector<double> vz = {-0.5, 0.6, 0.4, -1.3, 0.2, 0.1, -0.8, 1.0};
  const auto base =
      sonine_statistics(VelocityView(vx.data(), vy.data(), vz.data(), vx.size(), 1), {.max_order = 3});
  SnapshotObservables obs(3, false);
  for (int k = 1; k <= 4; ++k) {
    std::vector<double> x = vx, y = vy, z = vz;
    for (std::size_t i = 0; i < x.size(); ++i)
      x[i] *= std::sqrt(k), y[i] *= std::sqrt(k), z[i] *= std::sqrt(k);
    obs.add(VelocityView(x.data(), y.data(), z.data(), x.size(), 1));
  }
  CHECK(obs.snapshots() == 4);
  CHECK(obs.temperature().value == Approx(2.5 * base.temperature).epsilon(1e-14));
  CHECK(obs.temperature().standard_error ==
        Approx(std::sqrt(5.0 / 3.0) / 2 * base.temperature).epsilon(1e-13));
  const auto a = obs.a();
  REQUIRE(a.size() == 2);
  CHECK(a[0].value == Approx(base.a_projection[1]).epsilon(1e-12));
  CHECK(a[1].value == Approx(base.a_projection[2]).epsilon(1e-12));
  CHECK(a[0].standard_error < 1e-13);
}

// decay_exponent and the contact value: exact on a power law and on a polynomial.
TEST_CASE("decay_exponent and contact value: exact on known functions", "[compare][runner]") {
  // C(r) = 0.3 r^-1.7 on shells 2.5 .. 12, SE 1 % of each value: the fitted
  // exponent is 1.7 to rounding. g(r) = 1.4 + 0.2 (r - 1) - 0.1 (r - 1)^2 on
  // 1 < r < 2: the degree-5 extrapolation to contact is 1.4 to rounding.
  std::vector<CorrelationBin> power, poly;
  for (double r = 2.5; r < 12; r += 0.1053) {
    const double c = 0.3 * std::pow(r + 0.05265, -1.7);
    power.push_back({r, r + 0.05265, r + 0.1053, Estimate{c, 0.01 * c, 50}, 100});
  }
  for (double r = 1.0; r < 2.0; r += 0.1053) {
    const double x = r + 0.05265 - 1;
    poly.push_back({r, r + 0.05265, r + 0.1053, Estimate{1.4 + 0.2 * x - 0.1 * x * x, 0.01, 50}, 100});
  }
  const PowerLawFit f = fit_power_law(power, 2.5, 12);
  CHECK(f.alpha == Approx(1.7).epsilon(1e-12));
  CHECK(f.amplitude == Approx(0.3).epsilon(1e-11));
  const Extrapolation x = extrapolate_polynomial(poly, 1.0, 5, 1.0, 2.0);
  CHECK(x.value.value == Approx(1.4).epsilon(1e-10));
}
