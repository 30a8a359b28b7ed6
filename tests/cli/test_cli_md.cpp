// End-to-end tests of `granular md`: the output columns, resume after an
// interruption giving the uninterrupted numbers bit for bit, extended XYZ,
// and bad input (exit 2, one line on stderr, nothing on stdout).
#include <unistd.h>
#include <catch2/catch.hpp>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "run_command.hpp"
#include "signal_after.hpp"

using Catch::Matchers::Contains;
using granular::test::count_lines;
using granular::test::run_command;
using granular::test::signal_after_progress;
using granular::test::slurp;

namespace {
const std::string exe = GRANULAR_EXE;
const std::string small =
    " md --particles 500 --nu 0.1 --e 0.7 --snapshots 4 --interval 2 --transient 5 --seed 3";

std::string tmp(const char* tag) { return "/tmp/granular_cli_md_" + std::to_string(::getpid()) + "_" + tag; }

nlohmann::json first_row(const std::string& json_text) { return nlohmann::json::parse(json_text)["rows"][0]; }

// Runs `args` stopped (as by SIGINT) after `stop` collisions with a
// checkpoint, then `resume_args --resume`, and checks the result row
// against that of the uninterrupted run, bit for bit but for the seconds.
void check_resume(const std::string& args, const std::string& resume_args, const char* stop,
                  const std::string& uninterrupted) {
  const std::string ck = tmp("resume");
  const auto part =
      run_command(exe + args + " --format json --checkpoint " + ck + " --max-collisions " + stop);
  CHECK(part.exit_code == 3);
  CHECK(part.out.empty());
  CHECK_THAT(part.err, Contains("--resume"));
  const auto rest = run_command(exe + resume_args + " --format json --checkpoint " + ck + " --resume");
  REQUIRE(rest.exit_code == 0);
  auto a = first_row(uninterrupted), b = first_row(rest.out);
  a.erase("seconds"), b.erase("seconds");
  CHECK(a == b);
  std::remove(ck.c_str());
}
}  // namespace

TEST_CASE("granular md prints the DSMC columns plus kicks and pressure", "[cli][md]") {
  const auto r = run_command(exe + small + " --format json");
  REQUIRE(r.exit_code == 0);
  CHECK(r.err.empty());
  const auto row = first_row(r.out);
  for (const char* c : {"T", "T_se", "nu_coll", "nu_coll_se", "a2", "a2_se", "a3", "a3_se", "a4", "a4_se",
                        "a5", "a5_se", "collisions", "seconds", "kicks", "pressure", "pressure_se", "tc"})
    CHECK(row.contains(c));
  CHECK(row["particles"].get<int>() == 500);
  CHECK(row["kicks"].get<double>() > row["collisions"].get<double>());
  CHECK(row["T"].get<double>() > 0);
  CHECK(row["T_se"].get<double>() > 0);
  // Same seed, same numbers.
  const auto again = run_command(exe + small + " --format json");
  auto a = first_row(again.out), b = row;
  a.erase("seconds"), b.erase("seconds");
  CHECK(a == b);
}

// granular md --resume after a stop gives the uninterrupted numbers bit for bit.
TEST_CASE("granular md --resume after a stop: the uninterrupted numbers", "[cli][md][checkpoint]") {
  const auto full = run_command(exe + small + " --format json");
  REQUIRE(full.exit_code == 0);
  // Stopped in the middle of the transient (~1250 collisions; a stop there
  // once brought every particle to the stop time, a rounding step the
  // uninterrupted run does not take) and of the sampling.
  for (const char* stop : {"600", "2200"}) check_resume(small, small, stop, full.out);
}

// granular md --transient-kick-ratio: resumed in either part of the transient, bit for bit.
TEST_CASE("granular md --transient-kick-ratio: resumed in either part", "[cli][md][checkpoint][ratio]") {
  // 5,000 collisions of transient: up to 3,750 at R = 1, then 1,250 at R = 10.
  const std::string run =
      " md --particles 500 --nu 0.1 --e 0.7 --snapshots 4 --interval 2 --transient 20 --seed 3";
  const std::string coarse = " --transient-kick-ratio 1 --transient-settle 5";
  const auto full = run_command(exe + run + coarse + " --format json");
  REQUIRE(full.exit_code == 0);
  const auto plain = run_command(exe + run + " --format json");
  REQUIRE(plain.exit_code == 0);
  // Fewer kicks than the plain run: 3,750 collisions at 2 kicks per collision instead of 20.
  CHECK(first_row(full.out)["kicks"].get<double>() < first_row(plain.out)["kicks"].get<double>() - 50000);
  // The checkpoint carries the coarse transient: the resume does not repeat it.
  for (const char* stop : {"2000", "4500"}) check_resume(run + coarse, run, stop, full.out);
}

TEST_CASE("granular md --xyz writes extended XYZ frames", "[cli][md][xyz]") {
  const std::string path = tmp("frames.xyz");
  const auto r = run_command(exe + small + " --xyz " + path);
  REQUIRE(r.exit_code == 0);
  const std::string text = slurp(path);
  std::remove(path.c_str());
  CHECK(count_lines(text) == 4 * (500 + 2));
  std::istringstream is(text);
  std::string n, comment, atom;
  std::getline(is, n);
  std::getline(is, comment);
  std::getline(is, atom);
  CHECK(n == "500");
  CHECK_THAT(comment, Contains("Lattice=\"") &&
                          Contains("Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1") &&
                          Contains("pbc=\"T T T\""));
  std::istringstream as(atom);
  std::string species;
  double v[7];
  as >> species >> v[0] >> v[1] >> v[2] >> v[3] >> v[4] >> v[5] >> v[6];
  CHECK(species == "A");
  CHECK(v[6] == 0.5);
}

// --collapse-ratio reaches the engine: a limit below 1 stops every run at its first window of N
// collisions (they run at about Enskog's rate, not a tenth of it), naming the limit; 0 turns the
// detector off and the same run finishes.
TEST_CASE("granular md --collapse-ratio sets the inelastic-collapse detector", "[cli][md][errors]") {
  const auto stopped = run_command(exe + small + " --collapse-ratio 0.1");
  CHECK(stopped.exit_code == 1);
  CHECK(stopped.out.empty());
  CHECK_THAT(stopped.err, Contains("inelastic collapse") && Contains("collapse_ratio = 0.1"));
  CHECK(run_command(exe + small + " --collapse-ratio 0 --format csv").exit_code == 0);
}

TEST_CASE("granular md: bad input gives one line on stderr and exit code 2", "[cli][md][errors]") {
  const char* bad[] = {
      " md --particles 500 --nu 0.1 --e 1.5",
      " md --particles 500 --nu 0.9",
      " md --particles 500",
      " md --nu 0.1",
      " md --particles 500 --nu 0.1 --box 20",
      " md --particles 500 --nu 0.1 --e 1",
      " md --particles 500 --nu 0.1 --forcing 0 --e 0.5",
      " md --particles 500 --nu 0.55 --lattice sc",
      " md --particles 500 --nu 0.1 --kick-scheme bogus",
      " md --particles 500 --nu 0.1 --snapshots 1",
      " md --particles 500 --nu 0.1 --resume",
      " md --particles 500 --nu 0.1 --format xml",
      " md --particles 500 --nu 0.1 --collapse-ratio -1",
      " md --particles 500 --nu 0.1 --transient-kick-ratio -1",
      " md --particles 500 --nu 0.1 --transient-kick-ratio 2 --kick-interval 0.1",
      " md --particles 500 --nu 0.1 --transient-kick-ratio 2 --e 1 --run-time 5",
      " md --particles 500 --nu 0.1 --transient-kick-ratio 2 --transient-settle -1",
  };
  for (const auto& args : bad) GRANULAR_CHECK_USAGE_ERROR(exe + args);
  CHECK_THAT(run_command(exe + " md --particles 500 --nu 0.1 --e 1").err, Contains("no steady state"));
  CHECK_THAT(run_command(exe + " md --particles 500 --nu 0.1 --collapse-ratio -1").err,
             Contains("collapse_ratio"));
  const auto h = run_command(exe + " md --help");
  CHECK(h.exit_code == 0);
  CHECK_THAT(h.out,
             Contains("--kick-interval") && Contains("--checkpoint") && Contains("--xyz") && Contains("[t]"));
}

TEST_CASE("granular md stops on SIGINT with a checkpoint that resumes", "[cli][md][checkpoint]") {
  const std::string ck = tmp("sigint");
  // Snapshots far more than the test waits for: the signal always arrives mid-run.
  const std::string args =
      " md --particles 2000 --nu 0.1 --e 0.7 --transient 5 --interval 2 --snapshots 1000000 --seed 4"
      " --checkpoint " +
      ck;
  // The signal goes once snapshot 1 is on stderr, after the transient's ~5000 collisions
  // (issue 32.1: waiting for the transient's line let it arrive before the first collision).
  const auto r = signal_after_progress(exe + args + " --progress", "granular md: snapshot 1/", "INT");
  INFO(r.err);
  CHECK_THAT(r.out, Contains("code=3"));
  CHECK_THAT(r.err, Contains("stopped at t =") && Contains("--resume"));
  // The checkpoint is whole and loads; resuming with a signal again stops cleanly.
  // The first stop came before snapshot k + 1 (k the last one printed), so waiting for
  // snapshot k + 2 puts the second stop a whole interval (~2000 collisions) later.
  const auto last = r.err.rfind("granular md: snapshot ");
  REQUIRE(last != std::string::npos);
  const int k = std::stoi(r.err.substr(last + 22));
  const auto again = signal_after_progress(exe + args + " --resume --progress",
                                           "granular md: snapshot " + std::to_string(k + 2) + "/", "TERM");
  INFO(again.err);
  CHECK_THAT(again.out, Contains("code=3"));
  // It continued from the checkpoint: more collisions than at the first stop.
  auto collisions = [](const std::string& err) {
    const auto at = err.find(" after ");
    return at == std::string::npos ? 0.0 : std::stod(err.substr(at + 7));
  };
  CHECK(collisions(r.err) > 0);
  CHECK(collisions(again.err) > collisions(r.err));
  std::remove(ck.c_str());
}
