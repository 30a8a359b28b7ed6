// hydro_fields_a2_local (issue 30, item 3): MD's local a2 against ell with its
// SE, beside DSMC(matched) and the theory of the same point from sonine.csv.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "granular/compare/figures/figures.hpp"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;

TEST_CASE("figure hydro_fields_a2_local: MD points, DSMC(matched) and theory", "[figures]") {
  const fs::path dir = fs::temp_directory_path() / "granular_test_fields_figure";
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    std::ofstream f(dir / "hydro_fields.csv");
    f << "# units: ...\nmethod,e,nu,m,ell,particles_per_cell,a2_local,a2_local_se\n";
    for (int m : {1, 2, 4}) f << "md,0.5,0.2," << m << ',' << 40.0 / m << ",100,0.03,0.001\n";
    std::ofstream s(dir / "sonine.csv");
    s << "# units: ...\nmethod,e,nu,a2,a2_se\nmd,0.5,0.2,0.04,0.001\ndsmc-matched,0.5,0.2,0.025,0.001\n"
         "theory-hs,0.5,0.2,0.0251,0\n";
  }
  const auto files = granular::compare::figure_files(dir.string());
  REQUIRE(files.files.count("hydro_fields_a2_local.gp") == 1);
  const std::string& gp = files.files.at("hydro_fields_a2_local.gp");
  CHECK_THAT(gp, Contains("column('ell') : NaN):'a2_local':'a2_local_se' with yerrorbars"));
  CHECK_THAT(gp, Contains("0.025 with lines lt 1 dt 2 title 'DSMC(matched), "));
  CHECK_THAT(gp, Contains("0.0251 with lines lt 1 dt 3 title 'theory, "));
  CHECK_THAT(gp, Contains("set logscale x"));
  fs::remove_all(dir);
  // Without the table, no figure.
  fs::create_directories(dir);
  CHECK(granular::compare::figure_files(dir.string()).files.count("hydro_fields_a2_local.gp") == 0);
  fs::remove_all(dir);
}
