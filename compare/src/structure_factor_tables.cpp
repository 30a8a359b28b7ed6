// Tables of the structure factors against linear fluctuating hydrodynamics
// (theory/fluctuating_hydro.hpp; docs/physics.md, "Fluctuating hydrodynamics"):
// the theory is evaluated at each point's measured T and a2, in the same box.
#include <cmath>
#include <limits>
#include <numbers>

#include "granular/compare/correlations.hpp"
#include "granular/compare/runner.hpp"
#include "granular/theory/fluctuating_hydro.hpp"

namespace granular::compare {

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();
constexpr double shell_width = 0.1053;  // the correlation shells of run_md.cpp
constexpr double xi_fit_k_max = 1.0;    // [1/sigma]: fits of xi use k <= 1/sigma

theory::FluctuatingHydro hydro_of(const MethodResult& r) {
  return theory::FluctuatingHydro(
      {.e = r.point.e, .nu = r.point.nu, .T = r.temperature.value, .a2 = r.a.empty() ? 0.0 : r.a[0].value});
}

double box_of(const MethodResult& r) {
  return std::cbrt(static_cast<double>(r.particles) * std::numbers::pi / (6.0 * r.point.nu));
}

// S/T - 1 = 1/(k xi)^2 by weighted least squares through the origin in
// x = 1/k^2 over the shells with k <= xi_fit_k_max; weights from `se` (the
// MD standard errors, also used when fitting the theory values so that both
// fits weight the same shells alike). Returns xi and its standard error.
Estimate fit_xi(const std::vector<StructureFactorRow>& rows, double T, bool perp,
                const std::vector<double>* values) {
  double sxx = 0, sxy = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& q = rows[i];
    if (q.k > xi_fit_k_max) continue;
    const Estimate& e = perp ? q.s_perp : q.s_par;
    if (!(e.standard_error > 0)) continue;
    const double y = (values ? (*values)[i] : e.value) / T - 1.0, s = e.standard_error / T,
                 x = 1.0 / (q.k * q.k);
    sxx += x * x / (s * s);
    sxy += x * y / (s * s);
    ++n;
  }
  if (n < 2 || !(sxy > 0)) return {nan, nan, n};
  const double c = sxy / sxx, c_se = 1.0 / std::sqrt(sxx);
  return {1.0 / std::sqrt(c), 0.5 * c_se / (c * std::sqrt(c)), n};
}

// The box prediction of <c1|| c2||>(r) on the measured shells.
std::vector<double> box_theory(const MethodResult& r, const theory::FluctuatingHydro& h) {
  std::vector<std::array<double, 2>> shells;
  for (const auto& c : r.correlations) shells.push_back({c.r - 0.5 * shell_width, c.r + 0.5 * shell_width});
  const double T = h.temperature();
  return theory::box_parallel_correlation([&](double k) { return h.s_par(k) - T; },
                                          [&](double k) { return h.s_perp(k) - T; }, shells,
                                          {.box = box_of(r), .n = h.number_density(), .T = T});
}

std::vector<CorrelationBin> bins_of(const MethodResult& r, const std::vector<double>* theory) {
  std::vector<CorrelationBin> b;
  for (std::size_t i = 0; i < r.correlations.size(); ++i) {
    const auto& c = r.correlations[i];
    Estimate v = c.parallel;
    if (theory) v = {(*theory)[i], 0.0, 0};
    b.push_back({c.r - 0.5 * shell_width, c.r, c.r + 0.5 * shell_width, v, 0.0});
  }
  return b;
}

// d ln C / d ln r at r: the straight line of ln C on ln r through the shells
// with centres in [r/1.25, 1.25 r] (compare::fit_power_law, slope = -alpha).
Estimate local_slope(const std::vector<CorrelationBin>& bins, double r) {
  try {
    const PowerLawFit f = fit_power_law(bins, r / 1.25, r * 1.25);
    return {-f.alpha, f.alpha_se, static_cast<std::size_t>(f.points)};
  } catch (const std::invalid_argument&) {
    return {nan, nan, 0};
  }
}

bool has_sf(const MethodResult& r) { return !r.structure_factors.empty() && r.temperature.value > 0; }

}  // namespace

Table structure_factor_table(const Scene&, const std::vector<MethodResult>& results) {
  Table t("structure_factors",
          {{"method", "", ""},
           {"e", "1", ""},
           {"nu", "1", ""},
           {"k", "1/sigma", "2 pi |m| / L"},
           {"S_perp", "m sigma^2/t^2", "<|j_perp|^2>/(2N), mean over snapshots"},
           {"S_perp_se", "m sigma^2/t^2", "standard error"},
           {"S_perp_theory", "m sigma^2/t^2", "fluctuating hydrodynamics at the measured T, a2"},
           {"S_par", "m sigma^2/t^2", "<|k^.j|^2>/N"},
           {"S_par_se", "m sigma^2/t^2", "standard error"},
           {"S_par_theory", "m sigma^2/t^2", "fluctuating hydrodynamics"},
           {"S_nn", "1", "<|rho_k|^2>/N"},
           {"S_nn_se", "1", "standard error"},
           {"S_nn_theory", "1", "fluctuating hydrodynamics"},
           {"S_perp_tau", "1", "integrated autocorrelation time of the S_perp series [snapshot intervals]"},
           {"S_par_tau", "1", "same, S_par"},
           {"S_nn_tau", "1", "same, S_nn"},
           {"se_resolved", "1",
            "1: batches long enough that the SEs are short by at most 25 %; 0: understated"}});
  for (const auto& r : results) {
    if (!has_sf(r)) continue;
    const auto h = hydro_of(r);
    for (const auto& q : r.structure_factors) {
      const auto l = h.longitudinal(q.k);
      t.add_row({std::string(method_name(r.method)), r.point.e, r.point.nu, q.k, q.s_perp.value,
                 q.s_perp.standard_error, h.s_perp(q.k), q.s_par.value, q.s_par.standard_error, l.s_par,
                 q.s_nn.value, q.s_nn.standard_error, l.s_nn, q.tau_perp, q.tau_par, q.tau_nn,
                 q.se_resolved ? 1.0 : 0.0});
    }
  }
  return t;
}

Table correlation_theory_table(const Scene&, const std::vector<MethodResult>& results) {
  Table t("correlation_theory",
          {{"method", "", ""},
           {"e", "1", ""},
           {"nu", "1", ""},
           {"r", "sigma", "shell centre"},
           {"parallel", "1", "<c1|| c2||>(r), MD"},
           {"parallel_se", "1", "standard error"},
           {"parallel_theory", "1", "fluctuating hydrodynamics summed over the box's k"},
           {"slope", "1", "d ln C / d ln r, MD (line through shells in [r/1.25, 1.25 r])"},
           {"slope_se", "1", "standard error"},
           {"slope_theory", "1", "same fit through the theory values"}});
  for (const auto& r : results) {
    if (!has_sf(r) || r.correlations.empty()) continue;
    const auto h = hydro_of(r);
    const auto th = box_theory(r, h);
    const auto md_bins = bins_of(r, nullptr), th_bins = bins_of(r, &th);
    for (std::size_t i = 0; i < r.correlations.size(); ++i) {
      const auto& c = r.correlations[i];
      const Estimate s = local_slope(md_bins, c.r), st = local_slope(th_bins, c.r);
      t.add_row({std::string(method_name(r.method)), r.point.e, r.point.nu, c.r, c.parallel.value,
                 c.parallel.standard_error, th[i], s.value, s.standard_error, st.value});
    }
  }
  return t;
}

Table structure_summary_table(const Scene&, const std::vector<MethodResult>& results) {
  Table t("structure_summary",
          {{"method", "", ""},
           {"e", "1", ""},
           {"nu", "1", ""},
           {"T", "m sigma^2/t^2", "measured temperature"},
           {"xi_perp_md", "sigma", "fit S_perp/T - 1 = (k xi)^-2 over k <= 1/sigma"},
           {"xi_perp_md_se", "sigma", "standard error"},
           {"xi_perp_theory", "sigma", "sqrt(2 eta/(n zeta))"},
           {"xi_par_md", "sigma", "same fit of S_par"},
           {"xi_par_md_se", "sigma", "standard error"},
           {"xi_par_theory_fit", "sigma", "same fit through the theory's S_par at the same k"},
           {"xi_par_theory", "sigma", "sqrt(2 D/zeta), the k -> 0 limit"},
           {"k_min", "1/sigma", "2 pi/L"},
           {"S_perp_ratio_kmin", "1", "S_perp(MD)/S_perp(theory) at k_min"},
           {"S_perp_ratio_kmin_se", "1", "standard error"},
           {"S_par_ratio_kmin", "1", "S_par(MD)/S_par(theory) at k_min"},
           {"S_par_ratio_kmin_se", "1", "standard error"},
           {"slope_md_r5", "1", "d ln C/d ln r at r = 5 sigma, MD"},
           {"slope_md_r5_se", "1", "standard error"},
           {"slope_theory_r5", "1", "same, box theory"},
           {"slope_md_r15", "1", "d ln C/d ln r at r = 15 sigma, MD"},
           {"slope_md_r15_se", "1", "standard error"},
           {"slope_theory_r15", "1", "same, box theory"},
           {"sf_seconds", "s", "wall seconds spent on the structure factors"},
           {"run_seconds", "s", "wall seconds of the whole MD task"}});
  for (const auto& r : results) {
    if (!has_sf(r)) continue;
    const auto h = hydro_of(r);
    const double T = h.temperature();
    std::vector<double> par_theory;
    for (const auto& q : r.structure_factors) par_theory.push_back(h.s_par(q.k));
    const Estimate xp = fit_xi(r.structure_factors, T, true, nullptr);
    const Estimate xl = fit_xi(r.structure_factors, T, false, nullptr);
    const Estimate xlt = fit_xi(r.structure_factors, T, false, &par_theory);
    const auto& q0 = r.structure_factors.front();
    const double tp = h.s_perp(q0.k), tl = par_theory.front();
    Estimate s5{nan, nan, 0}, s15 = s5, t5 = s5, t15 = s5;
    if (!r.correlations.empty()) {
      const auto th = box_theory(r, h);
      const auto md_bins = bins_of(r, nullptr), th_bins = bins_of(r, &th);
      s5 = local_slope(md_bins, 5.0), s15 = local_slope(md_bins, 15.0);
      t5 = local_slope(th_bins, 5.0), t15 = local_slope(th_bins, 15.0);
    }
    t.add_row({std::string(method_name(r.method)),
               r.point.e,
               r.point.nu,
               T,
               xp.value,
               xp.standard_error,
               h.xi_perp(),
               xl.value,
               xl.standard_error,
               xlt.value,
               h.xi_par(),
               q0.k,
               q0.s_perp.value / tp,
               q0.s_perp.standard_error / tp,
               q0.s_par.value / tl,
               q0.s_par.standard_error / tl,
               s5.value,
               s5.standard_error,
               t5.value,
               s15.value,
               s15.standard_error,
               t15.value,
               r.structure_factor_seconds,
               r.seconds});
  }
  return t;
}

}  // namespace granular::compare
