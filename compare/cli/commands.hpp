#pragma once
// The `granular` subcommands. A command parses its own options, writes its
// result to `out` (buffered by main and printed only when the command
// succeeds) and reports bad input by throwing granular::compare::UsageError,
// a Boost.Program_options error or std::invalid_argument: main turns those
// into one line on stderr and exit code 2.
#include <ostream>
#include <span>
#include <string>
#include <vector>

#include <boost/program_options.hpp>

namespace granular::cli {

/// Runs `granular ARGS...`: the command's output goes to `out` only when it
/// succeeds; errors are one line on `err`. Returns the exit code (0, 1 or 2).
int dispatch(std::vector<std::string> args, std::ostream& out, std::ostream& err);

struct Command {
  const char* name;
  const char* summary;
  int (*run)(const std::vector<std::string>& args, std::ostream& out);
};

/// All subcommands, in the order `granular --help` lists them.
std::span<const Command> commands();

/// Parses args against desc (no positional arguments unless `positional` is
/// given), rejecting unknown options. Returns true when --help was asked,
/// after printing desc (the usage and every option) to out: the caller then
/// returns 0.
bool parse_options(const std::vector<std::string>& args,
                   const boost::program_options::options_description& desc,
                   boost::program_options::variables_map& vm, std::ostream& out,
                   const boost::program_options::positional_options_description* positional = nullptr);

int theory_command(const std::vector<std::string>& args, std::ostream& out);
int scenes_command(const std::vector<std::string>& args, std::ostream& out);
int compare_command(const std::vector<std::string>& args, std::ostream& out);
int sweep_command(const std::vector<std::string>& args, std::ostream& out);
int merge_command(const std::vector<std::string>& args, std::ostream& out);
int plot_command(const std::vector<std::string>& args, std::ostream& out);
int convergence_command(const std::vector<std::string>& args, std::ostream& out);
int reproduce_command(const std::vector<std::string>& args, std::ostream& out);
int dsmc_command(const std::vector<std::string>& args, std::ostream& out);
int md_command(const std::vector<std::string>& args, std::ostream& out);
int tail_command(const std::vector<std::string>& args, std::ostream& out);

}  // namespace granular::cli
