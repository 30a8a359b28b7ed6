// The hydrodynamic-fields section of the `granular reproduce` report (issue
// 30): per point, MD's a2 split into the local part and the field parts on
// cells of side ell (compare/stats/fields.hpp; docs/physics.md, "Hydrodynamic
// fields versus local molecular chaos"), and the verdict on local molecular
// chaos: at the smallest ell measured, is MD's local a2 within 3 SE of
// DSMC(matched)'s a2? The homogeneous DSMC has no space, so all of its a2 is
// local at every ell.
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "granular/compare/analysis/decomposition.hpp"
#include "report_format.hpp"

namespace granular::cli::report {

namespace {
constexpr double verdict_z = 3.0;  // standard errors within which local chaos holds
}

std::string hydro_fields_section(const std::vector<compare::MethodResult>& rs) {
  std::ostringstream md, trend;
  int points = 0, holds = 0, compared = 0;
  md << "Hydrodynamic fields of MD on m³ cells of side ℓ (`hydro_fields.csv`): a2 = local + temperature + "
        "flow + coupling, corrected for finite cells. chaos = a2(MD) − a2(DSMC(matched)) splits into "
        "fields = a2(MD) − a2_local(MD) (SE between replicas; none for one run, whose two terms share the "
        "snapshots) and local = a2_local(MD) − a2(DSMC(matched)) (SEs in quadrature), at the smallest ℓ of "
        "the scene's grids. Verdict: local molecular chaos holds where |local| ≤ 3 SE. The local part "
        "assumes that the velocities within a cell are independent draws (docs/physics.md): where they "
        "are not, the apparent temperature field is offset by a negative coupling, which a mixture of "
        "locally chaotic cells cannot give.\n\n"
        "| e | nu | ℓ [σ] | particles/cell | a2 MD | a2_local MD | a2_temperature | a2_flow | a2_coupling | "
        "a2 DSMC(matched) | chaos | fields | local | local/SE | ν_coll/⟨ν_E⟩_ℓ | verdict |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rs) {
    if (r.method != compare::Method::Md || r.hydro_fields.empty()) continue;
    ++points;
    const std::size_t fine = compare::finest_fields_row(r);  // the smallest ell
    const compare::HydroFieldsRow* q = &r.hydro_fields[fine];
    const compare::MethodResult* d = find_result(rs, compare::Method::DsmcMatched, r.point.index);
    std::string dsmc = "–", chaos = "–", local = "–", z_text = "–", verdict = "no DSMC(matched)";
    const compare::Estimate fields = compare::fields_part(r, fine);
    if (d && !d->a.empty()) {
      const compare::Estimate& a = d->a.front();
      const double l = q->a2_local.value - a.value,
                   se = std::hypot(q->a2_local.standard_error, a.standard_error);
      const double c = q->a2_global.value - a.value,
                   cse = std::hypot(q->a2_global.standard_error, a.standard_error);
      dsmc = pm(a);
      chaos = pm({c, cse, 0});
      local = pm({l, se, 0});
      const double z = se > 0 ? l / se : NAN;
      z_text = fmt(z, 3);
      ++compared;
      if (std::abs(z) <= verdict_z) {
        ++holds;
        verdict = "local chaos holds";
      } else {
        verdict = "violated locally";
      }
    }
    md << "| " << fmt(r.point.e) << " | " << fmt(r.point.nu) << " | " << fmt(q->ell, 3) << " | "
       << fmt(q->particles_per_cell, 6) << " | " << pm(q->a2_global) << " | " << pm(q->a2_local) << " | "
       << pm(q->a2_temperature) << " | " << pm(q->a2_flow) << " | " << pm(q->a2_coupling) << " | " << dsmc
       << " | " << chaos << " | "
       << (std::isfinite(fields.standard_error) ? pm(fields) : fmt(fields.value, 3)) << " | " << local
       << " | " << z_text << " | " << pm(q->nu_coll_over_local_enskog) << " | " << verdict << " |\n";
    trend << "- e = " << fmt(r.point.e) << ", nu = " << fmt(r.point.nu) << ": a2_local";
    for (const auto& row : r.hydro_fields)
      trend << " " << pm(row.a2_local) << " (ℓ = " << fmt(row.ell, 3) << ")";
    trend << "; ν_coll/⟨ν_E⟩_ℓ";
    for (const auto& row : r.hydro_fields) trend << " " << fmt(row.nu_coll_over_local_enskog.value, 4);
    trend << "\n";
  }
  if (points == 0) return "";
  md << "\nLocal molecular chaos holds (within 3 SE of DSMC(matched) at the smallest ℓ) at " << holds
     << " of " << compared
     << " points compared. The split depends on ℓ: at ℓ = L (one cell) everything is local; as "
        "ℓ shrinks the field parts take what the cells resolve and a2_local is what remains within cells "
        "of side ℓ, down to the smallest ℓ whose cells still hold ≥ 20 particles. Per point, in the order "
        "of fields.cells:\n\n"
     << trend.str() << "\n";
  return md.str();
}

}  // namespace granular::cli::report
