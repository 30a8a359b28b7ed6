// Engine checks: input validation, determinism, checkpoint/resume bit for
// bit (also after an interruption in the middle of a run), invariants.
#include <unistd.h>
#include <catch2/catch.hpp>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "granular/md/simulation.hpp"
#include "md_state.hpp"

using namespace granular;
using granular::test::md_state;

namespace {

md::Params forced_params() {
  return md::Params{
      .particles = 800, .volume_fraction = 0.2, .restitution = 0.7, .forcing = 1.0, .tc = 1e-5, .seed = 42};
}

std::string temp_path(const char* tag) {
  return "/tmp/granular_md_test_" + std::to_string(::getpid()) + "_" + tag + ".ckpt";
}

}  // namespace

TEST_CASE("Invalid parameters are rejected with the parameter named", "[md][errors]") {
  using Catch::Contains;
  md::Params p{.particles = 500, .volume_fraction = 0.1};
  p.restitution = 1.5;
  CHECK_THROWS_AS(md::Simulation(p), md::ParameterError);
  CHECK_THROWS_WITH(md::Simulation(p), Contains("restitution = 1.5") && Contains("[0, 1]"));
  p.restitution = 0.5;
  p.volume_fraction = 0.8;
  CHECK_THROWS_WITH(md::Simulation(p), Contains("volume_fraction"));
  // nu = 0.55 exceeds what a simple cubic lattice holds (pi/6 = 0.524).
  p.volume_fraction = 0.55;
  p.lattice = md::Lattice::SimpleCubic;
  CHECK_THROWS_WITH(md::Simulation(p), Contains("simple cubic") && Contains("overlaps"));
  p.lattice = md::Lattice::Fcc;
  CHECK_NOTHROW(md::Simulation(p));
  // e = 1 with forcing has no steady state.
  md::Params q{.particles = 100, .volume_fraction = 0.1, .restitution = 1.0, .forcing = 1.0};
  CHECK_THROWS_WITH(md::Simulation(q), Contains("no steady state"));
  q.fixed_run_time = true;
  CHECK_NOTHROW(md::Simulation(q));
  md::Params subset{.particles = 500, .volume_fraction = 0.1, .restitution = 0.5, .forcing = 1.0};
  subset.kicked_particles = 1;
  CHECK_THROWS_WITH(md::Simulation(subset), Contains("kicked_particles = 1") && Contains("[2, N]"));
  subset.kicked_particles = 501;
  CHECK_THROWS_WITH(md::Simulation(subset), Contains("kicked_particles = 501"));
  subset.kicked_particles = 100;
  subset.kick_scheme = md::KickScheme::RandomPairs;
  CHECK_THROWS_WITH(md::Simulation(subset), Contains("random-pair"));
  md::Params tiny{.particles = 2, .box = 4.0};
  CHECK_THROWS_WITH(md::Simulation(tiny), Contains("box = 4") && Contains("5 cells per side"));
  tiny.box = 10.0;
  tiny.min_cell_size = 2.5;
  CHECK_THROWS_WITH(md::Simulation(tiny), Contains("5 cells per side"));
}

// Small boxes at the least number of cells per side (5), where every pair of
// neighbour cells is within L/2 in each direction: no collision may be missed.
// The every-event overlap check runs throughout; 3 and 4 cells per side
// failed this within ~100 time units at most seeds. Also covers a calendar
// with very few events (N = 2: all events can share a bucket).
TEST_CASE("Small boxes at the least cell count never overlap", "[md][invariants]") {
  for (std::uint64_t n : {2u, 8u, 64u})
    for (double box : {5.0, 7.5})
      for (std::uint64_t seed = 1; seed <= 6; ++seed) {
        md::Params p{.particles = n, .box = box, .restitution = 0.7, .forcing = 1.0, .seed = seed};
        p.min_cell_size = box / 5.0;
        p.check_every_event = true;
        md::Simulation s(p);
        REQUIRE(s.cells_per_side() == 5);
        INFO("N = " << n << ", L = " << box << ", seed " << seed);
        CHECK_NOTHROW(s.run_until(100.0));
        CHECK_NOTHROW(s.validate_state());
        CHECK(s.counters().collisions > 0);
      }
}

TEST_CASE("Same seed gives the same numbers bit for bit, another seed differs", "[md][determinism]") {
  md::Simulation a(forced_params()), b(forced_params());
  a.run_until(2.0);
  b.run_until(2.0);
  CHECK(md_state(a.snapshot()) == md_state(b.snapshot()));
  md::Params p = forced_params();
  p.seed = 43;
  md::Simulation c(p);
  c.run_until(2.0);
  CHECK(md_state(a.snapshot()) != md_state(c.snapshot()));
}

TEST_CASE("Checkpoint and resume reproduce the uninterrupted run bit for bit", "[md][checkpoint]") {
  // Random pairs, synchronous, and synchronous with a subset of N/4 per step.
  const std::pair<md::KickScheme, std::uint64_t> schemes[] = {
      {md::KickScheme::RandomPairs, 0}, {md::KickScheme::Synchronous, 0}, {md::KickScheme::Synchronous, 1}};
  for (const auto& [scheme, quarter] : schemes) {
    md::Params p = forced_params();
    p.kick_scheme = scheme;
    p.kicked_particles = quarter * p.particles / 4;
    md::Simulation reference(p);
    reference.run_until(1.0);
    (void)reference.snapshot();
    reference.run_until(3.0);
    const auto want = md_state(reference.snapshot());

    // Interrupted in the middle of an event sequence by the stop flag (as
    // the signal handler does), checkpointed there, resumed in a new object.
    volatile std::sig_atomic_t flag = 0;
    struct StopAfter {
      volatile std::sig_atomic_t* flag;
      std::uint64_t left;
      void on_collision(const md::CollisionRecord&) {
        if (--left == 0) *flag = 1;
      }
    } stopper{&flag, 3000};
    md::Simulation first(p);
    first.run_until(1.0);
    (void)first.snapshot();
    first.set_stop_flag(&flag);
    first.set_collision_hook(md::collision_hook(stopper));
    first.run_until(3.0);
    REQUIRE(first.interrupted());
    REQUIRE(first.time() < 3.0);
    const std::string path = temp_path("resume");
    first.save_checkpoint(path, "caller data");
    std::string extra;
    md::Simulation resumed = md::Simulation::load_checkpoint(path, &extra);
    std::remove(path.c_str());
    CHECK(extra == "caller data");
    resumed.validate_state();
    resumed.run_until(3.0);
    CHECK_FALSE(resumed.interrupted());
    CHECK(md_state(resumed.snapshot()) == want);
  }
}

TEST_CASE("A corrupt checkpoint is refused", "[md][checkpoint][errors]") {
  md::Simulation sim(forced_params());
  const std::string path = temp_path("corrupt");
  sim.save_checkpoint(path);
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    f.put('\x7f');
  }
  CHECK_THROWS_AS(md::Simulation::load_checkpoint(path), md::SimulationError);
  std::remove(path.c_str());
  CHECK_THROWS_AS(md::Simulation::load_checkpoint(path), md::SimulationError);
}

// validate_state holds through a forced run and snapshot arrays are consistent.
TEST_CASE("validate_state holds in a forced run, snapshot arrays consistent", "[md][invariants]") {
  md::Simulation sim(forced_params());
  for (int k = 1; k <= 5; ++k) {
    sim.run_until(0.5 * k);
    sim.validate_state();
  }
  const md::Snapshot s = sim.snapshot();
  CHECK(s.time == 2.5);
  CHECK(s.particles == 800);
  for (std::size_t i = 0; i < s.particles; ++i) {
    CHECK(s.x[i * s.stride] >= -1e-9);
    CHECK(s.x[i * s.stride] <= s.box + 1e-9);
  }
  CHECK(s.counters.collisions > 0);
  CHECK(s.kick_interval > 0);
  CHECK(sim.memory_bytes() / 800 < 250);  // the memory budget per particle
}

// The re-prediction sweep after each synchronous kick computes each pair
// once from a cell-ordered copy with precomputed image shifts; with the
// every-event check on, each sweep is compared particle by particle with the
// particle's own full prediction (bit for bit) and a mismatch throws. Boxes
// of 5 cells per side (every row wraps) and larger ones, dilute and dense.
TEST_CASE("The re-prediction sweep agrees with each particle's own prediction", "[md][invariants]") {
  struct Case {
    std::uint64_t n;
    double nu;
  };
  for (const Case c : {Case{64, 0.05}, Case{500, 0.3}, Case{3000, 0.1}, Case{3000, 0.4}}) {
    md::Params p{.particles = c.n, .volume_fraction = c.nu, .restitution = 0.3, .forcing = 1.0, .seed = 11};
    p.kick_scheme = md::KickScheme::Synchronous;
    p.check_every_event = true;
    md::Simulation s(p);
    INFO("N = " << c.n << ", nu = " << c.nu << ", " << s.cells_per_side() << " cells per side");
    CHECK_NOTHROW(s.run_collisions(20 * c.n));
    CHECK(s.counters().kick_events > 20);
    CHECK_NOTHROW(s.validate_state());
  }
}

// Params::min_cell_size = 0 (the default) picks the cell side max(1, 0.55
// n^{-1/3}) capped at L/5; an explicit side is a lower bound >= 1.
TEST_CASE("The sweep's horizon changes no executed event", "[md][invariants]") {
  // The sweep skips pairs that cannot meet before the next kick. With
  // check_every_event each sweep is followed by every particle's own full
  // prediction (and compared with it up to the horizon), which restores the
  // skipped, never executed, later collisions: both runs must execute the
  // same events, bit for bit.
  struct Case {
    std::uint64_t n;
    double nu, e;
  };
  for (const Case c : {Case{500, 0.05, 0.9}, Case{800, 0.3, 0.3}, Case{1000, 0.2, 0.1}}) {
    md::Params p{.particles = c.n, .volume_fraction = c.nu, .restitution = c.e, .forcing = 1.0, .seed = 17};
    p.kick_scheme = md::KickScheme::Synchronous;
    p.check_every_event = false;
    md::Simulation fast(p);
    p.check_every_event = true;
    md::Simulation full(p);
    INFO("N = " << c.n << ", nu = " << c.nu << ", e = " << c.e);
    fast.run_collisions(20 * c.n);
    full.run_collisions(20 * c.n);
    CHECK(fast.counters().kick_events > 20);
    CHECK(md_state(fast.snapshot()) == md_state(full.snapshot()));
    CHECK(fast.counters().cell_crossings == full.counters().cell_crossings);
    CHECK(fast.counters().invalid_events == full.counters().invalid_events);
  }
}

TEST_CASE("The automatic cell side follows the density and keeps 5 cells per side", "[md][params]") {
  using Catch::Contains;
  struct Case {
    std::uint64_t n;
    double box;
    int cells;
  };
  // n = 0.002 (side 4.37, 22 cells); n = 0.5 (0.69 -> side 1, 20 cells); the
  // cap L/5 in a dilute small box (n = 8/216: 1.65 > 6/5, so 5 cells).
  for (const Case c : {Case{2000, 100.0, 22}, Case{4000, 20.0, 20}, Case{8, 6.0, 5}}) {
    md::Params p{.particles = c.n, .box = c.box, .restitution = 1.0};
    md::Simulation s(p);
    INFO("N = " << c.n << ", L = " << c.box);
    CHECK(s.cells_per_side() == c.cells);
    CHECK_NOTHROW(s.run_collisions(10 * c.n));
  }
  md::Params q{.particles = 2000, .box = 100.0, .restitution = 1.0};
  q.min_cell_size = 1.0;
  CHECK(md::Simulation(q).cells_per_side() == 100);
  q.min_cell_size = 0.5;
  CHECK_THROWS_WITH(md::Simulation(q), Contains("min_cell_size = 0.5") && Contains("0: automatic"));
}
