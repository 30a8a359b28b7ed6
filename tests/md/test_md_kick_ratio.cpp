// A change of the kick ratio mid-run (md::Simulation::set_kick_frequency_ratio)
// and the coarse transient built on it (compare::TransientKicks,
// granular/compare/harness/sampling.hpp).
#include <unistd.h>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "granular/compare/harness/sampling.hpp"
#include "granular/compare/stats/batch_means.hpp"
#include "granular/compare/stats/sonine_stats.hpp"
#include "granular/md/simulation.hpp"
#include "md_state.hpp"

using namespace granular;
using granular::test::md_state;

namespace {

md::Params params(md::KickScheme scheme) {
  md::Params p;
  p.particles = 2000;
  p.volume_fraction = 0.1;
  p.restitution = 0.5;
  p.forcing = 1.0;
  p.kick_scheme = scheme;
  p.kick_frequency_ratio = 10;
  p.seed = 11;
  return p;
}

// Kicks per collision over the next `collisions` collisions. Synchronous
// kicks: N per step, R steps per collision time and N/2 collisions in one,
// so 2R; random pairs: R kicks per particle per collision time, also 2R.
double kicks_per_collision(md::Simulation& sim, std::uint64_t collisions) {
  const md::Counters a = sim.counters();
  sim.run_collisions(collisions);
  const md::Counters b = sim.counters();
  return static_cast<double>(b.kicks - a.kicks) / static_cast<double>(b.collisions - a.collisions);
}

}  // namespace

// A change of the kick ratio scales the kick interval at once and is checked.
TEST_CASE("A kick-ratio change scales the kick interval at once, checked", "[md][kicks][ratio]") {
  md::Simulation sim(params(md::KickScheme::Synchronous));
  sim.run_collisions(5000);
  const double before = sim.kick_interval();
  sim.set_kick_frequency_ratio(10);  // the ratio in use: nothing changes, bit for bit
  CHECK(sim.kick_interval() == before);
  sim.set_kick_frequency_ratio(2);
  CHECK(sim.kick_interval() == before * (10.0 / 2.0));
  CHECK(sim.params().kick_frequency_ratio == 2);
  CHECK_THROWS_AS(sim.set_kick_frequency_ratio(0), md::ParameterError);
  CHECK_THROWS_AS(sim.set_kick_frequency_ratio(std::nan("")), md::ParameterError);
  CHECK(sim.params().kick_frequency_ratio == 2);  // a refused ratio leaves the run as it was

  md::Params fixed = params(md::KickScheme::Synchronous);
  fixed.kick_interval = 0.01;
  md::Simulation f(fixed);
  CHECK_THROWS_WITH(f.set_kick_frequency_ratio(2), Catch::Contains("kick_interval"));
}

TEST_CASE("After a change of the kick ratio the kicks follow the new ratio", "[md][kicks][ratio]") {
  // The automatic interval follows the collision rate measured over windows
  // of N collisions, whose relative SE is about sqrt(2/N) = 3 % at N = 2000;
  // over 20 N collisions the kicks per collision are within 10 % of 2R
  // (> 3 SE of one window's estimate, the one that sets the interval).
  for (const md::KickScheme scheme : {md::KickScheme::Synchronous, md::KickScheme::RandomPairs}) {
    md::Simulation sim(params(scheme));
    sim.run_collisions(40000);
    CHECK(kicks_per_collision(sim, 40000) == Approx(20.0).epsilon(0.10));
    sim.set_kick_frequency_ratio(2);
    (void)kicks_per_collision(sim, 2000);  // the step scheduled before the change
    CHECK(kicks_per_collision(sim, 40000) == Approx(4.0).epsilon(0.10));
    sim.set_kick_frequency_ratio(10);
    (void)kicks_per_collision(sim, 2000);
    CHECK(kicks_per_collision(sim, 40000) == Approx(20.0).epsilon(0.10));
  }
}

// The kick ratio is checkpointed: a run resumed after a change continues bit for bit.
TEST_CASE("The kick ratio is checkpointed: resumed after a change, exact", "[md][kicks][ratio][checkpoint]") {
  const md::Params p = params(md::KickScheme::Synchronous);
  md::Simulation reference(p);
  reference.run_collisions(5000);
  reference.set_kick_frequency_ratio(2);
  reference.run_collisions(3000);
  reference.run_collisions(6000);
  const auto want = md_state(reference.snapshot());

  md::Simulation first(p);
  first.run_collisions(5000);
  first.set_kick_frequency_ratio(2);
  first.run_collisions(3000);
  const std::string path = "/tmp/granular_md_ratio_" + std::to_string(::getpid()) + ".ckpt";
  first.save_checkpoint(path);
  md::Simulation resumed = md::Simulation::load_checkpoint(path);
  std::remove(path.c_str());
  CHECK(resumed.params().kick_frequency_ratio == 2);
  resumed.run_collisions(6000);
  CHECK(md_state(resumed.snapshot()) == want);
}

TEST_CASE("A coarse transient runs at its ratio, then settles at the sampling's", "[md][kicks][ratio]") {
  md::Simulation sim(params(md::KickScheme::Synchronous));
  compare::MdSampler engine(sim);
  // 60 collision times of transient, the last 20 at R = 10, the rest at R = 1.
  const std::uint64_t half_n = 1000, target = 60 * half_n, settle = 20 * half_n;
  const auto first = engine.transient(target, {.ratio = 1, .sampling_ratio = 10, .settle = settle});
  REQUIRE(first);
  CHECK(sim.counters().collisions == target);
  CHECK(sim.params().kick_frequency_ratio == 10);
  // Kicks: about 2 per collision over the coarse 40 collision times and 20
  // over the settle (the first step of each part at the previous interval;
  // 5 % for the rate estimate, as above).
  const double expected = 2.0 * (target - settle) + 20.0 * settle;
  CHECK(static_cast<double>(sim.counters().kicks) == Approx(expected).epsilon(0.05));
  // Without kicks (ratio 0) or with a settle longer than the transient the
  // whole transient runs at the sampling's ratio.
  md::Simulation plain(params(md::KickScheme::Synchronous));
  compare::MdSampler plain_engine(plain);
  REQUIRE(plain_engine.transient(target, {.ratio = 1, .sampling_ratio = 10, .settle = 2 * target}));
  CHECK(static_cast<double>(plain.counters().kicks) == Approx(20.0 * target).epsilon(0.05));
}

TEST_CASE("After a coarse transient a2 and T are those of the sampling's kicks",
          "[md][kicks][ratio][heavy]") {
  // e = 0.3, nu = 0.1, N = 2000, random-pair kicks. The transient runs at
  // R = 1, the smallest R the engine takes (core/kicks.hpp), whose own a2
  // is far from that at R = 10 (the control below: more than 5 SE, the
  // pairs' bias b/R; synchronous kicks have almost none at R = 1, and
  // R = 0.25, which showed it with them, is refused since issue 32), and
  // settles for 20 collision times at R = 10
  // (T relaxes in about 2/(1 - e^2) = 2.2 collision times). Then the
  // sampling's a2 and T agree with those of a run at R = 10 throughout
  // within 3 SE of the difference (batch-means SEs of 400 snapshots 2
  // collision times apart, in quadrature; fixed seeds).
  struct Result {
    compare::Estimate a2, T;
  };
  auto run = [](double coarse, double sampling, std::uint64_t seed) {
    md::Params p = params(md::KickScheme::RandomPairs);
    p.restitution = 0.3;
    p.kick_frequency_ratio = sampling;
    p.seed = seed;
    md::Simulation sim(p);
    compare::MdSampler engine(sim);
    const std::uint64_t half_n = 1000;
    const auto first =
        engine.transient(100 * half_n, {.ratio = coarse, .sampling_ratio = sampling, .settle = 20 * half_n});
    REQUIRE(first);
    const compare::Schedule schedule =
        compare::md_schedule(compare::md_grid(sim, 2.0, first->collision_frequency), p.seed, 400);
    compare::BatchSeries a2, T;
    compare::sample(engine, schedule, 1, [&](const compare::Sample<md::Snapshot>& s) {
      const auto st = compare::sonine_statistics(s.velocities);
      a2.add(st.a_projection[1]);
      T.add(st.temperature);
    });
    return Result{a2.estimate(), T.estimate()};
  };
  const Result coarse = run(1, 10, 21), plain = run(0, 10, 22), control = run(0, 1, 23);
  auto z = [](const compare::Estimate& a, const compare::Estimate& b) {
    return std::abs(a.value - b.value) / std::hypot(a.standard_error, b.standard_error);
  };
  INFO("a2: coarse " << coarse.a2.value << " +- " << coarse.a2.standard_error << ", plain " << plain.a2.value
                     << " +- " << plain.a2.standard_error << ", R = 1 throughout " << control.a2.value
                     << " +- " << control.a2.standard_error);
  INFO("T: coarse " << coarse.T.value << " +- " << coarse.T.standard_error << ", plain " << plain.T.value
                    << " +- " << plain.T.standard_error << ", R = 1 throughout " << control.T.value << " +- "
                    << control.T.standard_error);
  CHECK(z(control.a2, plain.a2) > 5);
  CHECK(z(coarse.a2, plain.a2) < 3);
  CHECK(z(coarse.T, plain.T) < 3);
}
