// The per-point structure-factor summary (compare::structure_summaries,
// structure_summary.csv) and its report section: MD/theory at k_min, and the
// power-law exponent of <c1|| c2||>(r) fitted to MD and to the box theory
// through the same shells with the same weights, so that a planted departure
// r^-d from the box theory comes back as exactly d; shells beyond L/2 are
// not used. Inputs are synthetic (no simulation): the theory is computed here
// from theory/fluctuating_hydro.hpp, independently of the summary's own code.
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <string>

#include "granular/compare/analysis/tables.hpp"
#include "granular/compare/harness/runner.hpp"
#include "granular/theory/enskog.hpp"
#include "granular/theory/fluctuating_hydro.hpp"
#include "report_format.hpp"

using namespace granular;

namespace {

constexpr double shell_width = 0.1053;  // the correlation shells of compare/harness/src/run_md.cpp

// An MD result at (e, nu) with N particles whose structure factors are
// `ratio` times the theory and whose correlations are the box theory times
// (r/5)^-d, each with a 1 % standard error.
compare::MethodResult planted(double e, double nu, std::uint64_t n, double ratio, double d) {
  compare::MethodResult r;
  r.method = compare::Method::Md;
  r.point = {0, e, nu};
  r.particles = n;
  r.temperature = {1.3, 0.001, 50};
  r.a = {{0.03, 0.001, 50}};
  const theory::FluctuatingHydro h({.e = e, .nu = nu, .T = 1.3, .a2 = 0.03});
  const double L = std::cbrt(static_cast<double>(n) * std::numbers::pi / (6.0 * nu));
  for (int m = 1; m <= 20; ++m) {
    const double k = 2 * std::numbers::pi * m / L;
    const auto l = h.longitudinal(k);
    compare::StructureFactorRow q;
    q.k = k;
    q.s_perp = {ratio * h.s_perp(k), 0.01 * ratio * h.s_perp(k), 50};
    q.s_par = {ratio * l.s_par, 0.01 * ratio * l.s_par, 50};
    q.s_nn = {l.s_nn, 0.01 * l.s_nn, 50};
    r.structure_factors.push_back(q);
  }
  std::vector<std::array<double, 2>> shells;
  for (double c = 1.0 + 0.5 * shell_width; c < 30.0; c += shell_width)
    shells.push_back({c - 0.5 * shell_width, c + 0.5 * shell_width});
  const double T = h.temperature();
  const auto th = theory::box_parallel_correlation([&](double k) { return h.s_par(k) - T; },
                                                   [&](double k) { return h.s_perp(k) - T; }, shells,
                                                   {.box = L, .n = h.number_density(), .T = T});
  for (std::size_t i = 0; i < shells.size(); ++i) {
    const double c = 0.5 * (shells[i][0] + shells[i][1]), v = th[i] * std::pow(c / 5.0, -d);
    r.correlations.push_back({c, {v, 0.01 * std::abs(v), 50}, {}, {}, {}});
  }
  return r;
}

}  // namespace

TEST_CASE("Structure summary: MD equal to the box theory", "[compare][structure_factors]") {
  const auto rows = compare::structure_summaries({planted(0.5, 0.214, 477200, 1.0, 0.0)});
  REQUIRE(rows.size() == 1);
  const auto& m = rows[0];
  CHECK(m.k_min == Approx(2 * std::numbers::pi / std::cbrt(477200 * std::numbers::pi / (6 * 0.214))));
  CHECK(m.s_perp_ratio_kmin.value == Approx(1.0).epsilon(1e-12));
  CHECK(m.s_perp_ratio_kmin.standard_error == Approx(0.01).epsilon(1e-9));
  CHECK(m.s_par_ratio_kmin.value == Approx(1.0).epsilon(1e-12));
  // The fits of MD and theory see the same numbers: identical exponents.
  REQUIRE(std::isfinite(m.exponent_2_20.value));
  CHECK(m.exponent_2_20.value == Approx(m.exponent_theory_2_20).epsilon(1e-9));
  CHECK(m.exponent_2_10.value == Approx(m.exponent_theory_2_10).epsilon(1e-9));
  CHECK(m.slope_r5.value == Approx(m.slope_theory_r5).epsilon(1e-9));
  CHECK(m.slope_r15.value == Approx(m.slope_theory_r15).epsilon(1e-9));
  // In the reference box the r^-1 law steepens: alpha > 1 over 2-20 sigma,
  // more than over 2-10 (docs/measurements/structure-factors.md, local slopes).
  CHECK(m.exponent_theory_2_20 > 1.05);
  CHECK(m.exponent_theory_2_20 > m.exponent_theory_2_10);
  const std::string text =
      granular::cli::report::structure_factor_section({planted(0.5, 0.214, 477200, 1.0, 0.0)});
  CHECK(text.find("within 2 SE of the box theory's at 1 of 1 points") != std::string::npos);
}

TEST_CASE("Structure summary: a planted departure from the box theory", "[compare][structure_factors]") {
  const double d = 0.3;
  const auto rows = compare::structure_summaries({planted(0.1, 0.214, 477200, 2.5, d)});
  REQUIRE(rows.size() == 1);
  const auto& m = rows[0];
  CHECK(m.s_perp_ratio_kmin.value == Approx(2.5).epsilon(1e-12));
  // ln C_MD = ln C_theory - d ln r + const on the same shells with the same
  // weights: the weighted least squares slopes differ by d exactly.
  CHECK(m.exponent_2_20.value - m.exponent_theory_2_20 == Approx(d).epsilon(1e-9));
  CHECK(m.exponent_2_10.value - m.exponent_theory_2_10 == Approx(d).epsilon(1e-9));
  CHECK(m.slope_r5.value - m.slope_theory_r5 == Approx(-d).epsilon(1e-9));
  CHECK(m.exponent_2_20.standard_error > 0);
  const std::string text =
      granular::cli::report::structure_factor_section({planted(0.1, 0.214, 477200, 2.5, d)});
  CHECK(text.find("at 0 of 1 points; it differs at e = 0.1, nu = 0.214") != std::string::npos);
  CHECK(text.find("Above 1 by more than 2 SE at 1 of 1 points") != std::string::npos);
}

TEST_CASE("Structure summary: no fit beyond half the box", "[compare][structure_factors]") {
  // N = 2000 at nu = 0.214: L = 17.0, so L/2 = 8.5 < 10 and < 1.25 x 15.
  const auto rows = compare::structure_summaries({planted(0.5, 0.214, 2000, 1.0, 0.0)});
  REQUIRE(rows.size() == 1);
  CHECK(std::isnan(rows[0].exponent_2_10.value));
  CHECK(std::isnan(rows[0].exponent_2_20.value));
  CHECK(std::isnan(rows[0].slope_r15.value));
  CHECK(std::isfinite(rows[0].slope_r5.value));  // 1.25 x 5 = 6.25 <= 8.5
  const std::string text =
      granular::cli::report::structure_factor_section({planted(0.5, 0.214, 2000, 1.0, 0.0)});
  CHECK(text.find("no verdict on δ") != std::string::npos);
}
