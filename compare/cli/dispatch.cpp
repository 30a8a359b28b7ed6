// Command dispatch of the `granular` front end (main.cpp calls it; the
// command-line fuzzer calls it in-process).
#include <cstdio>
#include <exception>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "granular/compare/harness/runner.hpp"
#include "granular/compare/stats/steady_state.hpp"

namespace {

void print_usage(std::ostream& os) {
  os << "granular: DSMC-versus-MD workbench for the white-noise heated granular gas\n"
        "(smooth inelastic hard spheres, sigma = m = 1).\n\n"
        "usage: granular COMMAND [OPTIONS]\n"
        "       granular COMMAND --help     options of one command, with units and defaults\n"
        "       granular --version\n\n"
        "commands:\n";
  for (const auto& c : granular::cli::commands()) {
    std::string name = c.name;
    name.resize(12, ' ');
    os << "  " << name << c.summary << '\n';
  }
  os << "\nExit codes: 0 success, 2 bad command line or input, 3 no steady state (T drifts across the\n"
        "snapshots beyond its standard error; md also: stopped early with a checkpoint), 130 interrupted\n"
        "(SIGINT/SIGTERM), 1 any other failure.\n";
}

}  // namespace

namespace granular::cli {

int dispatch(std::vector<std::string> args, std::ostream& stdout_, std::ostream& stderr_) {
  if (args.empty()) {
    print_usage(stderr_);
    return 2;
  }
  const std::string name = args.front();
  if (name == "--help" || name == "-h" || name == "help") {
    if (name == "help" && args.size() > 1) {
      args = {args[1], "--help"};
    } else {
      print_usage(stdout_);
      return 0;
    }
  }
  if (name == "--version") {
    stdout_ << "granular " << GRANULAR_VERSION << '\n';
    return 0;
  }
  const std::string cmd_name = args.front();
  for (const auto& c : granular::cli::commands()) {
    if (cmd_name != c.name) continue;
    std::ostringstream out;
    const std::vector<std::string> rest(args.begin() + 1, args.end());
    int code = 1;
    // SIGINT and SIGTERM set the stop flag for the whole command (runner.hpp), so that
    // every command ends with 130 on them (README "Exit codes"), never with the
    // default action's 143 for SIGTERM: engines polling the flag stop early, and a
    // command that cannot stop mid-way (merge, plot) finishes, its output dropped.
    const compare::StopSignalScope stop_signals;
    const auto interrupted = [&] {
      stderr_ << "granular " << c.name << ": interrupted\n";
      return 130;
    };
    try {
      code = c.run(rest, out);
    } catch (const boost::program_options::error& e) {
      stderr_ << "granular " << c.name << ": error: " << e.what() << " (see granular " << c.name
              << " --help)\n";
      return 2;
    } catch (const granular::compare::Interrupted& e) {
      stderr_ << "granular " << c.name << ": " << e.what() << '\n';
      return 130;
    } catch (const granular::compare::NoSteadyState& e) {
      stderr_ << "granular " << c.name << ": " << e.what() << '\n';
      return 3;
    } catch (const std::invalid_argument& e) {
      stderr_ << "granular " << c.name << ": error: " << e.what() << '\n';
      return 2;
    } catch (const std::exception& e) {
      // A failure after a signal (a child such as gnuplot got it too) is the interrupt.
      if (compare::stop_signalled()) return interrupted();
      stderr_ << "granular " << c.name << ": failed: " << e.what() << '\n';
      return 1;
    }
    // Finished although a signal came: the run was not asked to go on, so nothing is
    // printed. Other codes (md's 3 and 130, dsmc's 130) already say how it ended.
    if (code == 0 && compare::stop_signalled()) return interrupted();
    stdout_ << out.str() << std::flush;
    return stdout_ ? code : 1;
  }
  stderr_ << "granular: error: unknown command '" << cmd_name << "' (see granular --help)\n";
  return 2;
}

}  // namespace granular::cli
