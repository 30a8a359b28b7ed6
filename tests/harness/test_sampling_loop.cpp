// One test body for both engines through granular/compare/harness/sampling.hpp (the pattern
// of OpenMM's tests/TestX.h): each engine is a small fixture that builds a
// heated gas, runs its transient and gives the schedule; the shared
// behaviour (steady T, zero momentum, snapshots where the schedule puts
// them, an interrupted run resumes to the same numbers) is checked once.
#include <bit>
#include <catch2/catch.hpp>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "granular/compare/harness/sampling.hpp"
#include "granular/compare/harness/snapshot_phase.hpp"
#include "granular/compare/stats/steady_state.hpp"

using namespace granular;
using compare::Sample;
using compare::SamplingEnd;
using compare::Schedule;

namespace {

constexpr int snapshots = 24;  // >= min_drift_snapshots, so that the drift test can fire

/// Event-driven MD: N = 256 at nu = 0.1, e = 0.9, synchronous kicks (R = 10),
/// 20 collisions per particle of transient, snapshots 2 collision times apart.
struct MdFixture {
  using Sampler = compare::MdSampler;
  std::unique_ptr<md::Simulation> sim;
  std::optional<compare::MdSampler> sampler;
  Schedule schedule;
  double spacing = 0, jitter = 0;  // nominal time between snapshots, and the largest offset from it
  std::string checkpoint;

  explicit MdFixture(const std::string& name) : checkpoint(name + ".md.ckpt") {
    md::Params p;
    p.particles = 256;
    p.volume_fraction = 0.1;
    p.restitution = 0.9;
    p.forcing = 1;
    p.seed = 11;
    sim = std::make_unique<md::Simulation>(p);
    sampler.emplace(*sim);
    const auto first = sampler->transient(20 * p.particles / 2);
    REQUIRE(first);
    REQUIRE(first->collision_frequency > 0);
    const compare::MdGrid g = compare::md_grid(*sim, 2.0, first->collision_frequency);
    REQUIRE(g.step > 0);  // synchronous kicks: the offsets are exercised
    REQUIRE(g.t0 == sim->time());
    spacing = g.dt;
    jitter = std::min(g.step, spacing);
    schedule = compare::md_schedule(g, p.seed, snapshots);
  }
  ~MdFixture() { std::filesystem::remove(checkpoint); }
  /// Resumes as the CLI does: the state goes through a checkpoint file into a new engine.
  void resume() {
    sampler->save_checkpoint(checkpoint, "");
    sim = std::make_unique<md::Simulation>(md::Simulation::load_checkpoint(checkpoint));
    sampler.emplace(*sim);
  }
};

/// DSMC (hard spheres, exact forcing): N = 2000 at nu = 0.1, e = 0.9, 20
/// reference collision times of transient, snapshots 2 apart.
struct DsmcFixture {
  using Sampler = compare::DsmcSampler;
  std::unique_ptr<dsmc::Gas> gas;
  std::optional<compare::DsmcSampler> sampler;
  Schedule schedule;
  double spacing = 0, jitter = 0;

  explicit DsmcFixture(const std::string&) {
    dsmc::Params p;
    p.particles = 2000;
    p.volume_fraction = 0.1;
    p.restitution = 0.9;
    p.forcing = 1;
    p.transient = 20;
    p.interval = 2;
    p.snapshots = snapshots;
    p.seed = 11;
    gas = std::make_unique<dsmc::Gas>(p);
    sampler.emplace(*gas);
    schedule = compare::dsmc_schedule(*gas);
    spacing = p.interval * gas->collision_time();
  }
  /// DSMC has no checkpoint: the same engine continues (dsmc::Gas::set_stop_flag).
  void resume() {}
};

struct Record {
  int index;
  double time, temperature, collision_frequency;
  std::uint64_t collisions;
  /// Bit for bit, so that the NaN collision frequency of DSMC's first snapshot compares equal.
  bool operator==(const Record& o) const {
    auto bits = [](double x) { return std::bit_cast<std::uint64_t>(x); };
    return index == o.index && bits(time) == bits(o.time) && bits(temperature) == bits(o.temperature) &&
           bits(collision_frequency) == bits(o.collision_frequency) && collisions == o.collisions;
  }
};

template <class Fixture>
std::vector<Record> run(Fixture& f, int stop_after = -1) {
  volatile std::sig_atomic_t flag = 0;
  f.sampler->set_stop_flag(&flag);
  std::vector<Record> out;
  auto record = [&](const auto& s) {
    out.push_back({s.index, s.time, s.temperature, s.collision_frequency, s.collisions});
    if (static_cast<int>(out.size()) == stop_after) flag = 1;  // the next advance stops part-way
  };
  int from = f.schedule.first;
  const SamplingEnd end = compare::sample(*f.sampler, f.schedule, from, record);
  REQUIRE(end == (stop_after > 0 ? SamplingEnd::Interrupted : SamplingEnd::Finished));
  if (end == SamplingEnd::Interrupted) {
    REQUIRE(static_cast<int>(out.size()) == stop_after);
    CHECK(f.sampler->time() < f.schedule.time(f.schedule.first + stop_after));
    flag = 0;
    f.resume();
    f.sampler->set_stop_flag(&flag);
    from = f.schedule.first + static_cast<int>(out.size());
    REQUIRE(compare::sample(*f.sampler, f.schedule, from, record) == SamplingEnd::Finished);
  }
  return out;
}

}  // namespace

TEMPLATE_TEST_CASE("sampling loop: the same behaviour from each engine", "[sampling]", MdFixture,
                   DsmcFixture) {
  TestType f("test_sampling_loop");
  const Schedule schedule = f.schedule;
  std::vector<double> T;
  std::vector<double> times;
  double max_momentum = 0, mean_T = 0;
  std::size_t N = 0;
  int expected = schedule.first;
  const SamplingEnd end = compare::sample(*f.sampler, schedule, schedule.first, [&](const auto& s) {
    CHECK(s.index == expected++);
    CHECK(s.time == schedule.time(s.index));  // exactly where the schedule puts it
    T.push_back(s.temperature);
    times.push_back(s.time);
    N = s.velocities.size();
    for (double P : s.momentum) max_momentum = std::max(max_momentum, std::abs(P));
    mean_T += s.temperature / snapshots;
    // The collision frequency: a window per snapshot (DSMC has none before its first snapshot).
    if (s.index > 0) CHECK(s.collision_frequency > 0);
  });
  REQUIRE(end == SamplingEnd::Finished);
  REQUIRE(static_cast<int>(T.size()) == schedule.count());
  REQUIRE(static_cast<int>(T.size()) == snapshots);

  SECTION("a steady temperature is reached") {
    // granular/compare/stats/steady_state.hpp: no significant trend of T beyond 10 % over the run.
    const compare::DriftTest d = compare::drift_test(T, N);
    INFO(d.describe());
    CHECK_FALSE(d.drifting);
    CHECK(mean_T > 0);
  }
  SECTION("total momentum stays zero") {
    // Collisions and kicks conserve it exactly but for rounding: a sum of N
    // velocities of size sqrt(T) each carries ~N eps sqrt(T) of rounding per
    // operation; 1e-9 N sqrt(T) is six orders above that and ~1e-8 of one
    // particle's thermal momentum times N, so any real drift shows.
    CHECK(max_momentum < 1e-9 * static_cast<double>(N) * std::sqrt(mean_T));
  }
  SECTION("snapshots are spaced as asked") {
    for (std::size_t k = 1; k < times.size(); ++k) {
      const double gap = times[k] - times[k - 1];
      CHECK(gap > 0);
      CHECK(std::abs(gap - f.spacing) <= f.jitter + 1e-12 * times[k]);
    }
  }
}

// An interrupted run resumes to the same numbers (Catch2 appends " - <fixture>").
TEMPLATE_TEST_CASE("sampling loop: a resumed run gives the same numbers", "[sampling]", MdFixture,
                   DsmcFixture) {
  TestType a("test_sampling_loop_a"), b("test_sampling_loop_b");
  const std::vector<Record> whole = run(a);
  const std::vector<Record> resumed = run(b, snapshots / 3);
  REQUIRE(whole.size() == static_cast<std::size_t>(snapshots));
  CHECK(resumed == whole);  // bit for bit: time, T, collision frequency, collision count
}

TEST_CASE("sampling loop: DSMC's schedule is Gas::run's, bit for bit", "[sampling]") {
  // dsmc_schedule restates Gas::run's snapshot times in compare/; both loops
  // must give the same trajectory (here with md's synchronous kicks, whose
  // kick clock also depends on the advance times).
  dsmc::Params p;
  p.particles = 1000;
  p.volume_fraction = 0.2;
  p.restitution = 0.7;
  p.forcing = 1;
  p.forcing_scheme = dsmc::ForcingScheme::Synchronous;
  p.transient = 5;
  p.interval = 1.5;
  p.snapshots = 8;
  p.seed = 5;
  std::vector<Record> by_run, by_loop;
  {
    dsmc::Gas gas(p);
    gas.run([&](const dsmc::Snapshot& s) {
      by_run.push_back({static_cast<int>(s.index), s.time, s.temperature, 0.0, s.collisions});
    });
  }
  {
    dsmc::Gas gas(p);
    compare::DsmcSampler engine(gas);
    const Schedule schedule = compare::dsmc_schedule(gas);
    REQUIRE(compare::sample(engine, schedule, schedule.first, [&](const auto& s) {
              by_loop.push_back({s.index, s.time, s.temperature, 0.0, s.collisions});
            }) == SamplingEnd::Finished);
  }
  REQUIRE(by_run.size() == p.snapshots);
  CHECK(by_loop == by_run);
}
