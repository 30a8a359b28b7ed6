// Physics checks of the DSMC engine (issue checks, docs/physics.md). Every
// statistical tolerance is k = 4 standard errors of the mean, the standard
// error from batch means over consecutive snapshots (compare::BatchMeans fed
// with the means of `batch` consecutive snapshots, so that residual
// correlation between neighbouring snapshots does not shrink the error bar),
// plus, where stated, a documented bound on a systematic difference that the
// check is not about (finite N, Sonine truncation).
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <vector>

#include "granular/compare/stats/batch_means.hpp"
#include "granular/compare/stats/sonine_stats.hpp"
#include "granular/dsmc/gas.hpp"
#include "granular/theory/closed_forms.hpp"
#include "granular/theory/enskog.hpp"
#include "granular/theory/moment_equations.hpp"

using granular::compare::BatchMeans;
using granular::compare::Estimate;
using granular::compare::VelocityView;
namespace dsmc = granular::dsmc;
namespace theory = granular::theory;

namespace {

struct RunStats {
  Estimate a2, a3, T;
  Estimate nu_ratio;               ///< measured collisions per particle per time / (4 sqrt(pi) n chi sqrt(T))
  double max_momentum = 0;         ///< max over snapshots of |P| / (N sqrt(T))
  double max_energy_mismatch = 0;  ///< max |E - E0 - in + out| / (E0 + in + out)
  double injection_z = 0;          ///< (in - 3F(1-1/N) N t) / sd, last snapshot
  dsmc::Snapshot last;
};

VelocityView view(const dsmc::Snapshot& s) { return VelocityView(s.vx, s.vy, s.vz, s.count, s.stride); }

RunStats sample(const dsmc::Params& p, std::size_t batch) {
  dsmc::Gas gas(p);
  const double n = theory::number_density(p.volume_fraction);
  const double chi = theory::chi_carnahan_starling(p.volume_fraction);
  BatchMeans a2, a3, T, nu, ba2, ba3, bT, bnu;
  RunStats r;
  double t_prev = 0, T_prev = 0, T_max = 0;
  std::uint64_t k_prev = 0;
  auto flush = [&](BatchMeans& b, BatchMeans& to) {
    if (b.count() == batch) {
      to.add(b.mean());
      b = {};
    }
  };
  gas.run([&](const dsmc::Snapshot& s) {
    const auto st = granular::compare::sonine_statistics(view(s), {.max_order = 3});
    ba2.add(st.a_projection[1]);
    ba3.add(st.a_projection[2]);
    bT.add(s.temperature);
    if (s.index > 0) {
      const double rate = 2.0 * double(s.collisions - k_prev) / (double(s.count) * (s.time - t_prev));
      const double sqrtT = 0.5 * (std::sqrt(s.temperature) + std::sqrt(T_prev));
      bnu.add(rate / (4.0 * std::sqrt(std::numbers::pi) * n * chi * sqrtT));
      flush(bnu, nu);
    }
    flush(ba2, a2);
    flush(ba3, a3);
    flush(bT, T);
    const double P = std::hypot(s.momentum[0], s.momentum[1], s.momentum[2]);
    r.max_momentum = std::max(r.max_momentum, P / (double(s.count) * std::sqrt(s.temperature)));
    const double scale = s.initial_kinetic_energy + s.energy_injected + s.energy_dissipated;
    r.max_energy_mismatch = std::max(
        r.max_energy_mismatch,
        std::fabs(s.kinetic_energy - s.initial_kinetic_energy - s.energy_injected + s.energy_dissipated) /
            scale);
    T_max = std::max({T_max, s.temperature, p.initial_temperature});
    t_prev = s.time;
    T_prev = s.temperature;
    k_prev = s.collisions;
    r.last = s;
  });
  r.a2 = a2.estimate();
  r.a3 = a3.estimate();
  r.T = T.estimate();
  r.nu_ratio = nu.estimate();
  if (p.forcing > 0) {
    // The forcing injects 3F(1-1/N) per particle per unit time on average
    // (white noise in the zero-momentum frame); the martingale part
    // sum v.delta has variance ~ 6 F N T t (T bounded by its maximum).
    const double N = double(p.particles), t = r.last.time;
    const double mean = 3.0 * p.forcing * (1.0 - 1.0 / N) * N * t;
    r.injection_z = (r.last.energy_injected - mean) / std::sqrt(6.0 * p.forcing * N * T_max * t);
  }
  return r;
}

void check_conservation(const RunStats& r) {
  // Rounding only: |P| is a sum of N terms of size sqrt(T), each changed by
  // ~1e9 operations of relative error 1e-16 at most.
  CHECK(r.max_momentum < 1e-13);
  CHECK(r.max_energy_mismatch < 1e-12);
}

// Snapshots one reference collision time apart are correlated (lag-1
// autocorrelation of a2 measured 0.33 for hard spheres and 0.61 for
// pseudo-Maxwell at e = 0.5; negligible beyond 10 lags): batches of 20
// snapshots make the batch means independent, 400 snapshots give 20 batches.
constexpr std::size_t heated_batch = 20;

dsmc::Params heated(dsmc::Kernel kernel, double e, double nu, std::uint64_t seed) {
  dsmc::Params p;
  p.kernel = kernel;
  p.restitution = e;
  p.volume_fraction = nu;
  p.particles = 10000;
  p.forcing = 1.0;
  p.transient = 30;
  p.interval = 1;
  p.snapshots = 400;
  p.seed = seed;
  // Start at twice the reference temperature so that the check of the steady
  // T is a check of relaxation, not of the initial condition.
  p.initial_temperature = 2.0 * dsmc::reference_temperature(p);
  return p;
}

}  // namespace

// Elastic unforced hard spheres stay Maxwellian and collide at 4 sqrt(pi) n chi sqrt(T).
TEST_CASE("Elastic unforced hard spheres: Maxwellian, Enskog collision rate", "[dsmc][physics]") {
  dsmc::Params p;
  p.particles = 2000;
  p.restitution = 1.0;
  p.forcing = 0.0;
  p.initial_temperature = 1.0;
  p.volume_fraction = 0.1;
  p.transient = 1;
  p.interval = 2;
  p.snapshots = 150;
  p.seed = 2024;
  const RunStats r = sample(p, 3);
  INFO("a2 = " << r.a2.value << " +- " << r.a2.standard_error << ", a3 = " << r.a3.value << " +- "
               << r.a3.standard_error << ", nu/nu_E = " << r.nu_ratio.value << " +- "
               << r.nu_ratio.standard_error);
  // Finite-N bias of the estimators with the sample's own T at fixed total
  // energy: E[a2] ~ -(2/3)/N; bounded by 1/N.
  const double finite_n = 1.0 / double(p.particles);
  CHECK(std::fabs(r.a2.value) < 4 * r.a2.standard_error + finite_n);
  CHECK(std::fabs(r.a3.value) < 4 * r.a3.standard_error + finite_n);
  // Zero total momentum makes <g^2> over pairs 6T N/(N-1): nu is higher by
  // ~1/(2N), bounded by 1/N.
  CHECK(std::fabs(r.nu_ratio.value - 1.0) < 4 * r.nu_ratio.standard_error + finite_n);
  // Elastic collisions and no forcing: energy is conserved to rounding.
  CHECK(r.last.energy_dissipated == 0.0);
  CHECK(r.last.energy_injected == 0.0);
  CHECK(std::fabs(r.last.kinetic_energy - r.last.initial_kinetic_energy) <
        1e-12 * r.last.initial_kinetic_energy);
  CHECK(r.last.kicks == 0);
  check_conservation(r);
}

namespace {
// Steady a_k of the theory library's moment equations (K = order, nonlinear).
std::vector<double> theory_steady(theory::Model model, double e, int order) {
  theory::MomentParams mp;
  mp.model = model;
  mp.order = order;
  mp.nonlinear = true;
  mp.e = e;
  return theory::solve_steady(mp).a;
}
}  // namespace

// Heated hard spheres: steady T of the energy balance, best theory a2, no nu dependence.
TEST_CASE("Heated hard spheres: steady T, best theory a2, no nu dependence", "[dsmc][physics]") {
  const double e = 0.5;
  // The theory's best hard-sphere a2 (K = 6, nonlinear); its Sonine
  // truncation uncertainty is taken as the change from K = 5 to K = 6.
  const double a2_theory = theory_steady(theory::Model::HardSpheres, e, 6).at(0);
  const double truncation = std::fabs(a2_theory - theory_steady(theory::Model::HardSpheres, e, 5).at(0));
  std::vector<RunStats> runs;
  for (auto [nu, seed] : {std::pair{0.05, 11ULL}, std::pair{0.3, 12ULL}}) {
    const dsmc::Params p = heated(dsmc::Kernel::HardSpheres, e, nu, seed);
    const RunStats r = sample(p, heated_batch);
    const double N = double(p.particles);
    INFO("nu = " << nu << ": a2 = " << r.a2.value << " +- " << r.a2.standard_error << " (theory K = 6 "
                 << a2_theory << " +- " << truncation << "), T = " << r.T.value << " +- "
                 << r.T.standard_error << ", violations = " << r.last.majorant_violations
                 << ", missed collisions " << r.last.majorant_excess);
    CHECK(std::fabs(r.a2.value - a2_theory) < 4 * r.a2.standard_error + truncation);
    // Energy balance with the measured a2 and the forcing felt in the
    // zero-momentum frame, F(1 - 1/N). Allowances: 2/N for the zero-momentum
    // pair statistics (<|g|^3> over pairs larger by ~3/(2N), T lower by
    // ~(5/3)/N in all), 5e-4 for the cooling-rate terms beyond first order
    // in a2 (a2^2, a3 < 1e-3 here). SE of T_theory from SE(a2): dT/da2 = -T/8.
    const double n = theory::number_density(nu), chi = theory::chi_carnahan_starling(nu);
    const double T_theory = theory::steady_temperature(1.0 * (1.0 - 1.0 / N), e, n, chi, r.a2.value);
    const double se = std::hypot(r.T.standard_error, T_theory / 8.0 * r.a2.standard_error);
    CHECK(std::fabs(r.T.value / T_theory - 1.0) < 4 * se / T_theory + 2.0 / N + 5e-4);
    CHECK(std::fabs(r.injection_z) < 4.0);
    // Collision rate per particle against Enskog with the linear Sonine
    // corrections of <|g|>: 1 - a2/16 - a3/64 (coefficients by quadrature of
    // S_2, S_3 against the Maxwellian mean relative speed; a2^2, a4 terms
    // < 1e-4 here), measured a2, a3; plus 1/N for the zero-momentum pair
    // statistics (<|g|> over pairs higher by ~1/(2N)). SE of the ratio from
    // 20 batches ~2e-4 (with SE(a2)/16): a 4-SE test misses rate errors below
    // ~1e-3; dropping the a2 correction (a2/16 = 1.6e-3 at e = 0.5) fails it.
    const double nu_theory = 1.0 - r.a2.value / 16 - r.a3.value / 64;
    const double se_nu = std::hypot(r.nu_ratio.standard_error, r.a2.standard_error / 16);
    INFO("nu/nu_E = " << r.nu_ratio.value << " +- " << r.nu_ratio.standard_error << ", Sonine-corrected "
                      << nu_theory);
    CHECK(std::fabs(r.nu_ratio.value - nu_theory) < 4 * se_nu + 1.0 / N);
    // Majorant bias (dsmc/README.md, "Bias"): the expected number of collisions
    // missed by violations, as a fraction of all, is below 1e-6 at kappa = 6.
    CHECK(r.last.majorant_excess < 1e-6 * double(r.last.collisions));
    check_conservation(r);
    runs.push_back(r);
  }
  // The scaled distribution of the homogeneous gas depends on e alone
  // (docs/physics.md, "Enskog theory"): independent runs at two densities agree.
  CHECK(std::fabs(runs[0].a2.value - runs[1].a2.value) <
        4 * std::hypot(runs[0].a2.standard_error, runs[1].a2.standard_error));
}

// Heated pseudo-Maxwell molecules: a2 near e = 1 and the exact degree-4 moment balance.
TEST_CASE("Heated pseudo-Maxwell: a2 near e = 1, exact degree-4 balance", "[dsmc][physics]") {
  // The closed forms below (derived in dsmc/README.md from the degree-4 and
  // degree-6 moment equations of this kernel) are checked against the theory
  // library's exact pseudo-Maxwell hierarchy, an independent derivation.
  for (double e : {0.0, 0.3, 0.5, 0.9}) {
    const auto a = theory_steady(theory::Model::PseudoMaxwell, e, 3);
    CHECK(a.at(0) ==
          Approx(2 * (1 - e) * (1 - e) * (1 + e) / (13 - 9 * e + e * e - e * e * e)).epsilon(1e-12));
  }
  auto a3_exact = [](double e) {
    return -8 * std::pow(e - 1, 3) * (e + 1) * (e + 1) * (e * e * e - e * e + 8 * e - 10) /
           ((e * e * e - e * e + 9 * e - 13) *
            (std::pow(e, 5) - std::pow(e, 4) + 18 * e * e * e - 26 * e * e + 61 * e - 85));
  };
  auto a2_exact = [](double e) { return 2 * (1 - e) * (1 - e) * (1 + e) / (13 - 9 * e + e * e - e * e * e); };
  // The pseudo-Maxwell collision rate is n chi pi gbar(T) = 4 sqrt(pi) n chi sqrt(T)
  // per particle whatever f is (dsmc/README.md, "Scheme"): the measured ratio is
  // 1 up to O(1/N) (T in gbar is the N-particle temperature, the sqrt(T) of
  // the check the mean of its values at the ends of each interval).
  auto check_rate = [](const RunStats& r, double N) {
    INFO("nu/nu_E = " << r.nu_ratio.value << " +- " << r.nu_ratio.standard_error);
    CHECK(std::fabs(r.nu_ratio.value - 1.0) < 4 * r.nu_ratio.standard_error + 1.0 / N);
  };
  SECTION("e = 0.9 against the exact a2 and a3 of this kernel") {
    const double e = 0.9;
    const RunStats r = sample(heated(dsmc::Kernel::PseudoMaxwell, e, 0.2, 21), heated_batch);
    // The exact a2 (0.007629; the small-eps value (1 - e^2)^2/4 = 0.009025 is
    // printed for comparison only). SE(a2) from 20 batches ~3e-4: the 4-SE
    // check misses an a2 error below ~1.2e-3 (16 % of a2).
    INFO("a2 = " << r.a2.value << " +- " << r.a2.standard_error << ", exact " << a2_exact(e)
                 << ", leading order " << theory::a2_pseudo_maxwell(e));
    CHECK(std::fabs(r.a2.value - a2_exact(e)) < 4 * r.a2.standard_error);
    check_rate(r, 10000.0);
    INFO("a3 = " << r.a3.value << " +- " << r.a3.standard_error << ", exact " << a3_exact(e));
    CHECK(std::fabs(r.a3.value - a3_exact(e)) < 4 * r.a3.standard_error);
    check_conservation(r);
  }
  SECTION("e = 0.5 against the exact degree-4 and degree-6 moment balances of this kernel") {
    // For a rate independent of g the equation for <v^4> closes on <v^4> and
    // <v^2>^2 (dsmc/README.md); with white noise its steady state is
    //   a2 = 2(1-e)^2(1+e) / (13 - 9e + e^2 - e^3)   (0.08696 at e = 0.5;
    // the small-eps value (1-e^2)^2/4 = 0.1406 is far off here),
    // a3 from the degree-6 equation (-0.02718 at e = 0.5), and the energy
    // balance is exact: T^{3/2} = 2F/(sqrt(pi)(1-e^2) n chi) (times (1-1/N)^2
    // for the zero-momentum forcing and pair statistics).
    const double e = 0.5, nu = 0.2;
    dsmc::Params p = heated(dsmc::Kernel::PseudoMaxwell, e, nu, 22);
    p.snapshots = 800;  // pseudo-Maxwell collisions are cheap: halve the SE of the exact check
    const RunStats r = sample(p, heated_batch);
    const auto a_theory = theory_steady(theory::Model::PseudoMaxwell, e, 3);
    CHECK(a_theory.at(1) == Approx(a3_exact(e)).epsilon(1e-12));
    INFO("a2 = " << r.a2.value << " +- " << r.a2.standard_error << ", exact " << a2_exact(e));
    CHECK(std::fabs(r.a2.value - a2_exact(e)) < 4 * r.a2.standard_error);
    INFO("a3 = " << r.a3.value << " +- " << r.a3.standard_error << ", exact " << a3_exact(e));
    CHECK(std::fabs(r.a3.value - a3_exact(e)) < 4 * r.a3.standard_error);
    check_rate(r, double(p.particles));
    const double N = double(p.particles);
    const double n = theory::number_density(nu), chi = theory::chi_carnahan_starling(nu);
    const double T_exact = std::pow(2.0 / (std::sqrt(std::numbers::pi) * (1 - e * e) * n * chi), 2.0 / 3.0) *
                           std::pow(1.0 - 1.0 / N, 4.0 / 3.0);
    INFO("T = " << r.T.value << " +- " << r.T.standard_error << ", exact " << T_exact);
    CHECK(std::fabs(r.T.value - T_exact) < 4 * r.T.standard_error + T_exact / N);
    CHECK(r.T.value / dsmc::reference_temperature(p) == Approx(1.0).epsilon(0.01));
    CHECK(std::fabs(r.injection_z) < 4.0);
    CHECK(r.last.majorant_violations == 0);
    check_conservation(r);
  }
}

// Momentum and energy bookkeeping close to rounding in a small forced gas.
TEST_CASE("Momentum and energy bookkeeping close to rounding (forced gas)", "[dsmc][conservation]") {
  for (auto kernel : {dsmc::Kernel::HardSpheres, dsmc::Kernel::PseudoMaxwell}) {
    dsmc::Params p;
    p.kernel = kernel;
    p.particles = 50;
    p.restitution = 0.3;
    p.volume_fraction = 0.4;
    p.transient = 0;
    p.interval = 5;
    p.snapshots = 200;
    p.seed = 5;
    const RunStats r = sample(p, 1);
    INFO("kernel " << dsmc::kernel_name(kernel));
    CHECK(r.last.energy_injected > 0.0);
    CHECK(r.last.energy_dissipated > 0.0);
    check_conservation(r);
    CHECK(std::fabs(r.injection_z) < 4.0);
  }
}

// Runs are deterministic for a seed, and replicas have independent streams.
TEST_CASE("Runs are deterministic per seed, replicas have other streams", "[dsmc]") {
  dsmc::Params p;
  p.particles = 500;
  p.restitution = 0.7;
  p.transient = 2;
  p.interval = 1;
  p.snapshots = 3;
  auto run = [](const dsmc::Params& q) {
    std::vector<double> v;
    std::vector<double> times;
    dsmc::Gas gas(q);
    gas.run([&](const dsmc::Snapshot& s) {
      times.push_back(s.time / s.collision_time);
      for (std::size_t i = 0; i < s.count; ++i) v.push_back(s.vx[i * s.stride] + 3 * s.vz[i * s.stride]);
      v.push_back(double(s.collisions));
    });
    return std::pair{v, times};
  };
  const auto a = run(p), b = run(p);
  CHECK(a.first == b.first);  // bit for bit
  REQUIRE(a.second.size() == 3);
  for (std::size_t k = 0; k < 3; ++k) CHECK(a.second[k] == Approx(2.0 + double(k)).epsilon(1e-12));
  p.stream = 1;
  const auto c = run(p);
  CHECK(a.first != c.first);
}

// Invalid parameters throw ParameterError naming the parameter and range.
TEST_CASE("Invalid parameters throw ParameterError naming the parameter", "[dsmc][errors]") {
  auto bad = [](auto modify, const char* needle) {
    dsmc::Params p;
    modify(p);
    CHECK_THROWS_AS(dsmc::validate(p), dsmc::ParameterError);
    CHECK_THROWS_WITH(dsmc::Gas(p), Catch::Contains(needle));
  };
  bad([](dsmc::Params& p) { p.particles = 1; }, "N = 1");
  bad([](dsmc::Params& p) { p.restitution = 1.5; }, "e = 1.5 is outside [0, 1]");
  bad([](dsmc::Params& p) { p.restitution = std::nan(""); }, "e = nan");
  bad([](dsmc::Params& p) { p.volume_fraction = 0.74; }, "nu = 0.74 is outside (0, 0.74)");
  bad([](dsmc::Params& p) { p.volume_fraction = 0.0; }, "nu = 0");
  bad([](dsmc::Params& p) { p.restitution = 1.0; }, "no steady state");
  bad([](dsmc::Params& p) { p.interval = 0.0; }, "interval = 0");
  bad([](dsmc::Params& p) { p.interval = -1.0; }, "interval = -1");
  bad([](dsmc::Params& p) { p.transient = std::nan(""); }, "transient = nan");
  bad([](dsmc::Params& p) { p.forcing = -1.0; }, "F = -1");
  bad([](dsmc::Params& p) { p.snapshots = 0; }, "snapshots = 0");
  dsmc::Params ok;
  ok.restitution = 1.0;
  ok.forcing = 0.0;
  CHECK_NOTHROW(dsmc::validate(ok));
  CHECK(dsmc::parse_kernel("mm") == dsmc::Kernel::PseudoMaxwell);
  CHECK_THROWS_AS(dsmc::parse_kernel("xx"), dsmc::ParameterError);
}
