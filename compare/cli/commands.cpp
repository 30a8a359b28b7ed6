#include "commands.hpp"

#include <typeinfo>

#include "granular/compare/base/values.hpp"

namespace granular::cli {

namespace po = boost::program_options;

std::span<const Command> commands() {
  static const Command table[] = {
      {"theory", "closed-form kinetic theory: a2 of hard spheres and pseudo-Maxwell molecules versus e",
       &theory_command},
      {"scenes", "list the built-in scenes, document scene keys (--help-keys), show a resolved scene",
       &scenes_command},
      {"compare", "run a scene's methods on its (e, nu) grid and compare them (default scene: quick)",
       &compare_command},
      {"sweep", "run one shard of a scene's points (for job arrays across machines)", &sweep_command},
      {"merge", "check and combine sweep shards into the comparison tables", &merge_command},
      {"plot", "draw the tables of a result directory as SVG and PNG (gnuplot)", &plot_command},
      {"convergence", "error of a2 against run time for every method of a scene", &convergence_command},
      {"reproduce", "run the reference study's observables and write tables, figures and report.md",
       &reproduce_command},
      {"dsmc", "DSMC of the heated Enskog-Boltzmann equation: T, nu_coll, a2..a5 with standard errors",
       &dsmc_command},
      {"tail", "high-energy tail from a long DSMC run: fitted b and A per window against theory",
       &tail_command},
      {"md", "event-driven MD of the heated granular gas: T, nu_coll, pressure, a2..a5 over snapshots",
       &md_command},
  };
  return table;
}

bool parse_options(const std::vector<std::string>& args, const po::options_description& desc,
                   po::variables_map& vm, std::ostream& out,
                   const po::positional_options_description* positional) {
  // Boost.Program_options 1.74 formats its error messages by substituting
  // these placeholders until none is left; an argument that contains one makes
  // what() loop forever (found by fuzz/fuzz_cli). No real option or value
  // needs them.
  for (const auto& a : args)
    for (const char* token : {"%canonical_option%", "%option%", "%value%", "%prefix%", "%original_token%"})
      if (a.find(token) != std::string::npos)
        throw compare::UsageError(std::string("argument contains the reserved text ") + token);
  po::command_line_parser parser(args);
  parser.options(desc).style(po::command_line_style::default_style & ~po::command_line_style::allow_guessing);
  if (positional)
    parser.positional(*positional);
  else
    parser.positional(po::positional_options_description());
  const po::parsed_options parsed = parser.run();
  po::store(parsed, vm);
  // Unsigned options are parsed strictly, alike everywhere: Boost's
  // lexical_cast turns "-1" into 2^64 - 1 (md --seed -1, convergence --point -1).
  for (const auto& opt : parsed.options) {
    if (opt.string_key.empty() || !vm.count(opt.string_key)) continue;
    const auto& type = vm[opt.string_key].value().type();
    const bool is_unsigned = type == typeid(unsigned long) || type == typeid(unsigned int) ||
                             type == typeid(unsigned long long) || type == typeid(unsigned short);
    if (!is_unsigned) continue;
    for (const auto& v : opt.value)
      if (v.empty() || v.find_first_not_of("0123456789") != std::string::npos)
        throw compare::UsageError("--" + opt.string_key + ": '" + v + "' is not a non-negative integer");
  }
  if (vm.count("help")) {
    out << desc << '\n';
    return true;
  }
  po::notify(vm);
  return false;
}

}  // namespace granular::cli
