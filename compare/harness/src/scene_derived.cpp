// What each task of a scene derives from it (scene.hpp): the point and
// replica seeds, a replica's share of the snapshots, --replicas, the grids of
// hydro_fields for an MD point's N and the DSMC snapshots the tail needs.
#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "granular/compare/harness/scene.hpp"
#include "granular/compare/stats/fields.hpp"
#include "granular/compare/stats/tail.hpp"

namespace granular::compare {

std::vector<int> fields_grids(const Scene& s, std::uint64_t particles) {
  std::vector<int> grids;
  for (int m : s.field_cells) {
    // max of a point too small for one cell stays 0 and is refused by require_fields_grid.
    const int g = m == 0 ? finest_fields_grid(particles) : m;
    if (std::find(grids.begin(), grids.end(), g) == grids.end())
      grids.push_back(g);  // explicit repeats are refused
  }
  return grids;
}

std::uint64_t dsmc_tail_snapshots(const Scene& s) {
  if (!s.wants("tail")) return 0;
  const std::uint64_t n = s.dsmc.particles;
  const std::uint64_t have = n * static_cast<std::uint64_t>(s.sampling.snapshots);
  if (s.dsmc.tail_samples <= have) return 0;
  // Rounded up so that the snapshots in all are a multiple of the tail's batches (equal batches).
  const std::uint64_t extra = (s.dsmc.tail_samples - have + n - 1) / n;
  const std::uint64_t all = extra + static_cast<std::uint64_t>(s.sampling.snapshots), b = tail_batches;
  return extra + (b - all % b) % b;
}

namespace {
std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
std::uint64_t bits(double x) {
  std::uint64_t u;
  static_assert(sizeof u == sizeof x);
  std::memcpy(&u, &x, sizeof u);
  return u;
}
}  // namespace

std::uint64_t point_seed(std::uint64_t scene_seed, double e, double nu, Method m) {
  std::uint64_t h = splitmix64(scene_seed);
  h = splitmix64(h ^ bits(e));
  h = splitmix64(h ^ bits(nu));
  return splitmix64(h ^ static_cast<std::uint64_t>(m));
}

std::uint64_t replica_seed(std::uint64_t seed, int replica) {
  if (replica == 0) return seed;
  return splitmix64(splitmix64(seed) ^
                    splitmix64(0x5265706C69636121ull + static_cast<std::uint64_t>(replica)));
}

int replica_snapshots(int snapshots, int replicas, int replica) {
  return snapshots / replicas + (replica < snapshots % replicas ? 1 : 0);
}

int parse_replicas(const std::string& text, const std::string& name) {
  const auto bad = [&]() {
    return UsageError(name + " = " + text + " is not an integer in [1, " + std::to_string(max_replicas) +
                      "]");
  };
  if (text.empty() || text.size() > 6) throw bad();
  for (char c : text)
    if (c < '0' || c > '9') throw bad();
  const int m = std::stoi(text);
  if (m < 1 || m > max_replicas) throw bad();
  return m;
}

}  // namespace granular::compare
