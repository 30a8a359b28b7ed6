#pragma once
// Output files are written whole or not at all: to a temporary file in the
// same directory, flushed, then renamed over the target (through a link to
// its target; a FIFO or a device is refused: core/output_file.hpp).
#include <cstddef>
#include <string>

namespace granular::compare {

/// Writes `content` to `path` atomically (temporary
/// "<dir>/.tmp-<name>.<host>.<pid>.<n>", unique per host, process and call,
/// then rename). Creates the parent directory. Throws std::runtime_error on
/// failure, leaving no partial file behind.
void write_file_atomic(const std::string& path, const std::string& content);

/// Removes the temporaries of write_file_atomic in `dir` that are provably
/// stale: written on this host by a process that no longer exists. Those of
/// live processes and of other hosts (a shared filesystem) are kept.
/// Returns the number removed.
std::size_t remove_stale_temporaries(const std::string& dir);

/// Creates `dir` if needed and checks that files can be created in it (a
/// probe file is written and removed), so that an unwritable output is
/// found before any computation. Throws UsageError naming `option`, the
/// directory and the cause.
void require_writable_dir(const std::string& dir, const std::string& option);

/// Throws UsageError when `bytes` exceed the machine's physical memory,
/// naming `what` and the bytes.
/// Throws UsageError naming `option` unless `path` may be written by
/// write_file_atomic: absent, a regular file, or a link to one (or to
/// nothing); a FIFO, a device or a directory is refused
/// (core/output_file.hpp). For the checks before any computation.
void require_output_file(const std::string& path, const std::string& option);

void require_memory(const std::string& what, double bytes);

/// Reads a whole file; throws std::runtime_error naming the path on failure.
std::string read_file(const std::string& path);

}  // namespace granular::compare
