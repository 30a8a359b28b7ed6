// Threads of the MD engine (issue 31, item 2): the re-prediction sweep after
// a synchronous kick runs on T threads (Simulation::set_threads), and the
// trajectory must be the same bit for bit for every T. Each run hashes its
// exact event sequence and final state as test_md_trajectory.cpp does; the
// small case is also held to that file's pinned hash, so that T > 1 gives
// the recorded T = 1 trajectory, not merely one shared by all T.
#include <catch2/catch.hpp>
#include <cstdint>
#include <cstdio>
#include <string>

#include "fnv.hpp"
#include "granular/md/simulation.hpp"

using namespace granular;

namespace {

using granular::test::Fnv;

/// Every collision the hook reports, in test_md_trajectory.cpp's layout.
struct EventHash {
  Fnv f;
  void on_collision(const md::CollisionRecord& r) {
    f.f64(r.time);
    f.u64(r.i);
    f.u64(r.j);
    for (int d = 0; d < 3; ++d) f.f64(r.normal[d]);
    for (int d = 0; d < 3; ++d) f.f64(r.g_before[d]);
    for (int d = 0; d < 3; ++d) f.f64(r.g_after[d]);
    f.f64(r.restitution);
  }
};

std::string hex(std::uint64_t x) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(x));
  return b;
}

/// Events and final state of p on T threads, "events/state".
std::string run(md::Params p, int threads, std::uint64_t collisions, int cells = 0) {
  md::Simulation sim(p);
  if (cells) REQUIRE(sim.cells_per_side() == cells);
  sim.set_threads(threads);
  REQUIRE(sim.threads() == threads);
  EventHash eh;
  sim.set_collision_hook(md::collision_hook(eh));
  sim.run_collisions(collisions);
  sim.run_until(sim.time() * 1.25);
  // Cell lists and calendar as the threaded sweep left them, checked.
  sim.validate_state();
  const md::Snapshot s = sim.snapshot();
  Fnv st;
  for (std::size_t i = 0; i < s.particles; ++i)
    for (const double* a : {s.x, s.y, s.z, s.vx, s.vy, s.vz}) st.f64(a[i * s.stride]);
  st.f64(s.time);
  for (std::uint64_t c :
       {s.counters.collisions, s.counters.kicks, s.counters.cell_crossings, s.counters.invalid_events})
    st.u64(c);
  return hex(eh.f.h) + "/" + hex(st.h);
}

}  // namespace

TEST_CASE("MD trajectories are the same bit for bit on 1, 2 and 3 threads", "[md][threads]") {
  SECTION("the pinned synchronous trajectory of test_md_trajectory.cpp") {
    // Its "synchronous kicks of all particles" case: 500 particles, 10
    // cells per side, 10 slabs at T = 2 and 3.
    md::Params p;
    p.particles = 500;
    p.volume_fraction = 0.2;
    p.restitution = 0.8;
    p.forcing = 1.0;
    p.seed = 20261218;
    p.check_every_event = false;
    // The events hash of test_md_trajectory.cpp; its state hash also
    // covers counters this file does not hash.
    for (int T : {1, 2, 3}) {
      CAPTURE(T);
      CHECK(run(p, T, 3000).substr(0, 16) == "08ec021e17dca2c4");
    }
  }
  SECTION("an odd, small grid: 5 cells per side, 4 slabs of 1 or 2 layers") {
    // The smallest grid the engine allows: each slab writes into the
    // first layer of the next, the case a wrong colouring would race in.
    md::Params p;
    p.particles = 2000;
    p.box = 26.0;           // nu = 0.06
    p.min_cell_size = 5.2;  // 5 cells per side
    p.restitution = 0.1;
    p.forcing = 1.0;
    p.seed = 5;
    p.check_every_event = false;
    const std::string one = run(p, 1, 20000, 5);
    for (int T : {2, 3}) {
      CAPTURE(T);
      CHECK(run(p, T, 20000, 5) == one);
    }
  }
  SECTION("20,000 particles at nu = 0.214, e = 0.1, with every sweep checked") {
    // check_every_event compares each particle's event from the sweep with
    // its own full prediction at every kick (check_sweep), and throws on
    // the first difference.
    md::Params p;
    p.particles = 20000;
    p.volume_fraction = 0.214;
    p.restitution = 0.1;
    p.forcing = 1.0;
    p.seed = 31;
    p.check_every_event = false;
    const std::string one = run(p, 1, 30000);  // ~30 kicks (N / 2R collisions apart)
    for (int T : {2, 3}) {
      CAPTURE(T);
      CHECK(run(p, T, 30000) == one);
    }
    p.check_every_event = true;
    p.particles = 4000;
    CHECK_NOTHROW(run(p, 2, 6000));
  }
}

TEST_CASE("MD threads outside [1, 4 x hardware threads] are refused by name", "[md][threads]") {
  md::Params p;
  p.particles = 500;
  p.volume_fraction = 0.2;
  p.forcing = 1.0;
  p.restitution = 0.5;
  md::Simulation sim(p);
  const int hi = md::max_threads();
  CHECK(hi >= 4);
  for (int T : {0, -1, hi + 1}) {
    CAPTURE(T);
    try {
      sim.set_threads(T);
      FAIL("accepted");
    } catch (const md::ParameterError& e) {
      CHECK(e.parameter() == "threads");
      CHECK(e.value() == T);
    }
  }
  CHECK(sim.threads() == 1);
  sim.set_threads(hi);
  CHECK(sim.threads() == hi);
}
