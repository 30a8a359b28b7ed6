// The structure-factor section of the `granular reproduce` report: MD against
// linear fluctuating hydrodynamics evaluated in the same periodic box at the
// measured T and a2 (docs/physics.md, "Fluctuating hydrodynamics"; mode
// coupling: van Noije, Ernst, Trizac & Pagonabarraga, PRE 59, 4326 (1999)),
// with the numbers of compare::structure_summaries (structure_summary.csv).
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "report_format.hpp"

namespace granular::cli::report {

namespace {

// Standard errors between which a difference counts as resolved.
constexpr double resolved_z = 2.0;

std::string range(double lo, double hi) {
  if (!(lo <= hi)) return "–";
  return span(lo, hi);
}

}  // namespace

std::string structure_factor_section(const std::vector<compare::MethodResult>& rs) {
  const auto rows = compare::structure_summaries(rs);
  if (rows.empty()) return "";
  std::ostringstream md;
  md << "Structure factors against linear fluctuating hydrodynamics in the same box, at the measured T and "
        "a2 (`structure_summary.csv`; per shell: `structure_factors.csv`, `correlation_theory.csv`). ξ from "
        "S/T − 1 = (kξ)⁻² over k ≤ 1/σ; MD/theory at k_min = 2π/L; the local slope d ln C/d ln r at r = 5 "
        "and "
        "15σ; α of C ∝ r^−α fitted over 2–10σ and 2–20σ, MD and the box theory through the same shells with "
        "the same weights (the reference study's 1 + δ). † marks an SE at k_min that the batches do not "
        "resolve (understated; τ in snapshot intervals). The SE of α treats the shells as independent.\n\n"
        "| e | nu | ξ⊥ MD | ξ⊥ theory | ξ∥ MD | ξ∥ theory | S⊥(k_min) MD/theory | S∥(k_min) MD/theory | "
        "slope r = 5, MD | theory | slope r = 15, MD | theory | α 2–10σ, MD | theory | α 2–20σ, MD | theory "
        "|\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  const double inf = std::numeric_limits<double>::infinity();
  double box_lo_10 = inf, box_hi_10 = -inf, box_lo_20 = inf, box_hi_20 = -inf;
  int compared = 0, agree = 0, above = 0, below = 0, measured = 0, unresolved = 0;
  std::ostringstream ratios, misfits;
  for (const auto& m : rows) {
    const std::string dagger = m.se_resolved_kmin ? "" : " † (τ = " + fmt(m.s_perp_tau_kmin, 2) + ")";
    md << "| " << fmt(m.point.e) << " | " << fmt(m.point.nu) << " | " << pm(m.xi_perp) << " | "
       << fmt(m.xi_perp_theory, 3) << " | " << pm(m.xi_par) << " | " << fmt(m.xi_par_theory_fit, 3) << " | "
       << pm(m.s_perp_ratio_kmin) << dagger << " | " << pm(m.s_par_ratio_kmin) << " | " << pm(m.slope_r5)
       << " | " << fmt(m.slope_theory_r5, 3) << " | " << pm(m.slope_r15) << " | "
       << fmt(m.slope_theory_r15, 3) << " | " << pm(m.exponent_2_10) << " | "
       << fmt(m.exponent_theory_2_10, 3) << " | " << pm(m.exponent_2_20) << " | "
       << fmt(m.exponent_theory_2_20, 3) << " |\n";
    const auto& q = m.s_perp_ratio_kmin;
    if (std::isfinite(q.value) && q.standard_error > 0) {
      ++measured;
      if (!m.se_resolved_kmin) ++unresolved;
      if (q.value - 1 > resolved_z * q.standard_error) ++above;
      if (1 - q.value > resolved_z * q.standard_error) ++below;
      ratios << (measured > 1 ? "; " : "") << "e = " << fmt(m.point.e) << ", nu = " << fmt(m.point.nu) << ": "
             << pm(q) << (m.se_resolved_kmin ? "" : " †");
    }
    if (std::isfinite(m.exponent_theory_2_10)) {
      box_lo_10 = std::min(box_lo_10, m.exponent_theory_2_10 - 1);
      box_hi_10 = std::max(box_hi_10, m.exponent_theory_2_10 - 1);
    }
    const auto& a = m.exponent_2_20;
    if (std::isfinite(a.value) && a.standard_error > 0 && std::isfinite(m.exponent_theory_2_20)) {
      ++compared;
      box_lo_20 = std::min(box_lo_20, m.exponent_theory_2_20 - 1);
      box_hi_20 = std::max(box_hi_20, m.exponent_theory_2_20 - 1);
      const double z = (a.value - m.exponent_theory_2_20) / a.standard_error;
      if (std::abs(z) <= resolved_z)
        ++agree;
      else
        misfits << (compared - agree > 1 ? "; " : "") << "e = " << fmt(m.point.e)
                << ", nu = " << fmt(m.point.nu) << ": δ(MD) = " << pm(a.value - 1, a.standard_error, 3)
                << " against " << fmt(m.exponent_theory_2_20 - 1, 3) << " (" << fmt(z, 2) << " SE)";
    }
  }
  md << "\n**Renormalisation at the smallest k.** Mode coupling predicts S⊥(k → 0) above the mean-field "
        "(linear) value. Measured S⊥(k_min)/theory: "
     << ratios.str() << ". Above 1 by more than " << fmt(resolved_z) << " SE at " << above << " of "
     << measured << " points, below 1 at " << below
     << (unresolved > 0 ? " († " + std::to_string(unresolved) + " of them with an understated SE)"
                        : std::string())
     << ".\n\n";
  if (compared == 0)
    md << "**Verdict on δ.** No point has a fit of α over 2–20σ (it needs a box of L ≥ 40σ and enough "
          "resolved shells): no verdict on δ at this scale.\n\n";
  if (compared > 0) {
    md << "**Verdict on δ.** Fitted over 2–20σ, the box theory alone (an r⁻¹ law in infinite space) gives δ "
          "= "
       << range(box_lo_20, box_hi_20) << ", and over 2–10σ δ = " << range(box_lo_10, box_hi_10)
       << ": the finite periodic box and the end of the fit range make δ > 0 by themselves. MD's α over "
          "2–20σ is within "
       << fmt(resolved_z) << " SE of the box theory's at " << agree << " of " << compared << " points";
    if (agree < compared) md << "; it differs at " << misfits.str();
    md << ". Where they agree, the reference study's δ = 0.2–0.3 is the box and the fit range, not new "
          "physics; where they differ, MD departs from linear fluctuating hydrodynamics.\n\n";
  }
  return md.str();
}

}  // namespace granular::cli::report
