// Figure scripts (granular/compare/figures/figures.hpp): what the generated gnuplot says, read
// without running gnuplot, and the grown-bin merge of a correlation curve.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "granular/compare/figures/figures.hpp"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;

// grow_bins: log-spaced bins with the inverse-variance mean and SE (known answer).
TEST_CASE("grow_bins: log-spaced bins, inverse-variance mean and SE", "[figures]") {
  // Shells of width 0.1 centred at 1.05, 1.15, ...: with ratio 1.25 the first
  // bin [1.0, 1.25] takes the two shells with upper edges 1.1 and 1.2 (1.3 >
  // 1.25); the second starts at 1.2 and takes shells up to 1.5 (= 1.2 * 1.25).
  const std::vector<granular::compare::CorrelationShell> shells{
      {1.05, 1.0, 1.0}, {1.15, 2.0, 2.0}, {1.25, 4.0, 1.0}, {1.35, 2.0, 2.0}, {1.45, 3.0, NAN}};
  const auto b = granular::compare::grow_bins(shells, 0.1, 1.25);
  REQUIRE(b.size() == 2);
  // Bin 1: weights 1 and 1/4: mean (1 + 2/4)/(5/4) = 1.2, SE (5/4)^-1/2.
  CHECK(b[0].r_lo == Approx(1.0));
  CHECK(b[0].r_hi == Approx(1.2));
  CHECK(b[0].shells == 2);
  CHECK(b[0].value == Approx(1.2));
  CHECK(b[0].se == Approx(1.0 / std::sqrt(1.25)));
  CHECK(b[0].r == Approx((1.05 + 1.15 / 4) / 1.25));
  // Bin 2: the shell without an SE is left out; weights 1 and 1/4 again:
  // mean (4 + 2/4)/(5/4) = 3.6.
  CHECK(b[1].r_lo == Approx(1.2));
  CHECK(b[1].r_hi == Approx(1.5));
  CHECK(b[1].shells == 2);
  CHECK(b[1].value == Approx(3.6));
  CHECK(b[1].se == Approx(1.0 / std::sqrt(1.25)));
  CHECK_THROWS(granular::compare::grow_bins(shells, 0.1, 1.0));
}

// figure scripts: powers of ten on log axes, error bars from SE columns, PNG and SVG.
TEST_CASE("figure scripts: log axes, SE error bars, PNG and SVG", "[figures]") {
  const fs::path dir = fs::temp_directory_path() / "granular_test_figures";
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    std::ofstream f(dir / "correlations.csv");
    f << "# units: "
         "...\nmethod,e,nu,r,parallel,parallel_se,approaching,approaching_se,separating,separating_se,g,g_"
         "se\n";
    for (int i = 0; i < 40; ++i) {
      const double r = 1.05265 + 0.1053 * i;
      f << "md,0.5,0.1," << r << ',' << 0.1 / r << ",0.001,0.01,0.001,0.02,0.001,1.1,0.01\n";
    }
  }
  const auto files = granular::compare::figure_files(dir.string());
  REQUIRE(files.files.count("style.gp") == 1);
  REQUIRE(files.files.count("correlation_long.gp") == 1);
  REQUIRE(files.files.count("correlation_bins.csv") == 1);
  const std::string& gp = files.files.at("correlation_long.gp");
  CHECK_THAT(gp, Contains("load 'style.gp'"));
  CHECK_THAT(gp, Contains("set logscale y\nset format y '10^{%L}'"));
  CHECK_THAT(gp, Contains("set logscale x\nset format x '10^{%L}'"));
  // The SE column feeds error bars; the r^-1 guide is drawn.
  CHECK_THAT(gp, Contains(":'parallel':'parallel_se' with yerrorbars"));
  CHECK_THAT(gp, Contains("title 'r^{-1} (mode coupling)'"));
  // Both outputs, from the terminals of the one style file.
  CHECK_THAT(gp, Contains("do for [fmt in \"svg png\"]"));
  CHECK_THAT(gp, Contains("set output 'correlation_long.'.fmt"));
  CHECK_THAT(files.files.at("style.gp"), Contains("set terminal svg"));
  CHECK_THAT(files.files.at("style.gp"), Contains("set terminal pngcairo"));
  // Short-range figure: error bars from the approaching/separating SE columns.
  CHECK_THAT(files.files.at("correlation_short.gp"),
             Contains(":'approaching':'approaching_se' with yerrorbars"));
  // The grown bins hold fewer rows than the 40 shells, and the first bin
  // starts at contact.
  const std::string& bins = files.files.at("correlation_bins.csv");
  const auto rows = std::count(bins.begin(), bins.end(), '\n') - 3;
  CHECK(rows > 5);
  CHECK(rows < 40);
  CHECK_THAT(bins, Contains("\n0.5,0.1,1,"));
  fs::remove_all(dir);
}

// render_figures: a figure with no finite value is left out, not an error.
TEST_CASE("render_figures: a figure with no finite value is left out", "[figures]") {
  // The tables of a part whose tasks have not run (reproduce --report-only on
  // an unfinished run): every value NaN. gnuplot finds nothing to plot.
  const fs::path dir = fs::temp_directory_path() / "granular_test_figures_empty";
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    std::ofstream f(dir / "sonine.csv");
    f << "# units: ...\nmethod,e,nu,particles,T,T_se,nu_coll,nu_coll_se,nu_coll_enskog,a2,a2_se,a3,a3_se,a4,"
         "a4_se,a5,a5_se,collisions,seconds,seed\n";
    for (const char* m : {"dsmc-hs", "md"})
      for (const char* e : {"0.1", "0.5"})
        f << m << ',' << e << ",0.214,0,nan,nan,nan,nan,nan,nan,nan,nan,nan,nan,nan,nan,nan,0,0,1\n";
  }
  const auto files = granular::compare::figure_files(dir.string());
  REQUIRE_FALSE(files.figures.empty());
  std::vector<std::string> drawn;
  REQUIRE_NOTHROW(drawn = granular::compare::render_figures(dir.string()));
  CHECK(drawn.size() < files.figures.size());
  for (const auto& name : files.figures) {
    const bool was_drawn = std::find(drawn.begin(), drawn.end(), name) != drawn.end();
    CHECK(fs::exists(dir / "figures" / (name + ".svg")) == was_drawn);
    CHECK(fs::exists(dir / "figures" / (name + ".log")) == !was_drawn);  // the log says why
  }
  fs::remove_all(dir);
}
