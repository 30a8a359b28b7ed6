// Regression tests of issue 17 (an adversarial pass over the command line):
// each case is a class of fault, tested with more than the one reproducer.
#include <unistd.h>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "csv_rows.hpp"
#include "run_command.hpp"
#include "scratch_dir.hpp"
#include "signal_after.hpp"

using Catch::Matchers::Contains;
using granular::test::count_lines;
using granular::test::run_command;
using granular::test::slurp;
namespace fs = std::filesystem;

namespace {
const std::string exe = GRANULAR_EXE;

fs::path fresh(const std::string& tag) { return granular::test::scratch_dir("rel", tag); }

// Instant methods (closed forms) on a small grid.
const std::string theory_only =
    " --set scene.methods=theory-hs,theory-mm --set scene.e=0.3,0.8 --set scene.nu=0.1";

void check_usage_error(const std::string& args, const std::string& expect = "") {
  const auto r = run_command(exe + " " + args);
  INFO("granular " << args << " -> exit " << r.exit_code << ", stderr: " << r.err);
  CHECK(r.exit_code == 2);
  CHECK(r.out.empty());
  CHECK(count_lines(r.err) == 1);
  if (!expect.empty()) CHECK_THAT(r.err, Contains(expect));
}
}  // namespace

// An empty method list is a usage error everywhere (issue 17.1).
TEST_CASE("An empty method list is a usage error everywhere (17.1)", "[cli][reliability]") {
  const fs::path dir = fresh("methods");
  const fs::path ini = fresh("methods_ini").string() + ".ini";
  std::ofstream(ini) << "[scene]\nmethods =\ne = 0.5\n";
  for (const std::string& c : std::vector<std::string>{
           "compare quick --set scene.methods=", "compare quick --set 'scene.methods= '",
           "sweep quick --set scene.methods= --out " + dir.string(),
           "reproduce --set scene.methods= --out " + dir.string(), "convergence quick --set scene.methods=",
           "scenes --show quick --set scene.methods=", "compare " + ini.string()})
    check_usage_error(c, "scene.methods");
  CHECK(!fs::exists(dir));  // reproduce left an empty fig-distribution/ before
  fs::remove(ini);
}

// Scene files: only regular files under the size cap, named causes (17.3, 17.21).
TEST_CASE("Scene files: regular, under the size cap (17.3, 17.21)", "[cli][reliability]") {
  check_usage_error("compare /dev/zero", "not a regular file");
  check_usage_error("compare /dev/null", "not a regular file");
  check_usage_error("compare /tmp", "not a regular file");
  const fs::path big = fresh("big").string() + ".ini";
  {
    std::ofstream f(big);
    f << "[scene]\n";
    f << std::string((1 << 20) + 10, '#') << "\n";
  }
  check_usage_error("compare " + big.string(), "larger than");
  fs::remove(big);
  // A section header with blanks is the section, with a line number on errors.
  const fs::path spaced = fresh("spaced").string() + ".ini";
  std::ofstream(spaced) << "[ scene ]\nmethods = theory-hs\ne = 0.5\nnu = 0.1\n[ md ]\nbogus = 1\n";
  check_usage_error("compare " + spaced.string(), spaced.string() + ":6: md.bogus");
  std::ofstream(spaced) << "[ scene ]\nmethods = theory-hs\ne = 0.5\nnu = 0.1\n";
  CHECK(run_command(exe + " compare " + spaced.string()).exit_code == 0);
  fs::remove(spaced);
}

// Text that is not UTF-8 is refused before anything runs (17.9).
TEST_CASE("Non-UTF-8 text is refused before anything runs (17.9)", "[cli][reliability]") {
  const fs::path dir = fresh("utf8");
  check_usage_error("compare quick" + theory_only +
                        " --set \"$(printf 'scene.description=caf\\351')\" --out " + dir.string(),
                    "UTF-8");
  check_usage_error(
      "compare quick" + theory_only + " --set \"$(printf 'scene.name=\\377\\376')\" --out " + dir.string(),
      "UTF-8");
  // Overlong and surrogate encodings too; valid multi-byte text is kept.
  check_usage_error("compare quick" + theory_only + " --set \"$(printf 'scene.name=\\300\\257')\"", "UTF-8");
  check_usage_error("compare quick" + theory_only + " --set \"$(printf 'scene.name=\\355\\240\\200')\"",
                    "UTF-8");
  const fs::path ini = fresh("utf8_ini").string() + ".ini";
  std::ofstream(ini) << "[scene]\nmethods = theory-hs\ndescription = na\xefve\ne = 0.5\nnu = 0.1\n";
  check_usage_error("compare " + ini.string(), ini.string() + ":3");
  const fs::path bad_name =
      fs::temp_directory_path() / ("granular_rel_\xe9_" + std::to_string(::getpid()) + ".ini");
  std::ofstream(bad_name) << "[scene]\nmethods = theory-hs\ne = 0.5\nnu = 0.1\n";
  check_usage_error("compare '" + bad_name.string() + "'", "file name is not valid UTF-8");
  CHECK(!fs::exists(dir));
  const auto ok = run_command(exe + " compare quick" + theory_only +
                              " --set 'scene.description=café ∂' --out " + dir.string());
  CHECK(ok.exit_code == 0);
  CHECK_THAT(slurp((dir / "run.json").string()), Contains("café ∂"));
  fs::remove(ini);
  fs::remove(bad_name);
  fs::remove_all(dir);
}

// Unwritable output places are refused before any computation (17.13).
TEST_CASE("Unwritable outputs are refused before computing (17.13)", "[cli][reliability]") {
  const fs::path file = fresh("regular");
  std::ofstream(file) << "x";
  for (const std::string& out :
       std::vector<std::string>{std::string("/dev/null"), file.string(), std::string("/proc/granular_out")}) {
    check_usage_error("compare quick" + theory_only + " --out " + out, "--out");
    check_usage_error("sweep quick" + theory_only + " --out " + out, "--out");
    check_usage_error("reproduce --out " + out, "--out");
    check_usage_error("md --particles 100 --nu 0.1 --snapshots 2 --checkpoint " + out + "/ck",
                      "--checkpoint");
    check_usage_error("md --particles 100 --nu 0.1 --snapshots 2 --xyz " + out + "/x.xyz", "--xyz");
  }
  fs::remove(file);
}

// md leaves no temporaries and refuses what it cannot honour (17.14, 17.15).
TEST_CASE("md leaves no temporaries, refuses the impossible (17.15)", "[cli][reliability]") {
  const fs::path dir = fresh("md_tmp");
  fs::create_directories(dir);
  // A directory as --checkpoint is refused up front, not after a run.
  check_usage_error("md --particles 100 --nu 0.1 --snapshots 2 --checkpoint " + dir.string(),
                    "is a directory");
  check_usage_error("md --particles 100 --nu 0.1 --snapshots 2 --xyz " + dir.string(), "is a directory");
  // SIGINT without --checkpoint: the partial XYZ file is removed, exit 130 (issue 32.3).
  const std::string xyz = (dir / "x.xyz").string();
  // The signal goes once the run prints progress (not after a sleep, which flakes under load).
  const auto r = granular::test::signal_after_progress(
      exe + " md --particles 500 --nu 0.1 --snapshots 100000 --progress --xyz " + xyz, "transient", "INT");
  CHECK_THAT(r.out, Contains("code=130"));
  CHECK(!fs::exists(xyz + ".tmp"));
  CHECK(!fs::exists(xyz));
  // --xyz added at --resume would lack the frames already taken: refused.
  const std::string ck = (dir / "ck").string();
  const auto first = run_command(exe + " md --particles 200 --nu 0.1 --snapshots 6 --checkpoint " + ck +
                                 " --max-collisions 6000");
  REQUIRE(first.exit_code == 3);
  check_usage_error("md --checkpoint " + ck + " --resume --snapshots 6 --xyz " + xyz, "--xyz");
  CHECK(!fs::exists(xyz + ".tmp"));
  CHECK(run_command(exe + " md --checkpoint " + ck + " --resume --snapshots 6").exit_code == 0);
  // And the reverse: a run that wrote XYZ frames needs the file again (a new
  // run, so the finished run's checkpoint goes first: issue 32.25).
  fs::remove(ck);
  const auto with_xyz = run_command(exe + " md --particles 200 --nu 0.1 --snapshots 6 --checkpoint " + ck +
                                    " --max-collisions 6000 --xyz " + xyz);
  REQUIRE(with_xyz.exit_code == 3);
  check_usage_error("md --checkpoint " + ck + " --resume --snapshots 6", "--xyz");
  const auto resumed = run_command(exe + " md --checkpoint " + ck + " --resume --snapshots 6 --xyz " + xyz);
  CHECK(resumed.exit_code == 0);
  int frames = 0;
  std::ifstream f(xyz);
  for (std::string line; std::getline(f, line);) frames += line.rfind("Lattice=", 0) == 0;
  CHECK(frames == 6);
  for (const auto& e : fs::directory_iterator(dir)) CHECK(e.path().extension() != ".tmp");
  fs::remove_all(dir);
}

// A checkpoint that cannot be written leaves nothing and says why (17.14, full disk).
TEST_CASE("An unwritable checkpoint leaves nothing, says why (17.14)", "[cli][reliability]") {
  // A full disk, without filling one: the checkpoint's temporary name is a
  // symbolic link to /dev/full, where every write fails with ENOSPC.
  REQUIRE(fs::exists("/dev/full"));  // Linux provides it
  const fs::path dir = fresh("md_full");
  fs::create_directories(dir);
  const fs::path ck = dir / "ck", tmp = dir / "ck.tmp";
  fs::create_symlink("/dev/full", tmp);
  const auto r = run_command(exe + " md --particles 200 --nu 0.1 --snapshots 2 --checkpoint " + ck.string());
  INFO(r.err);
  CHECK(r.exit_code != 0);
  CHECK_THAT(r.err, Contains("cannot write checkpoint") && Contains("No space left on device"));
  CHECK(count_lines(r.err) == 1);
  CHECK(!fs::exists(fs::symlink_status(tmp)));  // the partial temporary is removed
  CHECK(!fs::exists(ck));
  fs::remove_all(dir);
}

TEST_CASE("Range checks come first and name the value (17.17)", "[cli][reliability]") {
  for (const char* e : {"nan", "1.1", "-0.5", "inf"})
    check_usage_error(std::string("md --particles 100 --nu 0.1 --e ") + e, std::string("= ") + e);
  for (const char* F : {"-1", "nan", "1e300"})
    check_usage_error(std::string("md --particles 100 --nu 0.1 --forcing ") + F, "forcing =");
  for (const char* e : {"nan", "1.1"}) check_usage_error(std::string("dsmc --e ") + e, e);
  // The physics messages remain for valid values.
  check_usage_error("md --particles 100 --nu 0.1 --e 1", "no steady state");
  check_usage_error("md --particles 100 --nu 0.1 --forcing 0", "no steady state");
}

TEST_CASE("Unsigned values are parsed strictly everywhere (17.18)", "[cli][reliability]") {
  for (const std::string& c : std::vector<std::string>{
           "md --particles 100 --nu 0.1 --seed -1", "md --particles -100 --nu 0.1",
           "md --particles 100 --nu 0.1 --max-collisions -5",
           "md --particles 100 --nu 0.1 --kicked-particles -2",
           "md --particles 100 --nu 0.1 --seed 18446744073709551616", "convergence --point -1",
           "convergence --point +1", "dsmc --seed -1", "dsmc --particles -5", "dsmc --snapshots +3"})
    check_usage_error(c);
  check_usage_error("convergence --point -1", "'-1' is not a non-negative integer");
}

TEST_CASE("theory validates every option given, used or not (17.19)", "[cli][reliability]") {
  for (const std::string& c :
       std::vector<std::string>{"--rtol nan", "--rtol 0", "--rtol -1", "--atol inf", "--max-steps -1",
                                "--max-steps 0", "--t-end nan", "--T0 -1 --integrator cvode", "--t-end 0"})
    check_usage_error("theory --model hs " + c);
  CHECK(run_command(exe + " theory --model hs --rtol 1e-8 --e 0.5").exit_code == 0);
}

TEST_CASE("Small ones (17.22)", "[cli][reliability]") {
  // Integers are printed as integers in range errors.
  check_usage_error("compare quick --set md.particles=100000001", "100000001 is outside [2, 100000000]");
  check_usage_error("compare quick --set sampling.snapshots=0", "0 is outside [2, 100000]");
  check_usage_error("scenes --show ''", "--show");
  // Snapshot times that double precision cannot resolve, and sizes beyond the machine.
  check_usage_error("dsmc --interval 1e-300", "interval");
  check_usage_error("dsmc --snapshots 4000000000", "bytes");
  check_usage_error("dsmc --particles 2000000000", "bytes");
  check_usage_error("md --particles 2000000000 --nu 0.1", "bytes");
  // md --forcing 1e300 gave T_se = inf: refused.
  check_usage_error("md --particles 100 --nu 0.1 --forcing 1e300", "forcing");
  // dsmc on SIGTERM (and SIGINT) exits 130 as documented, not 143, once its
  // engine has stopped at the stop flag: it says where, and prints no result
  // (the snapshots taken are not the run asked for). The signal goes once a
  // snapshot's progress line has appeared (not after a sleep).
  for (const char* sig : {"TERM", "INT"}) {
    const auto r = granular::test::signal_after_progress(
        exe + " dsmc --particles 2000 --snapshots 1000000 --progress", "granular dsmc: snapshot 1/", sig);
    INFO(sig << ": " << r.err);
    CHECK_THAT(r.out, Contains("code=130"));
    CHECK(count_lines(r.out) == 1);  // the exit code only: no table
    CHECK_THAT(r.err, Contains("granular dsmc: stopped at t = "));
    CHECK_THAT(r.err, Contains("of 1000000 snapshots); no result printed"));
  }
}

// DSMC refuses a gas without a steady state or a time scale (17.2, 17.5).
TEST_CASE("DSMC without steady state or time scale refused (17.2, 5)", "[cli][reliability]") {
  for (const std::string& c : std::vector<std::string>{
           "--kernel mm --particles 500 --snapshots 3 --forcing 1e300",
           "--kernel mm --particles 500 --snapshots 3 --forcing 1e-300",
           "--kernel mm --particles 500 --snapshots 3 --nu 1e-300", "--kernel hs --forcing 1e-300",
           "--kernel hs --nu 1e-300", "--kernel mm --T0 1e300 --forcing 0 --e 1", "--e 0.5 --forcing 0",
           "--kernel mm --e 0.99 --forcing 0", "--interval 1e300", "--transient 1e300"})
    check_usage_error("dsmc " + c);
  check_usage_error("compare quick --set forcing.F=1e300 --set scene.methods=dsmc-mm", "dsmc-mm");
  check_usage_error("compare quick --set forcing.F=1e-300 --set scene.methods=dsmc-hs", "dsmc-hs");
}

TEST_CASE("merge and plot name damaged inputs (17.11, 17.12)", "[cli][reliability]") {
  const fs::path dir = fresh("merge");
  REQUIRE(run_command(exe + " sweep quick" + theory_only + " --out " + dir.string()).exit_code == 0);
  const std::string record = (dir / "sweep.json").string();
  const std::string good = slurp(record);
  for (const std::string& damage :
       std::vector<std::string>{std::string(), std::string("{\"scene_text\": 3}"), std::string("[1,2"),
                                good.substr(0, good.size() / 2), std::string("\xff\xfe")}) {
    std::ofstream(record, std::ios::trunc) << damage;
    check_usage_error("merge " + dir.string(), record);
  }
  std::ofstream(record, std::ios::trunc) << good;
  REQUIRE(run_command(exe + " merge " + dir.string() + " --out " + dir.string()).exit_code == 0);
  // plot on garbage tables: one line naming the file, exit 2.
  const std::string csv = (dir / "comparison.csv").string();
  for (const std::string& garbage : std::vector<std::string>{
           std::string("\x01\x02\n,,,\n\"\n"), std::string("e,nu\n1,2,3,4\n"), std::string(),
           std::string("# units: x\na2_theory_hs,e,nu\n\"unterminated\n")}) {
    std::ofstream(csv, std::ios::trunc) << garbage;
    const auto r = run_command(exe + " plot " + dir.string());
    INFO(r.err);
    CHECK(r.exit_code == 2);
    CHECK(count_lines(r.err) == 1);
    CHECK_THAT(r.err, Contains("comparison.csv"));
  }
  fs::remove_all(dir);
}

TEST_CASE("An interrupt counts only finished tasks (17.20)", "[cli][reliability]") {
  const fs::path dir = fresh("interrupt");
  // theory-hs finishes at once; md runs for minutes.
  // The signal goes once the first task's progress line is out (theory-hs done, md running).
  const auto r = granular::test::signal_after_progress(
      exe +
          " compare quick --set scene.methods=theory-hs,md --set scene.e=0.5 --set scene.nu=0.1"
          " --set md.particles=500 --set sampling.snapshots=100000 --jobs 1 --progress --out " +
          dir.string(),
      "granular: [", "INT");
  INFO(r.err);
  CHECK_THAT(r.out, Contains("code=130"));
  CHECK_THAT(r.err, Contains("1 of 2 tasks finished") && Contains((dir / "points").string()));
  // Without --progress there is no line to wait for: the signal goes once the process
  // catches SIGINT (issue 32.1: a fixed sleep raced the handler's installation).
  const auto none = granular::test::signal_when_caught(
      exe +
          " compare quick --set scene.methods=md --set scene.e=0.5 --set scene.nu=0.1"
          " --set md.particles=500 --set sampling.snapshots=100000 --jobs 1 --out " +
          (dir / "other").string(),
      "INT");
  INFO(none.err);
  CHECK_THAT(none.out, Contains("code=130"));
  CHECK_THAT(none.err, Contains("0 of 1 tasks finished"));
  CHECK_THAT(none.err, !Contains("kept in"));
  fs::remove_all(dir);
}

TEST_CASE("Concurrent shards into one directory lose nothing (17.16)", "[cli][reliability]") {
  // Three shards of a scene start together into one --out, then merge; three
  // times over the same directory (reruns skip and rewrite nothing), once into
  // a fresh one. DSMC tasks of 0.1 - 0.3 s keep temporaries in flight while
  // the other shards start and write.
  const std::string scene =
      " quick --set scene.methods=theory-hs,dsmc-hs --set scene.e=0.2,0.4,0.6,0.8"
      " --set scene.nu=0.05,0.2 --set dsmc.particles=2000 --set sampling.snapshots=4"
      " --set sampling.transient=5 --jobs 2";
  for (int trial = 0; trial < 4; ++trial) {
    const fs::path dir = fresh("shards" + std::to_string(trial < 3 ? 0 : 1));
    if (trial == 0 || trial == 3) fs::remove_all(dir);
    std::string cmd = "(";
    for (int i = 1; i <= 3; ++i)
      cmd += " " + exe + " sweep" + scene + " --shard " + std::to_string(i) + "/3 --out " + dir.string() +
             " >/dev/null 2>>" + dir.string() + ".err & p" + std::to_string(i) + "=$!;";
    cmd += " s=0; for p in $p1 $p2 $p3; do wait $p || s=1; done; exit $s )";
    const auto r = run_command(cmd);
    INFO("trial " << trial << ": " << slurp(dir.string() + ".err"));
    CHECK(r.exit_code == 0);
    const auto m = run_command(exe + " merge " + dir.string() + " --format csv");
    INFO(m.err);
    CHECK(m.exit_code == 0);
    CHECK(granular::test::csv_rows(m.out).size() == 1 + 8);
    for (const auto& f : fs::directory_iterator(dir / "points"))
      CHECK(f.path().filename().string().rfind(".tmp-", 0) != 0);
    fs::remove(dir.string() + ".err");
  }
  fs::remove_all(fresh("shards0"));
  fs::remove_all(fresh("shards1"));
}

TEST_CASE("A run without a steady state exits 3 with one line (17.4)", "[cli][reliability]") {
  // The TC model with tc far above the collision time: T grows without bound.
  const auto r = run_command(exe + " md --particles 500 --nu 0.2 --e 0.5 --tc 0.1 --snapshots 10");
  INFO(r.err);
  CHECK(r.exit_code == 3);
  CHECK(r.out.empty());
  CHECK(count_lines(r.err) == 1);
  CHECK_THAT(r.err, Contains("no steady state"));
  // The same in a scene: the task fails with exit 3.
  const auto s = run_command(exe +
                             " compare quick --set scene.methods=md --set scene.e=0.5 --set scene.nu=0.2"
                             " --set md.particles=500 --set md.tc=0.5 --set sampling.snapshots=20");
  INFO(s.err);
  CHECK(s.exit_code == 3);
  CHECK_THAT(s.err, Contains("no steady state"));
}
