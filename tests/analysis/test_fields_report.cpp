// The hydro_fields table and report section (issue 30, items 3-4): one row per
// (method, e, nu, m), and the verdict on local molecular chaos at the smallest
// ell: MD's local a2 within 3 SE of DSMC(matched) or not.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "granular/compare/analysis/decomposition.hpp"
#include "granular/compare/analysis/tables.hpp"
#include "granular/compare/harness/scene.hpp"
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

TEST_CASE("decomposition: chaos = fields + local on the finest grid", "[analysis][fields][decomposition]") {
  // MD a2 0.04, local 0.035 at ell = 10 (m = 4), DSMC(matched) 0.025: chaos 0.015 = 0.005 + 0.010.
  compare::Scene s = compare::parse_scene(
      "[scene]\nmethods = theory-hs, dsmc-hs, dsmc-matched, md\ne = 0.1\nnu = 0.2\n"
      "observables = a_k, hydro_fields\n[md]\nparticles = 64000\n",
      "d.ini");
  compare::MethodResult md = md_at(0, 0.1, 0.035);
  md.a = {{0.04, 0.001, 20}};
  md.particles = 64000;
  std::vector<compare::MethodResult> rs = {md, dsmc_at(0, 0.1)};
  const compare::Point p = compare::scene_points(s).front();
  compare::Decomposition d = compare::decompose(s, p, rs, {});
  CHECK(d.fields_ell == 10);
  CHECK(d.chaos.value == Approx(0.015));
  CHECK(d.chaos_local.value == Approx(0.010));
  CHECK(d.chaos_local.standard_error == Approx(std::hypot(0.001, 0.001)));
  CHECK(d.chaos_fields.value + d.chaos_local.value == Approx(d.chaos.value).epsilon(1e-14));
  CHECK(std::isnan(d.chaos_fields.standard_error));  // one run: both terms from the same snapshots
  // Two replicas whose fields parts are 0.004 and 0.006: SE between them 0.001.
  compare::MethodResult r1 = md, r2 = md;
  r1.a = {{0.039, 0.001, 10}};
  r2.a = {{0.041, 0.001, 10}};
  r1.hydro_fields[2].a2_local.value = 0.035;
  r2.hydro_fields[2].a2_local.value = 0.035;
  rs[0].replica_runs = {r1, r2};
  d = compare::decompose(s, p, rs, {});
  CHECK(d.chaos_fields.standard_error == Approx(0.001));
  // comparison.csv has the columns only for scenes with hydro_fields.
  const auto cols = compare::decomposition_columns(s);
  CHECK(cols.back().name == "chaos_local_se");
  s.observables = {"a_k"};
  CHECK(compare::decomposition_columns(s).back().name == "md_inf_minus_dsmc_matched_se");
}

TEST_CASE("hydro_fields.csv with replicas: SE between, within, ratio", "[analysis][fields][replicas]") {
  // Two replicas with a2_local 0.034 and 0.036 at m = 4 (SE 0.001 each): between = SD/sqrt(2) = 0.001,
  // within = sqrt(2 x 0.001^2)/2 = 0.000707, ratio sqrt(2).
  compare::MethodResult r1 = md_at(0, 0.1, 0.034), r2 = md_at(0, 0.1, 0.036);
  compare::MethodResult c = md_at(0, 0.1, 0.035);
  r1.a = r2.a = c.a = {{0.04, 0.001, 20}};
  c.replica_runs = {r1, r2};
  compare::Scene s;
  s.replicas = 2;
  s.max_order = 2;  // a2 only
  const auto t = compare::hydro_fields_table(s, {c});
  const std::string csv = t.to_csv();
  CHECK_THAT(csv, Contains("nu_coll_over_local_enskog_se,a2_global_se_between,a2_global_se_within,"
                           "a2_global_se_ratio,a2_local_se_between"));
  REQUIRE(t.rows().size() == 3);
  const auto& cols = t.columns();
  std::size_t k = 0;
  while (k < cols.size() && cols[k].name != "a2_local_se_ratio") ++k;
  REQUIRE(k < cols.size());
  CHECK(std::get<double>(t.rows()[2][k]) == Approx(std::sqrt(2.0)).epsilon(1e-12));
  // The report's replica section gives the same ratio on the finest grid.
  const std::string md = cli::report::replica_section(s, {c});
  CHECK_THAT(md, Contains("hydrodynamic fields on each point's finest grid"));
  CHECK_THAT(md, Contains("| md | 0.1 | 0.2 | 10 | 1.4 |"));  // two digits
  // One run: the columns of one run only.
  s.replicas = 1;
  CHECK_THAT(compare::hydro_fields_table(s, {c}).to_csv(), !Contains("_se_between"));
}
