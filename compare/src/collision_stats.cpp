#include "granular/compare/collision_stats.hpp"

#include <cmath>
#include <stdexcept>

namespace granular::compare {

CollisionStatistics::CollisionStatistics(double bin_width, double x_max) : width_(bin_width) {
  if (!(bin_width > 0) || !(x_max > bin_width)) throw std::invalid_argument("collision statistics: bad binning");
  counts_.assign(static_cast<std::size_t>(std::ceil(x_max / bin_width - 1e-9)), 0);
}

void CollisionStatistics::add(double u, double T) {
  if (!(u >= 0) || !(T > 0)) throw std::invalid_argument("collision statistics: need u >= 0 and T > 0");
  const double x = u / (2.0 * std::sqrt(T));
  const auto k = static_cast<std::size_t>(x / width_);
  if (k < counts_.size()) ++counts_[k];
  ++total_;
  mean_.add(x);
}

std::vector<CollisionBin> CollisionStatistics::table() const {
  std::vector<CollisionBin> out;
  const double n = static_cast<double>(total_);
  for (std::size_t k = 0; k < counts_.size(); ++k) {
    const double lo = k * width_, hi = lo + width_;
    const double p = n > 0 ? counts_[k] / n : 0.0;
    out.push_back({lo, lo + 0.5 * width_, hi, p, n > 0 ? std::sqrt(p * (1 - p) / n) : 0.0,
                   std::exp(-lo * lo) - std::exp(-hi * hi)});
  }
  return out;
}

}  // namespace granular::compare
