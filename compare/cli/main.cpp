// granular: the command-line front end of the workbench.
#include <cstdio>
#include <exception>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"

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
  os << "\nExit codes: 0 success, 2 bad command line or input, 1 any other failure.\n";
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
    print_usage(std::cerr);
    return 2;
  }
  const std::string name = args.front();
  if (name == "--help" || name == "-h" || name == "help") {
    if (name == "help" && args.size() > 1) {
      args = {args[1], "--help"};
    } else {
      print_usage(std::cout);
      return 0;
    }
  }
  if (name == "--version") {
    std::cout << "granular " << GRANULAR_VERSION << '\n';
    return 0;
  }
  const std::string cmd_name = args.front();
  for (const auto& c : granular::cli::commands()) {
    if (cmd_name != c.name) continue;
    std::ostringstream out;
    const std::vector<std::string> rest(args.begin() + 1, args.end());
    int code = 1;
    try {
      code = c.run(rest, out);
    } catch (const boost::program_options::error& e) {
      std::cerr << "granular " << c.name << ": error: " << e.what() << " (see granular " << c.name << " --help)\n";
      return 2;
    } catch (const std::invalid_argument& e) {
      std::cerr << "granular " << c.name << ": error: " << e.what() << '\n';
      return 2;
    } catch (const std::exception& e) {
      std::cerr << "granular " << c.name << ": failed: " << e.what() << '\n';
      return 1;
    }
    std::cout << out.str() << std::flush;
    return std::cout ? code : 1;
  }
  std::cerr << "granular: error: unknown command '" << cmd_name << "' (see granular --help)\n";
  return 2;
}
