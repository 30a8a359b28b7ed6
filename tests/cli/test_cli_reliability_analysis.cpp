// Regression tests of issue 32 ("What a newcomer meets"), the second
// adversarial pass: theory, tail, plot and finite-size faults. Each case
// names the item it pins.
#include <unistd.h>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "csv_rows.hpp"
#include "granular/compare/analysis/decomposition.hpp"
#include "granular/compare/harness/scene.hpp"
#include "run_command.hpp"
#include "scratch_dir.hpp"

using Catch::Matchers::Contains;
using granular::test::count_lines;
using granular::test::run_command;
namespace fs = std::filesystem;

namespace {
const std::string exe = GRANULAR_EXE;

fs::path fresh(const std::string& tag) { return granular::test::scratch_dir("rel32", tag); }

// Exit 2, nothing on stdout, one line on stderr holding every `expect`.
void check_usage_error(const std::string& args, const std::vector<std::string>& expect) {
  const auto r = run_command(exe + " " + args);
  INFO("granular " << args << " -> exit " << r.exit_code << ", stderr: " << r.err);
  CHECK(r.exit_code == 2);
  CHECK(r.out.empty());
  CHECK(count_lines(r.err) == 1);
  for (const auto& e : expect) CHECK_THAT(r.err, Contains(e));
}

// A solver failure: exit 1, nothing on stdout, one line naming what was given.
void check_failure(const std::string& args, const std::vector<std::string>& expect) {
  const auto r = run_command(exe + " " + args);
  INFO("granular " << args << " -> exit " << r.exit_code << ", stderr: " << r.err);
  CHECK(r.exit_code == 1);
  CHECK(r.out.empty());
  CHECK(count_lines(r.err) == 1);
  for (const auto& e : expect) CHECK_THAT(r.err, Contains(e));
  CHECK_THAT(r.err, !Contains("gsl") && !Contains("T0") && !Contains("flag"));
}

std::string find_on_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::string p = path ? path : "";
  for (std::size_t start = 0; start <= p.size();) {
    const std::size_t end = std::min(p.find(':', start), p.size());
    const fs::path c = fs::path(p.substr(start, end - start)) / name;
    if (start != end && ::access(c.c_str(), X_OK) == 0) return c.string();
    start = end + 1;
  }
  return "";
}
}  // namespace

// 32.3: a kick interval below rounding (R = 1e16) and a Newton trial point of
// the period map (mm, order 4, R = 0.01) reached GSL's aborting handler
// (exit 134). Now R is bounded for sync and the trial failure is a typed
// error.
// theory sync: GSL never aborts; R outside [0.01, 1e6] is refused (32.3)
TEST_CASE("theory sync: GSL never aborts, R range refused", "[cli][reliability32]") {
  for (const char* R : {"1e16", "1e7", "0.001", "1e-300"})
    check_usage_error(std::string("theory --model hs --forcing-scheme sync --e 0.5 --kick-ratio ") + R,
                      {"kick_ratio", "[0.01, 1e+06]"});
  check_failure("theory --model mm --order 4 --forcing-scheme sync --e 0.5 --kick-ratio 0.01",
                {"periodic orbit", "e = 0.5", "kick_ratio 0.01"});
  // The ends of the range are computed.
  for (const char* R : {"1e6", "0.1"}) {
    const auto r =
        run_command(exe + " theory --model hs --forcing-scheme sync --e 0.5 --format csv --kick-ratio " + R);
    INFO(r.err);
    CHECK(r.exit_code == 0);
    CHECK(count_lines(r.out) == 3);
  }
}

// 32.8: the flow of Newton trial points took up to 2e6 CVODE steps per
// period (profile: CVode inside run_period); the step cap per period makes
// such a point out of range and Newton ends with a message (11 s here, no
// answer in 200 s before).
// theory sync order 12 at R = 0.01 fails with a message, not a hang (32.8)
TEST_CASE("theory sync order 12, R 0.01: message, no hang", "[cli][reliability32]") {
  check_failure("theory --model mm --order 12 --nonlinear --forcing-scheme sync --e 0.5 --kick-ratio 0.01",
                {"periodic orbit", "no convergence", "kick_ratio 0.01"});
}

// 32.18: messages name what the user gave: no "T0 = inf" for a kick ratio,
// no "kick_ratio 0.000000".
// theory kicks: failures name e and the kick ratio as given (32.18)
TEST_CASE("theory kicks: failures name e and R as given", "[cli][reliability32]") {
  check_failure("theory --model hs --forcing-scheme sync --e 0.5 --kick-ratio 0.01",
                {"e = 0.5", "kick_ratio 0.01"});
  check_failure("theory --model hs --forcing-scheme pairs --e 0.5 --kick-ratio 1e-5",
                {"e = 0.5", "kick_ratio 1e-05"});
}

// 32.18: compare with md.kick_ratio = 0.01 (and below the theory's range)
// failed on "T0 = inf is outside (0, inf)": the discrete-forcing prediction
// is now NaN (no prediction) there instead of an error.
// The forcing-bias prediction is NaN where the orbit is not solved (32.18)
TEST_CASE("Forcing-bias theory NaN where no orbit", "[cli][reliability32]") {
  granular::compare::Scene s = granular::compare::load_scene("quick");
  s.md.random_pairs = false;
  s.md.kicked_particles = 0;
  for (double R : {0.01, 0.001}) {
    s.md.kick_ratio = R;
    double b = 0;
    REQUIRE_NOTHROW(b = granular::compare::forcing_bias_theory(s, 0.5));
    CHECK(std::isnan(b));
  }
  s.md.kick_ratio = 10;
  CHECK(std::isfinite(granular::compare::forcing_bias_theory(s, 0.5)));
}

// 32.27: the default --e range 0:1:0.1 holds e = 1, which has no steady state
// under kicks; with --forcing-scheme it defaults to 0:0.9:0.1. An e = 1 the
// user gives is still refused.
// theory --forcing-scheme runs with its default --e (32.27)
TEST_CASE("theory forcing scheme runs at its default e", "[cli][reliability32]") {
  for (const char* scheme : {"sync", "pairs"}) {
    const auto r = run_command(exe + " theory --model hs --format csv --forcing-scheme " + scheme);
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    CHECK(count_lines(r.out) == 12);  // units, header, e = 0, 0.1, ..., 0.9
    CHECK_THAT(r.out, Contains("\n0.9,10,") && !Contains("\n1,10,"));
  }
  check_usage_error("theory --model hs --forcing-scheme sync --e 1", {"e = 1"});
}

// 32.9: --ratio 1.00001 made 333,224 bins and ran for minutes; the bin count
// is bounded (at most 1000 bins, ratio >= 1.0034).
// tail: the bin ratio is bounded so that there are at most 1000 bins (32.9)
TEST_CASE("tail: at most 1000 bins", "[cli][reliability32]") {
  for (const char* R : {"1.00001", "1.003", "1"})
    check_usage_error(std::string("tail --particles 20000 --samples 2e5 --ratio ") + R,
                      {"--ratio", "[1.0034, 10)", "1000 bins"});
  const auto r =
      run_command(exe +
                  " tail --e 0.3 --particles 1000 --samples 1e4 --batches 5 --transient 1 --ratio 1.0034"
                  " --format csv");
  INFO(r.err);
  CHECK(r.exit_code == 0);
}

// 32.19: outputs are checked before the run; sizes before any allocation.
// tail: unwritable outputs, too many particles or batches refused up front (32.19)
TEST_CASE("tail: bad outputs, sizes refused up front", "[cli][reliability32]") {
  const fs::path dir = fresh("tail");
  fs::create_directories(dir);
  const std::string run = "tail --e 0.3 --particles 1000 --samples 1e4 --batches 5 --transient 1";
  // A file where the directory should be, and a directory as the file.
  std::ofstream(dir / "file") << "x";
  check_usage_error(run + " --bins " + (dir / "file" / "bins.csv").string(), {"--bins"});
  check_usage_error(run + " --local " + dir.string(), {"--local", "is a directory"});
  if (::geteuid() != 0) {  // root writes anywhere
    const fs::path ro = dir / "ro";
    fs::create_directories(ro);
    fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
    check_usage_error(run + " --bins " + (ro / "bins.csv").string(), {"--bins", "cannot write"});
    fs::permissions(ro, fs::perms::owner_all);
  }
  check_usage_error("tail --batches 1e9", {"--batches", "[2, 1000]"});
  check_usage_error("tail --batches 1001", {"--batches", "[2, 1000]"});
  // 2^31 particles (dsmc's largest N) need about 86 GB: more than most
  // machines; where there is more, the check cannot trigger and is skipped.
  const double have = double(::sysconf(_SC_PHYS_PAGES)) * double(::sysconf(_SC_PAGE_SIZE));
  if (have < 2147483648.0 * 40.0)
    check_usage_error("tail --particles 2147483648", {"--particles 2147483648", "bytes"});
  else
    WARN("machine memory above 86 GB: the --particles memory check is not exercised");
  fs::remove_all(dir);
}

// 32.16: a row's values must lie in their physical range; slope 1e308 was
// read and printed finite_size = 5e304.
// --finite-size: each column is checked against its physical range (32.16)
TEST_CASE("finite-size table: each column in its range", "[cli][reliability32]") {
  const fs::path file = fresh("fs").string() + ".csv";
  const std::string header =
      "e,nu,kick_scheme,kick_ratio,model,a2_inf,a2_inf_se,slope,slope_se,cov_a2_inf_slope,n_min,n_max,chi2,"
      "dof\n";
  const std::string cmd =
      "compare quick --set scene.methods=theory-hs,theory-mm --set scene.e=0.3 --set scene.nu=0.1 "
      "--finite-size " +
      file.string();
  struct Bad {
    std::string row, column;
  };
  for (const Bad& b : std::vector<Bad>{
           {"0.5,0.1,sync,10,1/N,0.06,0.001,1e308,8,0,1000,5000,1.5,2", "slope: 1e+308"},
           {"0.5,0.1,sync,10,1/N,0.06,0.001,1001,8,0,1000,5000,1.5,2", "slope: 1001"},
           {"0.5,0.1,sync,10,1/L,0.06,0.001,20,8,0,1000,5000,1.5,2", "slope: 20"},  // L(1000) = 16.1
           {"0.5,0.1,sync,10,1/N,0.06,0.001,64,1e300,0,1000,5000,1.5,2", "slope_se"},
           {"0.5,0.1,sync,10,1/N,5,0.001,64,8,0,1000,5000,1.5,2", "a2_inf: 5"},
           {"0.5,0.1,sync,10,1/N,-0.5,0.001,64,8,0,1000,5000,1.5,2", "a2_inf: -0.5"},
           {"0.5,0.1,sync,10,1/N,0.06,2,64,8,0,1000,5000,1.5,2", "a2_inf_se: 2"},
           {"0.5,0.1,sync,10,1/N,0.06,0.001,64,8,1,1000,5000,1.5,2", "cov_a2_inf_slope: 1"},
           {"0.5,0.1,sync,1e300,1/N,0.06,0.001,64,8,0,1000,5000,1.5,2", "kick_ratio: 1e+300"},
           {"0.5,0.1,sync,10,1/N,0.06,0.001,64,8,0,1000,1e12,1.5,2", "n_max: 1000000000000"},
           {"0.5,0.1,sync,10,1/N,0.06,0.001,64,8,0,1000,5000,1e300,2", "chi2: 1e+300"}}) {
    std::ofstream(file, std::ios::trunc) << header << b.row << "\n";
    check_usage_error(cmd, {file.string() + ":2: " + b.column, "outside"});
  }
  // A row at the edges of the ranges is read (|slope| / n_min = 1, |cov| = a2_inf_se slope_se).
  std::ofstream(file, std::ios::trunc)
      << header << "0.5,0.1,sync,10,1/N,0.06,0.001,-1000,1000,1,1000,5000,1.5,2\n";
  const auto r = run_command(exe + " " + cmd);
  INFO(r.err);
  CHECK(r.exit_code == 0);
  fs::remove(file);
}

// 32.22: plot validates the tables before drawing; never a partial set of
// figures; the gnuplot-nox hint only when gnuplot is missing.
// plot: tables checked before drawing, no partial figure sets (32.22)
TEST_CASE("plot: tables checked, no partial figure sets", "[cli][reliability32]") {
  const std::string gnuplot = find_on_path("gnuplot");
  if (gnuplot.empty()) {
    WARN("gnuplot not installed: plot is not exercised");
    return;
  }
  const fs::path dir = fresh("plot");
  // Theory only, a density scan: two figures, a2_vs_e and a_vs_nu.
  const auto made = run_command(exe +
                                " compare quick --set scene.methods=theory-hs,theory-mm --set scene.e=0.3,0.8"
                                " --set scene.nu=0.05,0.1,0.2 --set theory.order=4 --out " +
                                dir.string());
  REQUIRE(made.exit_code == 0);
  const fs::path sonine = dir / "sonine.csv", figs = dir / "figures";
  const std::string good = granular::test::slurp(sonine.string());
  auto damage = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const auto at = t.find(from);
    REQUIRE(at != std::string::npos);
    t.replace(at, from.size(), to);
    std::ofstream(sonine, std::ios::trunc) << t;
  };
  // The first data row's e (0.3): inf, text; the header's nu: missing.
  const std::size_t row1 = good.find('\n', good.find("\nmethod,") + 1) + 1;
  const std::string first = good.substr(row1, good.find('\n', row1) - row1);
  const std::string m = first.substr(0, first.find(','));
  for (const auto& [to, what] : std::vector<std::pair<std::string, std::string>>{
           {m + ",inf,", "row 1, column e: inf is not finite"},
           {m + ",-inf,", "row 1, column e: -inf is not finite"},
           {m + ",x0.3,", "row 1, column e: 'x0.3' is not a number"}}) {
    damage(first.substr(0, first.find(',', m.size() + 1) + 1), to);
    check_usage_error("plot " + dir.string(), {"sonine.csv", what});
    CHECK(!fs::exists(figs));
  }
  damage(",nu,", ",nv,");
  check_usage_error("plot " + dir.string(), {"sonine.csv", "no column 'nu'"});
  CHECK(!fs::exists(figs));

  // gnuplot failing on the second figure: the first is removed too, and the
  // message does not blame a missing gnuplot.
  std::ofstream(sonine, std::ios::trunc) << good;
  const fs::path bin = fresh("plot_bin");
  fs::create_directories(bin);
  std::ofstream(bin / "gnuplot")
      << "#!/bin/sh\ncase \"$1\" in a_vs_nu.gp) echo fake failure >&2; exit 1;; esac\nexec " << gnuplot
      << " \"$@\"\n";
  fs::permissions(bin / "gnuplot", fs::perms::owner_all);
  const auto failed = run_command("PATH=" + bin.string() + ":$PATH " + exe + " plot " + dir.string());
  INFO(failed.err);
  CHECK(failed.exit_code == 1);
  CHECK_THAT(failed.err, Contains("gnuplot failed on") && Contains("a_vs_nu.gp") && !Contains("gnuplot-nox"));
  CHECK(!fs::exists(figs / "a2_vs_e.svg"));
  CHECK(!fs::exists(figs / "a_vs_nu.svg"));
  // gnuplot missing: said so, nothing drawn. The PATH holds only a directory
  // without gnuplot (the command itself is run by its full path).
  fs::remove_all(figs);
  fs::remove(bin / "gnuplot");
  const auto missing = run_command("PATH=" + bin.string() + " " + exe + " plot " + dir.string());
  INFO(missing.err);
  CHECK(missing.exit_code == 1);
  CHECK_THAT(missing.err, Contains("gnuplot is not on PATH") && Contains("gnuplot-nox"));
  CHECK(!fs::exists(figs / "a2_vs_e.svg"));
  // The intact tables draw both.
  const auto ok = run_command(exe + " plot " + dir.string());
  INFO(ok.err);
  CHECK(ok.exit_code == 0);
  CHECK(fs::exists(figs / "a2_vs_e.svg"));
  CHECK(fs::exists(figs / "a_vs_nu.svg"));
  fs::remove_all(dir);
  fs::remove_all(bin);
}
