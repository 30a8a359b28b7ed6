// libFuzzer target: the command line. Input: NUL- or newline-separated
// arguments after `granular theory` or `granular scenes` (the commands that
// finish quickly whatever their options; compare/sweep would start real runs).
// Every input must end with exit code 0 or 2 and, for 2, nothing on stdout.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  std::vector<std::string> args = {(data[0] & 1) ? "scenes" : "theory"};
  std::string cur;
  for (std::size_t i = 1; i < size; ++i) {
    const char c = static_cast<char>(data[i]);
    if (c == '\0' || c == '\n') {
      args.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  args.push_back(cur);
  if (args.size() > 16) return 0;
  // Cap the work a value list can ask for (each point is cheap, but a
  // million of them is slow under the sanitizers without being a bug).
  for (const auto& a : args)
    if (a.size() > 200) return 0;
  std::ostringstream out, err;
  const int code = granular::cli::dispatch(args, out, err);
  if (code != 0 && code != 2) std::abort();
  if (code == 2 && !out.str().empty()) std::abort();
  return 0;
}
