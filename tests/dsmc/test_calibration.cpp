// Are the standard errors the runner reports calibrated? R independent
// replicas (streams) of a case with a known answer, the heated
// pseudo-Maxwell gas, whose exact a2 and a3 follow from its closed moment
// hierarchy (dsmc/README.md; checked against theory/ in test_gas.cpp), each
// estimated exactly as the runner does it (compare::SnapshotObservables,
// i.e. compare::BatchSeries over the snapshots). Snapshots one reference
// collision time apart are strongly correlated here (lag-1 autocorrelation
// of a2 ~0.6 at e = 0.5, measured in test_gas.cpp), so the naive s/sqrt(n)
// would be too small by a factor ~2; the batch estimate must not be.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "granular/compare/stats/batch_means.hpp"
#include "granular/compare/stats/observables.hpp"
#include "granular/dsmc/gas.hpp"

using namespace granular;

namespace {

double a2_exact(double e) { return 2 * (1 - e) * (1 - e) * (1 + e) / (13 - 9 * e + e * e - e * e * e); }
double a3_exact(double e) {
  return -8 * std::pow(e - 1, 3) * (e + 1) * (e + 1) * (e * e * e - e * e + 8 * e - 10) /
         ((e * e * e - e * e + 9 * e - 13) *
          (std::pow(e, 5) - std::pow(e, 4) + 18 * e * e * e - 26 * e * e + 61 * e - 85));
}

struct Replica {
  compare::Estimate a2, a2_naive, a3;
};

Replica replica(double e, std::uint64_t stream) {
  dsmc::Params p;
  p.kernel = dsmc::Kernel::PseudoMaxwell;
  p.restitution = e;
  p.volume_fraction = 0.2;
  p.particles = 2000;
  p.forcing = 1.0;
  p.transient = 15;
  p.interval = 1;  // closer than the relaxation time of a2: correlated snapshots
  p.snapshots = 128;
  p.seed = 77;
  p.stream = stream;
  dsmc::Gas gas(p);
  compare::SnapshotObservables obs(3, false);
  compare::BatchSeries a2_series;  // the same a2 values, for the naive SE
  gas.run([&](const dsmc::Snapshot& s) {
    const compare::VelocityView v(s.vx, s.vy, s.vz, s.count, s.stride);
    obs.add(v);
    a2_series.add(compare::sonine_statistics(v, {.max_order = 2}).a_projection[1]);
  });
  const auto a = obs.a();
  return {a.at(0), a2_series.naive_estimate(), a.at(1)};
}

/// Wilson-Hilferty normal deviate of a chi-square value x with k degrees of freedom.
double chi2_z(double x, double k) {
  const double h = 2.0 / (9.0 * k);
  return (std::cbrt(x / k) - (1.0 - h)) / std::sqrt(h);
}

}  // namespace

// Reported standard errors are calibrated over independent replicas, correlated snapshots included.
TEST_CASE("Reported standard errors are calibrated over replicas", "[dsmc][calibration][heavy]") {
  // e = 0.5, where 128 snapshots one collision time apart are long enough for
  // the batches (integrated autocorrelation time of a2 ~4 snapshots, batches
  // of 16). At e = 0.2 it is ~5.5 snapshots with a slower tail and the
  // batch SE comes out ~25 % small at this run length (measured; the series
  // is shorter than ~30 tau): that case checks only the exact values below.
  const int R = 100;  // ~2 s in release, ~6 s under the sanitizers
  const double e = 0.5;
  std::vector<Replica> runs;
  for (int r = 0; r < R; ++r) runs.push_back(replica(e, static_cast<std::uint64_t>(r)));
  // The known answers. The finite-N bias of a2 is O(1/N): measured
  // -1.2e-3 (2.4/N) at N = 2000, a quarter of the per-replica SE (~4.5e-3):
  // it lowers the coverage below by ~1 %.
  const double a2 = a2_exact(e), a3 = a3_exact(e);
  compare::BatchMeans pooled2, pooled3;
  int within = 0;
  double se2 = 0, se2_naive = 0;
  for (const Replica& x : runs) {
    pooled2.add(x.a2.value);
    pooled3.add(x.a3.value);
    within += std::abs(x.a2.value - a2) < 2 * x.a2.standard_error;
    se2 += x.a2.standard_error * x.a2.standard_error / R;
    se2_naive += x.a2_naive.standard_error * x.a2_naive.standard_error / R;
  }
  const compare::Estimate m2 = pooled2.estimate(), m3 = pooled3.estimate();
  INFO("e = " << e << ": a2 = " << m2.value << " +- " << m2.standard_error << " (exact " << a2
              << "), a3 = " << m3.value << " +- " << m3.standard_error << " (exact " << a3 << "), " << within
              << "/" << R << " within 2 SE; replica sd " << std::sqrt(pooled2.variance())
              << ", rms reported SE " << std::sqrt(se2) << ", rms naive SE " << std::sqrt(se2_naive));
  // The pooled means against the exact values: SE from the spread of the R
  // replicas (4.5e-4 for a2 at R = 100): misses a2 errors below ~1.8e-3
  // (2 % of a2).
  CHECK(std::abs(m2.value - a2) < 4 * m2.standard_error);
  CHECK(std::abs(m3.value - a3) < 4 * m3.standard_error);
  // Binomial test: the fraction within 2 SE is 95 % if the SE is right
  // (~91 % for an SE from 8 batches: Student t with 7 dof). The count's sd
  // is sqrt(R 0.95 0.05) = 2.2 at R = 100: 4 sd below 95 % is 86; an SE too
  // small by 30 % gives ~83 % (by a factor 2, as the naive SE here, 68 %).
  CHECK(within >= 0.95 * R - 4 * std::sqrt(R * 0.95 * 0.05));
  // Chi-square test: the spread of the replica means against the mean
  // reported SE^2, X = (R - 1) s^2 / <SE^2> ~ chi^2(R - 1) when calibrated.
  // Within 4 normal deviates (Wilson-Hilferty): at R = 100 the test misses an
  // SE off by less than ~30 % in either direction.
  const double z = chi2_z((R - 1) * pooled2.variance() / se2, R - 1);
  INFO("chi-square z = " << z);
  CHECK(std::abs(z) < 4.0);
  // And the test has teeth on this very data: the naive SE (snapshots taken
  // as independent) fails it.
  const double z_naive = chi2_z((R - 1) * pooled2.variance() / se2_naive, R - 1);
  INFO("chi-square z with the naive SE = " << z_naive);
  CHECK(z_naive > 4.0);
}

// Heated pseudo-Maxwell molecules at e = 0.2: exact a2 and a3 over replicas.
TEST_CASE("Heated pseudo-Maxwell at e = 0.2: exact a2 and a3 over replicas", "[dsmc][physics]") {
  // Strong inelasticity, where the small-eps a2 = (1 - e^2)^2/4 = 0.23 is
  // far from the exact 0.1368. SE from the spread of R = 30 replicas
  // (~1.2e-3 for a2): misses a2 errors below ~5e-3 (3.5 %).
  const int R = 30;
  const double e = 0.2;
  compare::BatchMeans pooled2, pooled3;
  for (int r = 0; r < R; ++r) {
    const Replica x = replica(e, 1000 + static_cast<std::uint64_t>(r));
    pooled2.add(x.a2.value);
    pooled3.add(x.a3.value);
  }
  const compare::Estimate m2 = pooled2.estimate(), m3 = pooled3.estimate();
  INFO("a2 = " << m2.value << " +- " << m2.standard_error << " (exact " << a2_exact(e)
               << "), a3 = " << m3.value << " +- " << m3.standard_error << " (exact " << a3_exact(e) << ")");
  CHECK(std::abs(m2.value - a2_exact(e)) < 4 * m2.standard_error);
  CHECK(std::abs(m3.value - a3_exact(e)) < 4 * m3.standard_error);
}
