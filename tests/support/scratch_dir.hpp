#pragma once
// An empty scratch directory for one test of one process:
// TMPDIR/granular_<prefix>_<tag>_<pid>, removed first if an earlier run left
// it (and created when `create`), so that tests running at once in other
// processes never share one.
#include <unistd.h>

#include <filesystem>
#include <string>

namespace granular::test {

inline std::filesystem::path scratch_dir(const std::string& prefix, const std::string& tag,
                                         bool create = false) {
  namespace fs = std::filesystem;
  const fs::path d =
      fs::temp_directory_path() / ("granular_" + prefix + "_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  if (create) fs::create_directories(d);
  return d;
}

}  // namespace granular::test
