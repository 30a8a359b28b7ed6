// Issue 32, item 3: every command ends with exit code 130 on SIGINT and on
// SIGTERM (README "Exit codes"); before, tail, theory and convergence died of
// SIGTERM (143), and md without --checkpoint exited 3. Each run is far longer
// than the test (hours), and the signal goes only once the process has shown
// that it runs: a progress line, or its handler in /proc/PID/status
// (signal_after.hpp), never after a fixed sleep. Exit 130 alone does not prove
// the fix for SIGINT (a shell reports death by SIGINT as 130 as well), so each
// case also checks the command's own message.
#include <unistd.h>
#include <catch2/catch.hpp>
#include <filesystem>
#include <string>

#include "run_command.hpp"
#include "scratch_dir.hpp"
#include "signal_after.hpp"

using Catch::Matchers::Contains;
using granular::test::count_lines;
using granular::test::signal_after_progress;
using granular::test::signal_when_caught;
namespace fs = std::filesystem;

namespace {
const std::string exe = GRANULAR_EXE;

fs::path fresh(const std::string& tag) { return granular::test::scratch_dir("sig", tag, true); }

// The interrupted run printed nothing on stdout: only the helper's "code=" line.
void check_interrupted(const granular::test::CommandResult& r) {
  CHECK_THAT(r.out, Contains("code=130"));
  CHECK(count_lines(r.out) == 1);
}
}  // namespace

TEST_CASE("tail exits 130 on SIGTERM and SIGINT, writing nothing", "[cli][signals]") {
  const fs::path dir = fresh("tail");
  for (const char* sig : {"TERM", "INT"}) {
    const std::string bins = (dir / "bins.csv").string(), local = (dir / "local.csv").string();
    // 1e6 snapshots of 2000 particles: hours; tail has no progress line off a terminal.
    const auto r = signal_when_caught(
        exe + " tail --particles 2000 --samples 2e9 --bins " + bins + " --local " + local, sig);
    INFO(sig << ": " << r.err);
    check_interrupted(r);
    CHECK_THAT(r.err, Contains("granular tail: stopped at t = ") && Contains("no result printed or written"));
    CHECK(fs::is_empty(dir));  // neither file, nor a temporary
  }
  fs::remove_all(dir);
}

TEST_CASE("theory exits 130 on SIGTERM and SIGINT", "[cli][signals]") {
  for (const char* sig : {"TERM", "INT"}) {
    // The work-precision table of order 12 at 101 restitutions: over ten minutes, and
    // no progress line (the solvers cannot poll a stop flag; theory exits at once).
    const auto r = signal_when_caught(
        exe + " theory --work-precision --model hs --order 12 --nonlinear --e 0:1:0.01", sig);
    INFO(sig << ": " << r.err);
    check_interrupted(r);
    CHECK_THAT(r.err, Contains("granular theory: interrupted"));
  }
}

TEST_CASE("convergence exits 130 on SIGTERM and SIGINT", "[cli][signals]") {
  const fs::path dir = fresh("convergence");
  for (const char* sig : {"TERM", "INT"}) {
    // MD rungs of 100000 snapshots each: hours; convergence prints no progress.
    const auto r = signal_when_caught(exe +
                                          " convergence quick --set scene.methods=md --set md.particles=500"
                                          " --set sampling.snapshots=100000 --out " +
                                          dir.string(),
                                      sig);
    INFO(sig << ": " << r.err);
    check_interrupted(r);
    CHECK_THAT(r.err, Contains("granular convergence: interrupted"));
    CHECK(fs::is_empty(dir));
  }
  fs::remove_all(dir);
}

TEST_CASE("md without --checkpoint exits 130 on SIGTERM and SIGINT", "[cli][signals]") {
  for (const char* sig : {"TERM", "INT"}) {
    // Exit 3 is for a run stopped with a checkpoint to resume (test_cli_md); without
    // one the run is lost, as any interrupted run. The signal goes once the transient
    // has begun (its progress line).
    const auto r = signal_after_progress(exe + " md --particles 500 --nu 0.1 --snapshots 100000 --progress",
                                         "granular md: transient", sig);
    INFO(sig << ": " << r.err);
    check_interrupted(r);
    CHECK_THAT(r.err, Contains("granular md: stopped at t = "));
    CHECK_THAT(r.err, !Contains("--resume"));
  }
}
