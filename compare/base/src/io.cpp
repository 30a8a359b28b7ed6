#include "granular/compare/base/io.hpp"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "granular/compare/base/values.hpp"
#include "granular/core/output_file.hpp"

namespace granular::compare {

namespace {
std::string host_name() {
  char buf[256] = {};
  if (::gethostname(buf, sizeof buf - 1) != 0 || !buf[0]) return "localhost";
  std::string h(buf);
  for (char& c : h)
    if (c == '.' || c == '/') c = '_';  // the name's fields are separated by '.'
  return h;
}
std::atomic<unsigned long> temporary_counter{0};
}  // namespace

void write_file_atomic(const std::string& path, const std::string& content) {
  namespace fs = std::filesystem;
  // Through a link to its target, never onto a FIFO or a device
  // (core/output_file.hpp).
  const fs::path target(core::rename_target(path));
  if (target.has_parent_path()) fs::create_directories(target.parent_path());
  // Unique per host, process and call: concurrent processes (shards on a
  // shared filesystem) and threads never share a temporary.
  const fs::path tmp =
      target.parent_path() / (".tmp-" + target.filename().string() + "." + host_name() + "." +
                              std::to_string(::getpid()) + "." + std::to_string(temporary_counter++));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
  if (fd < 0) throw std::runtime_error("cannot write " + tmp.string() + ": " + std::strerror(errno));
  std::size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      throw std::runtime_error("cannot write " + tmp.string() + ": " + std::strerror(err));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot flush " + tmp.string() + ": " + std::strerror(err));
  }
  if (std::rename(tmp.c_str(), target.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot rename to " + path + ": " + std::strerror(err));
  }
}

std::size_t remove_stale_temporaries(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return 0;
  const std::string host = host_name();
  std::size_t removed = 0;
  for (const auto& f : fs::directory_iterator(dir, ec)) {
    const std::string name = f.path().filename().string();
    if (name.rfind(".tmp-", 0) != 0) continue;
    // .tmp-<target>.<host>.<pid>.<n>: the last three fields.
    const auto p3 = name.rfind('.');
    if (p3 == std::string::npos || p3 == 0) continue;
    const auto p2 = name.rfind('.', p3 - 1);
    if (p2 == std::string::npos || p2 == 0) continue;
    const auto p1 = name.rfind('.', p2 - 1);
    if (p1 == std::string::npos) continue;
    if (name.substr(p1 + 1, p2 - p1 - 1) != host) continue;  // another host: cannot tell
    const std::string pid_text = name.substr(p2 + 1, p3 - p2 - 1);
    if (pid_text.empty() || pid_text.find_first_not_of("0123456789") != std::string::npos ||
        pid_text.size() > 9)
      continue;
    const pid_t pid = static_cast<pid_t>(std::stol(pid_text));
    if (pid <= 0 || pid == ::getpid()) continue;
    if (::kill(pid, 0) == 0 || errno != ESRCH) continue;  // alive (or not ours to signal): keep
    if (fs::remove(f.path(), ec)) ++removed;
  }
  return removed;
}

void require_writable_dir(const std::string& dir, const std::string& option) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path d(dir);
  if (fs::exists(d, ec) && !fs::is_directory(d, ec))
    throw UsageError(option + ": " + dir + " exists and is not a directory");
  fs::create_directories(d, ec);
  if (ec) throw UsageError(option + ": cannot create " + dir + ": " + ec.message());
  const fs::path probe = d / (".probe." + host_name() + "." + std::to_string(::getpid()) + "." +
                              std::to_string(temporary_counter++));
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
  if (fd < 0) throw UsageError(option + ": cannot write in " + dir + ": " + std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
}

void require_output_file(const std::string& path, const std::string& option) {
  try {
    (void)core::rename_target(path);
  } catch (const std::runtime_error& e) {
    throw UsageError(option + ": " + e.what());
  }
}

void require_memory(const std::string& what, double bytes) {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return;  // unknown: the allocation decides
  const double have = double(pages) * double(page);
  if (!(bytes <= have)) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s needs about %.3g bytes, more than this machine's %.3g bytes of memory",
                  what.c_str(), bytes, have);
    throw UsageError(buf);
  }
}

std::string read_file(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot read " + path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace granular::compare
