// The hydro_fields table and report section (issue 30, items 3-4): one row per
// (method, e, nu, m), and the verdict on local molecular chaos at the smallest
// ell: MD's local a2 within 3 SE of DSMC(matched) or not.
#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "granular/compare/analysis/tables.hpp"
#include "report_format.hpp"

using namespace granular;
using Catch::Matchers::Contains;

namespace {
compare::MethodResult md_at(std::size_t index, double e, double local_at_m4) {
  compare::MethodResult r;
  r.method = compare::Method::Md;
  r.point = {index, e, 0.2};
  for (int m : {1, 2, 4}) {
    compare::HydroFieldsRow q;
    q.m = m;
    q.ell = 40.0 / m;
    q.particles_per_cell = 64000.0 / (m * m * m);
    q.a2_global = {0.04, 0.001, 20};
    q.a2_local = {m == 4 ? local_at_m4 : 0.04, 0.001, 20};
    q.nu_coll_over_local_enskog = {1.5, 0.01, 20};
    r.hydro_fields.push_back(q);
  }
  return r;
}
compare::MethodResult dsmc_at(std::size_t index, double e) {
  compare::MethodResult r;
  r.method = compare::Method::DsmcMatched;
  r.point = {index, e, 0.2};
  r.a = {{0.025, 0.001, 20}};
  return r;
}
}  // namespace

TEST_CASE("hydro_fields: table rows and the verdict on local chaos", "[analysis][fields]") {
  // Point 0: local a2 at ell = 10 is 0.027, 1.4 combined SE from DSMC's 0.025: holds.
  // Point 1: local a2 0.035, 7.1 SE away: violated.
  const std::vector<compare::MethodResult> rs = {md_at(0, 0.1, 0.027), dsmc_at(0, 0.1), md_at(1, 0.5, 0.035),
                                                 dsmc_at(1, 0.5)};
  const compare::Scene s;
  const auto t = compare::hydro_fields_table(s, rs);
  CHECK(t.rows().size() == 6);
  const std::string csv = t.to_csv();
  CHECK_THAT(csv, Contains("method,e,nu,m,ell,particles_per_cell,a2_global,a2_global_se,a2_local,a2_local_se,"
                           "a2_temperature,a2_temperature_se,a2_flow,a2_flow_se,a2_coupling,a2_coupling_se,"
                           "var_T_over_T2"));
  CHECK_THAT(csv, Contains("nu_coll_over_local_enskog,nu_coll_over_local_enskog_se\n"));
  const std::string md = cli::report::hydro_fields_section(rs);
  CHECK_THAT(md, Contains("| 0.1 | 0.2 | 10 | 1000 |"));
  CHECK_THAT(md, Contains("| 1.41 | 1.5 ± 0.01 | local chaos holds |"));
  CHECK_THAT(md, Contains("| 7.07 | 1.5 ± 0.01 | violated locally |"));
  CHECK_THAT(md, Contains("holds (within 3 SE of DSMC(matched) at the smallest ℓ) at 1 of 2 points"));
  CHECK(cli::report::hydro_fields_section({dsmc_at(0, 0.1)}).empty());
}
