// libFuzzer target: the scene parser. Input: scene text, optionally followed
// by a NUL byte and newline-separated --set overrides. Bad input must end in
// a SceneError/UsageError (std::invalid_argument); anything else -- another
// exception, a crash, a sanitizer report, a hang -- is a bug.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "granular/compare/harness/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  const auto nul = input.find('\0');
  const std::string text = input.substr(0, nul);
  std::vector<std::string> overrides;
  if (nul != std::string::npos) {
    std::istringstream is(input.substr(nul + 1));
    for (std::string line; std::getline(is, line);) overrides.push_back(line);
  }
  try {
    const auto scene = granular::compare::parse_scene(text, "fuzz.ini", overrides);
    (void)scene;
  } catch (const std::invalid_argument&) {
    // the documented way to reject input
  }
  return 0;
}
