#pragma once
// Statistics of the collisions themselves, against what molecular chaos
// predicts (physics brief, "what molecular chaos predicts directly").
//
// With molecular chaos and Maxwellian velocities at temperature T, the
// relative velocity g has independent Gaussian components of variance 2T and
// a collision happens at rate proportional to |g.n| for approaching pairs, so
// the normal relative speed u = |g.n| at collision has the density
//   P(u) = u/(2T) exp(-u^2/(4T)),  i.e.  x = u/(2 sqrt(T)):  P(x) = 2x exp(-x^2),
// mean <x> = sqrt(pi)/2. Deviations measure pre-collisional correlations (and,
// at the level of a2, the non-Gaussian one-particle distribution).
#include <cstdint>
#include <vector>

#include "granular/compare/batch_means.hpp"

namespace granular::compare {

struct CollisionBin {
  double x_lo, x_mid, x_hi;  ///< scaled normal speed x = u / (2 sqrt(T))
  double fraction;           ///< measured fraction of collisions in the bin
  double fraction_se;        ///< binomial standard error
  double chaos;              ///< molecular-chaos fraction exp(-x_lo^2) - exp(-x_hi^2)
};

class CollisionStatistics {
public:
  explicit CollisionStatistics(double bin_width = 0.1, double x_max = 4.0);
  /// One collision: normal relative speed u = |g.n| before it, and the
  /// temperature T at that time.
  void add(double normal_speed, double temperature);
  std::uint64_t count() const noexcept { return total_; }
  /// Mean of x over collisions; molecular chaos: sqrt(pi)/2.
  Estimate mean_scaled_speed() const { return mean_.estimate(); }
  std::vector<CollisionBin> table() const;

private:
  double width_;
  std::vector<std::uint64_t> counts_;
  std::uint64_t total_ = 0;
  BatchMeans mean_;
};

}  // namespace granular::compare
