#include "granular/compare/stats/batch_means.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace granular::compare {

void BatchMeans::add(double x) {
  ++n_;
  const double d = x - mean_;
  mean_ += d / static_cast<double>(n_);
  m2_ += d * (x - mean_);
}

void BatchMeans::merge(const BatchMeans& o) {
  if (o.n_ == 0) return;
  if (n_ == 0) {
    *this = o;
    return;
  }
  const double na = static_cast<double>(n_), nb = static_cast<double>(o.n_);
  const double d = o.mean_ - mean_;
  const double n = na + nb;
  mean_ += d * nb / n;
  m2_ += o.m2_ + d * d * na * nb / n;
  n_ += o.n_;
}

double BatchMeans::variance() const {
  if (n_ < 2) return std::numeric_limits<double>::quiet_NaN();
  return m2_ / static_cast<double>(n_ - 1);
}

Estimate BatchMeans::estimate() const {
  return {mean_,
          n_ < 2 ? std::numeric_limits<double>::quiet_NaN() : std::sqrt(variance() / static_cast<double>(n_)),
          n_};
}

namespace {
// Means of consecutive batches of length b over the last floor(n/b) * b values.
std::vector<double> batch_means(const std::vector<double>& x, std::size_t b) {
  const std::size_t nb = x.size() / b, skip = x.size() - nb * b;
  std::vector<double> m(nb, 0.0);
  for (std::size_t k = 0; k < nb; ++k) {
    double s = 0;
    for (std::size_t i = 0; i < b; ++i) s += x[skip + k * b + i];
    m[k] = s / static_cast<double>(b);
  }
  return m;
}

constexpr std::size_t min_batches = 8;

// A series of finite values whose sums or squares overflow (|x| near 1e308:
// [1e308, -1e308] gave NaN +- 0) is handled as the same series divided by a
// power of two, which is exact, with the mean and SE multiplied back. Only
// then: every other series keeps its arithmetic bit for bit.
bool all_finite(const std::vector<double>& x) {
  return std::all_of(x.begin(), x.end(), [](double v) { return std::isfinite(v); });
}
// x 2^-k with |x| 2^-k < 1 (k as an exponent: 2^k itself may overflow).
BatchSeries scaled_down(const std::vector<double>& x, int& k) {
  double m = 0;
  for (double v : x) m = std::max(m, std::abs(v));
  k = std::ilogb(m) + 1;
  BatchSeries s;
  for (double v : x) s.add(std::ldexp(v, -k));
  return s;
}
bool finite(const Estimate& e) {
  return std::isfinite(e.value) && (e.samples < 2 || std::isfinite(e.standard_error));
}
Estimate scaled_up(Estimate e, int k) {
  e.value = std::ldexp(e.value, k);
  e.standard_error = std::ldexp(e.standard_error, k);
  return e;
}
}  // namespace

double BatchSeries::autocorrelation_time() const {
  // tau = 1 + 2 sum_{k=1}^{W} rho(k), with Sokal's automatic window: the
  // smallest W >= 5 tau(W) (A. D. Sokal, "Monte Carlo methods in statistical
  // mechanics", Cargese lectures 1996, sec. 3). 1 for independent values.
  const std::size_t n = values_.size();
  if (n < 4) return 1.0;
  double mean = 0;
  for (double v : values_) mean += v;
  mean /= static_cast<double>(n);
  auto gamma = [&](std::size_t k) {
    double s = 0;
    for (std::size_t t = 0; t + k < n; ++t) s += (values_[t] - mean) * (values_[t + k] - mean);
    return s / static_cast<double>(n);
  };
  const double g0 = gamma(0);
  if (!std::isfinite(g0) && all_finite(values_)) {  // tau does not depend on the scale
    int k;
    return scaled_down(values_, k).autocorrelation_time();
  }
  if (!(g0 > 0)) return 1.0;
  double tau = 1.0;
  for (std::size_t W = 1; W < n / 2; ++W) {
    tau += 2.0 * gamma(W) / g0;
    if (static_cast<double>(W) >= 5.0 * tau) break;
  }
  return std::max(1.0, tau);
}

std::size_t BatchSeries::batch_length() const {
  // Batches of at least 4 tau (a power of two): the variance of the batch
  // means is then short of the true one by ~tau/(2b) <~ 12 % (AR(1)
  // estimate; tests/stats/test_batch_series.cpp), while at least 8
  // batches are kept, so that the SE is itself estimated to ~25 %.
  const std::size_t n = values_.size();
  if (n < 2 * min_batches) return 1;
  const double want = 4.0 * autocorrelation_time();
  std::size_t b = 1;
  while (static_cast<double>(b) < want && n / (2 * b) >= min_batches) b *= 2;
  return b;
}

Estimate BatchSeries::naive_estimate() const {
  BatchMeans b;
  for (double v : values_) b.add(v);
  const Estimate e = b.estimate();
  if (finite(e) || !all_finite(values_)) return e;
  int k;
  const BatchSeries scaled = scaled_down(values_, k);  // sets k: before scaled_up reads it
  return scaled_up(scaled.naive_estimate(), k);
}

Estimate BatchSeries::estimate() const {
  Estimate all = naive_estimate();
  const std::size_t b = batch_length();
  if (b == 1) return all;
  BatchMeans batches;
  for (double m : batch_means(values_, b)) batches.add(m);
  all.standard_error = batches.estimate().standard_error;
  if (finite(all) || !all_finite(values_)) return all;
  int k;
  const BatchSeries scaled = scaled_down(values_, k);  // sets k: before scaled_up reads it
  return scaled_up(scaled.estimate(), k);
}

void BatchMeansVector::add(const std::vector<double>& x) {
  if (x.size() != acc_.size()) throw std::invalid_argument("BatchMeansVector: size mismatch");
  for (std::size_t i = 0; i < x.size(); ++i) acc_[i].add(x[i]);
}

std::vector<Estimate> BatchMeansVector::estimates() const {
  std::vector<Estimate> out;
  out.reserve(acc_.size());
  for (const auto& a : acc_) out.push_back(a.estimate());
  return out;
}

}  // namespace granular::compare
