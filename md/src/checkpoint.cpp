// Checkpoints: the whole state (particles, events, cells, calendar, RNG,
// counters, window accumulators) and the caller's data in one binary file
// with an FNV-1a checksum, written to path.tmp and renamed. Format 2; the
// layout follows the order of the puts below.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <system_error>

#include "engine.hpp"
#include "granular/core/output_file.hpp"

namespace granular::md {

namespace {

constexpr char checkpoint_magic[8] = {'G', 'R', 'M', 'D', 'C', 'K', 'P', '2'};

template <class T>
void put(std::string& s, const T& x) {
  s.append(reinterpret_cast<const char*>(&x), sizeof x);
}
template <class T>
void put_vec(std::string& s, const std::vector<T>& v) {
  put(s, static_cast<std::uint64_t>(v.size()));
  if (!v.empty()) s.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}
struct Reader {
  const std::string& s;
  std::size_t pos = 0;
  void raw(void* out, std::size_t n) {
    if (pos + n > s.size()) throw SimulationError("checkpoint truncated");
    if (n == 0) return;  // an empty vector's data() may be null
    std::memcpy(out, s.data() + pos, n);
    pos += n;
  }
  template <class T>
  void get(T& x) {
    raw(&x, sizeof x);
  }
  template <class T>
  void get_vec(std::vector<T>& v) {
    std::uint64_t n;
    get(n);
    if (n > (s.size() - pos) / sizeof(T)) throw SimulationError("checkpoint truncated");
    v.resize(n);
    raw(v.data(), n * sizeof(T));
  }
};
std::uint64_t fnv1a(const char* d, std::size_t n) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (std::size_t k = 0; k < n; ++k) h = (h ^ static_cast<unsigned char>(d[k])) * 0x100000001b3ull;
  return h;
}

}  // namespace

std::string Simulation::Impl::serialize(const std::string& extra) const {
  std::string s;
  s.append(checkpoint_magic, sizeof checkpoint_magic);
  put(s, static_cast<std::uint64_t>(sizeof(Params)));
  put(s, p);
  put_vec(s, part);
  put_vec(s, ev);
  put_vec(s, grid.head);
  put_vec(s, cal.head);
  put(s, cal.overflow);
  put(s, cal.in_buckets);
  put(s, cal.origin);
  put(s, cal.width);
  put(s, cal.inv_width);
  put(s, cal.cur);
  put(s, cal.year_end);
  put_vec(s, last_collision);
  put(s, now);
  put(s, cnt);
  put(s, rng_forcing);
  put(s, kick_dt);
  put(s, next_kick);
  put(s, kinetic);
  put(s, win_t0);
  put(s, ke_integral);
  put(s, ke_t);
  put(s, virial);
  put(s, win_coll0);
  put(s, win_kick0);
  put(s, est_t0);
  put(s, est_coll0);
  put(s, est_ke_integral);
  put(s, static_cast<std::uint64_t>(extra.size()));
  s += extra;
  put(s, fnv1a(s.data(), s.size()));
  return s;
}

void Simulation::Impl::deserialize(const std::string& s, std::string* extra) {
  if (s.size() < sizeof checkpoint_magic + 8 ||
      std::memcmp(s.data(), checkpoint_magic, sizeof checkpoint_magic))
    throw SimulationError("not an MD checkpoint (bad magic)");
  std::uint64_t sum;
  std::memcpy(&sum, s.data() + s.size() - 8, 8);
  if (sum != fnv1a(s.data(), s.size() - 8)) throw SimulationError("checkpoint corrupt (checksum mismatch)");
  Reader r{s, sizeof checkpoint_magic};
  std::uint64_t psize;
  r.get(psize);
  if (psize != sizeof(Params)) throw SimulationError("checkpoint written by a different build");
  r.get(p);
  init_geometry();
  r.get_vec(part);
  r.get_vec(ev);
  r.get_vec(grid.head);
  r.get_vec(cal.head);
  allocate_scratch();
  r.get(cal.overflow);
  r.get(cal.in_buckets);
  r.get(cal.origin);
  r.get(cal.width);
  r.get(cal.inv_width);
  r.get(cal.cur);
  r.get(cal.year_end);
  r.get_vec(last_collision);
  const std::uint32_t nb = ring_size(N);
  cal.mask = nb - 1;
  if (part.size() != N || ev.size() != N ||
      grid.head.size() != static_cast<std::size_t>(grid.nc) * grid.nc * grid.nc || cal.head.size() != nb)
    throw SimulationError("checkpoint inconsistent with its parameters");
  // The cell coordinates follow from the index (files of the first
  // version of format 2 hold zeros there).
  for (Event& e : ev) {
    if (e.cell < 0 || static_cast<std::size_t>(e.cell) >= grid.head.size())
      throw SimulationError("checkpoint inconsistent: a particle's cell is out of range");
    e.cx = e.cell % grid.nc, e.cy = (e.cell / grid.nc) % grid.nc, e.cz = e.cell / (grid.nc * grid.nc);
  }
  r.get(now);
  r.get(cnt);
  r.get(rng_forcing);
  r.get(kick_dt);
  r.get(next_kick);
  r.get(kinetic);
  r.get(win_t0);
  r.get(ke_integral);
  r.get(ke_t);
  r.get(virial);
  r.get(win_coll0);
  r.get(win_kick0);
  r.get(est_t0);
  r.get(est_coll0);
  r.get(est_ke_integral);
  std::uint64_t n;
  r.get(n);
  if (n > s.size() - r.pos - 8) throw SimulationError("checkpoint truncated");
  if (extra) *extra = s.substr(r.pos, n);
}

void Simulation::save_checkpoint(const std::string& path, const std::string& extra) const {
  const std::string data = impl_->serialize(extra);
  // A link is written through to its target, a FIFO or a device is refused
  // (core/output_file.hpp): a rename would replace the node itself.
  std::string target;
  try {
    target = core::rename_target(path);
  } catch (const std::runtime_error& e) {
    throw SimulationError(std::string("cannot write checkpoint ") + e.what());
  }
  const std::string tmp = target + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f.write(data.data(), static_cast<std::streamsize>(data.size()));
    f.flush();
    if (!f) {
      const int err = errno;
      f.close();
      std::remove(tmp.c_str());  // no partial checkpoint is left behind
      throw SimulationError("cannot write checkpoint " + tmp + ": " + std::strerror(err));
    }
  }
  if (std::rename(tmp.c_str(), target.c_str()) != 0) {
    const int err = errno;
    std::remove(tmp.c_str());
    throw SimulationError("cannot rename checkpoint to " + target + ": " + std::strerror(err));
  }
}

Simulation Simulation::load_checkpoint(const std::string& path, std::string* extra) {
  // Only a regular file has a size to bound the read by: /dev/zero or a pipe
  // would be read until memory runs out, a directory reads as empty ("bad
  // magic"). Symbolic links are followed.
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st))
    throw SimulationError("cannot open checkpoint " + path + ": no such file");
  if (!std::filesystem::is_regular_file(st))
    throw SimulationError("cannot read checkpoint " + path + ": not a regular file (" +
                          (std::filesystem::is_directory(st) ? "a directory" : "a device, pipe or socket") +
                          ")");
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw SimulationError("cannot read checkpoint " + path + ": " + ec.message());
  std::ifstream f(path, std::ios::binary);
  if (!f) throw SimulationError("cannot open checkpoint " + path);
  // At most the size seen above (a file growing meanwhile is cut there; its
  // checksum then fails); the counts inside are checked against it.
  std::string data(static_cast<std::size_t>(size), '\0');
  f.read(data.data(), static_cast<std::streamsize>(size));
  data.resize(static_cast<std::size_t>(f.gcount()));
  auto impl = std::make_unique<Impl>();
  impl->deserialize(data, extra);
  return Simulation(std::move(impl));
}

}  // namespace granular::md
