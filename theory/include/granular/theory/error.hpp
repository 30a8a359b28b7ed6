#pragma once
// Typed error for out-of-range input to the theory library.
#include <stdexcept>
#include <string>

namespace granular::theory {

/// Thrown when a parameter is outside its accepted range (or NaN). The message
/// names the parameter, the value received and the accepted range, e.g.
/// "e = 1.5 is outside [0, 1]".
class ParameterError : public std::invalid_argument {
 public:
  ParameterError(std::string parameter, double value, std::string range);
  const std::string& parameter() const noexcept { return parameter_; }
  double value() const noexcept { return value_; }
  const std::string& range() const noexcept { return range_; }

 private:
  std::string parameter_;
  double value_;
  std::string range_;
};

/// Throws ParameterError unless lo <= x <= hi (closed) and x is not NaN.
void require_in_closed(const char* name, double x, double lo, double hi);
/// Throws ParameterError unless lo <= x < hi and x is not NaN.
void require_in_half_open(const char* name, double x, double lo, double hi);
/// Throws ParameterError unless x > 0, finite.
void require_positive(const char* name, double x);
/// Throws ParameterError unless x >= 0, finite.
void require_non_negative(const char* name, double x);

}  // namespace granular::theory
