#include "granular/compare/collision_stats.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace granular::compare {

namespace {
// -(antiderivative) of 2x e^{-x^2} [1 + A (x^4 - 3x^2 + 3/4)]: header comment.
double upper_mass(double x, double A) {
  const double x2 = x * x;
  return std::exp(-x2) * (1.0 + A * (x2 * x2 - x2 - 0.25));
}

// Ratio estimator over windows: value sum(y_w)/sum(n_w), and its standard
// error sqrt(sum (n_w/nbar)^2 (y_w/n_w - p)^2 / (W (W-1))).
template <class Y>
Estimate ratio_estimate(const std::vector<double>& n, Y y) {
  const std::size_t W = n.size();
  double sy = 0, sn = 0;
  for (std::size_t w = 0; w < W; ++w) {
    sy += y(w);
    sn += n[w];
  }
  const double p = sy / sn, nbar = sn / static_cast<double>(W);
  double s = 0;
  for (std::size_t w = 0; w < W; ++w) {
    const double d = (y(w) - p * n[w]) / nbar;
    s += d * d;
  }
  return {p, std::sqrt(s / (static_cast<double>(W) * static_cast<double>(W - 1))), W};
}
}  // namespace

double chaos_collision_fraction(double lo, double hi, double a2) {
  const double A = 0.25 * a2;
  return (upper_mass(lo, A) - upper_mass(hi, A)) / (1.0 - 0.25 * A);
}

double chaos_mean_scaled_speed(double a2) { return 0.5 * std::sqrt(std::numbers::pi) / (1.0 - a2 / 16.0); }

CollisionStatistics::CollisionStatistics(double bin_width, double x_max) : width_(bin_width) {
  if (!(bin_width > 0) || !(x_max > bin_width)) throw std::invalid_argument("collision statistics: bad binning");
  counts_.assign(static_cast<std::size_t>(std::ceil(x_max / bin_width - 1e-9)), 0);
  open_.counts.assign(counts_.size(), 0);
}

void CollisionStatistics::add(double u, double T) {
  if (!(u >= 0) || !(T > 0)) throw std::invalid_argument("collision statistics: need u >= 0 and T > 0");
  const double x = u / (2.0 * std::sqrt(T));
  const auto k = static_cast<std::size_t>(x / width_);
  if (k < counts_.size()) {
    ++counts_[k];
    ++open_.counts[k];
  }
  ++total_;
  ++open_.n;
  open_.sum += x;
  mean_.add(x);
}

void CollisionStatistics::end_window() {
  if (open_.n == 0) return;
  windows_.push_back(std::move(open_));
  open_ = {};
  open_.counts.assign(counts_.size(), 0);
}

Estimate CollisionStatistics::mean_scaled_speed() const {
  if (windows_.size() < 2) return mean_.estimate();
  std::vector<double> n;
  for (const auto& w : windows_) n.push_back(static_cast<double>(w.n));
  // The open window's collisions are in the pooled mean only through mean_;
  // the windowed estimate uses the closed windows.
  return ratio_estimate(n, [&](std::size_t w) { return windows_[w].sum; });
}

std::vector<CollisionBin> CollisionStatistics::table(double a2) const {
  std::vector<CollisionBin> out;
  const bool windowed = windows_.size() >= 2;
  std::vector<double> n;
  for (const auto& w : windows_) n.push_back(static_cast<double>(w.n));
  const double total = static_cast<double>(total_);
  for (std::size_t k = 0; k < counts_.size(); ++k) {
    const double lo = static_cast<double>(k) * width_, hi = lo + width_;
    double p = 0, se = 0;
    if (windowed) {
      const Estimate e =
          ratio_estimate(n, [&](std::size_t w) { return static_cast<double>(windows_[w].counts[k]); });
      p = e.value;
      se = e.standard_error;
    } else if (total > 0) {
      p = static_cast<double>(counts_[k]) / total;
      se = std::sqrt(p * (1 - p) / total);
    }
    out.push_back({lo, lo + 0.5 * width_, hi, p, se, chaos_collision_fraction(lo, hi, 0.0),
                   chaos_collision_fraction(lo, hi, a2)});
  }
  return out;
}

}  // namespace granular::compare
