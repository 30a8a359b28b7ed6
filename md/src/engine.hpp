#pragma once
// The state-owning core of the MD engine (internal to md/): the particles,
// their events, the cell grid and the calendar, the forcing state, counters
// and window accumulators, and the hot path of the event loop (prediction,
// collision, cell crossing), kept in one class so that it inlines into the
// loop. The other parts are member functions defined beside their subject:
//   simulation.cpp      setup, spatial sort, re-estimation, the public API
//   sweep.cpp           the re-prediction sweep after a synchronous kick
//   kick_schemes.hpp    the kick dispatch and the random-pair scheme (inline)
//   kick_schemes.cpp    the synchronous schemes (all particles, a subset)
//   core/kicks.hpp      the kick laws (shared with the DSMC), pure functions
//   invariants.cpp      validate_state and the per-event overlap checks
//   checkpoint.cpp      serialisation
//   calendar.hpp, cells.hpp, records.hpp  the data structures
#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "calendar.hpp"
#include "cells.hpp"
#include "granular/md/simulation.hpp"
#include "records.hpp"
#include "rng.hpp"

namespace granular::md {

using namespace detail;

struct Simulation::Impl {
  Params p;
  Geometry g;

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
  std::vector<std::uint32_t> sweep_slot;  ///< place of each particle in the copy (threaded sweep only)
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
  // Here rather than beside the geometry: the members' offsets matter to
  // the speed at N ~ 1e5 (docs/measurements/md.md, "The engine split").
  std::uint32_t N = 0;  ///< particles
  int threads = 1;      ///< of the re-prediction sweep (set_threads); not state

  // ---------------------------------------------------------------- setup

  // ------------------------------------------------------------ prediction
  void advance(Particle& q) const {
    const double dt = now - q.t;
    q.x += q.vx * dt;
    q.y += q.vy * dt;
    q.z += q.vz * dt;
    q.t = now;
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
  /// one inside the branchy scan (measured: docs/measurements/md.md).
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
  /// costly as the first (profile: docs/measurements/md.md). The two events are filed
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

  void sync_all() {
    for (auto& q : part) advance(q);
  }

  double recompute_kinetic() const {
    double s = 0;
    for (const auto& q : part) s += q.vx * q.vx + q.vy * q.vy + q.vz * q.vz;
    return 0.5 * s;
  }

  /// Processes events up to t_stop (exclusive of later ones) or until
  /// `target` collisions in total (simulation.cpp).
  void loop(double t_stop, std::uint64_t target);

  // ------------------------------------------------------------ validation

  // setup, spatial sort, re-estimation (simulation.cpp)
  void init_geometry();
  void allocate();
  void allocate_scratch();
  void place_on_lattice();
  void start();
  void spatial_sort();
  void window_check();
  [[noreturn]] void collapse_error(double ratio) const;

  // re-prediction of all particles (sweep.cpp)
  void predict_all();
  void predict_sweep();
  double sweep_reach() const;
  int sweep_slabs() const;
  void check_sweep();

  // kick schemes (kick_schemes.hpp, kick_schemes.cpp)
  inline void kick();
  inline void schedule_first_kick();
  inline double pair_kick_wait();
  inline void pair_kick();
  inline void draw_pair(detail::Rng& rng, std::uint32_t& i, std::uint32_t& j) const;
  inline double kick_step() const;
  inline bool subset_kicks() const;
  void subset_kick();
  void synchronous_kick();

  // invariants (invariants.cpp)
  [[noreturn]] void overlap_error(std::uint32_t i, std::uint32_t j, double r2) const;
  void check_local(std::uint32_t i) const;
  void validate() const;

  // checkpoint (checkpoint.cpp)
  std::string serialize(const std::string& extra) const;
  void deserialize(const std::string& s, std::string* extra);
};

}  // namespace granular::md
