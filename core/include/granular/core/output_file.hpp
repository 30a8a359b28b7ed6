#pragma once
// The file that an atomic write-by-rename (write a temporary, rename it onto
// the target) may replace: shared by md's checkpoint writer and compare's
// writer (compare/base/src/io.cpp), so that every output path (--out files,
// --xyz, --checkpoint, tail's --bins and --local) follows the same rule.
//
// A rename replaces whatever directory entry the target is: a symbolic link
// became a regular file (the file it pointed to kept its old content), a
// FIFO was replaced, and as root `--checkpoint /dev/full` replaced the
// device node. So a link is followed to its final target, which is then
// replaced (the link survives and the data land where it points), and a
// target that exists but is not a regular file is refused.
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>

namespace granular::core {

/// The path a write-by-rename of `path` must rename onto: `path` itself when
/// it does not exist or is a regular file; when it is a symbolic link (or a
/// chain of them), the final target, which must be absent or a regular file.
/// Throws std::runtime_error naming `path` when it (or its target) exists and
/// is not a regular file (FIFO, device, directory, socket), or when a link
/// cannot be read or the chain does not end.
inline std::string rename_target(const std::string& path) {
  namespace fs = std::filesystem;
  fs::path p(path);
  for (int hops = 0;; ++hops) {
    std::error_code ec;
    const fs::file_status st = fs::symlink_status(p, ec);
    if (ec && ec != std::errc::no_such_file_or_directory)
      throw std::runtime_error(path + ": cannot inspect " + p.string() + ": " + ec.message());
    if (!fs::exists(st) || fs::is_regular_file(st)) return p.string();
    if (!fs::is_symlink(st))
      throw std::runtime_error(path +
                               (p.string() == path ? std::string() : " (a link to " + p.string() + ")") +
                               " exists and is not a regular file: refusing to replace it");
    if (hops == 40)  // the kernel's own limit on a chain of links (ELOOP)
      throw std::runtime_error(path + ": too many levels of symbolic links");
    const fs::path to = fs::read_symlink(p, ec);
    if (ec) throw std::runtime_error(path + ": cannot read the link " + p.string() + ": " + ec.message());
    p = to.is_absolute() ? to : p.parent_path() / to;
  }
}

}  // namespace granular::core
