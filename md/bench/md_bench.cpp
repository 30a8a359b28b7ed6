// Benchmark of the MD engine: collisions per second on one core, the share
// of cell crossings, kicks and stale events, and memory per particle.
//
//   md_bench [--particles N] [--nu NU | --box L] [--e E] [--forcing F]
//            [--scheme pairs|sync] [--kick-ratio R] [--cell C (0: automatic)]
//            [--collisions C] [--warmup W] [--seed S]
//   md_bench --suite     the sizes of the issue (reference box 105.3), briefly,
//                        then the cost per collision at N = 1e6 over N = 1e4
//   md_bench --memory    this machine's memory: the time of a dependent load
//                        and of a prefetched random load, at the working sets
//                        of N = 1e4 and 1e6 (what the flatness figure rests on)
//
// Figures are wall-clock on whatever machine runs it; a shared machine
// drifts by tens of percent between runs.
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <algorithm>
#include <fstream>
#include <string>
#include <random>
#include <stdexcept>
#include <vector>

#include <sys/mman.h>

#include "granular/md/simulation.hpp"

using namespace granular::md;

namespace {

// A "VmHWM:" (peak) or "VmRSS:" (current) line of /proc/self/status, in kB.
long status_kb(const char* key) {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind(key, 0) == 0) return std::atol(line.c_str() + 6);
  return -1;
}

// CPU time of this process [s]: on a shared machine it excludes the time
// other jobs hold the core (not their effect on the caches).
double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Case {
  std::uint64_t n = 20000;
  double nu = 0.214, box = 0, e = 1, forcing = 0, kick_ratio = 10, cell = 0;  // cell 0: the engine's automatic side
  KickScheme scheme = KickScheme::RandomPairs;
  std::uint64_t collisions = 2000000, warmup = 0, seed = 1;
};

void header() {
  std::printf("%9s %7s %8s %4s %5s %5s %5s %10s %12s %10s %8s %8s %8s %9s %9s\n", "N", "nu", "L", "cell", "e", "F", "kick",
              "collisions", "coll/s", "cpu coll/s", "cross/c", "kicks/c", "stale/c", "B/part", "rssB/part");
}

/// Runs one case, prints its line, returns CPU collisions per second.
double run(const Case& c) {
  const long rss0 = status_kb("VmRSS:");
  Params p;
  p.particles = c.n;
  p.box = c.box;
  p.volume_fraction = c.box > 0 ? 0 : c.nu;
  p.restitution = c.e;
  p.forcing = c.forcing;
  p.kick_scheme = c.scheme;
  p.kick_frequency_ratio = c.kick_ratio;
  p.min_cell_size = c.cell;
  p.seed = c.seed;
  p.fixed_run_time = true;
  p.check_every_event = false;
  Simulation sim(p);
  const std::uint64_t warm = c.warmup ? c.warmup : 2 * c.n;  // leave the lattice: ~4 collisions per particle
  sim.run_collisions(warm);
  const Counters a = sim.counters();
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = cpu_seconds();
  sim.run_collisions(c.collisions);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu = cpu_seconds() - cpu0;
  const Counters b = sim.counters();
  const double coll = static_cast<double>(b.collisions - a.collisions);
  const long rss = status_kb("VmHWM:") - rss0;
  std::printf("%9llu %7.4f %8.2f %4.2g %5.2f %5.2f %5s %10.0f %12.4g %10.4g %8.3f %8.3f %8.3f %9.1f %9.1f\n",
              static_cast<unsigned long long>(c.n), sim.geometry().volume_fraction, sim.geometry().box, sim.geometry().box / sim.cells_per_side(), c.e,
              c.forcing, c.forcing > 0 ? (c.scheme == KickScheme::Synchronous ? "sync" : "pairs") : "-", coll,
              coll / secs, coll / cpu, static_cast<double>(b.cell_crossings - a.cell_crossings) / coll,
              static_cast<double>(b.kick_events - a.kick_events) / coll,
              static_cast<double>(b.invalid_events - a.invalid_events) / coll,
              static_cast<double>(sim.memory_bytes()) / static_cast<double>(c.n),
              rss > 0 ? 1024.0 * static_cast<double>(rss) / static_cast<double>(c.n) : -1.0);
  std::fflush(stdout);
  return coll / cpu;
}

/// The memory probe: over `bytes` of 64-byte lines (2 MB aligned and advised
/// for huge pages, as the engine's arrays), (1) a chase through all lines in
/// one random cycle, each load's address the previous load's value: the
/// latency of one cache miss; (2) loads of random lines in a known order,
/// each requested 16 loads ahead: the cost per line when misses overlap.
/// Their ratio is how much overlapping the misses gains (beyond the last
/// level cache: about how many misses the core keeps in flight). Prints one
/// line.
void memory_probe(std::size_t bytes) {
  struct alignas(64) Line {
    std::uint64_t next;
    char pad[56];
  };
  const std::size_t n = bytes / sizeof(Line);
  constexpr std::size_t huge = std::size_t{2} << 20;
  const std::size_t alloc = (n * sizeof(Line) + huge - 1) / huge * huge;
  Line* a = static_cast<Line*>(std::aligned_alloc(huge, alloc));
  if (a == nullptr) throw std::runtime_error("memory probe: allocation failed");
  ::madvise(a, alloc, MADV_HUGEPAGE);
  std::mt19937_64 rng(1);
  // Sattolo's algorithm: a random cyclic permutation, one cycle through all lines.
  std::vector<std::uint32_t> perm(n);
  for (std::size_t i = 0; i < n; ++i) perm[i] = static_cast<std::uint32_t>(i);
  for (std::size_t i = n - 1; i > 0; --i) std::swap(perm[i], perm[rng() % i]);
  for (std::size_t i = 0; i < n; ++i) a[i].next = perm[i];
  const std::size_t steps = 4000000;
  std::uint64_t k = 0;
  for (std::size_t s = 0; s < n; ++s) k = a[k].next;  // warm the caches and TLB once
  auto t0 = std::chrono::steady_clock::now();
  for (std::size_t s = 0; s < steps; ++s) k = a[k].next;
  const double chase = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() / steps;
  std::vector<std::uint32_t> order(steps);
  for (auto& o : order) o = static_cast<std::uint32_t>(rng() % n);
  constexpr std::size_t ahead = 16;
  std::uint64_t sum = k;
  t0 = std::chrono::steady_clock::now();
  for (std::size_t s = 0; s < steps; ++s) {
    if (s + ahead < steps) __builtin_prefetch(&a[order[s + ahead]]);
    sum += a[order[s]].next;
  }
  const double gather = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() / steps;
  std::free(a);
  volatile std::uint64_t keep = sum;  // the loads' results are used
  (void)keep;
  std::printf("%12.1f %18.1f %22.1f %16.0f\n", static_cast<double>(bytes) / 1e6, chase, gather, chase / gather);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  Case c;
  bool suite = false, memory = false;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    auto val = [&]() -> const char* {
      if (k + 1 >= argc) {
        std::fprintf(stderr, "md_bench: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++k];
    };
    if (a == "--suite") suite = true;
    else if (a == "--memory") memory = true;
    else if (a == "--particles") c.n = std::strtoull(val(), nullptr, 10);
    else if (a == "--nu") c.nu = std::atof(val());
    else if (a == "--box") c.box = std::atof(val());
    else if (a == "--e") c.e = std::atof(val());
    else if (a == "--forcing") c.forcing = std::atof(val());
    else if (a == "--kick-ratio") c.kick_ratio = std::atof(val());
    else if (a == "--cell") c.cell = std::atof(val());
    else if (a == "--collisions") c.collisions = std::strtoull(val(), nullptr, 10);
    else if (a == "--warmup") c.warmup = std::strtoull(val(), nullptr, 10);
    else if (a == "--seed") c.seed = std::strtoull(val(), nullptr, 10);
    else if (a == "--scheme") c.scheme = std::strcmp(val(), "sync") == 0 ? KickScheme::Synchronous : KickScheme::RandomPairs;
    else {
      std::fprintf(stderr, "md_bench: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  try {
    if (memory) {
      // The engine's arrays at nu = 0.214 (md/README.md): 140 bytes per particle.
      std::printf("# one core; working set of N = 1e4 is 1.4 MB, of N = 1e6 140 MB\n");
      std::printf("%12s %18s %22s %16s\n", "MB", "dependent ns/load", "prefetched ns/load", "ratio");
      for (double mb : {1.4, 14.0, 140.0}) memory_probe(static_cast<std::size_t>(mb * 1e6));
      return 0;
    }
    header();
    if (!suite) {
      (void)run(c);
      return 0;
    }
    // The sizes, in increasing N so that the peak-RSS column is that
    // of each case: N = 1e4 and 1e6 at nu = 0.214 (flatness of the cost),
    // and the reference box L = 105.3 at nu0 = 0.0429 (N = 95,495) and
    // 5 nu0 = 0.214 (N = 477,500), elastic and forced (e = 0.9, both kick schemes).
    std::vector<Case> cases;
    auto at_nu = [&](std::uint64_t n) {
      Case r = c;
      r.n = n;
      r.box = 0;
      r.nu = 0.214;
      return r;
    };
    const std::size_t small = cases.size();
    cases.push_back(at_nu(10000));
    for (std::uint64_t n : {95495ull, 477500ull}) {
      Case r = c;
      r.n = n;
      r.box = 105.3;
      cases.push_back(r);
      if (n == 95495) {  // against the automatic (larger) cells: side 1
        Case unit = r;
        unit.cell = 1;
        cases.push_back(unit);
      }
      r.e = 0.9;
      r.forcing = 1;
      r.collisions = std::max<std::uint64_t>(c.collisions / 5, 1);  // kicks make these ~10x slower
      r.scheme = KickScheme::RandomPairs;
      cases.push_back(r);
      r.scheme = KickScheme::Synchronous;
      cases.push_back(r);
    }
    const std::size_t large = cases.size();
    cases.push_back(at_nu(1000000));
    std::vector<double> rate;
    for (const Case& r : cases) rate.push_back(run(r));
    // The flatness target: cost per collision at N = 1e6 over that
    // at N = 1e4 (both nu = 0.214, elastic), at most 1.5.
    std::printf("cost per collision, N = 1e6 over N = 1e4 (nu = 0.214, elastic; target <= 1.5): %.2f\n",
                rate[small] / rate[large]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "md_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
