#pragma once
// Output files are written whole or not at all: to a temporary file in the
// same directory, flushed, then renamed over the target.
#include <string>

namespace granular::compare {

/// Writes `content` to `path` atomically (temporary "<dir>/.tmp-<name>-<pid>"
/// then rename). Creates the parent directory. Throws std::runtime_error on
/// failure, leaving no partial file behind.
void write_file_atomic(const std::string& path, const std::string& content);

/// Reads a whole file; throws std::runtime_error naming the path on failure.
std::string read_file(const std::string& path);

}  // namespace granular::compare
