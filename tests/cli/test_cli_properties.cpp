// Property test of issue 17: every numeric option of every command, given
// each of {nan, inf, -inf, -1, 0, 1e300, 1e-300, 2^64}, either succeeds
// (exit 0, every number in the CSV output finite) or is refused (exit 2,
// exactly one line on stderr). The documented exit 3 ("no steady state",
// one line) is also accepted, and so is MD's named inelastic collapse (exit
// 1, one line). Runs are kept short by tiny sizes given
// alongside (well under a second each); an invocation still running after
// 120 s is killed, which fails the case. That bound only turns a hang into a
// named failure: it is far above any run's time on a loaded machine (it was
// 20 s, close enough to race the load of the parallel suite; issue 32.1).
#include <unistd.h>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "csv_rows.hpp"
#include "run_command.hpp"

using granular::test::count_lines;
using granular::test::run_command;

namespace {
const std::string exe = GRANULAR_EXE;
const std::vector<std::string> values = {"nan", "inf",   "-inf",   "-1",
                                         "0",   "1e300", "1e-300", "18446744073709551616"};

bool is_number_text(const std::string& s) {
  if (s.empty()) return false;
  char* end = nullptr;
  (void)std::strtod(s.c_str(), &end);
  return *end == '\0';
}

int invocations = 0;

// Runs `granular COMMAND` with `base` options, `option` set to each value
// (replacing a base entry of that name), and checks the property.
void drive(const std::string& command, std::map<std::string, std::string> base, const std::string& option,
           const std::vector<std::string>& drop = {}) {
  for (const auto& d : drop) base.erase(d);
  for (const auto& v : values) {
    auto opts = base;
    opts[option] = v;
    std::string cmd = "timeout -s KILL 120 " + exe + " " + command;
    for (const auto& [k, x] : opts) cmd += " " + k + (x.empty() ? "" : " '" + x + "'");
    if (command.rfind("scenes", 0) != 0) cmd += " --format csv";
    const auto r = run_command(cmd);
    ++invocations;
    INFO(cmd << "\n -> exit " << r.exit_code << "\nstderr: " << r.err
             << "\nstdout: " << r.out.substr(0, 600));
    // Exit 1 is accepted only for the documented physical failure of MD,
    // inelastic collapse (e near 0 without the TC model), named on one line.
    const bool collapse = r.exit_code == 1 && r.err.find("inelastic collapse") != std::string::npos;
    const bool ok_exit = r.exit_code == 0 || r.exit_code == 2 || r.exit_code == 3 || collapse;
    CHECK(ok_exit);
    if (r.exit_code == 0) {
      for (const auto& row : granular::test::csv_rows(r.out))
        for (const auto& cell : row) {
          const bool named_non_finite = cell == "nan" || cell == "inf" || cell == "-inf";
          INFO("cell '" << cell << "'");
          CHECK(!named_non_finite);
          if (is_number_text(cell)) CHECK(std::isfinite(std::strtod(cell.c_str(), nullptr)));
        }
    } else if (ok_exit) {
      CHECK(r.out.empty());
      CHECK(count_lines(r.err) == 1);
    }
  }
}
}  // namespace

TEST_CASE("Property: every numeric option of md", "[cli][property]") {
  const std::map<std::string, std::string> base = {{"--particles", "50"},
                                                   {"--nu", "0.1"},
                                                   {"--snapshots", "3"},
                                                   {"--interval", "1"},
                                                   {"--transient", "1"}};
  for (const char* o : {"--e", "--particles", "--nu", "--forcing", "--snapshots", "--interval", "--transient",
                        "--kick-interval", "--kick-ratio", "--kicked-particles", "--tc", "--seed"})
    drive("md", base, o);
  drive("md", base, "--box", {"--nu"});
  drive("md", {{"--particles", "50"}, {"--nu", "0.1"}, {"--snapshots", "3"}, {"--e", "1"}}, "--run-time");
}

TEST_CASE("Property: every numeric option of dsmc", "[cli][property]") {
  const std::map<std::string, std::string> base = {
      {"--particles", "100"}, {"--snapshots", "3"}, {"--interval", "1"}, {"--transient", "1"}};
  for (const char* o : {"--e", "--nu", "--particles", "--forcing", "--T0", "--transient", "--snapshots",
                        "--interval", "--batch", "--seed", "--stream", "--majorant"})
    drive("dsmc", base, o);
}

TEST_CASE("Property: every numeric option of theory", "[cli][property]") {
  for (const char* o : {"--e", "--d"}) drive("theory", {}, o);
  for (const char* o : {"--e", "--order", "--F", "--nu", "--rtol", "--atol", "--max-steps", "--a0"})
    drive("theory", {{"--model", "hs"}, {"--e", "0.5"}}, o);
  for (const char* o : {"--t-end", "--samples", "--T0"})
    drive("theory", {{"--model", "hs"}, {"--e", "0.5"}, {"--evolve", ""}, {"--t-end", "1"}}, o);
}

// Property: every numeric scene key and option of compare, sweep, convergence.
TEST_CASE("Property: numeric keys of compare, sweep, convergence", "[cli][property]") {
  const std::string scene =
      "quick --set scene.methods=theory-hs,dsmc-hs,md --set scene.e=0.5 --set scene.nu=0.1"
      " --set dsmc.particles=100 --set md.particles=50 --set sampling.snapshots=3 --set sampling.interval=1"
      " --set sampling.transient=1";
  drive("compare " + scene, {}, "--jobs");
  // The key values themselves (with --jobs 1).
  for (const char* key : {"scene.e", "scene.nu", "scene.seed", "scene.max_order", "forcing.F",
                          "sampling.snapshots", "sampling.interval", "sampling.transient", "theory.order",
                          "dsmc.particles", "md.particles", "md.box", "md.kick_interval", "md.tc"})
    for (const auto& v : values) {
      const std::string cmd = "timeout -s KILL 120 " + exe + " compare " + scene + " --jobs 1 --set '" + key +
                              "=" + v + "'" + (std::string(key) == "md.box" ? " --set md.particles=" : "") +
                              " --format csv";
      const auto r = run_command(cmd);
      ++invocations;
      INFO(cmd << "\n -> exit " << r.exit_code << "\nstderr: " << r.err);
      CHECK((r.exit_code == 0 || r.exit_code == 2 || r.exit_code == 3));
      if (r.exit_code == 2 || r.exit_code == 3) CHECK(count_lines(r.err) == 1);
    }
  drive("convergence quick --set scene.methods=theory-hs", {}, "--point");
  drive("sweep " + scene + " --out /tmp/granular_property_sweep_" + std::to_string(::getpid()), {}, "--jobs");
  std::system(("rm -rf /tmp/granular_property_sweep_" + std::to_string(::getpid())).c_str());
  WARN("property test: " << invocations << " invocations so far");
}
