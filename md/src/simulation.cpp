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
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <vector>

#include "calendar.hpp"
#include "cells.hpp"
#include "granular/md/simulation.hpp"
#include "records.hpp"
#include "rng.hpp"

namespace granular::md {

using namespace detail;

namespace {

constexpr char checkpoint_magic[8] = {'G', 'R', 'M', 'D', 'C', 'K', 'P', '2'};

}  // namespace

struct Simulation::Impl {
  Params p;
  Geometry g;
  std::uint32_t N = 0;

  std::vector<Particle> part;
  std::vector<Event> ev;
  CellGrid grid;  ///< cells.hpp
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
  Calendar cal;                        ///< calendar.hpp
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
    grid.configure(g.box, g.min_cell_size);
  }

  void allocate() {
    assign_huge(part, N, Particle{});
    assign_huge(ev, N, Event{});
    grid.allocate();
    cal.allocate(N);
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
    const double a = grid.L / k;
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
    grid.rebuild(part.data(), ev.data(), N);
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

  // ------------------------------------------------------------ prediction
  void advance(Particle& q) const {
    const double dt = now - q.t;
    q.x += q.vx * dt;
    q.y += q.vy * dt;
    q.z += q.vz * dt;
    q.t = now;
  }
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

  /// Earliest collision of i (at time now) with the particles of the cell
  /// list starting at particle jj.
  void scan_list(std::uint32_t i, const Particle& a, std::int32_t jj, double& best,
                 std::uint32_t& best_j) const {
    for (; jj >= 0; jj = part[jj].next) {
      const std::uint32_t j = static_cast<std::uint32_t>(jj);
      const Particle& b = part[j];
      const double dtj = now - b.t;
      const double t =
          pair_time(i, j, grid.min_image(a.x - (b.x + b.vx * dtj)), grid.min_image(a.y - (b.y + b.vy * dtj)),
                    grid.min_image(a.z - (b.z + b.vz * dtj)), a.vx - b.vx, a.vy - b.vy, a.vz - b.vz);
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
      const double hi = ci[d] + 1 == grid.nc ? grid.L : (ci[d] + 1) * grid.w;
      const double lo = ci[d] == 0 ? 0.0 : ci[d] * grid.w;
      const bool up = v[d] > 0;
      const double q = (select(up, hi, lo) - x[d]) / v[d];
      const double t = select(v[d] != 0, q, inf);
      const bool take = t < best;
      best = select(take, t, best);
      dir = take ? 2 * d + (up ? 1 : 0) : dir;
    }
    return now + std::max(best, 0.0);
  }

  void set_event(std::uint32_t i, double coll, std::uint32_t partner) {
    Event& e = ev[i];
    e.coll_time = coll;
    e.partner = partner;
    e.partner_count = partner == no_partner ? 0 : part[partner].count;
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
    grid.neighbourhood(ev[i].cx, ev[i].cy, ev[i].cz, cells);
    std::int32_t first[27];
    const int n = grid.nonempty_heads(part.data(), cells, 27, first);
    predict_scan(i, first, n);
  }
  void predict(std::uint32_t i) {
    predict_core(i);
    cal.update(ev.data(), i);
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
    grid.neighbourhood(ev[i].cx, ev[i].cy, ev[i].cz, ci);
    grid.neighbourhood(ev[j].cx, ev[j].cy, ev[j].cz, cj);
    std::int32_t fi[27], fj[27];
    const int ni = grid.nonempty_heads(part.data(), ci, 27, fi);
    const int nj = grid.nonempty_heads(part.data(), cj, 27, fj);
    predict_scan(i, fi, ni);
    cal.prefetch_filing(ev[i]);
    predict_scan(j, fj, nj);
    cal.prefetch_filing(ev[j]);
    cal.update(ev.data(), i);
    cal.update(ev.data(), j);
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
    cal.build(ev.data(), N, now);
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
    std::fill(grid.head.begin(), grid.head.end(), 0);
    for (std::uint32_t i = 0; i < N; ++i) ++grid.head[ev[i].cell];
    std::int32_t sum = 0;
    for (auto& h : grid.head) {
      const std::int32_t k = h;
      h = sum;
      sum += k;
    }
    for (std::uint32_t i = 0; i < N; ++i) {
      const std::uint32_t k = static_cast<std::uint32_t>(grid.head[ev[i].cell]++);
      const Particle& q = part[i];
      sweep_rec[k] = {q.x, q.y, q.z, q.vx, q.vy, q.vz, inf, no_partner, i};
    }
    // Now head[c] is the end of cell c in the copy and head[c - 1] its start.
    auto first = [&](int c) { return c == 0 ? 0u : static_cast<std::uint32_t>(grid.head[c - 1]); };
    auto last = [&](int c) { return static_cast<std::uint32_t>(grid.head[c]); };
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
    auto shift = [&](int c0, int d) { return c0 + d >= grid.nc ? -grid.L : (c0 + d < 0 ? grid.L : 0.0); };
    static constexpr int rows[4][2] = {{1, 0}, {-1, 1}, {0, 1}, {1, 1}};
    int c = 0;
    for (int cz = 0; cz < grid.nc; ++cz)
      for (int cy = 0; cy < grid.nc; ++cy) {
        // The four forward rows of this row of cells: start and shifts.
        int row_base[4];
        double row_sy[4], row_sz[4];
        for (int q = 0; q < 4; ++q) {
          row_sy[q] = shift(cy, rows[q][0]);
          row_sz[q] = shift(cz, rows[q][1]);
          row_base[q] = (grid.wrap(cz + rows[q][1]) * grid.nc + grid.wrap(cy + rows[q][0])) * grid.nc;
        }
        for (int cx = 0; cx < grid.nc; ++cx, ++c) {
          const std::uint32_t s = first(c), e = last(c);
          if (s == e) continue;
          Range rg[14];
          int nr = 0;
          const int xm = grid.wrap(cx - 1), xp = grid.wrap(cx + 1);
          rg[nr++] = {s, e, 0.0, 0.0, 0.0};  // own cell (from the next particle on)
          rg[nr++] = {first(grid.index(xp, cy, cz)), last(grid.index(xp, cy, cz)), shift(cx, 1), 0.0, 0.0};
          for (int q = 0; q < 4; ++q) {
            const double sy = row_sy[q], sz = row_sz[q];
            const int row = row_base[q];
            if (cx > 0 && cx < grid.nc - 1) {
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
    std::fill(grid.head.begin(), grid.head.end(), -1);
    for (std::uint32_t i = N; i-- > 0;) {
      Event& f = ev[i];
      f.partner_count = f.partner == no_partner ? 0 : part[f.partner].count;
      grid.push(part.data(), ev.data(), i);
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
    const double rx = grid.min_image(a.x - b.x), ry = grid.min_image(a.y - b.y),
                 rz = grid.min_image(a.z - b.z);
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
      *x = ci[d] * grid.w;
      if (ci[d] == grid.nc) ci[d] = 0, *x = 0.0;
    } else {
      *x = ci[d] == 0 ? grid.L : ci[d] * grid.w;
      ci[d] = ci[d] == 0 ? grid.nc - 1 : ci[d] - 1;
    }
    // Only the 9 cells of the far layer are new neighbours; the stored
    // collision (even if its partner has changed since: then it fires early
    // and re-predicts) stays a lower bound for the old neighbourhood. Their
    // heads are requested first, so that they arrive while the particle
    // moves between the cell lists (a walk of dependent loads).
    const int layer = grid.wrap(ci[d] + (up ? 1 : -1));
    const int d1 = (d + 1) % 3, d2 = (d + 2) % 3;
    int cc[3];
    cc[d] = layer;
    int cells[9];
    int k = 0;
    for (int o1 = -1; o1 <= 1; ++o1) {
      cc[d1] = grid.wrap(ci[d1] + o1);
      for (int o2 = -1; o2 <= 1; ++o2) {
        cc[d2] = grid.wrap(ci[d2] + o2);
        cells[k] = grid.index(cc[0], cc[1], cc[2]);
        __builtin_prefetch(&grid.head[cells[k]]);
        ++k;
      }
    }
    grid.remove(part.data(), ev.data(), i);
    grid.insert(part.data(), ev.data(), i, ci[0], ci[1], ci[2]);
    ++cnt.cell_crossings;
    const double old_best = ev[i].coll_time;
    double best = old_best;
    std::uint32_t best_j = ev[i].partner;
    std::int32_t first[9];
    const int n = grid.nonempty_heads(part.data(), cells, 9, first);
    // The next crossing first: the event is then known unless the scan
    // finds an earlier collision (rarely), and its bucket can be requested.
    ev[i].cross_time = crossing(a, ev[i]);
    cal.prefetch_filing(ev[i]);
    for (k = 0; k < n; ++k) scan_list(i, a, first[k], best, best_j);
    if (best < old_best) set_event(i, best, best_j);  // also when the same partner is found earlier
    cal.update(ev.data(), i);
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
    for (std::size_t c = 0; c < grid.head.size(); ++c)
      for (std::int32_t jj = grid.head[c]; jj >= 0; jj = part[jj].next)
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
    cal.build(ev.data(), N, now);  // the lists link the old numbers
    grid.relink(part.data(), ev.data(), N);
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
    cal.build(ev.data(), N, now);  // re-tune the bucket width to the present event rate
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
      const std::uint32_t top = cal.top(ev.data(), part.data(), N, now);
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
          for (std::int32_t jj =
                   grid.head[grid.index(grid.wrap(cx + dx), grid.wrap(cy + dy), grid.wrap(cz + dz))];
               jj >= 0; jj = part[jj].next) {
            const std::uint32_t j = static_cast<std::uint32_t>(jj);
            if (j == i) continue;
            const Particle& b = part[j];
            const double dtj = now - b.t;
            const double rx = grid.min_image(ax - (b.x + b.vx * dtj));
            const double ry = grid.min_image(ay - (b.y + b.vy * dtj));
            const double rz = grid.min_image(az - (b.z + b.vz * dtj));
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
    for (std::size_t c = 0; c < grid.head.size(); ++c)
      for (std::int32_t jj = grid.head[c]; jj >= 0; jj = part[jj].next) {
        if (ev[jj].cell != static_cast<int>(c)) fail("cell list and particle cell disagree", jj);
        if (grid.index(ev[jj].cx, ev[jj].cy, ev[jj].cz) != ev[jj].cell)
          fail("cell coordinates disagree with the cell", jj);
        if (++seen[jj] > 1) fail("particle listed twice in the cell lists", jj);
      }
    const double tol = 1e-9 * std::max(1.0, grid.L);
    for (std::uint32_t i = 0; i < N; ++i) {
      if (seen[i] != 1) fail("particle missing from the cell lists", i);
      const Particle& a = part[i];
      if (a.t > now) fail("particle clock ahead of the simulation time", i);
      const double dt = now - a.t;
      const double x[3] = {a.x + a.vx * dt, a.y + a.vy * dt, a.z + a.vz * dt};
      const int ci[3] = {ev[i].cx, ev[i].cy, ev[i].cz};
      for (int d = 0; d < 3; ++d)
        if (x[d] < ci[d] * grid.w - tol || x[d] > (ci[d] + 1) * grid.w + tol)
          fail("particle outside its cell", i);
      check_local(i);
      const double key = std::min(ev[i].coll_time, ev[i].cross_time);
      if (ev[i].key != key) fail("calendar key differs from the event", i);
      if (key < now) fail("event in the past", i);
      if (ev[i].cal_slot != cal.slot_of(key)) fail("calendar entry in the wrong bucket", i);
    }
    // Every list doubly linked, each node in the list of its slot, each
    // particle once; the current bucket is within the year.
    if (!(cal.cur < cal.year_end && cal.year_end - cal.cur <= static_cast<std::int64_t>(cal.mask) + 1))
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
    for (std::uint32_t b = 0; b <= cal.mask; ++b) walk(cal.head[b], b);
    walk(cal.overflow, overflow_slot);
    for (std::uint32_t i = 0; i < N; ++i)
      if (seen[i] != 1) fail("particle missing from the calendar", i);
    if (in_buckets != cal.in_buckets) fail("calendar bucket count drifted", 0);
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
  s.box = m.grid.L;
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
  const double V = m.grid.L * m.grid.L * m.grid.L;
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
int Simulation::cells_per_side() const noexcept { return impl_->grid.nc; }
std::size_t Simulation::memory_bytes() const noexcept {
  const Impl& m = *impl_;
  return m.part.capacity() * sizeof(Particle) + m.ev.capacity() * sizeof(Event) +
         m.grid.head.capacity() * sizeof(std::int32_t) + m.cal.head.capacity() * sizeof(std::uint32_t) +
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
    if (!f) throw SimulationError("cannot write checkpoint " + tmp);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw SimulationError("cannot rename checkpoint to " + path);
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
