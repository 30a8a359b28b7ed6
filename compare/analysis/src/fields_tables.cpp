// hydro_fields.csv: the hydrodynamic fields of MD snapshots on m^3 cells and
// the split of a2 into local and field parts (compare/stats/fields.hpp;
// docs/physics.md, "Hydrodynamic fields versus local molecular chaos").
#include <string>
#include <vector>

#include "granular/compare/analysis/tables.hpp"

namespace granular::compare {

Table hydro_fields_table(const Scene&, const std::vector<MethodResult>& results) {
  Table t("hydro_fields",
          {{"method", "", ""},
           {"e", "1", ""},
           {"nu", "1", ""},
           {"m", "1", "m^3 cubic cells"},
           {"ell", "sigma", "cell side L/m"},
           {"particles_per_cell", "1", "N/m^3"},
           {"a2_global", "1", "a2 about the global mean velocity and T (finite-N corrected)"},
           {"a2_global_se", "1", "standard error (batch means over snapshots)"},
           {"a2_local", "1", "<T_c^2 a2_c>/<T_c^2>: velocities about their cell's U_c and T_c"},
           {"a2_local_se", "1", "standard error"},
           {"a2_temperature", "1", "Var(T_c)/<T_c>^2: the temperature field"},
           {"a2_temperature_se", "1", "standard error"},
           {"a2_flow", "1", "(<|U_c-U|^4> - 15 K^2)/(15 T^2): the flow field"},
           {"a2_flow_se", "1", "standard error"},
           {"a2_coupling", "1", "the rest: a2_global = local + temperature + flow + coupling"},
           {"a2_coupling_se", "1", "standard error"},
           {"var_T_over_T2", "1", "Var(T_c)/<T_c>^2, particle-weighted, finite-cell corrected"},
           {"var_T_over_T2_se", "1", "standard error"},
           {"var_n_over_n2", "1", "(Var(n_c) - ideal-gas variance)/<n_c>^2: 0 without clustering"},
           {"var_n_over_n2_se", "1", "standard error"},
           {"flow_energy_over_T", "1", "<|U_c - U|^2>/(3T), finite-cell corrected"},
           {"flow_energy_over_T_se", "1", "standard error"},
           {"nu_coll_over_local_enskog", "1", "nu_coll(MD) / <4 sqrt(pi) n_c chi(n_c) sqrt(T_c)>"},
           {"nu_coll_over_local_enskog_se", "1", "standard error"}});
  for (const auto& r : results)
    for (const auto& q : r.hydro_fields)
      t.add_row({std::string(method_name(r.method)),
                 r.point.e,
                 r.point.nu,
                 double(q.m),
                 q.ell,
                 q.particles_per_cell,
                 q.a2_global.value,
                 q.a2_global.standard_error,
                 q.a2_local.value,
                 q.a2_local.standard_error,
                 q.a2_temperature.value,
                 q.a2_temperature.standard_error,
                 q.a2_flow.value,
                 q.a2_flow.standard_error,
                 q.a2_coupling.value,
                 q.a2_coupling.standard_error,
                 q.var_T_over_T2.value,
                 q.var_T_over_T2.standard_error,
                 q.var_n_over_n2.value,
                 q.var_n_over_n2.standard_error,
                 q.flow_energy_over_T.value,
                 q.flow_energy_over_T.standard_error,
                 q.nu_coll_over_local_enskog.value,
                 q.nu_coll_over_local_enskog.standard_error});
  return t;
}

}  // namespace granular::compare
