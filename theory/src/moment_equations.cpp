// Moment equations (docs/physics.md, "Moment equations"; theory/README.md) and
// their steady state by Newton's method.
#include "granular/theory/moment_equations.hpp"

#include <Eigen/Dense>

#include <chrono>
#include <cmath>
#include <numbers>
#include <string>

#include "granular/theory/error.hpp"
#include "granular/theory/sonine.hpp"
#include "moment_internal.hpp"

namespace granular::theory {

namespace detail {

void validate(const MomentParams& p) {
  if (p.order < 2 || p.order > max_sonine_order)
    throw ParameterError("order", p.order, "[2, " + std::to_string(max_sonine_order) + "] (integer)");
  require_in_closed("e", p.e, 0.0, 1.0);
  require_positive("F", p.F);
  require_positive("n", p.n);
  require_positive("chi", p.chi);
}

double binomial(int n, int k) {
  double c = 1.0;
  for (int i = 1; i <= k; ++i) c = c * (n - k + i) / i;
  return c;
}

// d<c^{2p}>/da_j = (2p+1)!!/2^p (-1)^j C(p,j) for 2 <= j <= p (brief, "Sonine expansion").
double dmoment(int p, int j) {
  if (j < 2 || j > p) return 0.0;
  return maxwell_moment(p) * ((j % 2 == 0) ? 1.0 : -1.0) * binomial(p, j);
}

void scaled_moments(int K, std::span<const double> a, std::span<double> m) {
  for (int p = 0; p <= K; ++p) {
    double v = maxwell_moment(p);
    for (int j = 2; j <= p; ++j) v += dmoment(p, j) * a[j - 2];
    m[p] = v;
  }
}

}  // namespace detail

using detail::dmoment;

MomentSystem::MomentSystem(const MomentParams& params)
    : p_((detail::validate(params), params)), K_(params.order), mu_(params.model, params.order, params.e) {
  const int na = K_ - 1;
  lower_.assign(static_cast<std::size_t>(na) * na, 0.0);
  for (int p = 2; p <= K_; ++p)
    for (int j = 2; j <= p; ++j) lower_[(p - 2) * na + (j - 2)] = dmoment(p, j);
}

// y = (ln T, a_2..a_K). With M_p = (2T)^p m_p and nu = n chi sqrt(2T):
//   d ln T/dt = 2F/T - (2/3) nu mu_2                         (p = 1, energy balance)
//   dm_p/dt  = p(2p+1) (F/T) m_{p-1} - nu mu_{2p} - p m_p d ln T/dt,  p = 2..K,
// and dm_p/dt = sum_j L_pj da_j/dt with the constant lower-triangular L_pj = dm_p/da_j.
void MomentSystem::rhs(std::span<const double> y, std::span<double> dydt) const {
  const int na = K_ - 1;
  const auto a = y.subspan(1, na);
  const double T = std::exp(y[0]);
  const double ft = p_.F / T, nu = p_.n * p_.chi * std::sqrt(2.0 * T);
  double m[max_sonine_order + 1];
  detail::scaled_moments(K_, a, std::span<double>(m, K_ + 1));
  const double mu2 = mu_.mu(1, a, p_.nonlinear);
  const double fx = 2.0 * ft - (2.0 / 3.0) * nu * mu2;
  dydt[0] = fx;
  for (int p = 2; p <= K_; ++p) {
    double g = p * (2.0 * p + 1.0) * ft * m[p - 1] - nu * mu_.mu(p, a, p_.nonlinear) - p * m[p] * fx;
    for (int j = 2; j < p; ++j) g -= lower_[(p - 2) * na + (j - 2)] * dydt[j - 1];
    dydt[p - 1] = g / lower_[(p - 2) * na + (p - 2)];
  }
}

void MomentSystem::jacobian(std::span<const double> y, std::span<double> jac) const {
  const int na = K_ - 1, N = K_;
  const auto a = y.subspan(1, na);
  const double T = std::exp(y[0]);
  const double ft = p_.F / T, nu = p_.n * p_.chi * std::sqrt(2.0 * T);
  double m[max_sonine_order + 1], g1[max_sonine_order], gp[max_sonine_order];
  detail::scaled_moments(K_, a, std::span<double>(m, K_ + 1));
  const double mu2 = mu_.mu(1, a, p_.nonlinear);
  mu_.mu_gradient(1, a, p_.nonlinear, std::span<double>(g1, na));
  const double fx = 2.0 * ft - (2.0 / 3.0) * nu * mu2;
  // Row 0: d(fx)/dy; d nu/d ln T = nu/2, d(F/T)/d ln T = -F/T.
  jac[0] = -2.0 * ft - (1.0 / 3.0) * nu * mu2;
  for (int j = 2; j <= K_; ++j) jac[j - 1] = -(2.0 / 3.0) * nu * g1[j - 2];
  // Rows of g_p = dm_p/dt, then forward substitution with L, column by column.
  for (int p = 2; p <= K_; ++p) {
    double* row = &jac[(p - 1) * N];
    const double mup = mu_.mu(p, a, p_.nonlinear);
    mu_.mu_gradient(p, a, p_.nonlinear, std::span<double>(gp, na));
    row[0] = -p * (2.0 * p + 1.0) * ft * m[p - 1] - 0.5 * nu * mup - p * m[p] * jac[0];
    for (int j = 2; j <= K_; ++j)
      row[j - 1] = p * (2.0 * p + 1.0) * ft * dmoment(p - 1, j) - nu * gp[j - 2] - p * dmoment(p, j) * fx -
                   p * m[p] * jac[j - 1];
    for (int c = 0; c < N; ++c) {
      double v = row[c];
      for (int j = 2; j < p; ++j) v -= lower_[(p - 2) * na + (j - 2)] * jac[(j - 1) * N + c];
      row[c] = v / lower_[(p - 2) * na + (p - 2)];
    }
  }
}

double energy_balance_temperature(const MomentParams& params, std::span<const double> a) {
  detail::validate(params);
  if (params.e == 1.0)
    throw NoSteadyState("e = 1: no steady state (collisions conserve energy, T grows as 2Ft)");
  const CollisionalMoments mu(params.model, params.order, params.e);
  const double mu2 = mu.mu(1, a, params.nonlinear);
  if (!(mu2 > 0.0)) throw SolverError("energy balance: mu_2 = " + std::to_string(mu2) + " is not positive");
  const double t32 = 3.0 * params.F / (std::numbers::sqrt2 * params.n * params.chi * mu2);
  return std::cbrt(t32 * t32);
}

double collision_frequency(const MomentParams& params, double T) {
  detail::validate(params);
  require_positive("T", T);
  return 4.0 * std::sqrt(std::numbers::pi) * params.n * params.chi * std::sqrt(T);
}

// Scaled steady equations R_p(a) = mu_{2p}(a) - p(2p+1)/3 m_{p-1}(a) mu_2(a) = 0,
// p = 2..K: dm_p/dt = 0 with d ln T/dt = 0, i.e. F/T = nu mu_2 / 3.
SteadyState solve_steady(const MomentParams& params) {
  detail::validate(params);
  if (params.e == 1.0)
    throw NoSteadyState("e = 1: no steady state (collisions conserve energy, T grows as 2Ft)");
  const auto start = std::chrono::steady_clock::now();
  const int K = params.order, na = K - 1;
  const CollisionalMoments mu(params.model, K, params.e);
  const bool nl = params.nonlinear;
  double m[max_sonine_order + 1], g1[max_sonine_order], gp[max_sonine_order];
  Eigen::VectorXd a = Eigen::VectorXd::Zero(na), r(na), trial(na), rt(na);
  Eigen::MatrixXd J(na, na);
  SteadyState out;
  auto residual = [&](const Eigen::VectorXd& x, Eigen::VectorXd& res) {
    const std::span<const double> xs(x.data(), na);
    detail::scaled_moments(K, xs, std::span<double>(m, K + 1));
    const double mu2 = mu.mu(1, xs, nl);
    for (int p = 2; p <= K; ++p) res[p - 2] = mu.mu(p, xs, nl) - p * (2.0 * p + 1.0) / 3.0 * m[p - 1] * mu2;
    ++out.stats.rhs_evals;
    return mu2;
  };
  double mu2 = residual(a, r);
  bool converged = false;
  for (int it = 0; it < 100 && !converged; ++it) {
    ++out.stats.steps;
    const std::span<const double> xs(a.data(), na);
    mu.mu_gradient(1, xs, nl, std::span<double>(g1, na));
    for (int p = 2; p <= K; ++p) {
      mu.mu_gradient(p, xs, nl, std::span<double>(gp, na));
      const double c = p * (2.0 * p + 1.0) / 3.0;
      for (int j = 2; j <= K; ++j)
        J(p - 2, j - 2) = gp[j - 2] - c * (dmoment(p - 1, j) * mu2 + m[p - 1] * g1[j - 2]);
    }
    ++out.stats.jac_evals;
    const Eigen::VectorXd step = -J.partialPivLu().solve(r);
    if (!step.allFinite()) break;
    // Damped Newton: halve the step until the residual does not grow.
    double lambda = 1.0;
    double mu2_trial = 0.0;
    for (int h = 0; h < 30; ++h) {
      trial = a + lambda * step;
      mu2_trial = residual(trial, rt);
      if (rt.allFinite() && rt.lpNorm<Eigen::Infinity>() <= r.lpNorm<Eigen::Infinity>() * (1.0 + 1e-12))
        break;
      lambda *= 0.5;
    }
    const double change = (lambda * step).lpNorm<Eigen::Infinity>();
    a = trial, r = rt, mu2 = mu2_trial;
    // Quadratic convergence: once an update is below 1e-13 |a| the remaining
    // error is at rounding level.
    converged =
        change <= 1e-13 * std::max(a.lpNorm<Eigen::Infinity>(), 1e-300) || r.lpNorm<Eigen::Infinity>() == 0.0;
  }
  if (!converged)
    throw SolverError("steady state (Newton): no convergence after " + std::to_string(out.stats.steps) +
                      " iterations at e = " + std::to_string(params.e) + ", order " + std::to_string(K));
  out.a.assign(a.data(), a.data() + na);
  out.residual = r.lpNorm<Eigen::Infinity>() / mu2;
  out.T = energy_balance_temperature(params, out.a);
  out.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

const char* integrator_name(Integrator i) { return i == Integrator::Cvode ? "cvode" : "explicit"; }

}  // namespace granular::theory
