#pragma once
// Gauss rules (nodes and weights) from GSL's fixed-order quadrature (IQPACK,
// Golub-Welsch). Private to granular_theory: GSL types stay in quadrature.cpp.
#include <vector>

namespace granular::theory::detail {

struct GaussRule {
  std::vector<double> x;
  std::vector<double> w;
};

/// int_0^inf x^alpha exp(-x) p(x) dx, exact for deg p <= 2n-1.
GaussRule gauss_laguerre(int n, double alpha);
/// int_-inf^inf exp(-x^2) p(x) dx, exact for deg p <= 2n-1.
GaussRule gauss_hermite(int n);
/// int_a^b p(x) dx, exact for deg p <= 2n-1.
GaussRule gauss_legendre(int n, double a, double b);

}  // namespace granular::theory::detail
