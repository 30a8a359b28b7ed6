// hydro_fields.csv: the hydrodynamic fields of MD snapshots on m^3 cells and
// the split of a2 into local and field parts (compare/stats/fields.hpp;
// docs/physics.md, "Hydrodynamic fields versus local molecular chaos").
#include <string>
#include <vector>

#include "granular/compare/analysis/tables.hpp"

namespace granular::compare {

namespace {
struct FieldColumn {
  const char* name;
  Estimate HydroFieldsRow::*member;
  const char* description;
};
const std::vector<FieldColumn> field_columns = {
    {"a2_global", &HydroFieldsRow::a2_global, "a2 about the global mean velocity and T (finite-N corrected)"},
    {"a2_local", &HydroFieldsRow::a2_local,
     "<T_c^2 a2_c>/<T_c^2>: velocities about their cell's U_c and T_c"},
    {"a2_temperature", &HydroFieldsRow::a2_temperature, "Var(T_c)/<T_c>^2: the temperature field"},
    {"a2_flow", &HydroFieldsRow::a2_flow, "(<|U_c-U|^4> - 15 K^2)/(15 T^2): the flow field"},
    {"a2_coupling", &HydroFieldsRow::a2_coupling,
     "the rest: a2_global = local + temperature + flow + coupling"},
    {"var_T_over_T2", &HydroFieldsRow::var_T_over_T2,
     "Var(T_c)/<T_c>^2, particle-weighted, finite-cell corrected"},
    {"var_n_over_n2", &HydroFieldsRow::var_n_over_n2,
     "(Var(n_c) - ideal-gas variance)/<n_c>^2: 0 without clustering"},
    {"flow_energy_over_T", &HydroFieldsRow::flow_energy_over_T, "<|U_c - U|^2>/(3T), finite-cell corrected"},
    {"nu_coll_over_local_enskog", &HydroFieldsRow::nu_coll_over_local_enskog,
     "nu_coll(MD) / <4 sqrt(pi) n_c chi(n_c) sqrt(T_c)>"}};
}  // namespace

Table hydro_fields_table(const Scene& s, const std::vector<MethodResult>& results) {
  std::vector<Column> cols = {{"method", "", ""},
                              {"e", "1", ""},
                              {"nu", "1", ""},
                              {"m", "1", "m^3 cubic cells"},
                              {"ell", "sigma", "cell side L/m"},
                              {"particles_per_cell", "1", "N/m^3"}};
  for (const auto& c : field_columns) {
    cols.push_back({c.name, "1", c.description});
    cols.push_back({std::string(c.name) + "_se", "1",
                    s.replicas >= 2 ? "standard error (between replicas)"
                                    : "standard error (batch means over snapshots)"});
  }
  // With replicas: between, within and their ratio of every quantity, after
  // the columns of one run (which stay as they were).
  if (s.replicas >= 2)
    for (const auto& c : field_columns) add_replica_columns(cols, c.name, "1");
  Table t("hydro_fields", cols);
  for (const auto& r : results)
    for (std::size_t i = 0; i < r.hydro_fields.size(); ++i) {
      const HydroFieldsRow& q = r.hydro_fields[i];
      std::vector<Cell> row = {std::string(method_name(r.method)),
                               r.point.e,
                               r.point.nu,
                               double(q.m),
                               q.ell,
                               q.particles_per_cell};
      for (const auto& c : field_columns) {
        row.push_back((q.*c.member).value);
        row.push_back((q.*c.member).standard_error);
      }
      if (s.replicas >= 2)
        for (const auto& c : field_columns)
          add_replica_cells(row, result_spread(r, [i, &c](const MethodResult& x) {
                              return i < x.hydro_fields.size() ? x.hydro_fields[i].*c.member : Estimate{};
                            }));
      t.add_row(row);
    }
  return t;
}

}  // namespace granular::compare
