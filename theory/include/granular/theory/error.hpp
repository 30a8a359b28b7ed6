#pragma once
// Typed error for out-of-range input to the theory library: core's one
// ParameterError and its checks (core/include/granular/core/error.hpp).
#include "granular/core/error.hpp"

namespace granular::theory {

/// Thrown when a parameter is outside its accepted range (or NaN). The message
/// names the parameter, the value received and the accepted range, e.g.
/// "e = 1.5 is outside [0, 1]".
using ParameterError = core::ParameterError;

using core::require_in_closed;
using core::require_in_half_open;
using core::require_non_negative;
using core::require_positive;

}  // namespace granular::theory
