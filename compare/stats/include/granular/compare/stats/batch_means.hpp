#pragma once
// Value and standard error of an observable from its per-snapshot values.
// BatchMeans treats the values as independent: the standard error of the
// mean is s / sqrt(n), s the sample standard deviation (divisor n-1); right
// only for snapshots farther apart than every relaxation time. BatchSeries
// keeps the series and estimates the SE from batches of consecutive values
// long enough to be independent; the runner uses it for every per-snapshot
// observable (T, a_k, nu_coll, P), since snapshots ~10 collision times apart
// are not independent as e -> 1 (T relaxes in ~2/(1 - e^2) collision times).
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

/// Value and standard error of the mean of a time series whose neighbouring
/// values may be correlated (snapshots closer than the relaxation time):
/// batch means over batches long enough to be independent. The batch length
/// b is the smallest power of two >= 4 tau, tau the integrated
/// autocorrelation time of the series (Sokal's automatic window), kept at
/// most n/8 so that at least 8 batches remain. The value is the mean of all
/// values; the standard error s_b / sqrt(n_b) over the n_b = floor(n/b)
/// batches (the earliest n mod b values left out of the batches). Series of
/// fewer than 16 values are taken as independent. Finite values whose sums
/// or squares would overflow (|x| ~ 1e308) are handled exactly, scaled by a
/// power of two.
class BatchSeries {
 public:
  void add(double x) { values_.push_back(x); }
  std::size_t count() const noexcept { return values_.size(); }
  /// Blocking estimate (batch length batch_length()); NaN SE for n < 2.
  Estimate estimate() const;
  /// The standard error as if the values were independent, s/sqrt(n).
  Estimate naive_estimate() const;
  /// Batch length in use (1: no batching).
  std::size_t batch_length() const;
  /// Integrated autocorrelation time in units of the spacing (1: independent).
  double autocorrelation_time() const;
  const std::vector<double>& values() const noexcept { return values_; }

 private:
  std::vector<double> values_;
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
