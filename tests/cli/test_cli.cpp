// End-to-end tests of the `granular` executable: output matches the library
// bit for bit (CSV prints shortest round-trip doubles), bad input exits 2
// with one line on stderr and nothing on stdout.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "csv_rows.hpp"
#include "granular/theory/closed_forms.hpp"
#include "run_command.hpp"

using Catch::Matchers::Contains;
using granular::test::count_lines;
using granular::test::csv_rows;
using granular::test::run_command;

namespace {
const std::string exe = GRANULAR_EXE;
}  // namespace

TEST_CASE("granular theory CSV for e = 0.1, 0.5, 0.9 matches the library exactly", "[cli]") {
  const auto r = run_command(exe + " theory --e 0.1,0.5,0.9 --format csv");
  REQUIRE(r.exit_code == 0);
  CHECK(r.err.empty());
  const auto rows = csv_rows(r.out);
  REQUIRE(rows.size() == 4);
  CHECK(rows[0] == std::vector<std::string>{"e", "a2_hs", "a2_mm"});
  const double es[] = {0.1, 0.5, 0.9};
  for (int i = 0; i < 3; ++i) {
    CHECK(std::stod(rows[i + 1][0]) == es[i]);
    CHECK(std::stod(rows[i + 1][1]) == granular::theory::a2_hard_spheres(3, es[i]));
    CHECK(std::stod(rows[i + 1][2]) == granular::theory::a2_pseudo_maxwell(es[i]));
  }
}

TEST_CASE("granular theory JSON and table formats carry the same numbers", "[cli]") {
  const auto j = run_command(exe + " theory --e 0.5 --d 2 --format json");
  REQUIRE(j.exit_code == 0);
  const auto doc = nlohmann::json::parse(j.out);
  CHECK(doc["rows"][0]["a2_hs"].get<double>() == granular::theory::a2_hard_spheres(2, 0.5));
  const auto t = run_command(exe + " theory");
  REQUIRE(t.exit_code == 0);
  CHECK_THAT(t.out, Contains("a2_hs") && Contains("a2_mm"));
  CHECK(count_lines(t.out) == 2 + 11);  // header, units, e = 0 .. 1
}

TEST_CASE("Help explains every option with units and defaults", "[cli]") {
  const auto top = run_command(exe + " --help");
  CHECK(top.exit_code == 0);
  CHECK_THAT(top.out, Contains("theory"));
  const auto h = run_command(exe + " theory --help");
  CHECK(h.exit_code == 0);
  CHECK_THAT(h.out, Contains("--e") && Contains("--d") && Contains("--format") && Contains("(=0:1:0.1)") &&
                        Contains("Defaults are shown") && Contains("[1]"));
}

TEST_CASE("Bad input: one line on stderr, exit code 2, nothing on stdout", "[cli][errors]") {
  const char* bad[] = {
      " theory --e 1.5",
      " theory --e -0.1",
      " theory --e nan",
      " theory --e abc",
      " theory --format xml",
      " theory --d 0",
      " theory --bogus",
      " theory --e",
      " theory stray_positional",
      " nosuchcommand",
      " theory --d 2.5",
      " theory --e 0:1:0",
      // Boost.Program_options 1.74 loops forever formatting errors that contain
      // its own placeholders (found by fuzz/fuzz_cli); they must be refused.
      " theory -J%original_token%",
      " theory --e %value%",
  };
  for (const auto& args : bad) GRANULAR_CHECK_USAGE_ERROR(exe + args);
  const auto r = run_command(exe + " theory --e 1.5");
  CHECK_THAT(r.err, Contains("e = 1.5") && Contains("[0, 1]"));
  const auto none = run_command(exe);
  CHECK(none.exit_code == 2);
  CHECK(none.out.empty());
}
