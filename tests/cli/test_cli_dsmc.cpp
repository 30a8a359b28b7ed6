// End-to-end tests of `granular dsmc`: the printed statistics equal those
// computed here from the library with the same seed (bit for bit, CSV prints
// shortest round-trip doubles), the work-precision ladder has its shape, and
// bad input exits 2 with one line on stderr and nothing on stdout.
#include <catch2/catch.hpp>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "csv_rows.hpp"
#include "granular/compare/stats/batch_means.hpp"
#include "granular/compare/stats/sonine_stats.hpp"
#include "granular/dsmc/gas.hpp"
#include "run_command.hpp"

using Catch::Matchers::Contains;
using granular::test::count_lines;
using granular::test::csv_cell;
using granular::test::csv_rows;
using granular::test::run_command;

namespace {
const std::string exe = GRANULAR_EXE;

}  // namespace

TEST_CASE("granular dsmc CSV equals the library's run with the same seed", "[cli][dsmc]") {
  const auto r = run_command(exe +
                             " dsmc --e 0.3 --nu 0.1 --particles 400 --kernel mm --snapshots 6 --interval 1 "
                             "--transient 2 --seed 9 --format csv");
  REQUIRE(r.exit_code == 0);
  CHECK(r.err.empty());
  const auto rows = csv_rows(r.out);
  REQUIRE(rows.size() == 2);
  for (const char* c :
       {"T", "nu_coll", "a2", "a2_se", "a3", "a3_se", "a4", "a4_se", "a5", "a5_se", "collisions", "seconds"})
    CHECK(std::find(rows[0].begin(), rows[0].end(), c) != rows[0].end());

  granular::dsmc::Params p;
  p.restitution = 0.3;
  p.volume_fraction = 0.1;
  p.particles = 400;
  p.kernel = granular::dsmc::Kernel::PseudoMaxwell;
  p.snapshots = 6;
  p.interval = 1;
  p.transient = 2;
  p.seed = 9;
  granular::compare::BatchMeans a2, a5, T;
  std::uint64_t collisions = 0;
  granular::dsmc::Gas gas(p);
  gas.run([&](const granular::dsmc::Snapshot& s) {
    const auto st = granular::compare::sonine_statistics(
        granular::compare::VelocityView(s.vx, s.vy, s.vz, s.count, s.stride), {.max_order = 5});
    a2.add(st.a_projection[1]);
    a5.add(st.a_projection[4]);
    T.add(s.temperature);
    collisions = s.collisions;
  });
  CHECK(std::stod(csv_cell(rows, 1, "a2")) == a2.estimate().value);
  CHECK(std::stod(csv_cell(rows, 1, "a2_se")) == a2.estimate().standard_error);
  CHECK(std::stod(csv_cell(rows, 1, "a5")) == a5.estimate().value);
  CHECK(std::stod(csv_cell(rows, 1, "T")) == T.estimate().value);
  CHECK(std::stoull(csv_cell(rows, 1, "collisions")) == collisions);
  CHECK(csv_cell(rows, 1, "kernel") == "mm");
}

TEST_CASE("granular dsmc JSON, table and the work-precision ladder", "[cli][dsmc]") {
  const auto j = run_command(exe + " dsmc --particles 300 --snapshots 4 --interval 1 --format json");
  REQUIRE(j.exit_code == 0);
  const auto doc = nlohmann::json::parse(j.out);
  CHECK(doc["rows"].size() == 1);
  CHECK(doc["rows"][0]["N"].get<int>() == 300);
  CHECK(doc["rows"][0]["a2_se"].get<double>() > 0.0);
  const auto t = run_command(exe + " dsmc --particles 300 --snapshots 4 --interval 1");
  REQUIRE(t.exit_code == 0);
  CHECK(count_lines(t.out) == 3);  // header, units, one row
  CHECK_THAT(t.out, Contains("a2_se") && Contains("nu_coll"));

  const auto w =
      run_command(exe + " dsmc --particles 300 --snapshots 32 --interval 1 --work-precision --format csv");
  REQUIRE(w.exit_code == 0);
  const auto rows = csv_rows(w.out);
  REQUIRE(rows.size() == 1 + 5);  // 2, 4, 8, 16, 32 snapshots
  for (std::size_t r = 1; r < rows.size(); ++r) {
    CHECK(std::stoi(csv_cell(rows, r, "snapshots")) == (2 << (r - 1)));
    CHECK(std::stod(csv_cell(rows, r, "time_step")) == 0.0);
    if (r > 1) {
      CHECK(std::stod(csv_cell(rows, r, "seconds")) >= std::stod(csv_cell(rows, r - 1, "seconds")));
      CHECK(std::stoull(csv_cell(rows, r, "collisions")) > std::stoull(csv_cell(rows, r - 1, "collisions")));
    }
  }
}

TEST_CASE("granular dsmc help lists every option with units and defaults", "[cli][dsmc]") {
  const auto h = run_command(exe + " dsmc --help");
  CHECK(h.exit_code == 0);
  for (const char* s :
       {"--e", "--nu", "--particles", "--kernel", "--snapshots", "--interval", "--seed", "--format",
        "--work-precision", "--forcing", "(=10000)", "[sigma^2/t^3]", "no time step"})
    CHECK_THAT(h.out, Contains(s));
  const auto top = run_command(exe + " --help");
  CHECK_THAT(top.out, Contains("dsmc"));
}

// granular dsmc bad input: one line on stderr, exit code 2, nothing on stdout.
TEST_CASE("granular dsmc bad input: one stderr line, exit 2, no stdout", "[cli][dsmc][errors]") {
  const char* bad[] = {
      " dsmc --particles 1",
      " dsmc --particles 0",
      " dsmc --particles abc",
      " dsmc --particles 2.5",
      " dsmc --e 1.5",
      " dsmc --e -0.1",
      " dsmc --e nan",
      " dsmc --e 1",
      " dsmc --nu 0.74",
      " dsmc --nu -0.1",
      " dsmc --nu nan",
      " dsmc --interval 0",
      " dsmc --interval -1",
      " dsmc --interval nan",
      " dsmc --transient -1",
      " dsmc --snapshots 0",
      " dsmc --kernel xx",
      " dsmc --format xml",
      " dsmc --batch 0",
      " dsmc --forcing -1",
      " dsmc stray",
      " dsmc --bogus",
      " dsmc --seed -3",
      " dsmc --majorant 1",
      " dsmc --work-precision --snapshots 1",
  };
  for (const auto& args : bad) GRANULAR_CHECK_USAGE_ERROR(exe + args);
  CHECK_THAT(run_command(exe + " dsmc --e 1").err, Contains("no steady state"));
  CHECK_THAT(run_command(exe + " dsmc --particles 1").err, Contains("N = 1") && Contains("[2, 2^31]"));
  // One snapshot: no interval to measure the collision frequency over.
  const auto one = run_command(exe + " dsmc --particles 200 --snapshots 1 --interval 1 --format csv");
  REQUIRE(one.exit_code == 0);
  CHECK(csv_cell(csv_rows(one.out), 1, "nu_coll") == "nan");
  // Elastic without forcing is a valid (equilibrium) run.
  CHECK(run_command(exe + " dsmc --e 1 --forcing 0 --particles 200 --snapshots 2 --interval 1").exit_code ==
        0);
}

// granular dsmc --forcing-scheme: md's kicks, the same run as the library's.
TEST_CASE("granular dsmc --forcing-scheme: md's kicks, the library's run", "[cli][dsmc]") {
  const auto r =
      run_command(exe +
                  " dsmc --e 0.4 --particles 300 --snapshots 4 --interval 1 --transient 1 --seed 5 "
                  "--forcing-scheme pairs --kick-ratio 3 --format csv");
  REQUIRE(r.exit_code == 0);
  const auto rows = csv_rows(r.out);
  REQUIRE(rows.size() == 2);
  granular::dsmc::Params p;
  p.restitution = 0.4;
  p.particles = 300;
  p.snapshots = 4;
  p.interval = 1;
  p.transient = 1;
  p.seed = 5;
  p.forcing_scheme = granular::dsmc::ForcingScheme::RandomPairs;
  p.kick_ratio = 3;
  granular::compare::BatchMeans a2;
  granular::dsmc::Snapshot last;
  granular::dsmc::Gas gas(p);
  gas.run([&](const granular::dsmc::Snapshot& s) {
    a2.add(granular::compare::sonine_statistics(
               granular::compare::VelocityView(s.vx, s.vy, s.vz, s.count, s.stride), {.max_order = 5})
               .a_projection[1]);
    last = s;
  });
  CHECK(std::stod(csv_cell(rows, 1, "a2")) == a2.estimate().value);
  CHECK(csv_cell(rows, 1, "forcing_scheme") == "pairs");
  CHECK(std::stod(csv_cell(rows, 1, "kick_ratio")) == 3.0);
  CHECK(std::stoull(csv_cell(rows, 1, "kicks")) == last.kicks);
  CHECK(std::stoull(csv_cell(rows, 1, "kick_events")) == last.kick_events);
  CHECK(last.kicks == 2 * last.kick_events);
  CHECK(last.kick_events > 0);

  const auto s = run_command(exe +
                             " dsmc --particles 300 --snapshots 4 --interval 1 --forcing-scheme sync "
                             "--kicked-particles 30 --format csv");
  REQUIRE(s.exit_code == 0);
  const auto srows = csv_rows(s.out);
  CHECK(csv_cell(srows, 1, "forcing_scheme") == "sync");
  CHECK(std::stod(csv_cell(srows, 1, "kick_ratio")) == 10.0);
  CHECK(std::stoull(csv_cell(srows, 1, "kicks")) == 30 * std::stoull(csv_cell(srows, 1, "kick_events")));
  const auto e = run_command(exe + " dsmc --particles 300 --snapshots 2 --interval 1 --format csv");
  CHECK(csv_cell(csv_rows(e.out), 1, "forcing_scheme") == "exact");
  CHECK(csv_cell(csv_rows(e.out), 1, "kick_events") == "0");
  // The ladder's time_step column is the kick interval (about 1/R collision times).
  const auto w = run_command(exe +
                             " dsmc --particles 300 --snapshots 8 --interval 1 --forcing-scheme sync "
                             "--kick-ratio 4 --work-precision --format csv");
  REQUIRE(w.exit_code == 0);
  const auto wrows = csv_rows(w.out);
  CHECK(std::stod(csv_cell(wrows, 1, "time_step")) == Approx(0.25).epsilon(0.3));

  const auto h = run_command(exe + " dsmc --help");
  for (const char* o : {"--forcing-scheme", "--kick-ratio", "--kicked-particles", "exact|sync|pairs"})
    CHECK_THAT(h.out, Contains(o));

  const char* bad[] = {
      " dsmc --forcing-scheme poisson",
      " dsmc --kick-ratio 5",
      " dsmc --forcing-scheme exact --kicked-particles 10",
      " dsmc --forcing-scheme pairs --kick-ratio 0",
      " dsmc --forcing-scheme pairs --kick-ratio -1",
      " dsmc --forcing-scheme pairs --kick-ratio nan",
      " dsmc --forcing-scheme pairs --kicked-particles 10",
      " dsmc --forcing-scheme sync --kicked-particles 1",
      " dsmc --forcing-scheme sync --particles 100 --kicked-particles 101",
      " dsmc --forcing-scheme sync --forcing 0",
  };
  for (const auto& args : bad) GRANULAR_CHECK_USAGE_ERROR(exe + args);
  CHECK_THAT(run_command(exe + " dsmc --kick-ratio 5").err,
             Contains("--kick-ratio") && Contains("sync or pairs"));
  CHECK_THAT(run_command(exe + " dsmc --forcing-scheme pairs --kick-ratio 0").err,
             Contains("kick_ratio = 0") && Contains("[1, 1e6]"));
}

// MD and DSMC driven by the same kicks agree where molecular chaos holds
// (issue: tests that would catch wrong physics, "a2 at low density against
// DSMC with the same forcing"). At nu = 0.01 the mean free path is ~12 sigma;
// random pairs at R = 2 kicks per collision time raise a2 from 0.025 (exact
// white noise, e = 0.5) to ~0.056 (docs/measurements/theory.md, "a2(R) and
// a3(R)"), so the check pins the forcing itself: DSMC with exact forcing lies
// ~25 SE away.
// SE: MD's from independent batches of its 400 snapshots (~1.3e-3 at N =
// 2000), DSMC's ~3e-4; 3 SE of their quadrature (~4e-3) is the largest
// difference passed, so a forcing mismatch of more than ~15 % of the pair-kick
// bias, or a molecular-chaos failure of that size at this density, fails it.
// Dilute MD with pair kicks equals DSMC with the same kicks (a2 within 3 SE).
TEST_CASE("Dilute MD with pair kicks equals DSMC with them (a2 in 3 SE)", "[cli][dsmc][md][heavy]") {
  const auto md = run_command(exe +
                              " md --particles 2000 --nu 0.01 --e 0.5 --kick-scheme pairs --kick-ratio 2"
                              " --snapshots 400 --interval 2 --transient 20 --seed 5 --format csv");
  REQUIRE(md.exit_code == 0);
  const auto dsmc =
      run_command(exe +
                  " dsmc --particles 20000 --nu 0.01 --e 0.5 --forcing-scheme pairs --kick-ratio 2"
                  " --snapshots 800 --interval 1 --batch 10 --seed 5 --format csv");
  REQUIRE(dsmc.exit_code == 0);
  const auto exact = run_command(exe +
                                 " dsmc --particles 20000 --nu 0.01 --e 0.5 --snapshots 800 --interval 1"
                                 " --batch 10 --seed 6 --format csv");
  REQUIRE(exact.exit_code == 0);
  const auto m = csv_rows(md.out), d = csv_rows(dsmc.out), x = csv_rows(exact.out);
  const double a2_md = std::stod(csv_cell(m, 1, "a2")), se_md = std::stod(csv_cell(m, 1, "a2_se"));
  const double a2_d = std::stod(csv_cell(d, 1, "a2")), se_d = std::stod(csv_cell(d, 1, "a2_se"));
  const double a2_x = std::stod(csv_cell(x, 1, "a2")), se_x = std::stod(csv_cell(x, 1, "a2_se"));
  const double se = std::hypot(se_md, se_d);
  INFO("MD " << a2_md << " +- " << se_md << ", DSMC pairs " << a2_d << " +- " << se_d << ", DSMC exact "
             << a2_x << " +- " << se_x);
  CHECK(std::abs(a2_md - a2_d) < 3 * se);
  CHECK(a2_md - a2_x > 10 * std::hypot(se_md, se_x));  // the forcing is what is matched
}
