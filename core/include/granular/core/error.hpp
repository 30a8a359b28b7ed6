#pragma once
// The one typed error for invalid input, shared by md, dsmc and theory (each
// engine names it ParameterError in its own namespace), with the checks that
// throw it. The message names the parameter, the value and the accepted
// range, e.g. "e = 1.5 is outside [0, 1]" (design rule: ARCHITECTURE.md,
// "Error handling and output").
#include <charconv>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace granular::core {

/// The shortest decimal that reads back to the same double (std::to_chars),
/// so 0.74 prints as "0.74" and 2 as "2"; NaN prints as "nan".
inline std::string shortest(double x) {
  if (std::isnan(x)) return "nan";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

/// A parameter outside its accepted range (or NaN).
class ParameterError : public std::invalid_argument {
 public:
  /// "parameter = shortest(value) is outside range".
  ParameterError(std::string parameter, double value, std::string range)
      : ParameterError(std::move(parameter), value, shortest(value), std::move(range)) {}
  /// A value that is not a number, already written out, e.g. "'xx'" for a
  /// name: "parameter = value_text is outside range"; value() is NaN.
  ParameterError(std::string parameter, const std::string& value_text, std::string range)
      : ParameterError(std::move(parameter), std::numeric_limits<double>::quiet_NaN(), value_text,
                       std::move(range)) {}
  /// A condition no single range describes, as a whole sentence that still
  /// names the parameters and values; parameter() and range() are empty.
  explicit ParameterError(const std::string& message) : std::invalid_argument(message) {}

  const std::string& parameter() const noexcept { return parameter_; }
  double value() const noexcept { return value_; }
  const std::string& range() const noexcept { return range_; }

 private:
  ParameterError(std::string parameter, double value, const std::string& value_text, std::string range)
      : std::invalid_argument(parameter + " = " + value_text + " is outside " + range),
        parameter_(std::move(parameter)),
        value_(value),
        range_(std::move(range)) {}

  std::string parameter_;
  double value_ = std::numeric_limits<double>::quiet_NaN();
  std::string range_;
};

/// Throws ParameterError(name, value, range) unless ok.
inline void require(bool ok, const char* name, double value, const char* range) {
  if (!ok) throw ParameterError(name, value, range);
}
/// Throws ParameterError unless lo <= x <= hi (closed) and x is not NaN.
inline void require_in_closed(const char* name, double x, double lo, double hi) {
  if (!(x >= lo && x <= hi)) throw ParameterError(name, x, "[" + shortest(lo) + ", " + shortest(hi) + "]");
}
/// Throws ParameterError unless lo <= x < hi and x is not NaN.
inline void require_in_half_open(const char* name, double x, double lo, double hi) {
  if (!(x >= lo && x < hi)) throw ParameterError(name, x, "[" + shortest(lo) + ", " + shortest(hi) + ")");
}
/// Throws ParameterError unless x > 0, finite.
inline void require_positive(const char* name, double x) {
  if (!(x > 0.0 && std::isfinite(x))) throw ParameterError(name, x, "(0, inf)");
}
/// Throws ParameterError unless x >= 0, finite.
inline void require_non_negative(const char* name, double x) {
  if (!(x >= 0.0 && std::isfinite(x))) throw ParameterError(name, x, "[0, inf)");
}

}  // namespace granular::core
