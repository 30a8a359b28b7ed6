// libFuzzer target: the MD checkpoint reader. A damaged checkpoint must be
// refused with md::SimulationError (or another std::exception naming the
// cause); a crash, a sanitizer report, a hang or an unbounded allocation is
// a bug. The input is passed as an in-memory file (memfd).
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>

#include "granular/md/simulation.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const int fd = ::memfd_create("checkpoint", 0);
  if (fd < 0) return 0;
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd, data + done, size - done);
    if (n <= 0) break;
    done += static_cast<std::size_t>(n);
  }
  try {
    std::string extra;
    auto sim = granular::md::Simulation::load_checkpoint("/proc/self/fd/" + std::to_string(fd), &extra);
    (void)sim.time();
  } catch (const std::exception&) {
    // refused: the documented outcome for damaged input
  }
  ::close(fd);
  return 0;
}
