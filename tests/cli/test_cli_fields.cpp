// granular compare with the observable hydro_fields (issue 30): a grid too
// fine for the MD particle number exits 2 with one line naming fields.cells,
// m and N, nothing on stdout and nothing written; a small run writes
// hydro_fields.csv with one row per grid.
#include <unistd.h>
#include <catch2/catch.hpp>
#include <filesystem>
#include <string>

#include "csv_rows.hpp"
#include "run_command.hpp"
#include "scratch_dir.hpp"

using Catch::Matchers::Contains;
using granular::test::count_lines;
using granular::test::run_command;
using granular::test::slurp;
namespace fs = std::filesystem;

namespace {
const std::string exe = GRANULAR_EXE;
const std::string small =
    " quick --set scene.methods=md --set scene.e=0.5 --set scene.nu=0.1 --set "
    "scene.observables=a_k,hydro_fields"
    " --set md.particles=2000 --set sampling.snapshots=8 --set sampling.interval=1 --set "
    "sampling.transient=5";
fs::path fresh_dir(const std::string& tag) { return granular::test::scratch_dir("cli", tag); }
}  // namespace

TEST_CASE("compare: hydro_fields refuses too fine a grid, exit 2", "[cli][fields]") {
  const fs::path dir = fresh_dir("fields_refused");
  // N = 2000: m = 5 gives 16 particles per cell.
  const auto r = run_command(exe + " compare" + small + " --set fields.cells=1,5 --out " + dir.string());
  INFO(r.err);
  CHECK(r.exit_code == 2);
  CHECK(r.out.empty());
  CHECK(count_lines(r.err) == 1);
  CHECK_THAT(r.err, Contains("fields.cells = 5") && Contains("N = 2000") && Contains("[1, 4]"));
  CHECK_FALSE(fs::exists(dir));
}

TEST_CASE("compare: hydro_fields.csv has one row per grid", "[cli][fields]") {
  const fs::path dir = fresh_dir("fields_table");
  const auto r = run_command(exe + " compare" + small + " --set fields.cells=1,2,4 --out " + dir.string());
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const std::string csv = slurp(dir / "hydro_fields.csv");
  CHECK(count_lines(csv) == 2 + 3);  // units, header, three grids
  CHECK_THAT(csv, Contains("\nmd,0.5,0.1,4,"));
  fs::remove_all(dir);
}
