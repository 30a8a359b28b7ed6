// Recorded DSMC runs: short fixed-seed runs, one per kernel and forcing
// drive (none: elastic, exact increments, random-pair kicks, synchronous kicks of all
// particles and of a subset, with its complement draw), each hashed from
// two snapshots (velocities, time, counters, kick interval, energy
// bookkeeping, as raw bits) with FNV-1a. The hashes are pinned to the values
// the engine gave when they were recorded (before dsmc/src/gas.cpp was split
// into parts, issue 18): a refactoring that should not change the physics
// must leave them as they are, and any change of a single bit of a single
// velocity or sum changes a hash. A change meant to change results must
// re-record them and say why in its commit.
//
// N = 2000 so that the hard-sphere blocks take both paths (a block of 16
// candidates repeats a particle with probability about 32^2 / (2 N) = 26 %),
// and ten collision times (about five collisions per particle) so that the majorant is refreshed (every N/8
// candidates), the partial sums are folded (every 256 terms) and the kick
// interval is re-estimated (every N collisions) many times.
//
// Build independence: as for tests/md/test_md_trajectory.cpp (baseline
// x86-64, no FMA contraction; the AVX-512 and the portable distinctness test
// of a block give the same answer, so the hashes do not depend on the CPU).
#include <catch2/catch.hpp>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

#include "fnv.hpp"
#include "granular/dsmc/gas.hpp"

namespace dsmc = granular::dsmc;

namespace {

using granular::test::Fnv;

void hash_snapshot(Fnv& f, const dsmc::Snapshot& s) {
  for (std::size_t i = 0; i < s.count; ++i)
    for (const double* a : {s.vx, s.vy, s.vz}) f.f64(a[i * s.stride]);
  for (const double x :
       {s.time, s.kick_interval, s.majorant_excess, s.kinetic_energy, s.initial_kinetic_energy,
        s.energy_injected, s.energy_dissipated, s.temperature, s.momentum[0], s.momentum[1], s.momentum[2]})
    f.f64(x);
  for (const std::uint64_t c : {s.collisions, s.candidates, s.kicks, s.kick_events, s.majorant_violations})
    f.u64(c);
}

/// Runs p for five collision times, snapshots, runs five more, snapshots;
/// the hash of both snapshots as 16 hex digits. With `stop`, the first five
/// collision times run with the stop flag raised, so that every advance_to
/// returns at the loop's next majorant refresh and is called again; `stops`
/// counts the returns.
std::string record(const dsmc::Params& p, bool stop = false, int* stops = nullptr) {
  dsmc::Gas gas(p);
  Fnv f;
  const double t1 = 5.0 * gas.collision_time();
  volatile std::sig_atomic_t flag = stop ? 1 : 0;
  gas.set_stop_flag(&flag);
  for (double before = -1; gas.time() < t1;) {
    REQUIRE(gas.time() > before);  // each call gets on
    before = gas.time();
    gas.advance_to(t1);
    if (gas.interrupted() && stops) ++*stops;
    REQUIRE(gas.interrupted() == (gas.time() < t1));
  }
  flag = 0;
  hash_snapshot(f, gas.snapshot(0));
  gas.advance_to(10.0 * gas.collision_time());
  const dsmc::Snapshot s = gas.snapshot(1);
  REQUIRE(s.collisions > 4 * p.particles);  // ~5 per particle
  hash_snapshot(f, s);
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(f.h));
  return b;
}

dsmc::Params base(dsmc::Kernel k) {
  dsmc::Params p;
  p.particles = 2000;
  p.restitution = 0.7;
  p.volume_fraction = 0.2;
  p.kernel = k;
  p.forcing = 1.0;
  p.seed = 20261218;
  return p;
}

}  // namespace

TEST_CASE("Recorded DSMC runs are unchanged, bit for bit", "[dsmc][trajectory]") {
  const auto k = GENERATE(dsmc::Kernel::HardSpheres, dsmc::Kernel::PseudoMaxwell);
  const bool hs = k == dsmc::Kernel::HardSpheres;
  INFO("kernel " << dsmc::kernel_name(k));
  SECTION("unforced elastic") {
    dsmc::Params p = base(k);
    p.forcing = 0;
    p.restitution = 1.0;
    CHECK(record(p) == (hs ? "93754a7bf277af4e" : "374ed4b2c8f65782"));
  }
  SECTION("exact white noise") {
    const dsmc::Params p = base(k);
    CHECK(record(p) == (hs ? "d693eea9c7cc3f69" : "2c02e2900f886456"));
  }
  SECTION("random-pair kicks") {
    dsmc::Params p = base(k);
    p.forcing_scheme = dsmc::ForcingScheme::RandomPairs;
    CHECK(record(p) == (hs ? "4b050a6e00a8142f" : "dd1ef5e3d6d85507"));
  }
  SECTION("synchronous kicks of all particles") {
    dsmc::Params p = base(k);
    p.forcing_scheme = dsmc::ForcingScheme::Synchronous;
    CHECK(record(p) == (hs ? "31cd4c137ad8e139" : "c6784be9d06bbae1"));
  }
  SECTION("synchronous kicks of a subset, N_k = 60 < N / 2") {
    dsmc::Params p = base(k);
    p.forcing_scheme = dsmc::ForcingScheme::Synchronous;
    p.kicked_particles = 60;
    CHECK(record(p) == (hs ? "13ae01dc17e136e1" : "1a06b3f1e404ff9c"));
  }
  SECTION("complement draw of the subset, N_k = 1500 > N / 2") {
    dsmc::Params p = base(k);
    p.forcing_scheme = dsmc::ForcingScheme::Synchronous;
    p.kicked_particles = 1500;
    CHECK(record(p) == (hs ? "01c286826fe1f625" : "2ecca807cf7abbe1"));
  }
}

// A stop request (Gas::set_stop_flag) returns at the loop's next majorant
// refresh with the state exact, and calling advance_to again continues as if
// uninterrupted: a run stopped at every refresh of its first half gives the
// recorded hashes above bit for bit.
TEST_CASE("Stopped at every majorant refresh, a DSMC run continues bit for bit", "[dsmc][trajectory]") {
  const auto k = GENERATE(dsmc::Kernel::HardSpheres, dsmc::Kernel::PseudoMaxwell);
  const auto scheme = GENERATE(dsmc::ForcingScheme::Exact, dsmc::ForcingScheme::RandomPairs,
                               dsmc::ForcingScheme::Synchronous);
  INFO("kernel " << dsmc::kernel_name(k) << ", forcing " << dsmc::forcing_scheme_name(scheme));
  dsmc::Params p = base(k);
  p.forcing_scheme = scheme;
  int stops = 0;
  CHECK(record(p, true, &stops) == record(p));
  // Refreshes every N/8 candidates, several candidates per collision: tens
  // of stops in five collision times.
  CHECK(stops >= 10);
}
