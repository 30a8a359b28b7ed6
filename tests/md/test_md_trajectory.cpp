// Recorded trajectories: short fixed-seed runs, one per kick scheme (random
// pairs, synchronous, synchronous subset N_k < N), one unforced elastic, one
// with the TC model, all with the spatial sort on (renumbering included). Each
// run hashes its exact event sequence (every CollisionRecord the collision
// hook sees: time, i, j, normal, g before and after, e, as raw bits) and the
// final state (positions, velocities, time, counters, kick interval, as raw
// bits) with FNV-1a, and the hashes are pinned to the values the engine gave
// when they were recorded (before the engine was split into parts, issue 18).
// Any change of trajectory, by a single bit in a single collision, changes a
// hash: a refactoring that should not change the physics must leave them as
// they are. A change that is meant to change trajectories must re-record them
// and say why in its commit.
//
// Build independence: the hashes are the same in the release (-O3) and
// ci-debug (-O1, ASan + UBSan) presets, checked when they were recorded. That
// holds because the project builds for baseline x86-64 (SSE2, no -march): GCC
// has no FMA instruction to contract a * b + c into, so every operation rounds
// as written at any optimisation level. A build with -march=native (or
// -mfma, or another architecture such as aarch64, where GCC contracts by
// default) may round differently and fail here; it is then no longer the
// build whose trajectories were recorded, which is what this test is for.
#include <catch2/catch.hpp>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

#include "fnv.hpp"
#include "granular/md/simulation.hpp"

using namespace granular;

namespace {

using granular::test::Fnv;

/// Hashes every collision the hook reports.
struct EventHash {
  Fnv f;
  std::uint64_t records = 0;
  void on_collision(const md::CollisionRecord& r) {
    f.f64(r.time);
    f.u64(r.i);
    f.u64(r.j);
    for (int d = 0; d < 3; ++d) f.f64(r.normal[d]);
    for (int d = 0; d < 3; ++d) f.f64(r.g_before[d]);
    for (int d = 0; d < 3; ++d) f.f64(r.g_after[d]);
    f.f64(r.restitution);
    ++records;
  }
};

/// The two hashes as 16 hex digits each, "events/state" (a string, so that
/// a failure prints both in the form they are pinned in).
using Hashes = std::string;

std::string hex(std::uint64_t x) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(x));
  return b;
}

/// Runs p for `collisions` collisions, then on to a fixed time beyond (so
/// that both run_collisions and run_until are covered), and hashes.
Hashes record(md::Params p, std::uint64_t collisions, md::Counters* counters = nullptr) {
  p.check_every_event = false;  // the same path in every build type
  md::Simulation sim(p);
  EventHash eh;
  sim.set_collision_hook(md::collision_hook(eh));
  sim.run_collisions(collisions);
  sim.run_until(sim.time() * 1.25);
  const md::Snapshot s = sim.snapshot();
  REQUIRE(eh.records == s.counters.collisions);
  if (counters) *counters = s.counters;
  Fnv st;
  for (std::size_t i = 0; i < s.particles; ++i)
    for (const double* a : {s.x, s.y, s.z, s.vx, s.vy, s.vz}) st.f64(a[i * s.stride]);
  st.f64(s.time);
  st.f64(s.kick_interval);
  for (std::uint64_t c : {s.counters.collisions, s.counters.kicks, s.counters.kick_events,
                          s.counters.cell_crossings, s.counters.invalid_events, s.counters.elastic_by_tc})
    st.u64(c);
  return hex(eh.f.h) + "/" + hex(st.h);
}

md::Params base() {
  md::Params p;
  p.particles = 500;
  p.volume_fraction = 0.2;
  p.restitution = 0.8;
  p.forcing = 1.0;
  p.spatial_sort = true;
  p.seed = 20261218;
  return p;
}

// 6 N collisions: the spatial sort (every ~4 N) and the re-estimation of the
// kick interval (every N) both run.
constexpr std::uint64_t collisions = 3000;

}  // namespace

TEST_CASE("Recorded trajectories are unchanged, bit for bit", "[md][trajectory]") {
  SECTION("random pairs at Poisson times") {
    md::Params p = base();
    p.kick_scheme = md::KickScheme::RandomPairs;
    const Hashes h = record(p, collisions);
    CHECK(h == "eb383b6cf4181167/cc8878f017a08fb3");
  }
  SECTION("synchronous kicks of all particles") {
    md::Params p = base();
    p.kick_scheme = md::KickScheme::Synchronous;
    const Hashes h = record(p, collisions);
    CHECK(h == "08ec021e17dca2c4/4d9b35a9ea668b93");
  }
  SECTION("synchronous kicks of a subset, N_k = 60 < N") {
    md::Params p = base();
    p.kick_scheme = md::KickScheme::Synchronous;
    p.kicked_particles = 60;
    const Hashes h = record(p, collisions);
    CHECK(h == "1bc47b15046d865c/9c6755858d4395d9");
  }
  SECTION("complement draw of the subset, N_k = 400 > N/2") {
    md::Params p = base();
    p.kick_scheme = md::KickScheme::Synchronous;
    p.kicked_particles = 400;
    const Hashes h = record(p, collisions);
    CHECK(h == "a7a96eb88ca16d9b/035aba429e659320");
  }
  SECTION("unforced elastic") {
    md::Params p = base();
    p.restitution = 1.0;
    p.forcing = 0;
    const Hashes h = record(p, collisions);
    CHECK(h == "c21c690d8014d960/abaa6323c52cb9be");
  }
  SECTION("TC model, forced synchronously, strongly inelastic") {
    md::Params p = base();
    p.restitution = 0.3;
    p.tc = 1e-3;
    md::Counters c;
    const Hashes h = record(p, collisions, &c);
    CHECK(c.elastic_by_tc > 0);  // the model acted
    CHECK(h == "22c77872e4e9a9b4/f50856e6474e208b");
  }
}
