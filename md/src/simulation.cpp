// Event-driven MD of smooth inelastic hard spheres (docs/physics.md).
//
// Scheme (why it is shaped this way):
// - Lazy clocks: each particle stores its position at its own time t_i; only
//   the particles of an event are moved. Neighbour positions are
//   extrapolated on the fly during predictions.
// - One event per particle: the earliest of (its best predicted collision,
//   its next cell crossing). A collision event stores the partner's velocity
//   change counter at prediction time; when it fires and the counter has
//   moved, the event is stale and the particle is simply re-predicted
//   (lazy invalidation, no search through other particles' events).
// - Cell list with cells of side >= sigma; a cell crossing scans only the 9
//   cells that enter the neighbourhood (velocity unchanged, earlier finds
//   stay valid), which makes crossings about a third of a full prediction.
// - Calendar: a bounded calendar queue (G. Paul, J. Comput. Phys. 221, 615
//   (2007)): time buckets of ~2 events, doubly linked lists threaded through
//   the event records, an overflow list beyond the current year; O(1) per
//   update, against the binary heap's O(log N) cache misses at large N.
// - Particle data is one 64-byte record (position, velocity, clock, counter,
//   cell): a neighbour costs one cache line, which is what dominates at
//   large N (the snapshot exposes it as a strided array).
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <vector>

#include <sys/mman.h>

#include "granular/md/simulation.hpp"
#include "rng.hpp"

#ifdef __SSE2__
#include <emmintrin.h>
#endif

namespace granular::md {

namespace {

constexpr double inf = std::numeric_limits<double>::infinity();

// Branch-free scalar helpers. GCC turns `c ? a : b` on doubles into a
// branch, which costs a pipeline flush whenever c is a coin toss (as it is
// for most tests on neighbours: md/README.md, "Scheme"); these are bit
// operations on masks, and sqrtsd without the errno check of std::sqrt.
#ifdef __SSE2__
inline double select(bool c, double a, double b) {
  const __m128d m = _mm_castsi128_pd(_mm_set1_epi64x(-static_cast<long long>(c)));
  return _mm_cvtsd_f64(_mm_or_pd(_mm_and_pd(m, _mm_set_sd(a)), _mm_andnot_pd(m, _mm_set_sd(b))));
}
/// sqrt(max(x, 0)).
inline double sqrt_nonneg(double x) {
  const __m128d y = _mm_max_sd(_mm_set_sd(x), _mm_setzero_pd());
  return _mm_cvtsd_f64(_mm_sqrt_sd(y, y));
}
#else
inline double select(bool c, double a, double b) { return c ? a : b; }
inline double sqrt_nonneg(double x) { return std::sqrt(x > 0 ? x : 0.0); }
#endif
// Overlap accepted as rounding at contact: |r|^2 - sigma^2 down to -1e-9
// (relative 5e-10 in distance). Deeper is an error, never silently fixed.
constexpr double overlap_tolerance = 1e-9;
constexpr double contact_band = 1e-9;
constexpr double grazing_ratio2 = 1e-20;
constexpr std::uint32_t no_partner = 0xffffffffu;

struct alignas(64) Particle {
  double x, y, z;       ///< position at time t
  double vx, vy, vz;    ///< velocity
  double t;             ///< the particle's own clock
  std::uint32_t count;  ///< velocity changes so far (collision or kick)
  std::int32_t next;    ///< next particle in the same cell (-1: none); here
                        ///< so that walking a cell costs one cache line per particle
};
static_assert(sizeof(Particle) == 64);

constexpr std::uint32_t nil = 0xffffffffu;            ///< end of a calendar list
constexpr std::uint32_t overflow_slot = 0xffffffffu;  ///< calendar slot of the overflow list

// The particle's event and its calendar node in one cache line: an update
// of the calendar touches the record that the prediction has just written.
struct alignas(64) Event {
  double coll_time;       ///< best predicted collision (inf: none)
  double cross_time;      ///< next cell crossing
  double key;             ///< calendar key, min(coll_time, cross_time)
  std::uint32_t partner;  ///< collision partner (no_partner: none)
  std::uint32_t partner_count;
  std::int32_t cross_dir;  ///< 2*dim + (1 if towards +)
  std::int32_t cell;       ///< the particle's cell
  std::uint32_t cal_prev;  ///< neighbours in the calendar list (nil: none)
  std::uint32_t cal_next;
  std::uint32_t cal_slot;   ///< calendar bucket (ring slot) or overflow_slot
  std::int32_t cx, cy, cz;  ///< the cell's coordinates, kept with it: decoding
                            ///< the index costs three integer divisions on the
                            ///< way to every scan's first loads
};
static_assert(sizeof(Event) == 64);

/// Events per calendar bucket the width is tuned for, and the length of a
/// calendar year in mean times to the next event (sets the ring size)
/// (measured: md/README.md).
constexpr double events_per_bucket = 2.0;
constexpr double year_in_mean_times = 1.0;

/// Buckets in the calendar ring: a power of two >= year * N / events_per_bucket.
std::uint32_t ring_size(std::uint32_t n) {
  const double want = year_in_mean_times * n / events_per_bucket;
  std::uint32_t nb = 1;
  while (nb < want && nb < (1u << 31)) nb *= 2;
  return nb;
}

// Transparent huge pages for the big arrays: at N ~ 1e6 every event touches
// a few random cache lines in ~100 MB, and 4 kB pages add a TLB miss to most
// of them. Advice only: without THP nothing changes.
void advise_huge_pages(const void* data, std::size_t bytes) {
#ifdef MADV_HUGEPAGE
  constexpr std::uintptr_t huge = std::uintptr_t{2} << 20;
  const std::uintptr_t a = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t lo = (a + huge - 1) & ~(huge - 1), hi = (a + bytes) & ~(huge - 1);
  if (hi > lo) ::madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#else
  (void)data, (void)bytes;
#endif
}

/// Fills v with n copies of x in fresh memory advised for huge pages before
/// it is first touched.
template <class T>
void assign_huge(std::vector<T>& v, std::size_t n, const T& x) {
  std::vector<T>().swap(v);
  v.reserve(n);
  advise_huge_pages(v.data(), n * sizeof(T));
  v.assign(n, x);
}

constexpr char checkpoint_magic[8] = {'G', 'R', 'M', 'D', 'C', 'K', 'P', '2'};

}  // namespace

struct Simulation::Impl {
  Params p;
  Geometry g;
  double L = 0, half_L = 0, w = 0, inv_w = 0;
  int nc = 0;
  std::uint32_t N = 0;

  std::vector<Particle> part;
  std::vector<Event> ev;
  std::vector<std::int32_t> head;  ///< first particle of each cell (-1: empty)
  // Scratch of the re-prediction sweep (synchronous kicks of all particles
  // only; empty otherwise); not state.
  struct alignas(64) SweepRecord {
    double x, y, z, vx, vy, vz;
    double best;            ///< earliest collision found so far
    std::uint32_t partner;  ///< its partner (no_partner: none)
    std::uint32_t id;       ///< the particle
  };
  static_assert(sizeof(SweepRecord) == 64);
  std::vector<SweepRecord> sweep_rec;
  // Scratch of the subset kicks (Params::kicked_particles); not state.
  std::vector<std::uint8_t> kick_mark;
  std::vector<std::uint32_t> kick_drawn, kick_chosen;
  std::vector<double> kick_w;
  // Calendar queue (G. Paul, J. Comput. Phys. 221, 615 (2007)): a ring of
  // cal_mask + 1 buckets of width cal_width holding the events of the
  // current "year" [cal_cur, cal_year_end) (absolute bucket numbers counted
  // from cal_origin), a doubly linked list per bucket, and one overflow list
  // for the later events, redistributed when a year ends.
  std::vector<std::uint32_t> cal_head;
  std::uint32_t cal_mask = 0;
  std::uint32_t cal_overflow = nil;
  std::uint64_t cal_in_buckets = 0;  ///< events in the ring (not in the overflow list)
  double cal_origin = 0, cal_width = 1, cal_inv_width = 1;
  std::int64_t cal_cur = 0, cal_year_end = 0;
  std::vector<double> last_collision;  ///< only with the TC model

  double now = 0;
  Counters cnt;
  detail::Rng rng_forcing{1, detail::stream_forcing};
  double kick_dt = 0;  ///< mean kick interval per particle
  double next_kick = inf;
  double kinetic = 0;  ///< running (1/2) sum v^2
  // Window accumulators (since the last snapshot).
  double win_t0 = 0, ke_integral = 0, ke_t = 0, virial = 0;
  std::uint64_t win_coll0 = 0, win_kick0 = 0;
  // Re-estimation of the kick interval / collapse detector.
  double est_t0 = 0, est_ke_integral = 0;
  std::uint64_t est_coll0 = 0;

  CollisionHook hook;
  const volatile std::sig_atomic_t* stop_flag = nullptr;
  bool was_interrupted = false;

  // ---------------------------------------------------------------- setup
  void init_geometry() {
    g = md::validate(p);
    N = static_cast<std::uint32_t>(p.particles);
    L = g.box;
    half_L = 0.5 * L;
    // At least 5 (validate: L >= 5 min_cell_size; guards the rounding of L / (L / 5)).
    nc = std::max(5, static_cast<int>(std::floor(L / g.min_cell_size)));
    w = L / nc;
    inv_w = 1.0 / w;
  }

  void allocate() {
    assign_huge(part, N, Particle{});
    assign_huge(ev, N, Event{});
    assign_huge(head, static_cast<std::size_t>(nc) * nc * nc, std::int32_t{-1});
    const std::uint32_t nb = ring_size(N);
    assign_huge(cal_head, nb, nil);
    cal_mask = nb - 1;
    if (p.tc > 0) last_collision.assign(N, -inf);
    allocate_scratch();
  }
  /// Scratch that is not state (also after loading a checkpoint).
  void allocate_scratch() {
    if (p.forcing > 0 && p.kick_scheme == KickScheme::Synchronous && !subset_kicks()) {
      assign_huge(sweep_rec, N, SweepRecord{});
    }
  }

  void place_on_lattice() {
    detail::Rng rng(p.seed, detail::stream_initial);
    const bool fcc = p.lattice == Lattice::Fcc;
    const int basis = fcc ? 4 : 1;
    int k = static_cast<int>(std::ceil(std::cbrt(static_cast<double>(N) / basis)));
    while (static_cast<std::uint64_t>(basis) * k * k * k < N) ++k;
    const double a = L / k;
    const double nearest = fcc ? a / std::numbers::sqrt2 : a;
    if (!(nearest > 1.0 + 1e-9)) {
      const double sites = static_cast<double>(basis) * k * k * k;
      // Largest nu this lattice holds for this N: nearest-neighbour distance 1.
      const double a_min = fcc ? std::numbers::sqrt2 : 1.0;
      const double nu_max = static_cast<double>(N) * std::numbers::pi / (6.0 * std::pow(a_min * k, 3));
      char msg[400];
      std::snprintf(
          msg, sizeof msg,
          "volume_fraction = %.6g: the %s lattice needed for %u particles (%.0f sites, %d cells per "
          "side) overlaps; this N holds at most nu = %.6g on it",
          g.volume_fraction, fcc ? "FCC" : "simple cubic", N, sites, k, nu_max);
      throw ParameterError(std::string(msg));
    }
    static const double fcc_basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
    const std::uint64_t sites = static_cast<std::uint64_t>(basis) * k * k * k;
    std::vector<std::uint32_t> order(sites);
    for (std::uint64_t s = 0; s < sites; ++s) order[s] = static_cast<std::uint32_t>(s);
    // Random subset of the sites (partial Fisher-Yates) so that a partly
    // filled lattice is still homogeneous.
    for (std::uint32_t i = 0; i < N; ++i) std::swap(order[i], order[i + rng.below(sites - i)]);
    for (std::uint32_t i = 0; i < N; ++i) {
      const std::uint64_t s = order[i];
      const int b = static_cast<int>(s % basis);
      const std::uint64_t c = s / basis;
      const int ix = static_cast<int>(c % k), iy = static_cast<int>((c / k) % k),
                iz = static_cast<int>(c / k / k);
      const double off = 0.25;  // keep sites off cell boundaries
      Particle& q = part[i];
      q.x = (ix + off + (fcc ? fcc_basis[b][0] : 0)) * a;
      q.y = (iy + off + (fcc ? fcc_basis[b][1] : 0)) * a;
      q.z = (iz + off + (fcc ? fcc_basis[b][2] : 0)) * a;
      q.t = 0;
      q.count = 0;
    }
    double T0 = p.initial_temperature;
    if (T0 == 0) {
      if (p.forcing > 0 && p.restitution < 1)
        // Energy balance of the brief with a2 = 0: T^{3/2} = 3F / (2 sqrt(pi)(1-e^2) n chi).
        T0 = std::pow(3.0 * p.forcing /
                          (2.0 * std::sqrt(std::numbers::pi) * (1.0 - p.restitution * p.restitution) *
                           g.number_density * g.chi),
                      2.0 / 3.0);
      else
        T0 = 1.0;
    }
    double m[3] = {0, 0, 0};
    for (auto& q : part) {
      q.vx = rng.normal();
      q.vy = rng.normal();
      q.vz = rng.normal();
      m[0] += q.vx, m[1] += q.vy, m[2] += q.vz;
    }
    for (double& c : m) c /= N;
    double s2 = 0;
    for (auto& q : part) {
      q.vx -= m[0], q.vy -= m[1], q.vz -= m[2];
      s2 += q.vx * q.vx + q.vy * q.vy + q.vz * q.vz;
    }
    const double scale = std::sqrt(3.0 * N * T0 / s2);
    for (auto& q : part) q.vx *= scale, q.vy *= scale, q.vz *= scale;
  }

  void start() {
    rebuild_cells();
    if (p.spatial_sort) spatial_sort();
    kinetic = recompute_kinetic();
    ke_t = win_t0 = est_t0 = now;
    if (p.forcing > 0) {
      const double T = 2.0 * kinetic / (3.0 * N);
      kick_dt = p.kick_interval > 0
                    ? p.kick_interval
                    : 1.0 / (p.kick_frequency_ratio * enskog_collision_frequency(g.number_density, g.chi, T));
      schedule_first_kick();
    }
    predict_all();
  }

  void schedule_first_kick() {
    next_kick = p.kick_scheme == KickScheme::Synchronous ? now + kick_step() : now + pair_kick_wait();
  }
  // Pair kicks form a Poisson process of rate N / (2 kick_dt): each kicks two
  // particles, so each particle is kicked once per kick_dt on average.
  double pair_kick_wait() { return rng_forcing.exponential() * 2.0 * kick_dt / N; }

  // ---------------------------------------------------------------- cells
  int cell_coord(double x) const {
    int c = static_cast<int>(x * inv_w);
    return c < 0 ? 0 : (c >= nc ? nc - 1 : c);
  }
  int cell_index(int cx, int cy, int cz) const { return (cz * nc + cy) * nc + cx; }
  /// Puts i into the cell of coordinates (cx, cy, cz).
  void cell_insert(std::uint32_t i, int cx, int cy, int cz) {
    Event& e = ev[i];
    e.cell = cell_index(cx, cy, cz);
    e.cx = cx, e.cy = cy, e.cz = cz;
    cell_push(i);
  }
  /// Links i into the list of its recorded cell.
  void cell_push(std::uint32_t i) {
    const int c = ev[i].cell;
    part[i].next = head[c];
    head[c] = static_cast<std::int32_t>(i);
  }
  // Singly linked: cells hold about one particle (cell side ~ sigma), so
  // finding the predecessor is cheaper than keeping a prev array in memory.
  void cell_remove(std::uint32_t i) {
    std::int32_t* link = &head[ev[i].cell];
    while (*link != static_cast<std::int32_t>(i)) link = &part[*link].next;
    *link = part[i].next;
  }
  void rebuild_cells() {
    std::fill(head.begin(), head.end(), -1);
    for (std::uint32_t i = N; i-- > 0;) {
      Particle& q = part[i];
      for (double* x : {&q.x, &q.y, &q.z}) {
        if (*x >= L) *x -= L;
        if (*x < 0) *x += L;
      }
      cell_insert(i, cell_coord(q.x), cell_coord(q.y), cell_coord(q.z));
    }
  }

  // ------------------------------------------------------------- calendar
  // Each particle has one node (in its Event). Insert and delete are O(1);
  // the minimum is found by scanning the current bucket (~events_per_bucket
  // nodes) and skipping empty buckets. The minimum is taken in the total
  // order (key, particle), so the event sequence does not depend on the
  // order of the lists, and the calendar can be rebuilt at any time without
  // changing the run (it is, every N collisions, to re-tune the width).

  /// Position of time t on the calendar in buckets (absolute).
  double cal_pos(double t) const { return (t - cal_origin) * cal_inv_width; }

  /// The slot the key belongs to under the current year: overflow beyond
  /// the year, the current bucket for keys before it (an event predicted at
  /// a kick time earlier than the current bucket), else its own bucket.
  std::uint32_t cal_slot_of(double key) const {
    const double a = cal_pos(key);
    if (!(a < static_cast<double>(cal_year_end))) return overflow_slot;
    const std::int64_t b = a < static_cast<double>(cal_cur) ? cal_cur : static_cast<std::int64_t>(a);
    return static_cast<std::uint32_t>(b) & cal_mask;
  }
  std::uint32_t& cal_list(std::uint32_t slot) {
    return slot == overflow_slot ? cal_overflow : cal_head[slot];
  }

  void cal_link(std::uint32_t i, std::uint32_t slot) {
    Event& e = ev[i];
    std::uint32_t& h = cal_list(slot);
    e.cal_slot = slot;
    e.cal_prev = nil;
    e.cal_next = h;
    if (h != nil) ev[h].cal_prev = i;
    h = i;
    if (slot != overflow_slot) ++cal_in_buckets;
  }
  void cal_unlink(std::uint32_t i) {
    const Event& e = ev[i];
    if (e.cal_prev != nil)
      ev[e.cal_prev].cal_next = e.cal_next;
    else
      cal_list(e.cal_slot) = e.cal_next;
    if (e.cal_next != nil) ev[e.cal_next].cal_prev = e.cal_prev;
    if (e.cal_slot != overflow_slot) --cal_in_buckets;
  }
  /// Requests the list head of the bucket i's event will be filed in (a
  /// random entry of the ring, a cache miss at large N), some work before
  /// cal_update needs it.
  void prefetch_filing(std::uint32_t i) const {
    const Event& e = ev[i];
    const std::uint32_t slot = cal_slot_of(std::min(e.coll_time, e.cross_time));
    if (slot != overflow_slot) __builtin_prefetch(&cal_head[slot]);
  }
  /// Re-files i after its event changed.
  void cal_update(std::uint32_t i) {
    Event& e = ev[i];
    e.key = std::min(e.coll_time, e.cross_time);
    const std::uint32_t slot = cal_slot_of(e.key);
    if (slot == e.cal_slot) return;
    cal_unlink(i);
    cal_link(i, slot);
  }

  /// Rebuilds the calendar from the events: origin now, width tuned so that
  /// a bucket holds ~events_per_bucket events (the event rate estimated as
  /// N / mean time to the next event), one year of as many buckets as the
  /// ring has.
  void cal_build() {
    double sum = 0, first = inf;
    std::uint64_t finite = 0;
    for (Event& e : ev) {
      e.key = std::min(e.coll_time, e.cross_time);
      if (e.key < inf) sum += e.key - now, ++finite, first = std::min(first, e.key);
    }
    const double mean = finite > 0 ? sum / static_cast<double>(finite) : 0.0;
    if (mean > 0) {
      // Wide enough that the earliest event falls in the first half-year
      // (few particles with similar event times would otherwise all land
      // in the overflow list).
      const double ring = static_cast<double>(cal_mask) + 1.0;
      cal_width = std::max(events_per_bucket * mean / N, 2.0 * (first - now) / ring);
      cal_inv_width = 1.0 / cal_width;
    }
    cal_origin = now;
    cal_cur = 0;
    cal_year_end = static_cast<std::int64_t>(cal_mask) + 1;
    std::fill(cal_head.begin(), cal_head.end(), nil);
    cal_overflow = nil;
    cal_in_buckets = 0;
    for (std::uint32_t i = N; i-- > 0;) cal_link(i, cal_slot_of(ev[i].key));
  }

  /// Starts the next year: the overflow events that fall into it move to
  /// their buckets.
  void cal_next_year() {
    cal_year_end += static_cast<std::int64_t>(cal_mask) + 1;
    for (std::uint32_t k = cal_overflow; k != nil;) {
      const std::uint32_t next = ev[k].cal_next;
      const std::uint32_t slot = cal_slot_of(ev[k].key);
      if (slot != overflow_slot) {
        cal_unlink(k);
        cal_link(k, slot);
      }
      k = next;
    }
  }

  /// Requests the particle records k's event reads first, k's event record
  /// being at hand: its own, and for a collision the partner's particle (the
  /// stale check) and event record (the partner's prediction starts there).
  void prefetch_event(std::uint32_t k) const {
    const Event& e = ev[k];
    __builtin_prefetch(&part[k]);
    if (e.coll_time <= e.cross_time && e.partner != no_partner) {
      __builtin_prefetch(&part[e.partner]);
      __builtin_prefetch(&ev[e.partner]);
    }
  }

  /// The particle of the earliest event in the order (key, particle), or
  /// nil when no event is finite.
  std::uint32_t cal_top() {
    for (;;) {
      const std::uint32_t h = cal_head[static_cast<std::uint32_t>(cal_cur) & cal_mask];
      if (h != nil) {
        std::uint32_t best = h;
        double bk = ev[h].key;
        // The bucket's events come next: fetch their particle records, and
        // their partners' records, now, so the misses overlap (the
        // lookahead below covers only the first two events of a bucket:
        // measured, md/README.md).
        prefetch_event(h);
        for (std::uint32_t k = ev[h].cal_next; k != nil; k = ev[k].cal_next) {
          prefetch_event(k);
          const double kk = ev[k].key;
          if (kk < bk || (kk == bk && k < best)) best = k, bk = kk;
        }
        return best;
      }
      if (cal_in_buckets == 0) {
        // Only overflow events left (a long quiet spell): rebuild around
        // them; if none is finite there is no event.
        cal_build();
        if (cal_in_buckets == 0) return nil;
        continue;
      }
      if (++cal_cur == cal_year_end) cal_next_year();
      // A pipeline over the next three buckets, each stage reading only
      // records requested one bucket earlier: the first event record of
      // bucket +3; the second of bucket +2; for the first two events of
      // bucket +1 the records they read first (prefetch_event) and the
      // third event record. The bucket's first event to run is any of its
      // events (the lists are not in time order), so without the second
      // its partner's records arrived late about half the time (measured:
      // md/README.md).
      if (const std::uint32_t n = cal_head[static_cast<std::uint32_t>(cal_cur + 3) & cal_mask]; n != nil)
        __builtin_prefetch(&ev[n]);
      if (const std::uint32_t n = cal_head[static_cast<std::uint32_t>(cal_cur + 2) & cal_mask]; n != nil) {
        const std::uint32_t m = ev[n].cal_next;
        if (m != nil) __builtin_prefetch(&ev[m]);
      }
      if (const std::uint32_t n = cal_head[static_cast<std::uint32_t>(cal_cur + 1) & cal_mask]; n != nil) {
        const Event& e = ev[n];
        prefetch_event(n);
        if (e.cal_next != nil) {
          prefetch_event(e.cal_next);
          const std::uint32_t m = ev[e.cal_next].cal_next;
          if (m != nil) __builtin_prefetch(&ev[m]);
        }
      }
    }
  }

  // ------------------------------------------------------------ prediction
  void advance(Particle& q) const {
    const double dt = now - q.t;
    q.x += q.vx * dt;
    q.y += q.vy * dt;
    q.z += q.vz * dt;
    q.t = now;
  }
  double min_image(double d) const { return d > half_L ? d - L : (d < -half_L ? d + L : d); }

  [[noreturn]] void overlap_error(std::uint32_t i, std::uint32_t j, double r2) const {
    char msg[300];
    std::snprintf(msg, sizeof msg,
                  "overlap of particles %u and %u at t = %.17g: distance %.17g < sigma = 1 (state corrupt)",
                  i, j, now, std::sqrt(std::max(r2, 0.0)));
    throw SimulationError(msg);
  }

  /// Collision time of the pair (i, j) with separation r = r_i - r_j and
  /// relative velocity v = v_i - v_j at time now (minimum image applied);
  /// inf when they do not meet. Symmetric: (j, i) with -r, -v gives the same
  /// time bit for bit.
  ///
  /// Without branches on the outcome: whether a neighbour separates, misses
  /// or meets is a coin toss for the branch predictor (about half of the
  /// pairs separate), and a prediction tests ~10 of them; the root is
  /// computed for every pair and selected. i = j (r = v = 0) gives inf.
  double pair_time(std::uint32_t i, std::uint32_t j, double rx, double ry, double rz, double vx, double vy,
                   double vz) const {
    const double bb = rx * vx + ry * vy + rz * vz;
    const double r2 = rx * rx + ry * ry + rz * rz;
    const double c2 = r2 - 1.0;
    const double v2 = vx * vx + vy * vy + vz * vz;
    const double disc = bb * bb - v2 * c2;
    // Approaching (bb < 0) and not missing (disc >= 0). At contact (within
    // rounding) a normal approach speed below 1e-10 of |g| is rounding
    // noise of a grazing or stuck pair (e -> 0): treating it as a collision
    // "now" would repeat forever, as collide() may see the same pair
    // separating.
    const bool grazing = (c2 < contact_band) & (bb * bb < grazing_ratio2 * v2);
    const bool meet = (bb < 0) & (disc >= 0) & !grazing;
    if (meet & (c2 < -overlap_tolerance)) [[unlikely]]
      overlap_error(i, j, r2);
    // Smaller root of v2 t^2 + 2 b t + c2 = 0 in the cancellation-free form;
    // touching and approaching (c2 <= 0): collide now.
    const double root = c2 / (-bb + sqrt_nonneg(disc));
    return select(meet, now + select(c2 > 0, root, 0.0), inf);
  }

  /// The order of candidate collisions: by time, ties (pairs touching now)
  /// to the smaller partner index, so that a prediction does not depend on
  /// the order of the cell lists or of the sweep.
  static bool earlier(double t, std::uint32_t j, double best, std::uint32_t best_j) {
    return (t < best) | ((t == best) & (t < inf) & (j < best_j));
  }
  /// (best, best_j) <- (t, j) if earlier(), by selects.
  static void keep_earlier(double t, std::uint32_t j, double& best, std::uint32_t& best_j) {
    const bool take = earlier(t, j, best, best_j);
    best = select(take, t, best);
    best_j = take ? j : best_j;
  }

  /// The first particles of the non-empty cells among cells[0, n) into
  /// first, compacted without branches (a cell is empty or not at random),
  /// each prefetched (an empty cell's prefetch goes to particle 0); returns
  /// their number.
  int nonempty_heads(const int* cells, int n, std::int32_t* first) const {
    int m = 0;
    for (int k = 0; k < n; ++k) {
      const std::int32_t f = head[cells[k]];
      __builtin_prefetch(&part[static_cast<std::uint32_t>(f < 0 ? 0 : f)]);
      first[m] = f;
      m += f >= 0;
    }
    return m;
  }

  /// Earliest collision of i (at time now) with the particles of the cell
  /// list starting at particle jj.
  void scan_list(std::uint32_t i, const Particle& a, std::int32_t jj, double& best,
                 std::uint32_t& best_j) const {
    for (; jj >= 0; jj = part[jj].next) {
      const std::uint32_t j = static_cast<std::uint32_t>(jj);
      const Particle& b = part[j];
      const double dtj = now - b.t;
      const double t =
          pair_time(i, j, min_image(a.x - (b.x + b.vx * dtj)), min_image(a.y - (b.y + b.vy * dtj)),
                    min_image(a.z - (b.z + b.vz * dtj)), a.vx - b.vx, a.vy - b.vy, a.vz - b.vz);
      keep_earlier(t, j, best, best_j);  // never taken for j = i (t = inf)
    }
  }

  double crossing(const Particle& a, Event& e) const {
    const int ci[3] = {e.cx, e.cy, e.cz};
    return crossing(a.x, a.y, a.z, a.vx, a.vy, a.vz, ci, e.cross_dir);
  }
  /// Next crossing of a particle at (x, y, z) with velocity v in the cell of
  /// coordinates ci. Selects instead of branches (the signs of v are coin
  /// tosses for the branch predictor); v_d = 0 never crosses in d.
  double crossing(double px, double py, double pz, double pvx, double pvy, double pvz, const int ci[3],
                  std::int32_t& dir) const {
    const double x[3] = {px, py, pz}, v[3] = {pvx, pvy, pvz};
    double best = inf;
    dir = 0;
    for (int d = 0; d < 3; ++d) {
      const double hi = ci[d] + 1 == nc ? L : (ci[d] + 1) * w;
      const double lo = ci[d] == 0 ? 0.0 : ci[d] * w;
      const bool up = v[d] > 0;
      const double q = (select(up, hi, lo) - x[d]) / v[d];
      const double t = select(v[d] != 0, q, inf);
      const bool take = t < best;
      best = select(take, t, best);
      dir = take ? 2 * d + (up ? 1 : 0) : dir;
    }
    return now + std::max(best, 0.0);
  }

  int wrap(int c) const { return c < 0 ? c + nc : (c >= nc ? c - nc : c); }

  void set_event(std::uint32_t i, double coll, std::uint32_t partner) {
    Event& e = ev[i];
    e.coll_time = coll;
    e.partner = partner;
    e.partner_count = partner == no_partner ? 0 : part[partner].count;
  }

  /// The 27 cells of i's neighbourhood into cells, their heads requested.
  void neighbourhood(std::uint32_t i, int* cells) const {
    const int cx = ev[i].cx, cy = ev[i].cy, cz = ev[i].cz;
    const int xm = wrap(cx - 1), xp = wrap(cx + 1);
    int k = 0;
    for (int dz = -1; dz <= 1; ++dz) {
      const int z = wrap(cz + dz);
      for (int dy = -1; dy <= 1; ++dy) {
        const int base = (z * nc + wrap(cy + dy)) * nc;
        cells[k] = base + xm;
        cells[k + 1] = base + cx;
        cells[k + 2] = base + xp;
        __builtin_prefetch(&head[cells[k]]);
        __builtin_prefetch(&head[cells[k + 2]]);
        k += 3;
      }
    }
  }
  /// The rest of i's prediction once the first particles of its non-empty
  /// cells are known: the scan, the event, the next crossing.
  void predict_scan(std::uint32_t i, const std::int32_t* first, int n) {
    const Particle& a = part[i];
    double best = inf;
    std::uint32_t best_j = no_partner;
    for (int k = 0; k < n; ++k) scan_list(i, a, first[k], best, best_j);
    set_event(i, best, best_j);
    ev[i].cross_time = crossing(a, ev[i]);
  }

  /// Full prediction for i, which must be at time now. Does not touch the calendar.
  /// The 27 cell heads and the first particle of each non-empty cell are
  /// fetched before the scan: at large N these are cache misses, and issuing
  /// them together overlaps their latencies instead of paying them one by
  /// one inside the branchy scan (measured: md/README.md).
  void predict_core(std::uint32_t i) {
    int cells[27];
    neighbourhood(i, cells);
    std::int32_t first[27];
    const int n = nonempty_heads(cells, 27, first);
    predict_scan(i, first, n);
  }
  void predict(std::uint32_t i) {
    predict_core(i);
    cal_update(i);
  }
  /// predict(i) then predict(j), the same events bit for bit, with the
  /// memory requests of the two predictions issued together: the 54 cell
  /// heads, then the first particles of both neighbourhoods, so that j's
  /// misses overlap i's instead of following them. After a collision the
  /// partner's prediction, whose neighbourhood only partly overlaps, was as
  /// costly as the first (profile: md/README.md). The two events are filed
  /// after both scans, their buckets' list heads requested meanwhile.
  void predict_pair(std::uint32_t i, std::uint32_t j) {
    int ci[27], cj[27];
    neighbourhood(i, ci);
    neighbourhood(j, cj);
    std::int32_t fi[27], fj[27];
    const int ni = nonempty_heads(ci, 27, fi);
    const int nj = nonempty_heads(cj, 27, fj);
    predict_scan(i, fi, ni);
    prefetch_filing(i);
    predict_scan(j, fj, nj);
    prefetch_filing(j);
    cal_update(i);
    cal_update(j);
  }
  /// Predicts every particle; all must be at time now (start, synchronous
  /// kick). With the sweep scratch (synchronous forcing of all particles,
  /// where this runs every kick interval and is the dominant cost of a
  /// forced run) it is one cache-friendly sweep, else N predictions.
  void predict_all() {
    if (sweep_rec.empty()) {
      for (std::uint32_t i = 0; i < N; ++i) predict_core(i);
    } else {
      predict_sweep();
      if (p.check_every_event) check_sweep();
    }
    cal_build();
  }

  /// The re-prediction sweep. The particles are copied in cell order into
  /// contiguous scratch (a counting sort on the cell index, the cell heads
  /// serving as the cell offsets meanwhile), and the cells are swept in
  /// order: each particle meets the later particles of its own cell and
  /// those of the 13 cells of the forward half of its neighbourhood, whose
  /// rows of 3 cells are contiguous in the copy, and the pair's time updates
  /// both particles. Half the pair computations of N predictions, on
  /// streamed memory instead of linked lists (measured: md/README.md).
  /// Ties go to the smaller partner index (earlier()), as in a particle's
  /// own prediction, so the sweep gives the same events bit for bit. The
  /// cell lists are rebuilt afterwards in particle order.
  void predict_sweep() {
    const double reach2 = 2.0 * sweep_reach();
    std::fill(head.begin(), head.end(), 0);
    for (std::uint32_t i = 0; i < N; ++i) ++head[ev[i].cell];
    std::int32_t sum = 0;
    for (auto& h : head) {
      const std::int32_t k = h;
      h = sum;
      sum += k;
    }
    for (std::uint32_t i = 0; i < N; ++i) {
      const std::uint32_t k = static_cast<std::uint32_t>(head[ev[i].cell]++);
      const Particle& q = part[i];
      sweep_rec[k] = {q.x, q.y, q.z, q.vx, q.vy, q.vz, inf, no_partner, i};
    }
    // Now head[c] is the end of cell c in the copy and head[c - 1] its start.
    auto first = [&](int c) { return c == 0 ? 0u : static_cast<std::uint32_t>(head[c - 1]); };
    auto last = [&](int c) { return static_cast<std::uint32_t>(head[c]); };
    // The forward half, (dz > 0) or (dz = 0, dy > 0) or (dz = dy = 0,
    // dx > 0), as ranges of the copy: a row of 3 cells is one range unless
    // it wraps in x. Each range carries the periodic image shift of its
    // cells, which equals the minimum image (cells >= 5 per side: unwrapped
    // neighbours are < L/2 apart, wrapped ones > L/2), so the pair loop has
    // no image branches.
    struct Range {
      std::uint32_t lo, hi;
      double sx, sy, sz;
    };
    auto shift = [&](int c0, int d) { return c0 + d >= nc ? -L : (c0 + d < 0 ? L : 0.0); };
    static constexpr int rows[4][2] = {{1, 0}, {-1, 1}, {0, 1}, {1, 1}};
    int c = 0;
    for (int cz = 0; cz < nc; ++cz)
      for (int cy = 0; cy < nc; ++cy) {
        // The four forward rows of this row of cells: start and shifts.
        int row_base[4];
        double row_sy[4], row_sz[4];
        for (int q = 0; q < 4; ++q) {
          row_sy[q] = shift(cy, rows[q][0]);
          row_sz[q] = shift(cz, rows[q][1]);
          row_base[q] = (wrap(cz + rows[q][1]) * nc + wrap(cy + rows[q][0])) * nc;
        }
        for (int cx = 0; cx < nc; ++cx, ++c) {
          const std::uint32_t s = first(c), e = last(c);
          if (s == e) continue;
          Range rg[14];
          int nr = 0;
          const int xm = wrap(cx - 1), xp = wrap(cx + 1);
          rg[nr++] = {s, e, 0.0, 0.0, 0.0};  // own cell (from the next particle on)
          rg[nr++] = {first(cell_index(xp, cy, cz)), last(cell_index(xp, cy, cz)), shift(cx, 1), 0.0, 0.0};
          for (int q = 0; q < 4; ++q) {
            const double sy = row_sy[q], sz = row_sz[q];
            const int row = row_base[q];
            if (cx > 0 && cx < nc - 1) {
              rg[nr++] = {first(row + cx - 1), last(row + cx + 1), 0.0, sy, sz};
            } else {
              rg[nr++] = {first(row + xm), last(row + xm), shift(cx, -1), sy, sz};
              rg[nr++] = {first(row + cx), last(row + cx), 0.0, sy, sz};
              rg[nr++] = {first(row + xp), last(row + xp), shift(cx, 1), sy, sz};
            }
          }
          const int ci[3] = {cx, cy, cz};
          for (std::uint32_t k = s; k < e; ++k) {
            SweepRecord& a = sweep_rec[k];
            const std::uint32_t i = a.id;
            double best = a.best;
            std::uint32_t best_j = a.partner;
            rg[0].lo = k + 1;
            for (int r = 0; r < nr; ++r) {
              const Range& q = rg[r];
              for (std::uint32_t m = q.lo; m < q.hi; ++m) {
                SweepRecord& b = sweep_rec[m];
                // (a - b) + shift is min_image(a - b) bit for bit.
                const double rx = (a.x - b.x) + q.sx, ry = (a.y - b.y) + q.sy, rz = (a.z - b.z) + q.sz;
                const double vx = a.vx - b.vx, vy = a.vy - b.vy, vz = a.vz - b.vz;
                // Beyond the horizon (sweep_reach): most pairs, a branch
                // that is rarely not taken.
                if ((rx * rx + ry * ry + rz * rz) - 1.0 > -(rx * vx + ry * vy + rz * vz) * reach2) continue;
                // Both particles' bests updated by selects (pair_time has
                // no branches either: md/README.md, "Scheme").
                const std::uint32_t j = b.id;
                const double t = pair_time(i, j, rx, ry, rz, vx, vy, vz);
                keep_earlier(t, j, best, best_j);
                keep_earlier(t, i, b.best, b.partner);
              }
            }
            a.best = best;
            a.partner = best_j;
            ev[i].cross_time = crossing(a.x, a.y, a.z, a.vx, a.vy, a.vz, ci, ev[i].cross_dir);
          }
        }
      }
    // Only now are the bests final: a cell's forward half wraps around the
    // box to cells swept earlier, whose particles it still updates.
    for (const SweepRecord& a : sweep_rec) {
      ev[a.id].coll_time = a.best;
      ev[a.id].partner = a.partner;
    }
    std::fill(head.begin(), head.end(), -1);
    for (std::uint32_t i = N; i-- > 0;) {
      Event& f = ev[i];
      f.partner_count = f.partner == no_partner ? 0 : part[f.partner].count;
      cell_push(i);
    }
  }

  /// The sweep's horizon. The sweep runs at a synchronous kick, and every
  /// event is predicted again at the next one (next_kick, already set):
  /// a collision after it is never executed, and the sweep need not find
  /// it. A pair at separation r, relative velocity v, b = r.v, c = r^2 - 1
  /// meets at the smaller root t = c / (-b + sqrt(b^2 - v^2 c)) >= c / (-2 b)
  /// (b < 0; separating pairs never meet), so c > -2 b R implies t > R. The
  /// sweep skips such pairs with R this far ahead: 1e-6 relative and 1e-13
  /// of the time itself beyond the next kick, far more than the rounding of
  /// the root and of now + root, so that every skipped pair's time, as
  /// pair_time would compute it, is later than next_kick. Every collision
  /// up to the next kick is therefore found exactly as by the full sweep,
  /// and the run is the same bit for bit; a particle whose earliest
  /// collision lies beyond keeps a later one or none.
  double sweep_reach() const { return (next_kick - now) * (1.0 + 1e-6) + 1e-13 * std::abs(next_kick); }

  /// Debug check of the sweep: each particle's collision time and partner
  /// equal those of its own full prediction, bit for bit, up to the sweep's
  /// horizon; beyond it both are later than the next kick.
  void check_sweep() {
    for (std::uint32_t i = 0; i < N; ++i) {
      const double t = ev[i].coll_time;
      const std::uint32_t j = ev[i].partner;
      predict_core(i);
      if (t > next_kick && ev[i].coll_time > next_kick) continue;
      if (!(ev[i].partner == j && (ev[i].coll_time == t || (std::isinf(t) && std::isinf(ev[i].coll_time))))) {
        char msg[300];
        std::snprintf(
            msg, sizeof msg,
            "re-prediction sweep disagrees at t = %.17g: particle %u, sweep %.17g (partner %u), own "
            "prediction %.17g (partner %u)",
            now, i, t, j, ev[i].coll_time, ev[i].partner);
        throw SimulationError(msg);
      }
    }
  }

  // ---------------------------------------------------------------- events
  void note_kinetic_change(double delta) {
    const double area = kinetic * (now - ke_t);
    ke_integral += area;
    est_ke_integral += area;
    ke_t = now;
    kinetic += delta;
  }

  void collide(std::uint32_t i, std::uint32_t j) {
    Particle& a = part[i];
    Particle& b = part[j];
    advance(a);
    advance(b);
    const double rx = min_image(a.x - b.x), ry = min_image(a.y - b.y), rz = min_image(a.z - b.z);
    const double r = std::sqrt(rx * rx + ry * ry + rz * rz);
    const double nx = rx / r, ny = ry / r, nz = rz / r;
    const double gx = a.vx - b.vx, gy = a.vy - b.vy, gz = a.vz - b.vz;
    const double gn = gx * nx + gy * ny + gz * nz;
    if (!(gn < 0)) {
      // Predicted as approaching but separating at contact by rounding
      // (grazing): no impulse, re-predict both.
      ++cnt.invalid_events;
      predict_pair(i, j);
      return;
    }
    double e = p.restitution;
    if (p.tc > 0) {
      if (now - last_collision[i] < p.tc || now - last_collision[j] < p.tc) {
        e = 1.0;
        ++cnt.elastic_by_tc;
      }
      last_collision[i] = last_collision[j] = now;
    }
    // docs/physics.md, "System": v1' = v1 - (1+e)/2 (g.n) n, v2' = v2 + (1+e)/2 (g.n) n.
    const double s = 0.5 * (1.0 + e) * gn;
    a.vx -= s * nx, a.vy -= s * ny, a.vz -= s * nz;
    b.vx += s * nx, b.vy += s * ny, b.vz += s * nz;
    ++a.count;
    ++b.count;
    // Energy lost: (1/4)(1 - e^2)(g.n)^2; virial r_ij . Delta p_i = r |s|.
    note_kinetic_change(-0.25 * (1.0 - e * e) * gn * gn);
    virial -= r * s;
    ++cnt.collisions;
    if (hook.function) {
      CollisionRecord rec;
      rec.time = now;
      rec.i = i;
      rec.j = j;
      rec.normal[0] = nx, rec.normal[1] = ny, rec.normal[2] = nz;
      rec.g_before[0] = gx, rec.g_before[1] = gy, rec.g_before[2] = gz;
      rec.g_after[0] = a.vx - b.vx, rec.g_after[1] = a.vy - b.vy, rec.g_after[2] = a.vz - b.vz;
      rec.restitution = e;
      hook.function(hook.context, rec);
    }
    predict_pair(i, j);
    if (p.check_every_event) {
      check_local(i);
      check_local(j);
    }
  }

  void cross(std::uint32_t i) {
    Particle& a = part[i];
    advance(a);
    const int dir = ev[i].cross_dir;
    const int d = dir / 2;
    const bool up = dir & 1;
    int ci[3] = {ev[i].cx, ev[i].cy, ev[i].cz};
    double* x = d == 0 ? &a.x : (d == 1 ? &a.y : &a.z);
    if (up) {
      ++ci[d];
      *x = ci[d] * w;
      if (ci[d] == nc) ci[d] = 0, *x = 0.0;
    } else {
      *x = ci[d] == 0 ? L : ci[d] * w;
      ci[d] = ci[d] == 0 ? nc - 1 : ci[d] - 1;
    }
    // Only the 9 cells of the far layer are new neighbours; the stored
    // collision (even if its partner has changed since: then it fires early
    // and re-predicts) stays a lower bound for the old neighbourhood. Their
    // heads are requested first, so that they arrive while the particle
    // moves between the cell lists (a walk of dependent loads).
    const int layer = wrap(ci[d] + (up ? 1 : -1));
    const int d1 = (d + 1) % 3, d2 = (d + 2) % 3;
    int cc[3];
    cc[d] = layer;
    int cells[9];
    int k = 0;
    for (int o1 = -1; o1 <= 1; ++o1) {
      cc[d1] = wrap(ci[d1] + o1);
      for (int o2 = -1; o2 <= 1; ++o2) {
        cc[d2] = wrap(ci[d2] + o2);
        cells[k] = cell_index(cc[0], cc[1], cc[2]);
        __builtin_prefetch(&head[cells[k]]);
        ++k;
      }
    }
    cell_remove(i);
    cell_insert(i, ci[0], ci[1], ci[2]);
    ++cnt.cell_crossings;
    const double old_best = ev[i].coll_time;
    double best = old_best;
    std::uint32_t best_j = ev[i].partner;
    std::int32_t first[9];
    const int n = nonempty_heads(cells, 9, first);
    // The next crossing first: the event is then known unless the scan
    // finds an earlier collision (rarely), and its bucket can be requested.
    ev[i].cross_time = crossing(a, ev[i]);
    prefetch_filing(i);
    for (k = 0; k < n; ++k) scan_list(i, a, first[k], best, best_j);
    if (best < old_best) set_event(i, best, best_j);  // also when the same partner is found earlier
    cal_update(i);
    if (p.check_every_event) check_local(i);
  }

  void kick_vector(double sd, double& wx, double& wy, double& wz) {
    wx = sd * rng_forcing.normal();
    wy = sd * rng_forcing.normal();
    wz = sd * rng_forcing.normal();
  }

  void pair_kick() {
    // docs/physics.md, "Forcing": a random pair kicked +w / -w, w with
    // variance 2 F kick_dt per component.
    std::uint32_t i, j;
    draw_pair(rng_forcing, i, j);
    double wx, wy, wz;
    kick_vector(std::sqrt(2.0 * p.forcing * kick_dt), wx, wy, wz);
    Particle& a = part[i];
    Particle& b = part[j];
    advance(a);
    advance(b);
    const double before = a.vx * a.vx + a.vy * a.vy + a.vz * a.vz + b.vx * b.vx + b.vy * b.vy + b.vz * b.vz;
    a.vx += wx, a.vy += wy, a.vz += wz;
    b.vx -= wx, b.vy -= wy, b.vz -= wz;
    const double after = a.vx * a.vx + a.vy * a.vy + a.vz * a.vz + b.vx * b.vx + b.vy * b.vy + b.vz * b.vz;
    note_kinetic_change(0.5 * (after - before));
    ++a.count;
    ++b.count;
    cnt.kicks += 2;
    ++cnt.kick_events;
    predict_pair(i, j);
    if (p.check_every_event) {
      check_local(i);
      check_local(j);
    }
    next_kick = now + pair_kick_wait();
    // The next kick's pair, drawn from a copy of the stream (the draws come
    // next in it: nothing else draws from it between pair kicks), so that
    // its records arrive while the events in between run.
    detail::Rng peek = rng_forcing;
    std::uint32_t ni, nj;
    draw_pair(peek, ni, nj);
    for (const std::uint32_t k : {ni, nj}) {
      __builtin_prefetch(&part[k]);
      __builtin_prefetch(&ev[k]);
    }
  }
  /// A random pair i != j, uniform.
  void draw_pair(detail::Rng& rng, std::uint32_t& i, std::uint32_t& j) const {
    i = static_cast<std::uint32_t>(rng.below(N));
    j = static_cast<std::uint32_t>(rng.below(N - 1));
    if (j >= i) ++j;
  }

  /// Interval between synchronous kick instants: kick_dt, or kick_dt N_k / N
  /// when only N_k particles are kicked per step.
  double kick_step() const {
    return subset_kicks() ? kick_dt * static_cast<double>(p.kicked_particles) / N : kick_dt;
  }
  bool subset_kicks() const { return p.kicked_particles != 0 && p.kicked_particles < N; }

  /// The global time-stepped scheme with N_k < N (Params::kicked_particles):
  /// N_k distinct particles drawn uniformly (rejection against a marker, or
  /// the complement when N_k > N/2), each kicked with variance 2 F kick_dt
  /// per component; the subset's mean kick is removed and the variance
  /// restored by N_k/(N_k - 1). Only the kicked particles are re-predicted,
  /// as for a pair kick.
  void subset_kick() {
    const std::uint32_t nk = static_cast<std::uint32_t>(p.kicked_particles);
    const bool complement = 2ull * nk > N;
    const std::uint32_t draw = complement ? N - nk : nk;
    if (kick_mark.size() != N) kick_mark.assign(N, 0);
    kick_drawn.clear();
    while (kick_drawn.size() < draw) {
      const auto i = static_cast<std::uint32_t>(rng_forcing.below(N));
      if (!kick_mark[i]) kick_mark[i] = 1, kick_drawn.push_back(i);
    }
    kick_chosen.clear();
    if (complement) {
      for (std::uint32_t i = 0; i < N; ++i)
        if (!kick_mark[i]) kick_chosen.push_back(i);
    } else {
      kick_chosen = kick_drawn;
    }
    for (const std::uint32_t i : kick_drawn) kick_mark[i] = 0;  // O(draw), not O(N)
    const double sd = std::sqrt(2.0 * p.forcing * kick_dt * nk / (nk - 1.0));
    double m[3] = {0, 0, 0}, before = 0, after = 0;
    kick_w.resize(3 * static_cast<std::size_t>(nk));
    for (std::uint32_t k = 0; k < nk; ++k) {
      kick_vector(sd, kick_w[3 * k], kick_w[3 * k + 1], kick_w[3 * k + 2]);
      for (int c = 0; c < 3; ++c) m[c] += kick_w[3 * k + c];
    }
    for (double& c : m) c /= nk;
    for (std::uint32_t k = 0; k < nk; ++k) {
      Particle& q = part[kick_chosen[k]];
      advance(q);
      before += q.vx * q.vx + q.vy * q.vy + q.vz * q.vz;
      q.vx += kick_w[3 * k] - m[0], q.vy += kick_w[3 * k + 1] - m[1], q.vz += kick_w[3 * k + 2] - m[2];
      after += q.vx * q.vx + q.vy * q.vy + q.vz * q.vz;
      ++q.count;
    }
    note_kinetic_change(0.5 * (after - before));
    cnt.kicks += nk;
    ++cnt.kick_events;
    for (const std::uint32_t i : kick_chosen) predict(i);
    if (p.check_every_event)
      for (const std::uint32_t i : kick_chosen) check_local(i);
    next_kick = now + kick_step();
  }

  void synchronous_kick() {
    if (subset_kicks()) return subset_kick();
    // Every particle kicked at once with w_i of variance 2 F kick_dt per
    // component; the mean kick is removed (momentum conserved) and the
    // kicks scaled by sqrt(N/(N-1)) so that each still has that variance.
    sync_all();
    const double sd = std::sqrt(2.0 * p.forcing * kick_dt * N / (N - 1.0));
    double m[3] = {0, 0, 0};
    for (auto& q : part) {
      double wx, wy, wz;
      kick_vector(sd, wx, wy, wz);
      q.vx += wx, q.vy += wy, q.vz += wz;
      m[0] += wx, m[1] += wy, m[2] += wz;
      ++q.count;
    }
    for (double& c : m) c /= N;
    for (auto& q : part) q.vx -= m[0], q.vy -= m[1], q.vz -= m[2];
    note_kinetic_change(recompute_kinetic() - kinetic);
    cnt.kicks += N;
    ++cnt.kick_events;
    next_kick = now + kick_dt;  // before the sweep, which looks no further
    predict_all();
  }

  void sync_all() {
    for (auto& q : part) advance(q);
  }

  double recompute_kinetic() const {
    double s = 0;
    for (const auto& q : part) s += q.vx * q.vx + q.vy * q.vy + q.vz * q.vz;
    return 0.5 * s;
  }

  /// Renumbers the particles in cell order (z, y, x) so that neighbours
  /// are close in memory: at large N the neighbour scans are bound by cache
  /// misses, and particles drift apart from their initial numbering.
  void spatial_sort() {
    std::vector<std::uint32_t> new_id(N), order;
    order.reserve(N);
    for (std::size_t c = 0; c < head.size(); ++c)
      for (std::int32_t jj = head[c]; jj >= 0; jj = part[jj].next)
        order.push_back(static_cast<std::uint32_t>(jj));
    for (std::uint32_t k = 0; k < N; ++k) new_id[order[k]] = k;
    // In-place gather a[k] <- a[order[k]] along the permutation's cycles,
    // so the sort needs no second copy of the particle data (memory budget).
    std::vector<std::uint8_t> done(N, 0);
    auto gather = [&](auto& a) {
      std::fill(done.begin(), done.end(), 0);
      for (std::uint32_t start = 0; start < N; ++start) {
        if (done[start]) continue;
        auto tmp = a[start];
        std::uint32_t k = start;
        for (;;) {
          done[k] = 1;
          const std::uint32_t src = order[k];
          if (src == start) break;
          a[k] = a[src];
          k = src;
        }
        a[k] = tmp;
      }
    };
    gather(part);
    gather(ev);
    if (!last_collision.empty()) gather(last_collision);
    for (auto& e : ev)
      if (e.partner != no_partner) e.partner = new_id[e.partner];
    cal_build();  // the lists link the old numbers
    std::fill(head.begin(), head.end(), -1);
    for (std::uint32_t i = N; i-- > 0;) cell_push(i);
  }

  /// Every N collisions: re-estimate the automatic kick interval from the
  /// measured collision rate and watch for inelastic collapse.
  void window_check() {
    const double dt = now - est_t0;
    const double coll = static_cast<double>(cnt.collisions - est_coll0);
    est_t0 = now;
    est_coll0 = cnt.collisions;
    if (!(dt > 0)) {
      if (p.collapse_ratio > 0) collapse_error(inf);
      return;
    }
    const double rate = 2.0 * coll / (N * dt);
    // Enskog's rate at the window's time-averaged temperature, so that fast
    // cooling alone does not look like a runaway.
    const double T = 2.0 * (est_ke_integral + kinetic * (now - ke_t)) / (3.0 * N * dt);
    est_ke_integral = -kinetic * (now - ke_t);  // the next window starts now
    const double enskog = enskog_collision_frequency(g.number_density, g.chi, T);
    if (p.collapse_ratio > 0 && rate > p.collapse_ratio * enskog) collapse_error(rate / enskog);
    if (p.forcing > 0 && p.kick_interval == 0) kick_dt = 1.0 / (p.kick_frequency_ratio * rate);
    cal_build();  // re-tune the bucket width to the present event rate
  }
  [[noreturn]] void collapse_error(double ratio) const {
    char msg[400];
    std::snprintf(msg, sizeof msg,
                  "inelastic collapse at t = %.17g: the last %u collisions ran at %.3g times Enskog's rate "
                  "(limit collapse_ratio = %g); use the TC model (tc > 0) or a larger restitution",
                  now, N, ratio, p.collapse_ratio);
    throw SimulationError(msg);
  }

  /// Processes events up to t_stop (exclusive of later ones) or until
  /// `target` collisions in total. Returns with now = time of the last event.
  void loop(double t_stop, std::uint64_t target) {
    was_interrupted = false;
    while (cnt.collisions < target) {
      const std::uint32_t top = cal_top();
      const double te = top == nil ? inf : ev[top].key;
      const double tn = std::min(te, next_kick);
      if (tn > t_stop) break;
      if (tn < now) {
        char msg[300];
        std::snprintf(msg, sizeof msg,
                      "event in the past: t = %.17g < now = %.17g (particle %u); the calendar is corrupt", tn,
                      now, top);
        throw SimulationError(msg);
      }
      now = tn;
      if (next_kick < te) {
        if (p.kick_scheme == KickScheme::Synchronous)
          synchronous_kick();
        else
          pair_kick();
      } else {
        const std::uint32_t i = top;
        const Event& e = ev[i];
        if (e.coll_time <= e.cross_time) {
          const std::uint32_t j = e.partner;
          if (part[j].count != e.partner_count) {
            ++cnt.invalid_events;
            advance(part[i]);
            predict(i);
          } else {
            collide(i, j);
            if (cnt.collisions - est_coll0 >= N) {
              window_check();
              if (p.spatial_sort && cnt.collisions % (4ull * N) < N) spatial_sort();
            }
          }
        } else {
          cross(i);
        }
      }
      if (stop_flag && *stop_flag) {
        was_interrupted = true;
        break;
      }
    }
  }

  // ------------------------------------------------------------ validation
  void check_local(std::uint32_t i) const {
    const Particle& a = part[i];
    const int cx = ev[i].cx, cy = ev[i].cy, cz = ev[i].cz;
    const double dti = now - a.t;
    const double ax = a.x + a.vx * dti, ay = a.y + a.vy * dti, az = a.z + a.vz * dti;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          for (std::int32_t jj = head[cell_index(wrap(cx + dx), wrap(cy + dy), wrap(cz + dz))]; jj >= 0;
               jj = part[jj].next) {
            const std::uint32_t j = static_cast<std::uint32_t>(jj);
            if (j == i) continue;
            const Particle& b = part[j];
            const double dtj = now - b.t;
            const double rx = min_image(ax - (b.x + b.vx * dtj));
            const double ry = min_image(ay - (b.y + b.vy * dtj));
            const double rz = min_image(az - (b.z + b.vz * dtj));
            const double r2 = rx * rx + ry * ry + rz * rz;
            if (r2 - 1.0 < -overlap_tolerance) overlap_error(i, j, r2);
          }
  }

  void validate() const {
    auto fail = [&](const char* what, std::uint32_t i) {
      char msg[300];
      std::snprintf(msg, sizeof msg, "validate_state at t = %.17g: %s (particle %u)", now, what, i);
      throw SimulationError(msg);
    };
    std::vector<std::uint32_t> seen(N, 0);
    for (std::size_t c = 0; c < head.size(); ++c)
      for (std::int32_t jj = head[c]; jj >= 0; jj = part[jj].next) {
        if (ev[jj].cell != static_cast<int>(c)) fail("cell list and particle cell disagree", jj);
        if (cell_index(ev[jj].cx, ev[jj].cy, ev[jj].cz) != ev[jj].cell)
          fail("cell coordinates disagree with the cell", jj);
        if (++seen[jj] > 1) fail("particle listed twice in the cell lists", jj);
      }
    const double tol = 1e-9 * std::max(1.0, L);
    for (std::uint32_t i = 0; i < N; ++i) {
      if (seen[i] != 1) fail("particle missing from the cell lists", i);
      const Particle& a = part[i];
      if (a.t > now) fail("particle clock ahead of the simulation time", i);
      const double dt = now - a.t;
      const double x[3] = {a.x + a.vx * dt, a.y + a.vy * dt, a.z + a.vz * dt};
      const int ci[3] = {ev[i].cx, ev[i].cy, ev[i].cz};
      for (int d = 0; d < 3; ++d)
        if (x[d] < ci[d] * w - tol || x[d] > (ci[d] + 1) * w + tol) fail("particle outside its cell", i);
      check_local(i);
      const double key = std::min(ev[i].coll_time, ev[i].cross_time);
      if (ev[i].key != key) fail("calendar key differs from the event", i);
      if (key < now) fail("event in the past", i);
      if (ev[i].cal_slot != cal_slot_of(key)) fail("calendar entry in the wrong bucket", i);
    }
    // Every list doubly linked, each node in the list of its slot, each
    // particle once; the current bucket is within the year.
    if (!(cal_cur < cal_year_end && cal_year_end - cal_cur <= static_cast<std::int64_t>(cal_mask) + 1))
      fail("calendar year inconsistent", 0);
    std::fill(seen.begin(), seen.end(), 0);
    std::uint64_t in_buckets = 0;
    auto walk = [&](std::uint32_t h, std::uint32_t slot) {
      std::uint32_t prev = nil;
      for (std::uint32_t k = h; k != nil; prev = k, k = ev[k].cal_next) {
        if (k >= N) fail("calendar list holds a bad index", k);
        if (ev[k].cal_slot != slot || ev[k].cal_prev != prev) fail("calendar list links inconsistent", k);
        if (++seen[k] > 1) fail("particle twice in the calendar", k);
        if (slot != overflow_slot) ++in_buckets;
      }
    };
    for (std::uint32_t b = 0; b <= cal_mask; ++b) walk(cal_head[b], b);
    walk(cal_overflow, overflow_slot);
    for (std::uint32_t i = 0; i < N; ++i)
      if (seen[i] != 1) fail("particle missing from the calendar", i);
    if (in_buckets != cal_in_buckets) fail("calendar bucket count drifted", 0);
    const double ke = recompute_kinetic();
    if (std::abs(ke - kinetic) > 1e-9 * ke) fail("kinetic energy bookkeeping drifted", 0);
  }

  // ---------------------------------------------------------- checkpoints
  template <class T>
  static void put(std::string& s, const T& x) {
    s.append(reinterpret_cast<const char*>(&x), sizeof x);
  }
  template <class T>
  static void put_vec(std::string& s, const std::vector<T>& v) {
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
  static std::uint64_t fnv1a(const char* d, std::size_t n) {
    std::uint64_t h = 0xcbf29ce484222325ull;
    for (std::size_t k = 0; k < n; ++k) h = (h ^ static_cast<unsigned char>(d[k])) * 0x100000001b3ull;
    return h;
  }

  std::string serialize(const std::string& extra) const {
    std::string s;
    s.append(checkpoint_magic, sizeof checkpoint_magic);
    put(s, static_cast<std::uint64_t>(sizeof(Params)));
    put(s, p);
    put_vec(s, part);
    put_vec(s, ev);
    put_vec(s, head);
    put_vec(s, cal_head);
    put(s, cal_overflow);
    put(s, cal_in_buckets);
    put(s, cal_origin);
    put(s, cal_width);
    put(s, cal_inv_width);
    put(s, cal_cur);
    put(s, cal_year_end);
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

  void deserialize(const std::string& s, std::string* extra) {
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
    r.get_vec(head);
    r.get_vec(cal_head);
    allocate_scratch();
    r.get(cal_overflow);
    r.get(cal_in_buckets);
    r.get(cal_origin);
    r.get(cal_width);
    r.get(cal_inv_width);
    r.get(cal_cur);
    r.get(cal_year_end);
    r.get_vec(last_collision);
    const std::uint32_t nb = ring_size(N);
    cal_mask = nb - 1;
    if (part.size() != N || ev.size() != N || head.size() != static_cast<std::size_t>(nc) * nc * nc ||
        cal_head.size() != nb)
      throw SimulationError("checkpoint inconsistent with its parameters");
    // The cell coordinates follow from the index (files of the first
    // version of format 2 hold zeros there).
    for (Event& e : ev) {
      if (e.cell < 0 || static_cast<std::size_t>(e.cell) >= head.size())
        throw SimulationError("checkpoint inconsistent: a particle's cell is out of range");
      e.cx = e.cell % nc, e.cy = (e.cell / nc) % nc, e.cz = e.cell / (nc * nc);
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
};

Simulation::Simulation(const Params& p) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.p = p;
  m.init_geometry();
  m.allocate();
  m.rng_forcing = detail::Rng(p.seed, detail::stream_forcing);
  m.place_on_lattice();
  m.start();
}
Simulation::Simulation(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

void Simulation::run_until(double t) {
  Impl& m = *impl_;
  if (!(t >= m.now)) throw ParameterError("run_until time", t, "[now, inf)");
  m.loop(t, std::numeric_limits<std::uint64_t>::max());
  if (m.was_interrupted) return;
  m.now = t;
  m.sync_all();
}

void Simulation::run_collisions(std::uint64_t count) {
  Impl& m = *impl_;
  m.loop(inf, m.cnt.collisions + count);
  m.sync_all();
}

Snapshot Simulation::snapshot() {
  Impl& m = *impl_;
  m.sync_all();
  Snapshot s;
  s.time = m.now;
  s.particles = m.N;
  s.box = m.L;
  s.counters = m.cnt;
  s.window = m.now - m.win_t0;
  s.window_collisions = m.cnt.collisions - m.win_coll0;
  s.window_kicks = m.cnt.kicks - m.win_kick0;
  double mom[3] = {0, 0, 0}, v2 = 0;
  for (const auto& q : m.part) {
    mom[0] += q.vx, mom[1] += q.vy, mom[2] += q.vz;
    v2 += q.vx * q.vx + q.vy * q.vy + q.vz * q.vz;
  }
  s.momentum = {mom[0], mom[1], mom[2]};
  const double N = m.N;
  s.temperature = (v2 - (mom[0] * mom[0] + mom[1] * mom[1] + mom[2] * mom[2]) / N) / (3.0 * N);
  const double V = m.L * m.L * m.L;
  if (s.window > 0) {
    const double ke_int = m.ke_integral + m.kinetic * (m.now - m.ke_t);
    s.mean_temperature = 2.0 * ke_int / (3.0 * N * s.window);
    s.collision_frequency = 2.0 * static_cast<double>(s.window_collisions) / (N * s.window);
    s.collisional_pressure = m.virial / (3.0 * V * s.window);
    s.pressure = m.g.number_density * s.mean_temperature + s.collisional_pressure;
  } else {
    s.mean_temperature = s.temperature;
  }
  s.kick_interval = m.p.forcing > 0 ? m.kick_dt : 0.0;
  s.tc = m.p.tc;
  s.x = &m.part[0].x;
  s.y = &m.part[0].y;
  s.z = &m.part[0].z;
  s.vx = &m.part[0].vx;
  s.vy = &m.part[0].vy;
  s.vz = &m.part[0].vz;
  s.stride = sizeof(Particle) / sizeof(double);
  m.est_ke_integral += m.kinetic * (m.now - m.ke_t);
  m.win_t0 = m.ke_t = m.now;
  m.ke_integral = 0;
  m.virial = 0;
  m.win_coll0 = m.cnt.collisions;
  m.win_kick0 = m.cnt.kicks;
  return s;
}

void Simulation::validate_state() const { impl_->validate(); }
double Simulation::time() const noexcept { return impl_->now; }
const Params& Simulation::params() const noexcept { return impl_->p; }
const Geometry& Simulation::geometry() const noexcept { return impl_->g; }
Counters Simulation::counters() const noexcept { return impl_->cnt; }
double Simulation::kick_interval() const noexcept { return impl_->p.forcing > 0 ? impl_->kick_dt : 0.0; }
int Simulation::cells_per_side() const noexcept { return impl_->nc; }
std::size_t Simulation::memory_bytes() const noexcept {
  const Impl& m = *impl_;
  return m.part.capacity() * sizeof(Particle) + m.ev.capacity() * sizeof(Event) +
         m.head.capacity() * sizeof(std::int32_t) + m.cal_head.capacity() * sizeof(std::uint32_t) +
         m.last_collision.capacity() * sizeof(double) + m.kick_mark.capacity() +
         (m.kick_drawn.capacity() + m.kick_chosen.capacity()) * sizeof(std::uint32_t) +
         m.kick_w.capacity() * sizeof(double) + m.sweep_rec.capacity() * sizeof(Impl::SweepRecord) +
         sizeof(Impl);
}
void Simulation::set_collision_hook(CollisionHook hook) noexcept { impl_->hook = hook; }
void Simulation::set_stop_flag(const volatile std::sig_atomic_t* flag) noexcept { impl_->stop_flag = flag; }
bool Simulation::interrupted() const noexcept { return impl_->was_interrupted; }

void Simulation::save_checkpoint(const std::string& path, const std::string& extra) const {
  const std::string data = impl_->serialize(extra);
  const std::string tmp = path + ".tmp";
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
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    std::remove(tmp.c_str());
    throw SimulationError("cannot rename checkpoint to " + path + ": " + std::strerror(err));
  }
}

Simulation Simulation::load_checkpoint(const std::string& path, std::string* extra) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw SimulationError("cannot open checkpoint " + path);
  std::stringstream ss;
  ss << f.rdbuf();
  auto impl = std::make_unique<Impl>();
  impl->deserialize(ss.str(), extra);
  return Simulation(std::move(impl));
}

}  // namespace granular::md
