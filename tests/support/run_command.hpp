#pragma once
// Runs a shell command, capturing stdout, stderr and the exit code, for the
// end-to-end tests of the `granular` executable.
#include <sys/wait.h>
#include <unistd.h>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace granular::test {

struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

inline std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

inline CommandResult run_command(const std::string& command) {
  static int counter = 0;
  const std::string base =
      "/tmp/granular_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++);
  const std::string full = command + " >" + base + ".out 2>" + base + ".err";
  const int status = std::system(full.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(base + ".out");
  r.err = slurp(base + ".err");
  std::remove((base + ".out").c_str());
  std::remove((base + ".err").c_str());
  return r;
}

/// Number of lines in s (a final line without newline counts).
inline int count_lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += (c == '\n');
  if (!s.empty() && s.back() != '\n') ++n;
  return n;
}

/// The CLI's bad-input contract: exit code 2, nothing on stdout, one line on
/// stderr. Returns the result for further checks.
#define GRANULAR_CHECK_USAGE_ERROR(command)                 \
  [&]() {                                                   \
    const auto r_ = ::granular::test::run_command(command); \
    INFO((command) << " -> stderr: " << r_.err);            \
    CHECK(r_.exit_code == 2);                               \
    CHECK(r_.out.empty());                                  \
    CHECK(::granular::test::count_lines(r_.err) == 1);      \
    return r_;                                              \
  }()

}  // namespace granular::test
