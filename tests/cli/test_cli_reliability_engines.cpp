// Regression tests of issue 32 (a second adversarial pass, the md and dsmc
// command lines and the writes by rename): each case is a class of fault,
// tested with the reproducers and more. Helpers as in
// test_cli_reliability.cpp.
#include <sys/stat.h>
#include <unistd.h>
#include <catch2/catch.hpp>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "granular/dsmc/gas.hpp"
#include "granular/md/simulation.hpp"
#include "run_command.hpp"
#include "scratch_dir.hpp"

using Catch::Matchers::Contains;
using granular::test::count_lines;
using granular::test::run_command;
using granular::test::slurp;
namespace fs = std::filesystem;

namespace {
const std::string exe = GRANULAR_EXE;

fs::path fresh(const std::string& tag) { return granular::test::scratch_dir("rel32", tag, true); }

void check_usage_error(const std::string& args, const std::string& expect = "") {
  const auto r = run_command(exe + " " + args);
  INFO("granular " << args << " -> exit " << r.exit_code << ", stderr: " << r.err);
  CHECK(r.exit_code == 2);
  CHECK(r.out.empty());
  CHECK(count_lines(r.err) == 1);
  if (!expect.empty()) CHECK_THAT(r.err, Contains(expect));
}

const std::string md_small = "md --particles 200 --nu 0.1 --e 0.5 --snapshots 2 --interval 2 --transient 5";
}  // namespace

// Kick ratios outside [1, 1e6] never reach md (32.2, 32.12)
TEST_CASE("Kick ratios out of range never reach md", "[cli][reliability32]") {
  // The reproducers: 5e-324 crashed, 1e-100 corrupted the state,
  // 0.01 gave T = 70 +- 73 from two kicks, 1e-300 no kick at all.
  const std::string md = "md --particles 2000 --nu 0.1 --e 0.5 --snapshots 10 --interval 5";
  for (const char* R : {"5e-324", "1e-100", "1e-15", "0.01", "0.5", "1e-300"}) {
    check_usage_error(md + " --transient-kick-ratio " + R, "--transient-kick-ratio");
    check_usage_error(md + " --kick-ratio " + R, "--kick-ratio");
    check_usage_error(std::string("compare quick --set scene.methods=md --set md.kick_ratio=") + R,
                      "md.kick_ratio");
    check_usage_error(std::string("compare quick --set scene.methods=md --set md.transient_kick_ratio=") + R,
                      "md.transient_kick_ratio");
  }
  check_usage_error(md + " --kick-ratio 2e6", "--kick-ratio");
  // The engine itself (the one place Python's set_kick_frequency_ratio and
  // Simulation(kick_frequency_ratio=...) pass through).
  granular::md::Params p{.particles = 256, .volume_fraction = 0.1, .restitution = 0.5, .forcing = 1};
  p.kick_frequency_ratio = 0.5;
  CHECK_THROWS_AS(granular::md::validate(p), granular::md::ParameterError);
  p.kick_frequency_ratio = 10;
  granular::md::Simulation sim(p);
  for (double R : {5e-324, 1e-100, 0.99, 1e300})
    CHECK_THROWS_WITH(sim.set_kick_frequency_ratio(R),
                      Contains("kick_frequency_ratio") && Contains("[1, 1e6]"));
  CHECK(sim.params().kick_frequency_ratio == 10);  // unchanged by the refusals
  CHECK_NOTHROW(sim.set_kick_frequency_ratio(1));
}

// DSMC's kick ratio has md's bounds and a cost bound (32.6, 32.12)
TEST_CASE("DSMC kick ratio: md's bounds, a cost bound", "[cli][reliability32]") {
  check_usage_error("dsmc --particles 5000 --forcing-scheme sync --kick-ratio 1e300", "kick_ratio = 1e+300");
  check_usage_error("dsmc --forcing-scheme pairs --kick-ratio 2e6", "[1, 1e6]");
  for (const char* R : {"0.01", "1e-300"})
    check_usage_error(std::string("dsmc --forcing-scheme sync --kick-ratio ") + R, "[1, 1e6]");
  // Within [1, 1e6] but 2.6e12 particle kicks (N R (transient + S X)):
  // refused with the largest R this run may have.
  check_usage_error("dsmc --particles 5000 --forcing-scheme sync --kick-ratio 1e6", "at most 1e12");
  granular::dsmc::Params p;
  p.forcing_scheme = granular::dsmc::ForcingScheme::Synchronous;
  p.kick_ratio = 1e12;  // Python's Gas(forcing_scheme='sync', kick_ratio=1e12)
  CHECK_THROWS_AS(granular::dsmc::validate(p), granular::dsmc::ParameterError);
  p.kick_ratio = 1;
  CHECK_NOTHROW(granular::dsmc::validate(p));
}

// DSMC's kick loops read the stop flag inside a burst of kicks (32.6)
TEST_CASE("DSMC kick loops read the stop flag in a burst", "[reliability32]") {
  // The flag is raised before the call, so that nothing races: the gas must
  // stop within the 8 N particle kicks between two reads of it (plus the
  // step under way), not at the next majorant refresh, which at R = 1e5 is
  // ~R/4 = 25000 synchronous steps (5e7 particle kicks) away.
  for (const auto kernel : {granular::dsmc::Kernel::HardSpheres, granular::dsmc::Kernel::PseudoMaxwell}) {
    for (const std::uint64_t nk : {std::uint64_t{0}, std::uint64_t{500}}) {
      granular::dsmc::Params p;
      p.particles = 2000;
      p.kernel = kernel;
      p.forcing_scheme = granular::dsmc::ForcingScheme::Synchronous;
      p.kick_ratio = 1e5;
      p.kicked_particles = nk;
      p.snapshots = 2;
      p.transient = 1;
      p.interval = 1;
      granular::dsmc::Gas gas(p);
      volatile std::sig_atomic_t flag = 1;
      gas.set_stop_flag(&flag);
      const double t_end = 0.2 * gas.collision_time();  // a refresh (N/8 candidates) later
      gas.advance_to(t_end);
      INFO("kernel " << granular::dsmc::kernel_name(kernel) << ", kicked particles " << nk);
      CHECK(gas.interrupted());
      CHECK(gas.time() < t_end);
      const granular::dsmc::Snapshot s = gas.snapshot();
      CHECK(s.kicks <= 9 * p.particles);
      CHECK(std::isfinite(s.temperature));
      CHECK(s.temperature > 0);
      // Cleared, the run goes on to the end.
      flag = 0;
      gas.advance_to(t_end);
      CHECK(!gas.interrupted());
      CHECK(gas.time() == t_end);
    }
  }
}

// md refuses a run of absurd cost with its estimate (32.10)
TEST_CASE("md refuses a run of absurd cost", "[cli][reliability32]") {
  // --kick-ratio 1e6: 1.1e12 events (54 h); --nu 1e-9: 1e5 cell crossings per
  // collision, 4e11 events (21 h).
  check_usage_error("md --particles 2000 --nu 0.1 --e 0.5 --kick-ratio 1e6", "--max-events");
  check_usage_error("md --particles 2000 --nu 1e-9 --e 0.5", "--max-events");
  check_usage_error("md --particles 2000 --nu 1e-9 --e 0.5", "a larger --nu");
  // A coarse transient above the run's own ratio only costs more.
  check_usage_error("md --particles 2000 --nu 0.1 --e 0.5 --transient-kick-ratio 1e6",
                    "[1, --kick-ratio = 10]");
  // The bound is the option's: a small run under a small bound is refused,
  // and runs under it.
  check_usage_error(md_small + " --max-events 1e4", "estimated cost");
  check_usage_error(md_small + " --max-events -1", "--max-events");
  CHECK(run_command(exe + " " + md_small + " --max-events 1e8").exit_code == 0);
  CHECK_THAT(run_command(exe + " md --help").out, Contains("--max-events") && Contains("hours"));
}

// Writes by rename go through links and never replace FIFOs (32.23)
TEST_CASE("Writes follow links, never replace FIFOs", "[cli][reliability32]") {
  const fs::path dir = fresh("rename");
  const fs::path fifo = dir / "fifo";
  REQUIRE(::mkfifo(fifo.c_str(), 0644) == 0);
  // Every output path: md's --checkpoint and --xyz, tail's --bins and
  // --local, refused up front (exit 2, the FIFO left as it was).
  check_usage_error(md_small + " --checkpoint " + fifo.string(), "--checkpoint");
  check_usage_error(md_small + " --xyz " + fifo.string(), "not a regular file");
  const std::string tail = "tail --particles 2000 --samples 1e4 --batches 2";
  check_usage_error(tail + " --bins " + fifo.string(), "--bins");
  check_usage_error(tail + " --local " + fifo.string(), "--local");
  // A link to a FIFO is a FIFO.
  const fs::path to_fifo = dir / "to_fifo";
  fs::create_symlink(fifo, to_fifo);
  check_usage_error(md_small + " --checkpoint " + to_fifo.string(), "not a regular file");
  CHECK(fs::is_fifo(fs::symlink_status(fifo)));
  // compare's --out files (the shared writer): comparison.csv as a FIFO is
  // refused, the FIFO stays.
  const fs::path out = dir / "out";
  fs::create_directories(out);
  REQUIRE(::mkfifo((out / "comparison.csv").c_str(), 0644) == 0);
  const auto c =
      run_command(exe +
                  " compare quick --set scene.methods=theory-hs --set scene.e=0.5 --set scene.nu=0.1"
                  " --out " +
                  out.string());
  INFO(c.err);
  CHECK(c.exit_code != 0);
  CHECK_THAT(c.err, Contains("not a regular file"));
  CHECK(fs::is_fifo(fs::symlink_status(out / "comparison.csv")));
  // Links to regular files (or to nothing) are written through: the link
  // stays a link, the data land in its target (in another directory).
  const fs::path elsewhere = dir / "elsewhere";
  fs::create_directories(elsewhere);
  const fs::path ck_link = dir / "ck", ck_target = elsewhere / "ck.bin";
  fs::create_symlink(ck_target, ck_link);  // dangling until the first write
  const fs::path xyz_link = dir / "x.xyz", xyz_target = elsewhere / "x.xyz";
  std::ofstream(xyz_target) << "old\n";
  fs::create_symlink(xyz_target, xyz_link);
  const auto r =
      run_command(exe + " " + md_small + " --checkpoint " + ck_link.string() + " --xyz " + xyz_link.string());
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(fs::is_symlink(fs::symlink_status(ck_link)));
  CHECK(fs::is_regular_file(fs::symlink_status(ck_target)));
  CHECK(fs::file_size(ck_target) > 0);
  CHECK(fs::is_symlink(fs::symlink_status(xyz_link)));
  CHECK_THAT(slurp(xyz_target.string()), Contains("Lattice="));
  CHECK(!fs::exists(xyz_target.string() + ".tmp"));
  // A checkpoint written through a link resumes (it is whole).
  const fs::path ck2_link = dir / "ck2";
  fs::create_symlink(elsewhere / "ck2.bin", ck2_link);
  REQUIRE(run_command(exe + " " + md_small + " --checkpoint " + ck2_link.string()).exit_code == 0);
  CHECK(run_command(exe + " md --snapshots 2 --checkpoint " + ck2_link.string() + " --resume").exit_code ==
        0);
  CHECK(fs::is_symlink(fs::symlink_status(ck2_link)));
  // tail's --bins through a link, too.
  const fs::path bins_link = dir / "bins.csv", bins_target = elsewhere / "bins.csv";
  fs::create_symlink(bins_target, bins_link);
  REQUIRE(run_command(exe + " " + tail + " --bins " + bins_link.string()).exit_code == 0);
  CHECK(fs::is_symlink(fs::symlink_status(bins_link)));
  CHECK(fs::file_size(bins_target) > 0);
  fs::remove_all(dir);
}

// md --checkpoint refuses an existing file without --resume (32.25)
TEST_CASE("md checkpoint: existing file needs resume", "[cli][reliability32]") {
  const fs::path dir = fresh("existing");
  const fs::path ck = dir / "ck";
  std::ofstream(ck) << "another run's checkpoint";
  check_usage_error(md_small + " --checkpoint " + ck.string(), ck.string());
  check_usage_error(md_small + " --checkpoint " + ck.string(), "pass --resume");
  CHECK(slurp(ck.string()) == "another run's checkpoint");  // untouched
  // Removed, a new run writes it; then it is refused again, and resumes.
  fs::remove(ck);
  REQUIRE(run_command(exe + " " + md_small + " --checkpoint " + ck.string()).exit_code == 0);
  check_usage_error(md_small + " --checkpoint " + ck.string(), "exists");
  CHECK(run_command(exe + " md --snapshots 2 --checkpoint " + ck.string() + " --resume").exit_code == 0);
  CHECK_THAT(run_command(exe + " md --help").out, Contains("refused unless --resume"));
  fs::remove_all(dir);
}

// --kicked-particles: 0 is all particles, a subset needs sync, everywhere (32.29)
TEST_CASE("kicked particles: 0 is all, subset needs sync", "[cli][reliability32]") {
  // 0 is the default, "all particles": accepted by md, dsmc and Python's
  // kicked_particles alike, and the same run bit for bit (but the seconds).
  const std::string dsmc = "dsmc --particles 1000 --snapshots 3 --interval 2 --transient 2 --format csv";
  const auto cut_cpu = [](const std::string& csv) {
    // The cpu column (last) differs from run to run: compare the rest.
    std::string s;
    std::istringstream is(csv);
    for (std::string line; std::getline(is, line);) s += line.substr(0, line.rfind(',')) + "\n";
    return s;
  };
  for (const char* scheme : {"exact", "sync", "pairs"}) {
    const auto with = run_command(exe + " " + dsmc + " --forcing-scheme " + scheme + " --kicked-particles 0");
    const auto without = run_command(exe + " " + dsmc + " --forcing-scheme " + scheme);
    INFO(scheme << ": " << with.err);
    CHECK(with.exit_code == 0);
    CHECK(cut_cpu(with.out) == cut_cpu(without.out));
  }
  CHECK(run_command(exe + " " + md_small + " --kick-scheme pairs --kicked-particles 0").exit_code == 0);
  // A subset: sync only, and the message says so (not "sync or pairs").
  for (const char* scheme : {"", " --forcing-scheme exact", " --forcing-scheme pairs"}) {
    check_usage_error(std::string("dsmc --kicked-particles 5") + scheme, "needs --forcing-scheme sync)");
    CHECK_THAT(run_command(exe + " dsmc --kicked-particles 5" + scheme).err, !Contains("or pairs"));
  }
  check_usage_error(md_small + " --kick-scheme pairs --kicked-particles 5", "needs --kick-scheme sync)");
  for (const char* nk : {"1", "201"}) {
    check_usage_error(md_small + " --kicked-particles " + nk, "is outside 0 (all particles) or [2, N = 200]");
    check_usage_error(std::string("dsmc --particles 200 --forcing-scheme sync --kicked-particles ") + nk,
                      "is outside 0 (all particles) or [2, N = 200]");
  }
  for (const char* cmd : {" md --help", " dsmc --help"})  // (the help wraps its lines: short pieces)
    CHECK_THAT(run_command(exe + cmd).out,
               Contains("NK in [2, N];") && Contains("sync only: kick NK random"));
}
