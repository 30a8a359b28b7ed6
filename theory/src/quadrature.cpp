#include "quadrature.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_integration.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "granular/core/error.hpp"
#include "granular/theory/moment_equations.hpp"

namespace granular::theory::detail {

namespace {

// GSL's default error handler calls abort() (a periodic orbit with a kick
// interval below 2e-16 killed the process in legendre.c). It is switched off
// once, the first time the library calls GSL, and every GSL status is checked
// where it is returned: a failure is a SolverError. A throwing handler is not
// an option: an exception must not unwind through GSL's C frames.
void gsl_errors_as_status() {
  static const bool off = [] {
    gsl_set_error_handler_off();
    return true;
  }();
  (void)off;
}

GaussRule make(const gsl_integration_fixed_type* type, int n, double a, double b, double alpha, double beta) {
  if (n < 1) throw std::invalid_argument("Gauss rule: n = " + std::to_string(n) + " is outside [1, inf)");
  gsl_errors_as_status();
  std::unique_ptr<gsl_integration_fixed_workspace, decltype(&gsl_integration_fixed_free)> ws(
      gsl_integration_fixed_alloc(type, static_cast<std::size_t>(n), a, b, alpha, beta),
      &gsl_integration_fixed_free);
  if (!ws)
    throw SolverError("Gauss rule: GSL could not build a rule of " + std::to_string(n) +
                      " nodes (parameters " + granular::core::shortest(a) + ", " +
                      granular::core::shortest(b) + ")");
  const double* x = gsl_integration_fixed_nodes(ws.get());
  const double* w = gsl_integration_fixed_weights(ws.get());
  return GaussRule{std::vector<double>(x, x + n), std::vector<double>(w, w + n)};
}
}  // namespace

GaussRule gauss_laguerre(int n, double alpha) {
  // GSL laguerre: weight (x-a)^alpha exp(-b (x-a)) on [a, inf).
  return make(gsl_integration_fixed_laguerre, n, 0.0, 1.0, alpha, 0.0);
}

GaussRule gauss_hermite(int n) {
  // GSL hermite: weight |x-a|^alpha exp(-b (x-a)^2).
  return make(gsl_integration_fixed_hermite, n, 0.0, 1.0, 0.0, 0.0);
}

GaussRule gauss_legendre(int n, double a, double b) {
  return make(gsl_integration_fixed_legendre, n, a, b, 0.0, 0.0);
}

}  // namespace granular::theory::detail
