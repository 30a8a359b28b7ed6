// End-to-end tests of `granular tail`: table shape, the per-bin file agrees
// with the fit's sample counts, an unreachable window is reported as NaN, and
// bad input exits 2 with one line on stderr.
#include <unistd.h>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "csv_rows.hpp"
#include "run_command.hpp"

using granular::test::csv_cell;
using granular::test::csv_rows;
using granular::test::run_command;
using granular::test::slurp;

namespace {
const std::string exe = GRANULAR_EXE;

}  // namespace

TEST_CASE("granular tail writes the fit table and the per-bin counts", "[cli][tail]") {
  const std::string bins = "/tmp/granular_tail_bins_" + std::to_string(::getpid()) + ".csv";
  const auto r = run_command(exe +
                             " tail --e 0.3 --particles 4000 --samples 4e5 --batches 10 --transient 5 "
                             "--windows 1:2.5,8:9 --seed 4 --format csv --bins " +
                             bins);
  REQUIRE(r.exit_code == 0);
  CHECK(r.err.empty());
  const auto rows = csv_rows(r.out);
  REQUIRE(rows.size() == 3);
  for (const char* c :
       {"method", "e", "nu", "c_min", "c_max", "b", "b_se", "A", "A_se", "A_theory", "A_asym"})
    CHECK(std::find(rows[0].begin(), rows[0].end(), c) != rows[0].end());
  CHECK(csv_cell(rows, 1, "method") == "dsmc-hs");
  const double b = std::stod(csv_cell(rows, 1, "b")), b_se = std::stod(csv_cell(rows, 1, "b_se"));
  CHECK(b > 1.0);
  CHECK(b < 2.5);
  CHECK(b_se > 0);
  CHECK(csv_cell(rows, 2, "b") == "nan");  // nothing reaches c = 8 in 4e5 samples
  CHECK(std::stod(csv_cell(rows, 2, "A_theory")) == Approx(std::stod(csv_cell(rows, 1, "A_theory"))));
  // The samples of the first window are the sum of the bin counts between its edges.
  const auto b_rows = csv_rows(slurp(bins));
  std::remove(bins.c_str());
  REQUIRE(b_rows.size() > 10);
  const double lo = std::stod(csv_cell(rows, 1, "c_min")), hi = std::stod(csv_cell(rows, 1, "c_max"));
  long long in_window = 0, all = 0;
  for (std::size_t i = 1; i < b_rows.size(); ++i) {
    const long long n = std::stoll(csv_cell(b_rows, i, "count"));
    all += n;
    if (std::stod(csv_cell(b_rows, i, "c_lo")) >= lo * (1 - 1e-12) &&
        std::stod(csv_cell(b_rows, i, "c_hi")) <= hi * (1 + 1e-12))
      in_window += n;
  }
  CHECK(all == 400000);
  CHECK(std::to_string(in_window) == csv_cell(rows, 1, "samples"));
}

TEST_CASE("granular tail rejects bad input with exit code 2", "[cli][tail]") {
  for (const char* args :
       {"--e 1", "--windows 3:2", "--windows 2", "--batches 1", "--samples -5", "--ratio 1"}) {
    const auto r = run_command(exe + " tail --samples 1000 --particles 100 " + args);
    INFO(args << ": " << r.err);
    CHECK(r.exit_code == 2);
    CHECK(r.out.empty());
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  }
}
