#include "granular/compare/batch_means.hpp"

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
