#include "granular/compare/sonine_stats.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "granular/theory/sonine.hpp"

namespace granular::compare {

MeanAndTemperature mean_and_temperature(const VelocityView& v) {
  const std::size_t n = v.size();
  if (n == 0) throw std::invalid_argument("velocity sample is empty");
  MeanAndTemperature r;
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) r.mean_velocity[c] += v(i, c);
  for (auto& u : r.mean_velocity) u /= static_cast<double>(n);
  double sum2 = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      const double w = v(i, c) - r.mean_velocity[c];
      sum2 += w * w;
    }
  r.temperature = sum2 / (3.0 * static_cast<double>(n));
  return r;
}

void scaled_speeds(const VelocityView& v, const std::array<double, 3>& u, double T, std::span<double> out) {
  if (out.size() != v.size()) throw std::invalid_argument("scaled_speeds: output size mismatch");
  if (!(T > 0.0)) throw std::invalid_argument("scaled_speeds: temperature must be positive");
  const double inv = 1.0 / std::sqrt(2.0 * T);
  for (std::size_t i = 0; i < v.size(); ++i) {
    double s = 0.0;
    for (int c = 0; c < 3; ++c) {
      const double w = v(i, c) - u[c];
      s += w * w;
    }
    out[i] = std::sqrt(s) * inv;
  }
}

SonineSample sonine_statistics(const VelocityView& v, const SonineOptions& options) {
  const int K = options.max_order;
  if (K < 1) throw std::invalid_argument("Sonine order K = " + std::to_string(K) + " is outside [1, inf)");
  const MeanAndTemperature mt = mean_and_temperature(v);
  SonineSample s;
  s.count = v.size();
  s.mean_velocity = options.subtract_mean_velocity ? mt.mean_velocity : std::array<double, 3>{};
  s.temperature = mt.temperature;
  s.scaling_temperature = options.temperature.value_or(mt.temperature);
  if (!(s.scaling_temperature > 0.0) || !std::isfinite(s.scaling_temperature))
    throw std::invalid_argument("scaling temperature must be positive and finite");
  if (!options.subtract_mean_velocity && !options.temperature) {
    // Own T is defined about the mean; about zero velocity use <|v|^2>/3.
    double sum2 = 0.0;
    for (std::size_t i = 0; i < v.size(); ++i)
      for (int c = 0; c < 3; ++c) sum2 += v(i, c) * v(i, c);
    s.scaling_temperature = sum2 / (3.0 * static_cast<double>(v.size()));
  }

  const double inv2T = 1.0 / (2.0 * s.scaling_temperature);
  std::vector<double> pow_sum(K + 1, 0.0), son_sum(K + 1, 0.0), son(K + 1);
  for (std::size_t i = 0; i < v.size(); ++i) {
    double w2 = 0.0;
    for (int c = 0; c < 3; ++c) {
      const double w = v(i, c) - s.mean_velocity[c];
      w2 += w * w;
    }
    const double x = w2 * inv2T;  // c^2
    theory::sonine_all(K, x, son);
    double p = 1.0;
    for (int k = 0; k <= K; ++k) {
      pow_sum[k] += p;
      son_sum[k] += son[k];
      p *= x;
    }
  }
  const double invN = 1.0 / static_cast<double>(v.size());
  s.moments.resize(K + 1);
  s.sonine_means.resize(K + 1);
  for (int k = 0; k <= K; ++k) {
    s.moments[k] = pow_sum[k] * invN;
    s.sonine_means[k] = son_sum[k] * invN;
  }
  s.a_projection.resize(K);
  for (int k = 1; k <= K; ++k) s.a_projection[k - 1] = theory::projection_weight(k) * s.sonine_means[k];
  s.a_recursion = theory::coefficients_from_moments(s.moments);
  return s;
}

}  // namespace granular::compare
