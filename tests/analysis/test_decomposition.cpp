// The decomposition of MD - theory (granular/compare/analysis/decomposition.hpp) and the reader
// of the finite-size table (granular/compare/analysis/finite_size.hpp), on synthetic inputs
// whose answers are known by hand: differences, SEs in quadrature, the
// identity, empty parts when a method or a fit is absent. No engine runs
// (the discrete-forcing theory is called at a few points, milliseconds).
#include <unistd.h>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "granular/compare/analysis/decomposition.hpp"
#include "granular/compare/analysis/finite_size.hpp"
#include "granular/compare/analysis/tables.hpp"
#include "granular/compare/harness/runner.hpp"
#include "granular/compare/harness/scene.hpp"
#include "granular/theory/discrete_forcing.hpp"
#include "granular/theory/moment_equations.hpp"

using namespace granular::compare;
using Catch::Matchers::Contains;
namespace fs = std::filesystem;

namespace {

const std::string header =
    "e,nu,kick_scheme,kick_ratio,model,a2_inf,a2_inf_se,slope,slope_se,cov_a2_inf_slope,n_min,n_max,chi2,"
    "dof\n";

Scene scene(const std::string& methods, const std::string& md = "particles = 2048\n") {
  return parse_scene("[scene]\nmethods = " + methods + "\ne = 0.5\nnu = 0.1\n[md]\n" + md, "synthetic");
}

MethodResult result(Method m, double a2, double a2_se, std::uint64_t particles = 0) {
  MethodResult r;
  r.method = m;
  r.point = Point{0, 0.5, 0.1};
  r.a = {Estimate{a2, a2_se, 50}};
  r.particles = particles;
  return r;
}

// Dyadic values, so that every difference below is exact in binary.
std::vector<MethodResult> dyadic_results() {
  return {result(Method::TheoryHs, 0.0625, 0), result(Method::DsmcHs, 0.0546875, 0.003),
          result(Method::DsmcMatched, 0.0703125, 0.004), result(Method::Md, 0.09375, 0.003, 2048)};
}

// slope 64 in 1/N over N in [1000, 5000]: at N = 2048, fs = 64/2048 = 1/32, SE 8/2048.
FiniteSizeFit fit_1_over_n() {
  return parse_finite_size(header + "0.5,0.1,sync,10,1/N,0.0625,0.001,64,8,0,1000,5000,1.5,2\n", "synthetic")
      .at(0);
}

double cell(const Table& t, const std::string& column, std::size_t row = 0) {
  const auto& cols = t.columns();
  for (std::size_t k = 0; k < cols.size(); ++k)
    if (cols[k].name == column) return std::get<double>(t.rows().at(row).at(k));
  FAIL("no column " << column);
  return 0;
}
// A part that is not available is an empty cell (not NaN) in the tables.
bool empty(const Table& t, const std::string& column, std::size_t row = 0) {
  const auto& cols = t.columns();
  for (std::size_t k = 0; k < cols.size(); ++k)
    if (cols[k].name == column) {
      const std::string* text = std::get_if<std::string>(&t.rows().at(row).at(k));
      return text && text->empty();
    }
  FAIL("no column " << column);
  return false;
}
bool has_column(const Table& t, const std::string& column) {
  for (const auto& c : t.columns())
    if (c.name == column) return true;
  return false;
}
std::string text_cell(const Table& t, const std::string& column, std::size_t row = 0) {
  const auto& cols = t.columns();
  for (std::size_t k = 0; k < cols.size(); ++k)
    if (cols[k].name == column) return std::get<std::string>(t.rows().at(row).at(k));
  FAIL("no column " << column);
  return "";
}

}  // namespace

TEST_CASE("parse_finite_size reads the rows of data/finite_size.csv's format", "[compare][finite_size]") {
  const std::string text = "# granular finite-size ... (source line)\n\n" + header +
                           "0.1,0.214,sync,10,1/L,0.0712,0.0003,-0.5,0.02,-1e-6,2000,477500,3.2,4\n"
                           "# a comment between rows\n"
                           "0.5,0.0429,pairs,10,1/N,0.031,0.0002,12.5,1.5,0,2000,95495,0.7,3\n";
  const auto fits = parse_finite_size(text, "x.csv");
  REQUIRE(fits.size() == 2);
  CHECK(fits[0].e == 0.1);
  CHECK(fits[0].nu == 0.214);
  CHECK(fits[0].kick_scheme == "sync");
  CHECK(fits[0].model == FiniteSizeFit::Model::InverseL);
  CHECK(fits[0].a2_inf == 0.0712);
  CHECK(fits[0].slope == -0.5);
  CHECK(fits[0].cov_a2_inf_slope == -1e-6);
  CHECK(fits[0].n_max == 477500);
  CHECK(fits[0].dof == 4);
  CHECK(fits[1].kick_scheme == "pairs");
  CHECK(fits[1].model == FiniteSizeFit::Model::InverseN);
  CHECK(fits[1].slope_se == 1.5);
  CHECK(fits[1].n_min == 2000);
  // A header alone: no rows, not an error (the committed file may have none yet).
  CHECK(parse_finite_size("# only the source\n" + header, "x.csv").empty());
}

TEST_CASE("parse_finite_size rejects malformed files, naming line and column", "[compare][finite_size]") {
  const std::string row = "0.5,0.1,sync,10,1/N,0.06,0.001,64,8,0,1000,5000,1.5,2\n";
  auto fails = [&](const std::string& text, const std::string& what) {
    INFO(text);
    CHECK_THROWS_WITH(parse_finite_size(text, "f.csv"), Contains(what));
    CHECK_THROWS_AS(parse_finite_size(text, "f.csv"), FiniteSizeError);
  };
  fails("", "f.csv: header: missing");
  fails("e,nu\n" + row, "f.csv:1: header");
  fails(header + "0.5,0.1,sync\n", "f.csv:2: row: 3 cells, expected 14");
  fails(header + "0.5,0.1,sync,10,1/M,0.06,0.001,64,8,0,1000,5000,1.5,2\n", "f.csv:2: model: '1/M'");
  fails(header + "0.5,0.1,exact,10,1/N,0.06,0.001,64,8,0,1000,5000,1.5,2\n", "kick_scheme: 'exact'");
  fails(header + "0.5,0.1,sync,10,1/N,abc,0.001,64,8,0,1000,5000,1.5,2\n",
        "a2_inf: 'abc' is not a finite number");
  fails(header + "0.5,0.1,sync,10,1/N,0.06,-0.001,64,8,0,1000,5000,1.5,2\n", "a2_inf_se: -0.001 is outside");
  fails(header + "0.5,0.1,sync,10,1/N,0.06,0.001,64,8,0,1000,500,1.5,2\n", "n_max: 500 is below n_min");
  fails(header + "0.5,0.1,sync,10,1/N,0.06,0.001,64,8,0,1000.5,5000,1.5,2\n",
        "n_min: '1000.5' is not an integer");
  fails(header + "1.5,0.1,sync,10,1/N,0.06,0.001,64,8,0,1000,5000,1.5,2\n", "e: 1.5 is outside [0, 1]");
  fails(header + "0.5,0.1,sync,0,1/N,0.06,0.001,64,8,0,1000,5000,1.5,2\n", "kick_ratio: 0 is outside");
  fails(header + row + "# again\n" + row, "f.csv:4: e: a second row for e = 0.5, nu = 0.1, sync, R = 10");
}

TEST_CASE("read_finite_size reads a file, a missing one is an error", "[compare][finite_size]") {
  const fs::path dir = fs::temp_directory_path() / ("granular-finite-size-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / "finite_size.csv";
  {
    std::ofstream(file) << "# synthetic\n"
                        << header << "0.5,0.1,sync,10,1/N,0.0625,0.001,64,8,0,1000,5000,1.5,2\n";
  }
  const auto fits = read_finite_size(file.string());
  REQUIRE(fits.size() == 1);
  CHECK(fits[0].slope == 64);
  CHECK_THROWS_AS(read_finite_size((dir / "none.csv").string()), FiniteSizeError);
  CHECK_THROWS_AS(read_finite_size(dir.string()), FiniteSizeError);
  // decomposition_inputs with the file: the fits, and the theory at every e.
  const auto in = decomposition_inputs(scene("theory-hs, md"), file.string());
  CHECK(in.finite_size.size() == 1);
  CHECK(in.forcing_bias_theory.count(0.5) == 1);
  CHECK_THROWS_AS(decomposition_inputs(scene("theory-hs, md"), (dir / "none.csv").string()), FiniteSizeError);
  fs::remove_all(dir);
}

// match_finite_size applies a fit only at its (e, nu, kicks, R) and from n_min up.
TEST_CASE("match_finite_size: a fit only at its (e, nu, kicks, R), n_min", "[compare][finite_size]") {
  const std::vector<FiniteSizeFit> fits = {fit_1_over_n()};
  CHECK(match_finite_size(fits, 0.5, 0.1, "sync", 10, 2048) == &fits[0]);
  CHECK(match_finite_size(fits, 0.5 + 5e-10, 0.1 - 5e-10, "sync", 10, 2048) == &fits[0]);  // within 1e-9
  CHECK(match_finite_size(fits, 0.5 + 2e-9, 0.1, "sync", 10, 2048) == nullptr);
  CHECK(match_finite_size(fits, 0.5, 0.1 + 2e-9, "sync", 10, 2048) == nullptr);
  CHECK(match_finite_size(fits, 0.5, 0.1, "pairs", 10, 2048) == nullptr);
  CHECK(match_finite_size(fits, 0.5, 0.1, "sync", 20, 2048) == nullptr);
  CHECK(match_finite_size(fits, 0.5, 0.1, "sync", 10, 1000) == &fits[0]);  // the range is inclusive
  CHECK(match_finite_size(fits, 0.5, 0.1, "sync", 10, 5000) == &fits[0]);
  CHECK(match_finite_size(fits, 0.5, 0.1, "sync", 10, 999) == nullptr);
  CHECK(match_finite_size(fits, 0.5, 0.1, "sync", 10, 5001) == &fits[0]);  // towards N = infinity
  // fs(N) = slope x(N), SE |x| slope_se, for x = 1/N and x = 1/L.
  const Estimate n = finite_size_part(fits[0], 2048, 99.0);
  CHECK(n.value == 0.03125);
  CHECK(n.standard_error == 8.0 / 2048);
  FiniteSizeFit l = fits[0];
  l.model = FiniteSizeFit::Model::InverseL;
  l.slope = -0.5;
  l.slope_se = 0.25;
  const Estimate x = finite_size_part(l, 2048, 16.0);
  CHECK(x.value == -0.03125);
  CHECK(x.standard_error == 0.015625);
}

TEST_CASE("decomposition: parts, SEs in quadrature and the identity, exactly", "[compare][decomposition]") {
  const Scene s = scene("theory-hs, dsmc-hs, dsmc-matched, md");
  const auto rs = dyadic_results();
  DecompositionInputs in;
  in.finite_size = {fit_1_over_n()};
  in.forcing_bias_theory[0.5] = 0.0125;
  const Table t = comparison_table(s, rs, in);
  REQUIRE(t.rows().size() == 1);
  // By hand: md 3/32, theory 1/16, dsmc-hs 7/128, dsmc-matched 9/128.
  CHECK(cell(t, "md_minus_theory_hs") == 0.03125);
  CHECK(cell(t, "md_minus_theory_hs_se") == 0.003);  // the theory has no error
  CHECK(cell(t, "sonine_truncation") == 0.0078125);  // theory - dsmc-hs
  CHECK(cell(t, "sonine_truncation_se") == 0.003);
  CHECK(cell(t, "forcing_bias") == 0.015625);                         // dsmc-matched - dsmc-hs
  CHECK(cell(t, "forcing_bias_se") == Approx(0.005).epsilon(1e-15));  // sqrt(0.003^2 + 0.004^2)
  CHECK(cell(t, "forcing_bias_theory") == 0.0125);
  CHECK(cell(t, "md_minus_dsmc_matched") == 0.0234375);
  CHECK(cell(t, "md_minus_dsmc_matched_se") == Approx(0.005).epsilon(1e-15));
  CHECK(cell(t, "finite_size") == 0.03125);
  CHECK(cell(t, "finite_size_se") == 8.0 / 2048);
  CHECK(cell(t, "md_inf_minus_dsmc_matched") == -0.0078125);
  CHECK(cell(t, "md_inf_minus_dsmc_matched_se") == Approx(std::hypot(0.005, 8.0 / 2048)).epsilon(1e-15));
  // The identity (docs/physics.md, "Decomposition of MD - theory"), exact for these values.
  CHECK(cell(t, "md_minus_theory_hs") ==
        cell(t, "md_minus_dsmc_matched") + cell(t, "forcing_bias") - cell(t, "sonine_truncation"));
  CHECK(cell(t, "md_minus_dsmc_matched") == cell(t, "finite_size") + cell(t, "md_inf_minus_dsmc_matched"));
  // The printed table says the same.
  const Table d = decomposition_table(s, rs, in);
  REQUIRE(d.rows().size() == 1);
  CHECK(text_cell(d, "md-theory") == "3.125e-02 ± 3.0e-03");
  CHECK(text_cell(d, "sonine") == "7.812e-03 ± 3.0e-03");
  CHECK(text_cell(d, "finite_size") == "3.125e-02 ± 3.9e-03");
  CHECK(text_cell(d, "forcing(theory)") == "1.250e-02");
}

// scheme_contrast: the kick scheme's effect on MD against DSMC, exactly.
TEST_CASE("scheme_contrast: the kick scheme's effect on MD against DSMC", "[compare][decomposition]") {
  const Scene pairs =
      scene("theory-hs, dsmc-hs, dsmc-matched, md", "particles = 2048\nkick_scheme = pairs\n");
  const Scene sync = scene("theory-hs, dsmc-hs, dsmc-matched, md", "particles = 2048\nkick_scheme = sync\n");
  const auto ra = dyadic_results();  // md 3/32 (SE 0.003), dsmc-matched 9/128 (SE 0.004)
  const std::vector<MethodResult> rb = {
      result(Method::TheoryHs, 0.0625, 0), result(Method::DsmcHs, 0.0546875, 0.003),
      result(Method::DsmcMatched, 0.0546875, 0.003), result(Method::Md, 0.0859375, 0.004, 2048)};
  const Point p{0, 0.5, 0.1};
  const SchemeContrast c = scheme_contrast(pairs, ra, p, sync, rb, p);
  CHECK(c.md.value == 0.0078125);  // 3/32 - 11/128
  CHECK(c.md.standard_error == Approx(0.005).epsilon(1e-15));
  CHECK(c.dsmc.value == 0.015625);  // 9/128 - 7/128: the forcing biases' difference
  CHECK(c.dsmc.standard_error == Approx(0.005).epsilon(1e-15));
  CHECK(c.excess.value == -0.0078125);  // = chaos(pairs) - chaos(sync)
  CHECK(c.excess.standard_error == Approx(std::sqrt(0.00005)).epsilon(1e-15));
  const Decomposition da = decompose(pairs, p, ra, {}), db = decompose(sync, p, rb, {});
  CHECK(c.excess.value == da.chaos.value - db.chaos.value);
  CHECK(c.dsmc.value == da.forcing_bias.value - db.forcing_bias.value);
  // A protocol without its kicked DSMC: the DSMC change and the excess are empty.
  const Scene bare = scene("theory-hs, md", "particles = 2048\nkick_scheme = sync\n");
  const SchemeContrast e = scheme_contrast(pairs, ra, p, bare, rb, p);
  CHECK(e.md.value == 0.0078125);
  CHECK(std::isnan(e.dsmc.value));
  CHECK(std::isnan(e.excess.value));
}

TEST_CASE("decomposition: the identity holds to rounding for arbitrary values", "[compare][decomposition]") {
  const Scene s = scene("theory-hs, dsmc-hs, dsmc-matched, md");
  std::mt19937_64 rng(19);
  std::uniform_real_distribution<double> a2(-0.05, 0.1), se(1e-4, 1e-2);
  DecompositionInputs in;
  in.finite_size = {fit_1_over_n()};
  for (int k = 0; k < 200; ++k) {
    const std::vector<MethodResult> rs = {
        result(Method::TheoryHs, a2(rng), 0), result(Method::DsmcHs, a2(rng), se(rng)),
        result(Method::DsmcMatched, a2(rng), se(rng)), result(Method::Md, a2(rng), se(rng), 3000)};
    const Decomposition d = decompose(s, scene_points(s).at(0), rs, in);
    REQUIRE(d.finite_size_measured);
    // Three roundings of numbers below 0.2: within 4 ulp of 0.2.
    const double ulp = std::numeric_limits<double>::epsilon() * 0.2;
    CHECK(std::abs(d.md_minus_theory.value -
                   (d.chaos.value + d.forcing_bias.value - d.sonine_truncation.value)) <= 4 * ulp);
    CHECK(std::abs(d.chaos.value - (d.finite_size.value + d.chaos_inf.value)) <= 4 * ulp);
  }
}

// decomposition: parts of absent methods and unmatched fits are empty.
TEST_CASE("decomposition: absent methods, unmatched fits give empty parts", "[compare][decomposition]") {
  const auto all = dyadic_results();
  auto without = [&](Method m) {
    std::vector<MethodResult> rs;
    for (const auto& r : all)
      if (r.method != m) rs.push_back(r);
    return rs;
  };
  DecompositionInputs in;
  in.finite_size = {fit_1_over_n()};
  {
    // No dsmc-matched in the scene: forcing and chaos are empty, Sonine is not.
    const Scene s = scene("theory-hs, dsmc-hs, md");
    const Table t = comparison_table(s, without(Method::DsmcMatched), in);
    CHECK(empty(t, "forcing_bias"));
    CHECK(empty(t, "forcing_bias_se"));
    CHECK(empty(t, "md_minus_dsmc_matched"));
    CHECK(empty(t, "md_inf_minus_dsmc_matched"));
    CHECK(cell(t, "finite_size") == 0.03125);  // MD alone decides it
    CHECK(cell(t, "sonine_truncation") == 0.0078125);
    CHECK(cell(t, "md_minus_theory_hs") == 0.03125);
  }
  {
    // No dsmc-hs: Sonine and forcing are empty, chaos is not.
    const Scene s = scene("theory-hs, dsmc-matched, md");
    const Table t = comparison_table(s, without(Method::DsmcHs), in);
    CHECK(empty(t, "sonine_truncation"));
    CHECK(empty(t, "forcing_bias"));
    CHECK(cell(t, "md_minus_dsmc_matched") == 0.0234375);
  }
  {
    // In the scene but failed (a placeholder): empty too.
    const Scene s = scene("theory-hs, dsmc-hs, dsmc-matched, md");
    auto rs = all;
    rs[2] = placeholder_result(s, {Method::DsmcMatched, scene_points(s).at(0)}, "failed: test");
    const Decomposition d = decompose(s, scene_points(s).at(0), rs, in);
    CHECK(std::isnan(d.forcing_bias.value));
    CHECK(std::isnan(d.chaos.value));
    CHECK(d.sonine_truncation.value == 0.0078125);
  }
  {
    // A fit for another kick scheme, or MD below the fit's sizes: not measured.
    const Scene pairs =
        scene("theory-hs, dsmc-hs, dsmc-matched, md", "particles = 2048\nkick_scheme = pairs\n");
    const Decomposition d = decompose(pairs, scene_points(pairs).at(0), all, in);
    CHECK(!d.finite_size_measured);
    CHECK(std::isnan(d.finite_size.value));
    CHECK(std::isnan(d.chaos_inf.value));
    const Table t = decomposition_table(pairs, all, in);
    CHECK(text_cell(t, "finite_size") == "not measured");
    CHECK(text_cell(t, "chaos(N=inf)") == "not measured");
    auto small = all;
    small[3].particles = 999;
    const Scene s = scene("theory-hs, dsmc-hs, dsmc-matched, md");
    CHECK(!decompose(s, scene_points(s).at(0), small, in).finite_size_measured);
    auto big = all;  // above n_max: the fit's extrapolation towards N = infinity
    big[3].particles = 6000;
    CHECK(decompose(s, scene_points(s).at(0), big, in).finite_size_measured);
    CHECK(!decompose(s, scene_points(s).at(0), all, DecompositionInputs{}).finite_size_measured);
  }
  {
    // Without md or theory-hs there is nothing to decompose: no columns.
    const Scene s = scene("dsmc-hs, dsmc-matched, md");
    CHECK(!has_column(comparison_table(s, without(Method::TheoryHs), in), "md_minus_theory_hs"));
    CHECK(has_column(comparison_table(scene("theory-hs, md"), all, in), "md_minus_theory_hs"));
  }
}

// forcing_bias_theory follows the MD's scheme and R (discrete-forcing theory).
TEST_CASE("forcing_bias_theory follows the MD's scheme and R", "[compare][decomposition][theory]") {
  // Pairs: a2(R) - a2(white) = b/R + O(1/R^2) with b analytic (leading_bias):
  // at R = 1e4 the O(1/R^2) rest is ~1e-4 of the leading term; a wrong R or
  // scheme would be off by orders of magnitude.
  const Scene pairs = scene("theory-hs, md", "particles = 2048\nkick_scheme = pairs\nkick_ratio = 10000\n");
  granular::theory::MomentParams p;
  p.order = pairs.theory.order;
  p.nonlinear = pairs.theory.nonlinear;
  p.e = 0.5;
  p.forcing = granular::theory::Forcing::Pairs;
  const double b = granular::theory::leading_bias(p).a2;
  CHECK(forcing_bias_theory(pairs, 0.5) == Approx(b / 1e4).epsilon(1e-3));
  // Sync: O(1/R^2); at R = 20 it is the Richardson coefficient (from R = 10, 20) over R^2 to 2 %.
  const Scene sync = scene("theory-hs, md", "particles = 2048\nkick_ratio = 20\n");
  p.forcing = granular::theory::Forcing::Synchronous;
  const auto lead = granular::theory::leading_bias(p);
  CHECK(lead.power == 2);
  CHECK(forcing_bias_theory(sync, 0.5) == Approx(lead.a2 / 400).epsilon(0.02));
  // Sync with N_k < N is not covered by the theory; e = 1 has no steady state.
  CHECK(std::isnan(
      forcing_bias_theory(scene("theory-hs, md", "particles = 2048\nkicked_particles = 100\n"), 0.5)));
  CHECK(std::isnan(forcing_bias_theory(sync, 1.0)));
}
