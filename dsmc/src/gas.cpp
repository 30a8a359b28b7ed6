// The DSMC event loop. Scheme (dsmc/README.md, "Scheme"):
//
// * Collisions: a Poisson process over unordered pairs. The kernel's rate for
//   pair (i, j), integrated over impact directions, is
//     w_ij = (n chi pi / (N-1)) |g_ij|        (hard spheres)
//     w_ij = (n chi pi / (N-1)) gbar(T)       (pseudo-Maxwell),
//   since int dn Theta(-g.n)|g.n| = pi|g| (sigma = 1); the 1/(N-1) makes the
//   rate per particle exactly n chi pi <|g|>, i.e. 4 sqrt(pi) n chi sqrt(T) for
//   a Maxwellian (docs/physics.md, "Enskog theory"). Candidates arrive at the
//   majorant rate R = (N/2) n chi pi g_max with exponential waiting times, a
//   uniform pair, and acceptance w_ij / (n chi pi g_max / (N-1)) (thinning:
//   exact, no time step).
// * Impact direction: n with density proportional to |g^.n| on the approaching
//   hemisphere. For this weight the elastic post-collision relative velocity
//   |g| u is isotropic (hard-sphere scattering is isotropic in the centre of
//   mass frame), and (g.n) n = (g - |g| u)/2 with u uniform on the sphere, so
//     v1' = v1 - (1+e)/4 (g - |g|u),  v2' = v2 + (1+e)/4 (g - |g|u),
//   which is the brief's rule v1' = v1 - (1+e)/2 (g.n) n without building n.
//   Energy lost: (1/4)(1-e^2)(g.n)^2 = (1-e^2)/8 (|g|^2 - |g| g.u).
// * Forcing: between its updates a particle's velocity is Brownian motion
//   (docs/physics.md, "Forcing"); when a particle is touched at time t its
//   velocity receives the exact increment sqrt(2F (t - t_i)) G per component.
//   Total momentum: the increment delta given to particle i is taken from all
//   N particles equally (delta/N each) through a global offset C, true velocity
//   v_k = u_k - C, so sum v stays zero and relative velocities are untouched.
//   This is white noise projected on the zero-momentum subspace: each particle
//   feels F(1 - 1/N) in the centre-of-mass frame.
// * Kicks (Params::forcing_scheme sync | pairs): instead of the exact
//   increments, md's discrete kicks (core/kicks.hpp): random pairs +w / -w at
//   Poisson times, or synchronous steps at fixed instants. They are events of
//   the same loop, interleaved with the collision candidates in time order;
//   between kicks no forcing is applied.
#include "granular/dsmc/gas.hpp"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <numbers>
#include <type_traits>
#include <vector>

#ifdef __linux__
#include <sys/mman.h>
#endif
#ifdef __SSE2__
#include <emmintrin.h>
#endif
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

#include "granular/core/enskog.hpp"
#include "granular/core/kicks.hpp"
#include "random.hpp"

namespace granular::dsmc {

namespace {

/// Neumaier's compensated sum: bookkeeping of ~1e9 terms closes to rounding.
struct CompensatedSum {
  double sum = 0, c = 0;
  void add(double x) noexcept {
    const double t = sum + x;
    c += (std::fabs(sum) >= std::fabs(x)) ? (sum - t) + x : (x - t) + sum;
    sum = t;
  }
  double value() const noexcept { return sum + c; }
};

struct alignas(32) Particle {
  double v[3];  ///< stored velocity u; true velocity u - C
  double t;     ///< time up to which the forcing has been applied
};
static_assert(sizeof(Particle) == Gas::bytes_per_particle());

/// The particle store: N records in one block aligned to 2 MiB and, on Linux,
/// marked for transparent huge pages. At N = 1e6 (32 MB) random access with
/// 4 KiB pages misses the TLB on most candidates; with 2 MiB pages it does not.
class ParticleStore {
 public:
  explicit ParticleStore(std::size_t n) : n_(n) {
    constexpr std::size_t huge = std::size_t{1} << 21;
    const std::size_t bytes = (n * sizeof(Particle) + huge - 1) / huge * huge;
    p_ = static_cast<Particle*>(std::aligned_alloc(huge, bytes));
    if (!p_) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
    madvise(p_, bytes, MADV_HUGEPAGE);  // advice only: failure leaves 4 KiB pages
#endif
    for (std::size_t i = 0; i < n; ++i) new (p_ + i) Particle{};
  }
  ~ParticleStore() { std::free(p_); }
  ParticleStore(const ParticleStore&) = delete;
  ParticleStore& operator=(const ParticleStore&) = delete;
  Particle* data() noexcept { return p_; }
  Particle* begin() noexcept { return p_; }
  Particle* end() noexcept { return p_ + n_; }
  const Particle* begin() const noexcept { return p_; }
  const Particle* end() const noexcept { return p_ + n_; }
  Particle& operator[](std::size_t i) noexcept { return p_[i]; }

 private:
  Particle* p_ = nullptr;
  std::size_t n_;
};
static_assert(std::is_trivially_destructible_v<Particle>);

constexpr int ring_size =
    16;  // pseudo-Maxwell: candidate pairs drawn ahead so their particles can be prefetched
constexpr int hs_block = 16;  // hard spheres: candidates per block (Gas::Impl::loop_hs)

/// How an event loop applies the forcing: not at all (F = 0), by exact
/// increments of the candidates' particles, or by kick events (core/kicks.hpp).
enum class Drive { None, Exact, Kicks };

}  // namespace

struct Gas::Impl {
  Params p;
  std::size_t N;
  double e, F;
  double sqrt_2F;
  double invN;
  double rate_prefactor;  ///< n chi pi
  double tau_ref;
  ParticleStore parts;
  detail::Xoshiro256pp rng;
  const detail::ZigguratTables& zn = detail::normal_tables();
  const detail::ZigguratTables& ze = detail::exponential_tables();

  double t = 0;
  double C[3] = {0, 0, 0};
  double energy = 0;  ///< E of the stored state up to the unfolded partial sums (pending forcing excluded)
  double sum_t = 0;   ///< sum of the particles' t_i (pending forcing time = N t - sum_t)
  double E0 = 0;
  CompensatedSum injected, dissipated;
  // Plain partial sums of up to `partial_len` terms, folded into the compensated
  // sums: keeps Neumaier's data-dependent branch out of the hot loop while the
  // rounding error stays that of 256-term sums.
  double injected_partial = 0, dissipated_partial = 0;
  unsigned partial_terms = 0;
  static constexpr unsigned partial_len = 256;
  std::uint64_t collisions = 0, candidates = 0, kicks = 0, violations = 0;
  double g_max = 0;   ///< majorant: relative speed (hs) or gbar (mm)
  double kappa;       ///< hs: g_max / sqrt(2 T) at each refresh (Params::majorant)
  double excess = 0;  ///< sum over violations of (ratio - 1): the acceptance probability not applied
  std::uint32_t ring[ring_size][2];  ///< pseudo-Maxwell
  int ring_pos = 0;
  std::uint32_t pairs[2][hs_block][2];  ///< hard spheres: this block's pairs and the next block's
  int pairs_half = 0;
  // Random numbers in blocks (src/random.hpp): raw words (pair indices,
  // uniforms), normal and exponential variates, each refilled from the bulk
  // lanes when used up. Blocks keep the ziggurat's rare slow paths (wedges,
  // tail) and the generator's state out of the event loop.
  detail::Xoshiro256ppX4 bulk;
  static constexpr int block = 1024;
  alignas(64) std::uint64_t words[block];
  alignas(64) double normals[block];
  alignas(64) double exponentials[block];
  int word_pos = block, normal_pos = block, exponential_pos = block;

  // Kicks (Params::forcing_scheme sync | pairs; core/kicks.hpp).
  bool kicked;         ///< a kick scheme with F > 0 (no exact increments, nothing pending)
  double kick_dt = 0;  ///< mean kick interval per particle
  double kick_sd = 0;  ///< per-component standard deviation of a pair kick, sqrt(2 F kick_dt)
  double next_kick = std::numeric_limits<double>::infinity();
  std::uint32_t kick_pair_next[2] = {0, 0};  ///< the next pair kick's particles (drawn ahead, prefetched)
  std::uint64_t kick_events = 0;
  double est_t0 = 0;                    ///< start of the collision-rate window (re-estimation of kick_dt)
  std::uint64_t est_coll0 = 0;          ///< collisions at est_t0
  std::vector<std::uint8_t> kick_mark;  ///< subset steps: scratch of core::kicks::draw_subset
  std::vector<std::uint32_t> kick_drawn, kick_chosen;
  std::vector<double> kick_w;

  [[gnu::noinline]] void refill_words() noexcept {
    detail::fill_words(bulk, words, block);
    word_pos = 0;
  }
  [[gnu::noinline]] void refill_normals() noexcept {
    detail::fill_normals(bulk, rng, zn, normals, block);
    normal_pos = 0;
  }
  [[gnu::noinline]] void refill_exponentials() noexcept {
    detail::fill_exponentials(bulk, rng, ze, exponentials, block);
    exponential_pos = 0;
  }
  std::uint64_t next_word() noexcept {
    if (word_pos == block) [[unlikely]]
      refill_words();
    return words[word_pos++];
  }
  /// m consecutive words / normals (one bound check; a block's last < m
  /// values are skipped, the same way in every run).
  const std::uint64_t* take_words(int m) noexcept {
    if (word_pos > block - m) [[unlikely]]
      refill_words();
    const std::uint64_t* r = words + word_pos;
    word_pos += m;
    return r;
  }
  const double* take_normals(int m) noexcept {
    if (normal_pos > block - m) [[unlikely]]
      refill_normals();
    const double* r = normals + normal_pos;
    normal_pos += m;
    return r;
  }
  double next_normal() noexcept {
    if (normal_pos == block) [[unlikely]]
      refill_normals();
    return normals[normal_pos++];
  }
  double next_exponential() noexcept {
    if (exponential_pos == block) [[unlikely]]
      refill_exponentials();
    return exponentials[exponential_pos++];
  }
  const double* take_exponentials(int m) noexcept {
    if (exponential_pos > block - m) [[unlikely]]
      refill_exponentials();
    const double* r = exponentials + exponential_pos;
    exponential_pos += m;
    return r;
  }

  static constexpr double mm_margin = 1.2;  ///< pseudo-Maxwell majorant gbar_max = 1.2 gbar(T)

  explicit Impl(const Params& params)
      : p(params),
        N(params.particles),
        e(params.restitution),
        F(params.forcing),
        sqrt_2F(std::sqrt(2.0 * params.forcing)),
        invN(1.0 / double(params.particles)),
        parts(params.particles),
        rng(params.seed, params.stream),
        kappa(params.majorant),
        bulk(rng),
        kicked(params.forcing_scheme != ForcingScheme::Exact && params.forcing > 0.0) {
    const double n = core::number_density(p.volume_fraction),
                 chi = core::chi_carnahan_starling(p.volume_fraction);
    rate_prefactor = n * chi * std::numbers::pi;
    tau_ref = reference_collision_time(p);
    const double T0 = p.initial_temperature > 0.0 ? p.initial_temperature : reference_temperature(p);
    double mean[3] = {0, 0, 0};
    for (auto& q : parts) {
      for (int c = 0; c < 3; ++c) {
        q.v[c] = detail::normal(rng, zn);
        mean[c] += q.v[c];
      }
      q.t = 0;
    }
    for (double& m : mean) m /= double(N);
    double s2 = 0;
    for (auto& q : parts)
      for (int c = 0; c < 3; ++c) {
        q.v[c] -= mean[c];
        s2 += q.v[c] * q.v[c];
      }
    const double scale = std::sqrt(3.0 * double(N) * T0 / s2);
    for (auto& q : parts)
      for (double& x : q.v) x *= scale;
    energy = kinetic_energy();
    E0 = energy;
    if (p.kernel == Kernel::HardSpheres)
      for (auto& r : pairs[0]) draw_pair(r);
    else
      for (auto& r : ring) draw_pair(r);
    refresh_majorant();
    if (kicked) {
      // md's rule (core/kicks.hpp): Enskog's collision frequency at the
      // initial temperature, re-estimated from the measured rate every N
      // collisions (reestimate_kick_interval).
      set_kick_interval(
          core::kicks::kick_interval(p.kick_ratio, core::enskog_collision_frequency(n, chi, T0)));
      schedule_next_kick(0.0);
    }
  }

  double kinetic_energy() const noexcept {
    double s = 0;
    for (const auto& q : parts)
      for (int c = 0; c < 3; ++c) {
        const double v = q.v[c] - C[c];
        s += v * v;
      }
    return 0.5 * s;
  }

  /// Temperature with the pending forcing replaced by its mean,
  /// E_pending = 3F(1 - 1/N) * sum_i (t - t_i).
  double current_temperature() const noexcept {
    // Kicks leave nothing pending.
    const double pending = kicked ? 0.0 : 3.0 * F * (1.0 - 1.0 / double(N)) * (double(N) * t - sum_t);
    return (energy + injected_partial - dissipated_partial + pending) / (1.5 * double(N));
  }

  static double gbar(double T) noexcept { return 4.0 * std::sqrt(T / std::numbers::pi); }

  void refresh_majorant() noexcept {
    const double T = current_temperature();
    if (p.kernel == Kernel::HardSpheres)
      g_max = kappa * std::sqrt(2.0 * T);
    else
      g_max = mm_margin * gbar(T);
  }

  double majorant_rate() const noexcept { return 0.5 * double(N) * rate_prefactor * g_max; }

  void draw_pair(std::uint32_t* r) noexcept { draw_pair(r, take_words(2)); }
  void draw_pair(std::uint32_t* r, const std::uint64_t* w) noexcept {
    const auto i = detail::uniform_index(w[0], N);
    auto j = detail::uniform_index(w[1], N - 1);
    j += (j >= i);
    r[0] = static_cast<std::uint32_t>(i);
    r[1] = static_cast<std::uint32_t>(j);
  }

  /// The floating-point state the event loop updates, held in locals of the
  /// loop (registers) and written back to the members at its exits and
  /// before the rare calls that read them.
  struct Hot {
    double t, C[3], sum_t, injected, dissipated;
  };
  Hot load_hot() const noexcept {
    return {t, {C[0], C[1], C[2]}, sum_t, injected_partial, dissipated_partial};
  }
  void store_hot(const Hot& h) noexcept {
    t = h.t;
    C[0] = h.C[0], C[1] = h.C[1], C[2] = h.C[2];
    sum_t = h.sum_t;
    injected_partial = h.injected;
    dissipated_partial = h.dissipated;
  }
  /// The majorant refreshed from the current temperature inside an event
  /// loop: the loop's hot state is stored first, the loop's copies of g_max
  /// and 1/R are updated.
  void refresh_in_loop(const Hot& h, double& gm, double& inv_R) noexcept {
    store_hot(h);
    refresh_majorant();
    gm = g_max;
    inv_R = 1.0 / majorant_rate();
  }

  /// Exact white-noise increment of particle q up to the time h.t.
  /// z: three standard normal variates. Returns the work on the gas.
  double increment(Particle& __restrict q, double s, const double* __restrict z, Hot& h) noexcept {
    double dE = 0, d2 = 0;
    for (int c = 0; c < 3; ++c) {
      const double d = s * z[c];
      dE += (q.v[c] - h.C[c]) * d;
      d2 += d * d;
      q.v[c] += d;
      h.C[c] += d * invN;
    }
    // Work on the whole gas (particle i gains delta(1-1/N), every other particle
    // loses delta/N, and sum v = 0): dE = v_i.delta + |delta|^2 (1 - 1/N)/2.
    return dE + 0.5 * d2 * (1.0 - invN);
  }
  /// Exact white-noise increment of particle q up to the time h.t.
  void kick(Particle& __restrict q, Hot& h, const double* __restrict z) noexcept {
    const double dt = h.t - q.t;
    q.t = h.t;
    h.sum_t += dt;
    h.injected += increment(q, sqrt_2F * std::sqrt(dt), z, h);
    count_term(h);
    ++kicks;
  }
  /// The same for both particles of a candidate (z: six normal variates); the
  /// two square roots in one SSE2 instruction.
  void kick_pair(Particle& __restrict a, Particle& __restrict b, Hot& h,
                 const double* __restrict z) noexcept {
    const double dta = h.t - a.t, dtb = h.t - b.t;
    a.t = b.t = h.t;
    h.sum_t += dta + dtb;
#ifdef __SSE2__
    double r[2];
    _mm_storeu_pd(r, _mm_sqrt_pd(_mm_set_pd(dtb, dta)));
    const double sa = sqrt_2F * r[0], sb = sqrt_2F * r[1];
#else
    const double sa = sqrt_2F * std::sqrt(dta), sb = sqrt_2F * std::sqrt(dtb);
#endif
    const double dE = increment(a, sa, z, h);
    h.injected += dE + increment(b, sb, z + 3, h);
    count_term(h, 2);
    kicks += 2;
  }

  void count_term(Hot& h, unsigned terms = 1) noexcept {
    partial_terms += terms;
    if (partial_terms >= partial_len) [[unlikely]] {
      store_hot(h);
      fold_partials();
      h.injected = h.dissipated = 0;
    }
  }
  void fold_partials() noexcept {
    energy += injected_partial - dissipated_partial;
    injected.add(injected_partial);
    dissipated.add(dissipated_partial);
    injected_partial = dissipated_partial = 0;
    partial_terms = 0;
  }

  void collide(Particle& __restrict a, Particle& __restrict b, const double* __restrict g, double g2,
               Hot& h) noexcept {
    const double gn = std::sqrt(g2);
    // Uniform direction on the sphere: a standard normal 3-vector divided by
    // its length (the Gaussian is rotation invariant; Muller, Commun. ACM 2
    // (1959) 19). No rejection branch.
    const double* z = take_normals(3);
    const double zz = z[0] * z[0] + z[1] * z[1] + z[2] * z[2];
    const double rz = zz > 0.0 ? 1.0 / std::sqrt(zz) : 0.0;  // zz = 0 has probability ~2^-156
    const double u[3] = {z[0] * rz, z[1] * rz, zz > 0.0 ? z[2] * rz : 1.0};
    const double k = 0.25 * (1.0 + e);
    double gu = 0;
    for (int c = 0; c < 3; ++c) {
      const double d = k * (g[c] - gn * u[c]);
      gu += g[c] * u[c];
      a.v[c] -= d;
      b.v[c] += d;
    }
    const double loss = 0.125 * (1.0 - e * e) * (g2 - gn * gu);
    h.dissipated += loss;
    count_term(h);
    ++collisions;
  }

  /// All 2B particle indices of a block distinct? (i != j within a pair by
  /// construction.) The 2B indices in 2B/4 vectors of four; every pair of
  /// lanes is compared once: vectors A < B' under the four lane rotations of
  /// B', lanes of one vector under rotations 1 and 2. Branch free.
  static bool distinct(const std::uint32_t (&pr)[hs_block][2]) noexcept {
    typedef std::uint32_t u32x4 __attribute__((vector_size(16)));
    constexpr int V = 2 * hs_block / 4;
    u32x4 x[V], r1[V], r2[V], r3[V];
    __builtin_memcpy(x, pr, sizeof x);
    u32x4 any[V] = {};
    for (int a = 0; a < V; ++a) {
      r1[a] = __builtin_shufflevector(x[a], x[a], 1, 2, 3, 0);
      r2[a] = __builtin_shufflevector(x[a], x[a], 2, 3, 0, 1);
      r3[a] = __builtin_shufflevector(x[a], x[a], 3, 0, 1, 2);
      any[a] = (x[a] == r1[a]) | (x[a] == r2[a]);
    }
    for (int a = 0; a < V; ++a)
      for (int b = a + 1; b < V; ++b)
        any[a] |= (x[a] == x[b]) | (x[a] == r1[b]) | (x[a] == r2[b]) | (x[a] == r3[b]);
    u32x4 all = any[0];
    for (int a = 1; a < V; ++a) all |= any[a];
    return (all[0] | all[1] | all[2] | all[3]) == 0;
  }

#if defined(__x86_64__) || defined(__i386__)
  /// distinct() with AVX-512 conflict detection: vpconflictd gives, per lane,
  /// the lanes before it holding the same index, within 16 lanes. The 32
  /// indices are four groups of eight (A0 A1 B0 B1: the two 512-bit loads'
  /// halves), and the six vectors A, B, A0B0, A0B1, A1B0, A1B1 hold every
  /// pair of groups once, so every pair of indices is compared.
  [[gnu::target("avx512f,avx512cd")]] static bool distinct_avx512(
      const std::uint32_t (&pr)[hs_block][2]) noexcept {
    static_assert(2 * hs_block == 32);
    // The shuffles in their zero-masked form with every lane kept: GCC 12's
    // plain _mm512_shuffle_i64x2 reads an undefined vector (-Werror=uninitialized).
    const __m512i a = _mm512_loadu_si512(pr[0]), b = _mm512_loadu_si512(pr[hs_block / 2]);
    __m512i c = _mm512_or_si512(_mm512_conflict_epi32(a), _mm512_conflict_epi32(b));
    c = _mm512_or_si512(c, _mm512_conflict_epi32(_mm512_maskz_shuffle_i64x2(0xFF, a, b, 0x44)));  // A0 B0
    c = _mm512_or_si512(c, _mm512_conflict_epi32(_mm512_maskz_shuffle_i64x2(0xFF, a, b, 0xE4)));  // A0 B1
    c = _mm512_or_si512(c, _mm512_conflict_epi32(_mm512_maskz_shuffle_i64x2(0xFF, a, b, 0x4E)));  // A1 B0
    c = _mm512_or_si512(c, _mm512_conflict_epi32(_mm512_maskz_shuffle_i64x2(0xFF, a, b, 0xEE)));  // A1 B1
    return _mm512_test_epi32_mask(c, c) == 0;
  }
  static bool has_avx512cd() noexcept {
    static const bool has = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512cd");
    return has;
  }
#endif

  /// One hard-sphere candidate (pair i, j) at the time h.t, as the scheme
  /// states it: force both particles, accept with probability |g| / g_max,
  /// collide. z: six normal variates.
  template <bool Forced>
  void candidate(Particle& __restrict a, Particle& __restrict b, double U, double gm, const double* z,
                 Hot& h) {
    if constexpr (Forced) kick_pair(a, b, h, z);
    const double g[3] = {a.v[0] - b.v[0], a.v[1] - b.v[1], a.v[2] - b.v[2]};
    const double g2 = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
    const double ug = U * gm;
    if (g2 > ug * ug) {  // accept with probability |g| / g_max
      if (g2 > gm * gm) [[unlikely]]
        count_violation(g2, gm);
      collide(a, b, g, g2, h);
    }
  }
  /// The pair exceeded the majorant: accepted with probability 1 instead of
  /// |g|/g_max > 1, i.e. |g|/g_max - 1 collisions missed in expectation
  /// (README, "Bias"). The majorant stays kappa sqrt(2T).
  [[gnu::noinline]] void count_violation(double g2, double gm) noexcept {
    ++violations;
    excess += std::sqrt(g2) / gm - 1.0;
  }

  /// Hard spheres, in blocks of B = hs_block candidates.
  ///
  /// A block draws its B waiting times (candidate times t_1 <= ... <= t_B),
  /// acceptance uniforms and six forcing normals per candidate at once, and
  /// the next block's pairs (prefetched). If the 2B particle indices are all
  /// distinct, the block is evaluated in three passes: (1) every candidate's
  /// two particles are forced to its time t_k and their relative speed and
  /// acceptance computed, in loops over the B candidates without branches;
  /// (2) the forced velocities and clocks are written back (forcing is always
  /// committed); (3) the accepted candidates collide, in candidate order.
  /// This computes the same function of the state and of the random numbers
  /// as taking the candidates one by one: the operations of candidate k read
  /// and write only its own two particles (velocity, clock), the majorant
  /// (fixed inside a block: it is refreshed between blocks) and the momentum
  /// offset C, which enters the energy bookkeeping but no velocity difference;
  /// so candidates that share no particle commute, and the order "all
  /// forcing, all tests, then the collisions" is one of the equivalent orders.
  /// The bookkeeping reproduces the sequential offset: the kick n of a block
  /// (order a_1, b_1, a_2, ...) sees C_0 + D_{<n}/N, D the sum of the earlier
  /// increments. Whether a block takes this path depends on the pair indices
  /// only (random inputs independent of the state), and both paths compute
  /// the same thing, so the choice does not bias. A block with a repeated
  /// particle (probability about (2B)^2/(2N): 0.5% at N = 1e5), or in which
  /// the stop time falls, takes the candidates one by one with the same random
  /// numbers; the candidates after the stop time are discarded
  /// (memoryless: the process restarts afresh at t_stop).
  ///
  /// With kicks (D = Drive::Kicks) the candidates are those of the unforced
  /// gas, and the kick events that fall before a candidate are applied first
  /// (in time order; kicks at t_stop included). The candidate times stay
  /// those of the block: the majorant rate does not depend on the kicks
  /// (fixed between refreshes), so the candidates are a Poisson process of
  /// that rate whatever happens in between. A block with no kick before its
  /// last candidate takes the three-pass path unforced.
  template <Drive D>
  void loop_hs(double t_stop) {
    constexpr bool Forced = D == Drive::Exact;
    constexpr int B = hs_block;
    // The majorant is refreshed from the current temperature about every N/8
    // candidates, between blocks (it follows T during transients and cooling).
    const std::uint64_t refresh_every = std::max<std::uint64_t>(B, N / 8 / B * B);
    std::uint64_t until_refresh = refresh_every;
    Particle* const __restrict P = parts.data();
    Hot h = load_hot();
    double gm = g_max;
    double inv_R = 1.0 / majorant_rate();
#if defined(__x86_64__) || defined(__i386__)
    const bool cd = has_avx512cd();
#endif
    const auto all_distinct = [&](const std::uint32_t(&pr)[B][2]) {
#if defined(__x86_64__) || defined(__i386__)
      if (cd) return distinct_avx512(pr);
#endif
      return distinct(pr);
    };
    for (;;) {
      const double* ex = take_exponentials(B);
      alignas(64) double tk[B];
      double tt = h.t;
      int m = 0;
      for (int k = 0; k < B; ++k) {
        tt += ex[k] * inv_R;
        tk[k] = tt;
      }
      for (int k = 0; k < B; ++k) m += int(tk[k] <= t_stop);  // tk is nondecreasing
      const std::uint32_t(&cur)[B][2] = pairs[pairs_half];
      std::uint32_t(&next)[B][2] = pairs[pairs_half ^ 1];
      pairs_half ^= 1;
      const std::uint64_t* w = take_words(3 * B);  // 2B: next block's pairs; B: this block's uniforms
      for (int k = 0; k < B; ++k) {
        draw_pair(next[k], w + 2 * k);
        __builtin_prefetch(&P[next[k][0]]);
        __builtin_prefetch(&P[next[k][1]]);
      }
      const std::uint64_t* wu = w + 2 * B;
      const double* z = Forced ? take_normals(6 * B) : nullptr;
      if constexpr (D == Drive::Kicks) {
        if (m == B && tk[B - 1] < next_kick && all_distinct(cur)) {
          block_hs<false>(cur, tk, wu, z, gm, h);
        } else {
          // The uniforms are copied: a kick's take_words may refill the block they point into.
          std::uint64_t uc[B];
          for (int k = 0; k < B; ++k) uc[k] = wu[k];
          for (int k = 0; k < m; ++k) {
            while (next_kick <= tk[k]) kick_event(h);
            h.t = tk[k];
            candidate<false>(P[cur[k][0]], P[cur[k][1]], detail::unit52(uc[k]), gm, z, h);
          }
        }
      } else if (m == B && all_distinct(cur)) [[likely]] {
        block_hs<Forced>(cur, tk, wu, z, gm, h);
      } else {
        // One by one. The forcing normals are copied: a collision's take_normals
        // may refill the block they point into.
        alignas(64) double zc[Forced ? 6 * B : 1];
        if constexpr (Forced)
          for (int k = 0; k < m; ++k)
            for (int c = 0; c < 6; ++c) zc[6 * k + c] = z[c * B + k];  // block_hs's assignment
        for (int k = 0; k < m; ++k) {
          h.t = tk[k];
          candidate<Forced>(P[cur[k][0]], P[cur[k][1]], detail::unit52(wu[k]), gm, zc + 6 * k, h);
        }
      }
      candidates += std::uint64_t(m);
      if (m < B) {
        if constexpr (D == Drive::Kicks)
          while (next_kick <= t_stop) kick_event(h);
        h.t = t_stop;
        break;
      }
      h.t = tk[B - 1];
      if constexpr (D == Drive::Kicks)
        if (collisions - est_coll0 >= N) [[unlikely]]
          reestimate_kick_interval(h.t);
      until_refresh -= B;
      if (until_refresh == 0) [[unlikely]] {
        until_refresh = refresh_every;
        refresh_in_loop(h, gm, inv_R);
      }
    }
    store_hot(h);
  }

  /// The three passes of a block of distinct pairs (loop_hs). Normals: z[c B
  /// + k] (c < 3) for the first particle of candidate k, z[(3 + c) B + k] for
  /// the second; uniforms unit52(wu[k]).
  template <bool Forced>
  void block_hs(const std::uint32_t (&pr)[hs_block][2], const double* __restrict tk,
                const std::uint64_t* __restrict wu, const double* __restrict z, double gm, Hot& h) noexcept {
    constexpr int B = hs_block;
    Particle* const __restrict P = parts.data();
    alignas(64) double va[3][B], vb[3][B], ta[B], tb[B];
    for (int k = 0; k < B; ++k) {
      const Particle& a = P[pr[k][0]];
      const Particle& b = P[pr[k][1]];
      for (int c = 0; c < 3; ++c) {
        va[c][k] = a.v[c];
        vb[c][k] = b.v[c];
      }
      ta[k] = a.t;
      tb[k] = b.t;
    }
    if constexpr (Forced) {
      // Exact increments sqrt(2F (t_k - t_i)) G of both particles, and their
      // work with the offset C_0 of the block start.
      alignas(64) double sa[B], sb[B], da[3][B], db[3][B], dE[B], dts[B];
      for (int k = 0; k < B; ++k) {
        sa[k] = tk[k] - ta[k];
        sb[k] = tk[k] - tb[k];
        dts[k] = sa[k] + sb[k];
      }
#ifdef __SSE2__
      for (int k = 0; k < B; k += 2) {  // no errno branch
        _mm_store_pd(sa + k, _mm_sqrt_pd(_mm_load_pd(sa + k)));
        _mm_store_pd(sb + k, _mm_sqrt_pd(_mm_load_pd(sb + k)));
      }
#else
      for (int k = 0; k < B; ++k) sa[k] = std::sqrt(sa[k]), sb[k] = std::sqrt(sb[k]);
#endif
      const double C0[3] = {h.C[0], h.C[1], h.C[2]};
      const double half_1mN = 0.5 * (1.0 - invN);
      for (int k = 0; k < B; ++k) dE[k] = 0;
      for (int c = 0; c < 3; ++c)
        for (int k = 0; k < B; ++k) {
          const double x = sqrt_2F * sa[k] * z[c * B + k], y = sqrt_2F * sb[k] * z[(3 + c) * B + k];
          da[c][k] = x;
          db[c][k] = y;
          dE[k] += (va[c][k] - C0[c]) * x + (vb[c][k] - C0[c]) * y + half_1mN * (x * x + y * y);
          va[c][k] += x;
          vb[c][k] += y;
        }
      // In order: kick n sees C_0 + D/N, D the sum of the block's earlier
      // increments, so its work has the extra term -D.delta/N.
      double D[3] = {0, 0, 0}, corr = 0, work = 0, sum_dt = 0;
      for (int k = 0; k < B; ++k) {
        corr += D[0] * da[0][k] + D[1] * da[1][k] + D[2] * da[2][k];
        for (int c = 0; c < 3; ++c) D[c] += da[c][k];
        corr += D[0] * db[0][k] + D[1] * db[1][k] + D[2] * db[2][k];
        for (int c = 0; c < 3; ++c) D[c] += db[c][k];
        work += dE[k];
        sum_dt += dts[k];
      }
      for (int c = 0; c < 3; ++c) h.C[c] += D[c] * invN;
      h.sum_t += sum_dt;
      h.injected += work - corr * invN;
      kicks += 2 * B;
      count_term(h, 2 * B);
    }
    // Acceptance (U g_max)^2 < |g|^2, and the list of accepted candidates.
    alignas(64) double g2[B], ug[B];
    for (int k = 0; k < B; ++k) ug[k] = detail::unit52(wu[k]) * gm;
    alignas(64) std::int64_t accepted[B];
    for (int k = 0; k < B; ++k) {
      const double gx = va[0][k] - vb[0][k], gy = va[1][k] - vb[1][k], gz = va[2][k] - vb[2][k];
      g2[k] = gx * gx + gy * gy + gz * gz;
      accepted[k] = g2[k] > ug[k] * ug[k] ? 1 : 0;
    }
    int list[B], n = 0;
    for (int k = 0; k < B; ++k) {
      list[n] = k;
      n += int(accepted[k]);
    }
    if constexpr (Forced)
      for (int k = 0; k < B; ++k) {
        Particle& a = P[pr[k][0]];
        Particle& b = P[pr[k][1]];
        for (int c = 0; c < 3; ++c) {
          a.v[c] = va[c][k];
          b.v[c] = vb[c][k];
        }
        a.t = b.t = tk[k];
      }
    const double gm2 = gm * gm;
    for (int q = 0; q < n; ++q) {
      const int k = list[q];
      Particle& a = P[pr[k][0]];
      Particle& b = P[pr[k][1]];
      const double g[3] = {va[0][k] - vb[0][k], va[1][k] - vb[1][k], va[2][k] - vb[2][k]};
      if (g2[k] > gm2) [[unlikely]]
        count_violation(g2[k], gm);
      collide(a, b, g, g2[k], h);
    }
  }

  // ---------------------------------------------------------------- kicks

  bool subset_kicks() const noexcept { return p.kicked_particles != 0 && p.kicked_particles < N; }
  void set_kick_interval(double dt) noexcept {
    kick_dt = dt;
    kick_sd = core::kicks::kick_sd(F, dt);
  }
  /// The next kick instant after the current time t (md's schedule): pairs a
  /// Poisson waiting time of rate N / (2 dt), synchronous steps dt (or
  /// dt N_k / N) after the previous one.
  void schedule_next_kick(double now) noexcept {
    if (p.forcing_scheme == ForcingScheme::RandomPairs) {
      next_kick = now + core::kicks::pair_kick_wait(next_exponential(), kick_dt, double(N));
      const std::uint64_t* w = take_words(2);
      int k = 0;
      core::kicks::draw_pair(
          std::uint32_t(N), [&](std::uint64_t n) { return detail::uniform_index(w[k++], n); },
          kick_pair_next[0], kick_pair_next[1]);
      __builtin_prefetch(&parts[kick_pair_next[0]]);
      __builtin_prefetch(&parts[kick_pair_next[1]]);
    } else {
      next_kick = now + (subset_kicks() ? core::kicks::subset_step_interval(
                                              kick_dt, double(p.kicked_particles), double(N))
                                        : kick_dt);
    }
  }
  /// md's rule: every N collisions, dt = 1 / (R nu_coll) with nu_coll the
  /// collision frequency measured since the previous re-estimate (a kick
  /// already scheduled keeps its time).
  [[gnu::noinline]] void reestimate_kick_interval(double now) noexcept {
    const double window = now - est_t0;
    const double coll = double(collisions - est_coll0);
    est_t0 = now;
    est_coll0 = collisions;
    if (!(window > 0.0)) return;
    set_kick_interval(core::kicks::kick_interval(
        p.kick_ratio, core::kicks::measured_collision_frequency(coll, double(N), window)));
  }
  /// The kick event at next_kick (<= the next candidate's time), inside an
  /// event loop with hot state h.
  void kick_event(Hot& h) noexcept {
    h.t = next_kick;
    if (p.forcing_scheme == ForcingScheme::RandomPairs) {
      pair_kick(h);
    } else {
      store_hot(h);
      synchronous_step();
      h = load_hot();
    }
  }
  /// +w / -w to the pair drawn ahead, w with variance 2 F dt per component.
  /// Momentum is conserved (C is untouched: stored = true velocities with
  /// kicks). Work: w.(v_a - v_b) + |w|^2.
  void pair_kick(Hot& h) noexcept {
    Particle& a = parts[kick_pair_next[0]];
    Particle& b = parts[kick_pair_next[1]];
    const double* z = take_normals(3);
    int k = 0;
    double w[3];
    core::kicks::kick_vector(
        kick_sd, [&] { return z[k++]; }, w[0], w[1], w[2]);
    const double work = w[0] * (a.v[0] - b.v[0]) + w[1] * (a.v[1] - b.v[1]) + w[2] * (a.v[2] - b.v[2]) +
                        (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    core::kicks::apply_pair_kick(a.v[0], a.v[1], a.v[2], b.v[0], b.v[1], b.v[2], w[0], w[1], w[2]);
    kicks += 2;
    ++kick_events;
    schedule_next_kick(h.t);
    h.injected += work;
    count_term(h);
  }
  /// A synchronous step at the time t (members hold the hot state): all N
  /// particles, or N_k random ones, kicked with the mean kick removed.
  /// Work, with d_i = w_i - m and P = sum v: sum v_i.d_i + |d_i|^2/2 =
  /// sum v_i.w_i - m.P + sum |w_i|^2/2 - n|m|^2/2 (n particles kicked).
  [[gnu::noinline]] void synchronous_step() {
    fold_partials();
    auto normal = [&] { return next_normal(); };
    double work = 0;
    std::uint64_t n = 0;
    if (subset_kicks()) {
      const auto nk = std::uint32_t(p.kicked_particles);
      core::kicks::draw_subset(
          std::uint32_t(N), nk, [&](std::uint64_t m) { return detail::uniform_index(next_word(), m); },
          kick_mark, kick_drawn, kick_chosen);
      const auto m =
          core::kicks::subset_kick_vectors(nk, core::kicks::mean_removed_sd(F, kick_dt, nk), normal, kick_w);
      for (std::uint32_t k = 0; k < nk; ++k) {
        Particle& q = parts[kick_chosen[k]];
        for (int c = 0; c < 3; ++c) {
          const double d = kick_w[3 * k + c] - m[c];
          work += q.v[c] * d + 0.5 * d * d;
          q.v[c] += d;
        }
      }
      n = nk;
    } else {
      double vw = 0, ww = 0, P[3] = {0, 0, 0};
      Particle* const __restrict q = parts.data();
      const auto m = core::kicks::synchronous_kicks(
          std::uint32_t(N), core::kicks::mean_removed_sd(F, kick_dt, double(N)), normal,
          [&](std::uint32_t i, double wx, double wy, double wz) {
            double* v = q[i].v;
            vw += v[0] * wx + v[1] * wy + v[2] * wz;
            ww += wx * wx + wy * wy + wz * wz;
            P[0] += v[0], P[1] += v[1], P[2] += v[2];
            v[0] += wx, v[1] += wy, v[2] += wz;
          });
      for (std::size_t i = 0; i < N; ++i)
        for (int c = 0; c < 3; ++c) q[i].v[c] -= m[c];
      work = vw - (m[0] * P[0] + m[1] * P[1] + m[2] * P[2]) + 0.5 * ww -
             0.5 * double(N) * (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
      n = N;
    }
    energy += work;
    injected.add(work);
    kicks += n;
    ++kick_events;
    schedule_next_kick(t);
  }

  /// Pseudo-Maxwell molecules, one candidate at a time; kicks (D =
  /// Drive::Kicks) as in loop_hs.
  template <Drive D>
  void loop_mm(double t_stop) {
    constexpr bool Forced = D == Drive::Exact;
    // The majorant is refreshed from the current temperature every N/8
    // candidates (it follows T during transients and cooling).
    const std::uint64_t refresh_every = std::max<std::uint64_t>(8, N / 8);
    std::uint64_t until_refresh = refresh_every;
    Particle* const __restrict P = parts.data();
    Hot h = load_hot();
    double gm = g_max;
    double inv_R = 1.0 / majorant_rate();
    for (;;) {
      const double dt = next_exponential() * inv_R;
      if (h.t + dt > t_stop) {
        // Memoryless: the process restarts afresh at t_stop.
        if constexpr (D == Drive::Kicks)
          while (next_kick <= t_stop) kick_event(h);
        h.t = t_stop;
        break;
      }
      if constexpr (D == Drive::Kicks) {
        const double tc = h.t + dt;
        while (next_kick <= tc) kick_event(h);
        h.t = tc;
      } else {
        h.t += dt;
      }
      ++candidates;
      std::uint32_t* slot = ring[ring_pos];
      const std::uint32_t i = slot[0], j = slot[1];
      const std::uint64_t* w = take_words(3);
      draw_pair(slot, w);
      __builtin_prefetch(&P[slot[0]]);
      __builtin_prefetch(&P[slot[1]]);
      ring_pos = (ring_pos + 1) & (ring_size - 1);
      Particle& a = P[i];
      Particle& b = P[j];
      const double U = detail::uniform01(w[2]);
      {
        const double pending = D == Drive::Kicks ? 0.0 : 3.0 * F * (1.0 - invN) * (double(N) * h.t - h.sum_t);
        const double gb = gbar((energy + h.injected - h.dissipated + pending) / (1.5 * double(N)));
        if (U * gm < gb) {  // accept with probability gbar(T) / gbar_max
          if (gb > gm) [[unlikely]] {
            ++violations;
            excess += gb / gm - 1.0;
            g_max = gm = mm_margin * gb;
            inv_R = 1.0 / majorant_rate();
          }
          if constexpr (Forced) {
            kick_pair(a, b, h, take_normals(6));
          }
          const double g[3] = {a.v[0] - b.v[0], a.v[1] - b.v[1], a.v[2] - b.v[2]};
          collide(a, b, g, g[0] * g[0] + g[1] * g[1] + g[2] * g[2], h);
          if constexpr (D == Drive::Kicks)
            if (collisions - est_coll0 >= N) [[unlikely]]
              reestimate_kick_interval(h.t);
        }
      }
      if (--until_refresh == 0) [[unlikely]] {
        until_refresh = refresh_every;
        refresh_in_loop(h, gm, inv_R);
      }
    }
    store_hot(h);
  }

  void advance_to(double t_stop) {
    if (!(t_stop >= t)) throw ParameterError("t", t_stop, "[current time, inf)");
    const bool hs = p.kernel == Kernel::HardSpheres;
    const bool forced = F > 0.0;
    if (hs && kicked)
      loop_hs<Drive::Kicks>(t_stop);
    else if (hs && forced)
      loop_hs<Drive::Exact>(t_stop);
    else if (hs)
      loop_hs<Drive::None>(t_stop);
    else if (kicked)
      loop_mm<Drive::Kicks>(t_stop);
    else if (forced)
      loop_mm<Drive::Exact>(t_stop);
    else
      loop_mm<Drive::None>(t_stop);
  }

  Snapshot snapshot(std::size_t index) {
    if (F > 0.0 && !kicked) {
      Hot h = load_hot();
      for (auto& q : parts) kick(q, h, take_normals(3));
      store_hot(h);
    }
    fold_partials();
    // Fold the momentum offset into the stored velocities so that they are the
    // true velocities, and resynchronise the running energy (one pass).
    double P[3] = {0, 0, 0}, v2 = 0;
    for (auto& q : parts)
      for (int c = 0; c < 3; ++c) {
        const double v = q.v[c] - C[c];
        q.v[c] = v;
        P[c] += v;
        v2 += v * v;
      }
    C[0] = C[1] = C[2] = 0;
    energy = 0.5 * v2;
    sum_t = double(N) * t;

    Snapshot s;
    s.index = index;
    s.time = t;
    s.collision_time = tau_ref;
    s.collisions = collisions;
    s.candidates = candidates;
    s.kicks = kicks;
    s.kick_events = kick_events;
    s.kick_interval = kicked ? kick_dt : 0.0;
    s.majorant_violations = violations;
    s.majorant_excess = excess;
    s.kinetic_energy = energy;
    s.initial_kinetic_energy = E0;
    s.energy_injected = injected.value();
    s.energy_dissipated = dissipated.value();
    // About the mean velocity: sum |v - P/N|^2 = sum |v|^2 - |P|^2/N (P is
    // zero to rounding, so there is no cancellation).
    const double s2 = v2 - (P[0] * P[0] + P[1] * P[1] + P[2] * P[2]) / double(N);
    s.momentum = {P[0], P[1], P[2]};
    s.temperature = s2 / (3.0 * double(N));
    s.count = N;
    s.stride = sizeof(Particle) / sizeof(double);
    s.vx = &parts[0].v[0];
    s.vy = &parts[0].v[1];
    s.vz = &parts[0].v[2];
    return s;
  }
};

Gas::Gas(const Params& p) {
  validate(p);
  impl_ = std::make_unique<Impl>(p);
}
Gas::~Gas() = default;
Gas::Gas(Gas&&) noexcept = default;
Gas& Gas::operator=(Gas&&) noexcept = default;

void Gas::run(const std::function<void(const Snapshot&)>& callback) {
  const double tau = impl_->tau_ref;
  const double t0 = impl_->t;
  for (std::size_t k = 0; k < impl_->p.snapshots; ++k) {
    // Times from the index (no accumulated rounding of the interval).
    impl_->advance_to(t0 + (impl_->p.transient + double(k) * impl_->p.interval) * tau);
    callback(impl_->snapshot(k));
  }
}

void Gas::advance_to(double t) { impl_->advance_to(t); }
Snapshot Gas::snapshot(std::size_t index) { return impl_->snapshot(index); }
double Gas::time() const noexcept { return impl_->t; }
const Params& Gas::params() const noexcept { return impl_->p; }
double Gas::collision_time() const noexcept { return impl_->tau_ref; }

}  // namespace granular::dsmc
