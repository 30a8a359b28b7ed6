#pragma once
// Value and standard error of an observable from its per-snapshot values.
// Snapshots taken far enough apart (the brief's ~10 collision times) are
// treated as independent: the standard error is the standard error of the
// mean, s / sqrt(n), s the sample standard deviation (divisor n-1). This is
// what the reference study's error bars are ("from the spread of the
// snapshots"); reports say so.
#include <cstddef>
#include <vector>

namespace granular::compare {

struct Estimate {
  double value = 0;           ///< mean over snapshots
  double standard_error = 0;  ///< s/sqrt(n); NaN for fewer than 2 snapshots
  std::size_t samples = 0;    ///< n
};

/// Welford accumulator: numerically stable single pass.
class BatchMeans {
 public:
  void add(double x);
  void merge(const BatchMeans& other);  ///< Chan et al. pairwise combination
  std::size_t count() const noexcept { return n_; }
  double mean() const noexcept { return mean_; }
  double variance() const;  ///< sample variance (n-1); NaN for n < 2
  Estimate estimate() const;

 private:
  std::size_t n_ = 0;
  double mean_ = 0;
  double m2_ = 0;
};

/// Estimates of several observables at once (e.g. a_1..a_K).
class BatchMeansVector {
 public:
  explicit BatchMeansVector(std::size_t size) : acc_(size) {}
  void add(const std::vector<double>& x);  ///< x.size() must equal size()
  std::size_t size() const noexcept { return acc_.size(); }
  const BatchMeans& operator[](std::size_t i) const { return acc_.at(i); }
  std::vector<Estimate> estimates() const;

 private:
  std::vector<BatchMeans> acc_;
};

}  // namespace granular::compare
