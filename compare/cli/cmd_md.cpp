// granular md: event-driven MD of the white-noise heated gas; Sonine
// statistics over snapshots (computed here, in compare/, never in md/).
#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "granular/compare/batch_means.hpp"
#include "granular/compare/io.hpp"
#include "granular/compare/runner.hpp"
#include "granular/compare/snapshot_phase.hpp"
#include "granular/compare/sonine_stats.hpp"
#include "granular/compare/steady_state.hpp"
#include "granular/compare/table.hpp"
#include "granular/compare/values.hpp"
#include "granular/md/simulation.hpp"

namespace granular::cli {

namespace po = boost::program_options;

namespace {

/// Sets the stop flag once the collision count reaches a limit.
struct CollisionLimit {
  std::uint64_t limit;
  std::uint64_t seen;
  void on_collision(const md::CollisionRecord&) {
    if (++seen >= limit) compare::request_stop();
  }
};

constexpr int n_obs = 7;  // T, nu_coll, a2..a5, pressure
constexpr int max_order = 5;

/// Run progress that a checkpoint carries besides the engine state: the
/// per-snapshot values (re-added in order on resume, so the batch means are
/// bit for bit those of an uninterrupted run).
struct Progress {
  int phase = 0;  // 0 transient, 1 sampling
  double t0 = 0, dt = 0;
  double step = 0;  // kick step for the snapshot offsets (compare/snapshot_phase.hpp); 0: none
  int done = 0;
  std::uint64_t xyz_bytes = 0;
  std::vector<double> values;  // n_obs per finished snapshot

  std::string encode() const {
    std::ostringstream os;
    os.precision(17);
    os << "md-progress 2 " << phase << ' ' << std::hexfloat << t0 << ' ' << dt << ' ' << step << ' '
       << std::dec << done << ' ' << xyz_bytes << ' ' << values.size();
    for (double v : values) os << ' ' << std::hexfloat << v;
    return os.str();
  }
  static Progress decode(const std::string& s) {
    std::istringstream is(s);
    std::string tag;
    int version = 0;
    Progress p;
    std::size_t n = 0;
    std::string t0, dt, step = "0";
    is >> tag >> version >> p.phase >> t0 >> dt;
    if (version == 2) is >> step;  // version 1 (no snapshot offsets) resumes without them
    is >> p.done >> p.xyz_bytes >> n;
    if (!is || tag != "md-progress" || (version != 1 && version != 2))
      throw std::runtime_error("checkpoint carries no md run progress");
    p.t0 = std::strtod(t0.c_str(), nullptr);
    p.dt = std::strtod(dt.c_str(), nullptr);
    p.step = std::strtod(step.c_str(), nullptr);
    p.values.resize(n);
    for (auto& v : p.values) {
      std::string x;
      is >> x;
      v = std::strtod(x.c_str(), nullptr);
    }
    if (!is) throw std::runtime_error("checkpoint run progress truncated");
    return p;
  }
};

void write_xyz_frame(std::ostream& os, const md::Snapshot& s) {
  char buf[256];
  os << s.particles << '\n';
  std::snprintf(
      buf, sizeof buf,
      "Lattice=\"%.17g 0 0 0 %.17g 0 0 0 %.17g\" Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1 "
      "pbc=\"T T T\" Time=%.17g\n",
      s.box, s.box, s.box, s.time);
  os << buf;
  for (std::size_t i = 0; i < s.particles; ++i) {
    const std::size_t k = i * s.stride;
    auto wrap = [&](double x) { return x - s.box * std::floor(x / s.box); };
    std::snprintf(buf, sizeof buf, "A %.10g %.10g %.10g %.10g %.10g %.10g 0.5\n", wrap(s.x[k]), wrap(s.y[k]),
                  wrap(s.z[k]), s.vx[k], s.vy[k], s.vz[k]);
    os << buf;
  }
}

}  // namespace

int md_command(const std::vector<std::string>& args, std::ostream& out) {
  double e = 0.9, nu = 0, box = 0, forcing = 1, interval = 10, transient = 50, kick_interval = 0, tc = 0,
         run_time = 0, kick_ratio = 10, collapse_ratio = 100;
  std::uint64_t particles = 0, seed = 1, max_collisions = 0, kicked = 0;
  int snapshots = 50;
  std::string format_text, checkpoint, xyz, scheme_text, lattice_text;
  po::options_description desc(
      "usage: granular md --particles N (--nu NU | --box L) [options]\n\n"
      "Event-driven MD of smooth inelastic hard spheres (sigma = m = 1) in a cubic periodic box,\n"
      "heated by white noise of strength F (a velocity component changes by sqrt(2 F dt) G(0,1)\n"
      "over dt). After a transient, S snapshots are taken X mean collision times apart; T,\n"
      "nu_coll, the virial pressure and a2..a5 (projection estimator, each snapshot's own T) are\n"
      "averaged over snapshots, with standard errors of the mean (_se) from batches of snapshots\n"
      "long enough to be independent (automated blocking, compare/batch_means.hpp).\n"
      "Units: sigma = m = 1, t the time unit of F. Defaults are shown as (=value).\n"
      "Exit code 3: stopped early (SIGINT/SIGTERM or --max-collisions), checkpoint written;\n"
      "--resume takes every engine parameter from the checkpoint. Exit code 3 also: no steady state\n"
      "(T changes by more than 10 % over the snapshots, a least-squares trend beyond its standard\n"
      "error; compare/steady_state.hpp; nothing printed).\n\noptions");
  desc.add_options()("help,h", "print this help and exit")(
      "e", po::value(&e)->default_value(0.9)->value_name("E"),
      "normal coefficient of restitution [1], in [0, 1]")("particles", po::value(&particles)->value_name("N"),
                                                          "number of particles N [1], >= 2 (required)")(
      "nu", po::value(&nu)->value_name("NU"),
      "volume fraction N pi/(6 L^3) [1], in (0, 0.74); or give --box")(
      "box", po::value(&box)->value_name("L"), "box side L [sigma]; or give --nu")(
      "forcing", po::value(&forcing)->default_value(1.0)->value_name("F"),
      "white-noise strength F [sigma^2/t^3], >= 0 (0: unforced; needs --run-time unless e = 1)")(
      "snapshots", po::value(&snapshots)->default_value(50)->value_name("S"),
      "number of snapshots [1], >= 2")(
      "interval", po::value(&interval)->default_value(10.0)->value_name("X"),
      "snapshot interval [mean collision times], > 0 (time = X / nu_coll measured over the transient)")(
      "transient", po::value(&transient)->default_value(50.0)->value_name("X"),
      "transient before the first snapshot [collisions per particle], >= 0")(
      "kick-interval", po::value(&kick_interval)->default_value(0.0)->value_name("X"),
      "mean kick interval per particle [t], >= 0 (0: automatic, 1/(R nu_coll), re-estimated as nu_coll "
      "changes)")("kick-ratio", po::value(&kick_ratio)->default_value(10.0)->value_name("R"),
                  "automatic kick interval: R kicks per mean collision time [1], > 0")(
      "kick-scheme", po::value(&scheme_text)->default_value("sync")->value_name("S"),
      "sync: every particle kicked at once, kick-interval apart, mean kick removed (unbiased a2 down to "
      "R = 1); pairs: random pairs kicked +w/-w at Poisson times (the reference study's scheme; a2 biased "
      "upwards ~ 1/R)")(
      "kicked-particles", po::value(&kicked)->default_value(0)->value_name("NK"),
      "sync only: kick NK random particles per step, steps kick-interval NK/N apart (the global time-stepped "
      "scheme), NK in [2, N]; 0: all particles")(
      "tc", po::value(&tc)->default_value(0.0)->value_name("X"),
      "TC model [t], >= 0: a collision is elastic when either particle collided less than tc ago (0: off)")(
      "collapse-ratio", po::value(&collapse_ratio)->default_value(100.0)->value_name("X"),
      "inelastic-collapse detector [1], >= 0: stop when the collision rate over a window of N collisions "
      "exceeds X times Enskog's rate (0: off). It only stops a run, never changes one; small boxes at low e "
      "have bursts that trip 100")(
      "run-time", po::value(&run_time)->default_value(0.0)->value_name("X"),
      "fixed run time [t], >= 0: no transient, snapshots evenly spaced to this time (required for e = 1 with "
      "forcing and for unforced e < 1, which have no steady state)")(
      "lattice", po::value(&lattice_text)->default_value("fcc")->value_name("L"),
      "initial lattice: fcc or sc")("seed", po::value(&seed)->default_value(1)->value_name("S"),
                                    "random seed [1]")(
      "checkpoint", po::value(&checkpoint)->value_name("FILE"),
      "write the whole state to FILE (atomically) after every snapshot and on SIGINT/SIGTERM")(
      "resume", "continue from --checkpoint FILE; gives the numbers of the uninterrupted run bit for bit")(
      "max-collisions", po::value(&max_collisions)->default_value(0)->value_name("C"),
      "stop as on SIGINT once C collisions in total have happened (with --checkpoint; 0: no limit)")(
      "xyz", po::value(&xyz)->value_name("FILE"), "write every snapshot to FILE as extended XYZ (OVITO)")(
      "format", po::value(&format_text)->default_value("table")->value_name("FMT"),
      "output format: table, csv or json")(
      "progress", "progress lines on stderr even when it is not a terminal (on a terminal always)");
  po::variables_map vm;
  if (parse_options(args, desc, vm, out)) return 0;
  const compare::Format format = compare::parse_format(format_text);
  const bool resume = vm.count("resume") > 0;
  if (resume && checkpoint.empty()) throw compare::UsageError("--resume needs --checkpoint FILE");
  if (max_collisions > 0 && checkpoint.empty())
    throw compare::UsageError("--max-collisions needs --checkpoint FILE");
  if (snapshots < 2)
    throw compare::UsageError("--snapshots = " + std::to_string(snapshots) + " is outside [2, inf)");
  if (!(interval > 0) || !std::isfinite(interval)) throw compare::UsageError("--interval must be > 0");
  if (!(transient >= 0) || !std::isfinite(transient)) throw compare::UsageError("--transient must be >= 0");
  if (!(run_time >= 0) || !std::isfinite(run_time)) throw compare::UsageError("--run-time must be >= 0");
  // Runs that cannot end are refused: the expected collisions, N/2 per mean
  // collision time, must fit the 64-bit counter (--interval 1e300 hung), and
  // kicks must not outnumber collisions by more than 1e6 per collision time.
  if (!(0.5 * double(particles) * (transient + snapshots * interval) < 4e18))
    throw compare::UsageError("--transient + --snapshots x --interval = " +
                              compare::format_double(transient + snapshots * interval) +
                              " collision times: the collisions would overflow the 64-bit counter");
  if (run_time > 1e12)
    throw compare::UsageError("--run-time = " + compare::format_double(run_time) +
                              " is outside [0, 1e12] (a practical limit: the run would not end)");
  if (!(kick_ratio > 0 && kick_ratio <= 1e6))
    throw compare::UsageError("--kick-ratio = " + compare::format_double(kick_ratio) +
                              " is outside (0, 1e6]");
  if (!(kick_interval == 0 || (kick_interval >= 1e-9 && std::isfinite(kick_interval))))
    throw compare::UsageError("--kick-interval = " + compare::format_double(kick_interval) +
                              " is outside [1e-9, inf) (or 0: automatic)");

  md::Params p;
  if (!resume) {
    if (!vm.count("particles")) throw compare::UsageError("--particles N is required");
    if (vm.count("nu") == vm.count("box")) throw compare::UsageError("give exactly one of --nu and --box");
    p.particles = particles;
    p.volume_fraction = nu;
    p.box = box;
    if (vm.count("box") && !(box > 0)) throw compare::UsageError("--box must be > 0");
    if (vm.count("nu") && !(nu > 0)) throw compare::UsageError("--nu must be in (0, 0.74)");
    p.restitution = e;
    p.forcing = forcing;
    p.kick_interval = kick_interval;
    p.kick_frequency_ratio = kick_ratio;
    if (scheme_text == "pairs")
      p.kick_scheme = md::KickScheme::RandomPairs;
    else if (scheme_text == "sync")
      p.kick_scheme = md::KickScheme::Synchronous;
    else
      throw compare::UsageError("--kick-scheme = " + scheme_text + " is not one of pairs, sync");
    p.kicked_particles = kicked;
    if (lattice_text == "fcc")
      p.lattice = md::Lattice::Fcc;
    else if (lattice_text == "sc")
      p.lattice = md::Lattice::SimpleCubic;
    else
      throw compare::UsageError("--lattice = " + lattice_text + " is not one of fcc, sc");
    p.tc = tc;
    p.collapse_ratio = collapse_ratio;
    p.seed = seed;
    p.fixed_run_time = run_time > 0;
    p.check_every_event = false;
    {
      // Every range first, so that a bad value is named (not reported as a
      // missing steady state); the steady-state rule below is the CLI's.
      md::Params ranges = p;
      ranges.fixed_run_time = true;
      (void)md::validate(ranges);
    }
    const bool steady = forcing > 0 && e < 1;
    if (!steady && run_time == 0)
      throw compare::UsageError(
          forcing > 0
              ? "e = 1 with forcing has no steady state (T grows as 2 F t): give --run-time"
              : "an unforced gas has no steady state unless e = 1: give --run-time, or --forcing > 0");
  }

  // Output paths are checked before any computation: a directory as
  // --checkpoint (or --xyz) and an unwritable place are refused up front.
  namespace fs = std::filesystem;
  for (const auto& [option, file] : {std::pair<std::string, std::string>{"--checkpoint", checkpoint},
                                     std::pair<std::string, std::string>{"--xyz", xyz}}) {
    if (file.empty()) continue;
    std::error_code ec;
    if (fs::is_directory(file, ec)) throw compare::UsageError(option + ": " + file + " is a directory");
    const fs::path parent = fs::path(file).parent_path();
    compare::require_writable_dir(parent.empty() ? "." : parent.string(), option);
  }
  if (!resume) compare::require_memory("--particles " + std::to_string(particles), 128.0 * double(particles));

  std::unique_ptr<md::Simulation> sim;
  Progress prog;
  if (resume) {
    std::string extra;
    sim = std::make_unique<md::Simulation>(md::Simulation::load_checkpoint(checkpoint, &extra));
    prog = Progress::decode(extra);
    // The XYZ file must hold every frame or none: a run that wrote none
    // cannot start one at --resume, and one that wrote some needs it again.
    if (prog.done > 0 && !xyz.empty() && prog.xyz_bytes == 0)
      throw compare::UsageError("--xyz at --resume: the interrupted run wrote no XYZ frames (" +
                                std::to_string(prog.done) +
                                " snapshots done), so the file would lack them; resume without --xyz");
    if (prog.xyz_bytes > 0 && xyz.empty())
      throw compare::UsageError(
          "--resume: the interrupted run wrote an XYZ file: give the same --xyz FILE again");
  } else {
    sim = std::make_unique<md::Simulation>(p);
  }
  p = sim->params();  // on resume the checkpoint's parameters rule

  compare::StopSignalScope guard;  // SIGINT/SIGTERM stop the run after the current event
  sim->set_stop_flag(compare::stop_flag());
  CollisionLimit limit{max_collisions, sim->counters().collisions};
  if (max_collisions > 0) sim->set_collision_hook(md::collision_hook(limit));

  const std::string xyz_tmp = xyz.empty() ? std::string() : xyz + ".tmp";
  std::ofstream xyz_out;
  if (!xyz.empty()) {
    if (resume) {
      if (::truncate(xyz_tmp.c_str(), static_cast<off_t>(prog.xyz_bytes)) != 0 && prog.xyz_bytes > 0)
        throw std::runtime_error("cannot resume the XYZ file " + xyz_tmp);
      xyz_out.open(xyz_tmp, std::ios::app);
    } else {
      xyz_out.open(xyz_tmp, std::ios::trunc);
    }
    if (!xyz_out) throw std::runtime_error("cannot write " + xyz_tmp);
  }

  // Without a checkpoint to resume from, a partial XYZ file is of no use:
  // removed on every exit but success (the guard is disarmed by the rename).
  struct TemporaryGuard {
    std::string path;
    ~TemporaryGuard() {
      if (!path.empty()) std::remove(path.c_str());
    }
  } xyz_guard{checkpoint.empty() ? xyz_tmp : std::string()};

  const bool tty = ::isatty(2);
  // --progress off a terminal: whole lines (for logs, and for tests that wait for a line).
  const bool lines = !tty && vm.count("progress") > 0;
  const auto wall0 = std::chrono::steady_clock::now();
  auto stopped = [&]() -> int {
    if (!checkpoint.empty()) sim->save_checkpoint(checkpoint, prog.encode());
    if (xyz_out.is_open() && checkpoint.empty()) xyz_out.close();
    std::cerr << (tty ? "\n" : "") << "granular md: stopped at t = " << sim->time() << " after "
              << sim->counters().collisions << " collisions"
              << (checkpoint.empty() ? std::string()
                                     : "; checkpoint " + checkpoint + ", continue with --resume")
              << '\n';
    return 3;
  };

  const double N = static_cast<double>(p.particles);
  if (prog.phase == 0) {
    if (p.fixed_run_time) {
      prog.t0 = sim->time();
      prog.dt = run_time / snapshots;
    } else {
      const std::uint64_t target = static_cast<std::uint64_t>(transient * N / 2);
      const std::uint64_t done = sim->counters().collisions;
      if (tty || lines)
        std::cerr << "granular md: transient (" << target << " collisions)..." << (lines ? "\n" : "")
                  << std::flush;
      if (target > done) sim->run_collisions(target - done);
      if (sim->interrupted()) return stopped();
      const md::Snapshot s = sim->snapshot();  // starts the first window
      prog.t0 = s.time;
      // The interval is in collision times measured over the transient: a
      // transient without collisions (--transient 0) would give an endless run.
      if (!(s.collision_frequency > 0) || !std::isfinite(s.collision_frequency))
        throw compare::UsageError(
            "--transient = " + compare::format_double(transient) +
            " gave no collisions to measure the collision time over: give --transient >= 1");
      prog.dt = interval / s.collision_frequency;
      // Snapshots a random fraction of a kick step late (uniform kick phase); the step is fixed
      // here, so that a resumed run computes the same snapshot times.
      prog.step = compare::kick_step(sim->params(), sim->kick_interval());
    }
    prog.phase = 1;
    (void)sim->snapshot();
  }

  std::vector<compare::BatchSeries> acc(n_obs);  // SE from batches of snapshots long enough to be independent
  for (std::size_t k = 0; k < prog.values.size(); ++k) acc[k % n_obs].add(prog.values[k]);
  for (int k = prog.done + 1; k <= snapshots; ++k) {
    // A random fraction of a kick period late: uniform in the phase of synchronous kicks.
    sim->run_until(compare::snapshot_time(prog.t0, prog.dt, k, prog.step, sim->params().seed));
    if (sim->interrupted()) return stopped();
    const md::Snapshot s = sim->snapshot();
    const compare::VelocityView v(s.vx, s.vy, s.vz, s.particles, s.stride);
    const auto st = compare::sonine_statistics(v, {.max_order = max_order});
    const double row[n_obs] = {st.temperature,     s.collision_frequency, st.a_projection[1],
                               st.a_projection[2], st.a_projection[3],    st.a_projection[4],
                               s.pressure};
    for (int o = 0; o < n_obs; ++o) {
      acc[o].add(row[o]);
      prog.values.push_back(row[o]);
    }
    if (xyz_out.is_open()) {
      write_xyz_frame(xyz_out, s);
      xyz_out.flush();
      if (!xyz_out) throw std::runtime_error("cannot write " + xyz_tmp);
      prog.xyz_bytes = static_cast<std::uint64_t>(xyz_out.tellp());
    }
    prog.done = k;
    if (!checkpoint.empty()) sim->save_checkpoint(checkpoint, prog.encode());
    if (tty || lines) {
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
      std::fprintf(stderr,
                   lines ? "granular md: snapshot %d/%d  t = %.4g  ETA %.0f s\n"
                         : "\rgranular md: snapshot %d/%d  t = %.4g  ETA %.0f s   ",
                   k, snapshots, s.time, el / k * (snapshots - k));
    }
  }
  if (tty) std::cerr << '\n';
  if (xyz_out.is_open()) {
    xyz_out.close();
    if (std::rename(xyz_tmp.c_str(), xyz.c_str()) != 0)
      throw std::runtime_error("cannot rename to " + xyz + ": " + std::strerror(errno));
    xyz_guard.path.clear();
  }
  if (!p.fixed_run_time) {
    // A steady state has no trend of T across the snapshots (steady_state.hpp).
    std::vector<double> T;
    for (std::size_t k = 0; k < prog.values.size(); k += n_obs) T.push_back(prog.values[k]);
    const compare::DriftTest d = compare::drift_test(T, p.particles);
    if (d.drifting)
      throw compare::NoSteadyState("no steady state: " + d.describe() +
                                   (p.tc > 0 ? "; is tc too large for the collision time?" : ""));
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const md::Counters c = sim->counters();

  compare::Table table("md",
                       {{"e", "1", "normal coefficient of restitution"},
                        {"nu", "1", "volume fraction N pi/(6 L^3)"},
                        {"particles", "1", "number of particles"},
                        {"tc", "t", "TC-model collision interval (0: off)"},
                        {"T", "m sigma^2/t^2", "granular temperature, mean over snapshots"},
                        {"T_se", "m sigma^2/t^2", "standard error of T over snapshots"},
                        {"nu_coll", "1/t", "collision frequency per particle over each snapshot window"},
                        {"nu_coll_se", "1/t", "standard error of nu_coll"},
                        {"a2", "1", "Sonine a2 (projection, each snapshot's own T)"},
                        {"a2_se", "1", "standard error of a2"},
                        {"a3", "1", "Sonine a3"},
                        {"a3_se", "1", "standard error of a3"},
                        {"a4", "1", "Sonine a4"},
                        {"a4_se", "1", "standard error of a4"},
                        {"a5", "1", "Sonine a5"},
                        {"a5_se", "1", "standard error of a5"},
                        {"pressure", "m/(sigma t^2)", "virial pressure n<T> + collision virial / (3 V t)"},
                        {"pressure_se", "m/(sigma t^2)", "standard error of pressure"},
                        {"collisions", "1", "collisions in the whole run"},
                        {"kicks", "1", "particle kicks in the whole run"},
                        {"seconds", "s", "wall-clock time of this invocation"}});
  std::vector<compare::Cell> row{p.restitution, sim->geometry().volume_fraction,
                                 static_cast<std::int64_t>(p.particles), p.tc};
  for (int o = 0; o < 6; ++o) {
    const auto est = acc[o].estimate();
    row.push_back(est.value);
    row.push_back(est.standard_error);
  }
  const auto pe = acc[6].estimate();
  row.push_back(pe.value);
  row.push_back(pe.standard_error);
  row.push_back(static_cast<std::int64_t>(c.collisions));
  row.push_back(static_cast<std::int64_t>(c.kicks));
  row.push_back(seconds);
  table.add_row(row);
  out << table.render(format);
  return 0;
}

}  // namespace granular::cli
