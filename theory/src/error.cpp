#include "granular/theory/error.hpp"

#include <charconv>
#include <cmath>

namespace granular::theory {

namespace {
// Shortest decimal that reads back to the same double, so 0.74 prints as 0.74.
std::string shortest(double x) {
  if (std::isnan(x)) return "nan";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}
std::string format_message(const std::string& parameter, double value, const std::string& range) {
  return parameter + " = " + shortest(value) + " is outside " + range;
}
std::string fmt(double x) { return shortest(x); }
}  // namespace

ParameterError::ParameterError(std::string parameter, double value, std::string range)
    : std::invalid_argument(format_message(parameter, value, range)),
      parameter_(std::move(parameter)),
      value_(value),
      range_(std::move(range)) {}

void require_in_closed(const char* name, double x, double lo, double hi) {
  if (!(x >= lo && x <= hi)) throw ParameterError(name, x, "[" + fmt(lo) + ", " + fmt(hi) + "]");
}

void require_in_half_open(const char* name, double x, double lo, double hi) {
  if (!(x >= lo && x < hi)) throw ParameterError(name, x, "[" + fmt(lo) + ", " + fmt(hi) + ")");
}

void require_positive(const char* name, double x) {
  if (!(x > 0.0 && std::isfinite(x))) throw ParameterError(name, x, "(0, inf)");
}

void require_non_negative(const char* name, double x) {
  if (!(x >= 0.0 && std::isfinite(x))) throw ParameterError(name, x, "[0, inf)");
}

}  // namespace granular::theory
