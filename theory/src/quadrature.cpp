#include "quadrature.hpp"

#include <gsl/gsl_integration.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace granular::theory::detail {

namespace {
GaussRule make(const gsl_integration_fixed_type* type, int n, double a, double b, double alpha, double beta) {
  if (n < 1) throw std::invalid_argument("Gauss rule: n = " + std::to_string(n) + " is outside [1, inf)");
  std::unique_ptr<gsl_integration_fixed_workspace, decltype(&gsl_integration_fixed_free)> ws(
      gsl_integration_fixed_alloc(type, static_cast<std::size_t>(n), a, b, alpha, beta),
      &gsl_integration_fixed_free);
  if (!ws)
    throw std::runtime_error("Gauss rule: GSL could not build a rule of " + std::to_string(n) + " nodes");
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
