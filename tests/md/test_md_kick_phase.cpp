// Snapshots sample the phase of synchronous kicks uniformly
// (granular/compare/harness/snapshot_phase.hpp; docs/physics.md, "What a snapshot sees").
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

#include "granular/compare/harness/snapshot_phase.hpp"
#include "granular/md/simulation.hpp"

using namespace granular;

namespace {
// Phases in [0, 1) of the snapshots of an MD run with a fixed kick interval
// and a snapshot interval of exactly 25 kick intervals: the grid alone sees
// one phase every time.
std::vector<double> phases(bool offsets) {
  md::Params p;
  p.particles = 500;
  p.volume_fraction = 0.05;
  p.restitution = 0.5;
  p.forcing = 1.0;
  p.kick_interval = 0.02;
  p.seed = 7;
  md::Simulation sim(p);
  sim.run_collisions(2000);
  const double t0 = sim.time(), dt = 25 * p.kick_interval;
  std::vector<double> out;
  for (int k = 1; k <= 64; ++k) {
    const double t =
        offsets ? compare::snapshot_time(t0, dt, k, compare::kick_step(p, sim.kick_interval()), p.seed)
                : t0 + k * dt;
    sim.run_until(t);
    const md::Snapshot s = sim.snapshot();
    out.push_back(1.0 - (s.next_kick - s.time) / s.kick_interval);
  }
  return out;
}

// Rayleigh's statistic Z = n |mean exp(2 pi i phase)|^2: for uniform phases
// P(Z > z) = exp(-z) for large n.
double rayleigh(const std::vector<double>& ph) {
  std::complex<double> m = 0;
  for (double x : ph) m += std::polar(1.0, 2 * std::numbers::pi * x);
  m /= static_cast<double>(ph.size());
  return static_cast<double>(ph.size()) * std::norm(m);
}
}  // namespace

// Not "in [0, 1)": an unbalanced "[" in a name makes CMake's list of the discovered
// tests swallow the following names, so that ctest ran none of them (issue 32.2).
TEST_CASE("Snapshot offsets: stateless, in 0 <= u < 1, increasing times", "[md][kicks][phase]") {
  double mean = 0;
  const int n = 4096;
  for (int k = 1; k <= n; ++k) {
    const double u = compare::snapshot_phase_fraction(11, k);
    REQUIRE(u >= 0);
    REQUIRE(u < 1);
    CHECK(u == compare::snapshot_phase_fraction(11, k));  // a resumed run takes the same times
    mean += u / n;
    CHECK(compare::snapshot_time(0, 1.0, k + 1, 5.0, 11) > compare::snapshot_time(0, 1.0, k, 5.0, 11));
  }
  // Uniform: SE of the mean 1/sqrt(12 n) = 0.0045; 4 SE.
  CHECK(std::abs(mean - 0.5) < 4 * 0.0045);
  CHECK(compare::snapshot_phase_fraction(11, 1) != compare::snapshot_phase_fraction(12, 1));
  md::Params pairs;
  pairs.particles = 100;
  pairs.forcing = 1;
  pairs.kick_scheme = md::KickScheme::RandomPairs;
  CHECK(compare::kick_step(pairs, 0.1) == 0);  // Poisson times: no offset
  md::Params subset;
  subset.particles = 100;
  subset.forcing = 1;
  subset.kicked_particles = 10;
  CHECK(compare::kick_step(subset, 0.1) == Approx(0.01));
  md::Params sync;
  sync.particles = 100;
  sync.forcing = 1;
  CHECK(compare::kick_step(sync, 0.1) == 0.1);
  sync.forcing = 0;
  CHECK(compare::kick_step(sync, 0.1) == 0);  // unforced
}

TEST_CASE("Snapshots sample the synchronous kick phase uniformly", "[md][kicks][phase]") {
  // 64 snapshots 25 kick intervals apart. Without offsets every snapshot
  // sees the same phase (Z = n = 64); with them the phases are uniform, and
  // Z < 9.2 has probability 1 - 1e-4 (Rayleigh, P(Z > z) = exp(-z)). The
  // mean phase must also be 1/2 within 4 SE (SE = 1/sqrt(12 x 64) = 0.036).
  const auto grid = phases(false);
  for (double x : grid) CHECK(std::abs(x - grid.front()) < 1e-6);
  CHECK(rayleigh(grid) > 60);
  const auto spread = phases(true);
  CHECK(rayleigh(spread) < 9.2);
  double mean = 0;
  for (double x : spread) mean += x / spread.size();
  CHECK(std::abs(mean - 0.5) < 4 * 0.036);
}
