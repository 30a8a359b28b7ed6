#include "commands.hpp"

namespace granular::cli {

namespace po = boost::program_options;

std::span<const Command> commands() {
  static const Command table[] = {
      {"theory", "closed-form kinetic theory: a2 of hard spheres and pseudo-Maxwell molecules versus e",
       &run_theory},
      {"md", "event-driven MD of the heated granular gas: T, nu_coll, pressure, a2..a5 over snapshots", &run_md},
  };
  return table;
}

bool parse_options(const std::vector<std::string>& args, const po::options_description& desc,
                   po::variables_map& vm, const po::positional_options_description* positional) {
  po::command_line_parser parser(args);
  parser.options(desc).style(po::command_line_style::default_style &
                             ~po::command_line_style::allow_guessing);
  if (positional)
    parser.positional(*positional);
  else
    parser.positional(po::positional_options_description());
  po::store(parser.run(), vm);
  if (vm.count("help")) return true;
  po::notify(vm);
  return false;
}

}  // namespace granular::cli
