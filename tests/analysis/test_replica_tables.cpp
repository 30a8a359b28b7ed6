// The result tables of replicas (issue 31, items 1 and 3): the columns
// *_se_between, *_se_within and *_se_ratio appear with scene.replicas >= 2
// only; their numbers are those of the replicas' own results; the fitted
// structure of replicas is the mean of the replicas' fits; the decomposition
// uses the between-replica SE.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "granular/compare/analysis/decomposition.hpp"
#include "granular/compare/analysis/tables.hpp"
#include "granular/compare/harness/runner.hpp"
#include "report_format.hpp"

using namespace granular::compare;
using Catch::Matchers::Contains;

namespace {
// Small MD with every fitted observable, DSMC with the tail, theory for the decomposition.
Scene scene(int replicas) {
  return parse_scene(
      "[scene]\nmethods = theory-hs, dsmc-hs, md\ne = 0.5\nnu = 0.2\nseed = 11\nreplicas = " +
          std::to_string(replicas) +
          "\nobservables = a_k, correlations, structure_factors, tail\n[sampling]\nsnapshots = 8\ninterval = "
          "2\ntransient = 5\n[dsmc]\nparticles = 500\n[md]\nparticles = 500\n",
      "replica_tables.ini");
}

std::vector<MethodResult> run(const Scene& s) {
  return combine_replicas(s, run_tasks(s, scene_tasks(s, scene_points(s)), {"", 2, false, false}));
}

int column(const Table& t, const std::string& name) {
  for (std::size_t k = 0; k < t.columns().size(); ++k)
    if (t.columns()[k].name == name) return static_cast<int>(k);
  return -1;
}

double number(const Table& t, std::size_t row, const std::string& name) {
  const int k = column(t, name);
  REQUIRE(k >= 0);
  const Cell& c = t.rows().at(row).at(static_cast<std::size_t>(k));
  if (const double* x = std::get_if<double>(&c)) return *x;
  return std::nan("");  // an empty cell
}

std::size_t row_of(const Table& t, const std::string& method) {
  for (std::size_t r = 0; r < t.rows().size(); ++r)
    if (std::get<std::string>(t.rows()[r].at(0)) == method) return r;
  FAIL("no row of " << method);
  return 0;
}

ReplicaSpread spread_of(const std::vector<Estimate>& xs) { return replica_spread(xs); }
}  // namespace

TEST_CASE("One replica: the tables have no replica columns", "[analysis][replicas]") {
  const Scene s = scene(1);
  const auto rs = run(s);
  for (const Table& t : {sonine_table(s, rs), comparison_table(s, rs), structure_summary_table(s, rs),
                         tail_fit_table(s, rs)}) {
    INFO(t.name());
    for (const auto& c : t.columns()) CHECK(c.name.find("_se_between") == std::string::npos);
  }
}

TEST_CASE("Replica columns of sonine and comparison: the replicas' spread", "[analysis][replicas]") {
  const Scene s = scene(2);
  const auto rs = run(s);
  const MethodResult* md = nullptr;
  for (const auto& r : rs)
    if (r.method == Method::Md) md = &r;
  REQUIRE(md);
  REQUIRE(md->replica_runs.size() == 2);
  std::vector<Estimate> a2, T;
  for (const auto& x : md->replica_runs) a2.push_back(x.a.at(0)), T.push_back(x.temperature);
  const ReplicaSpread sa = spread_of(a2), sT = spread_of(T);
  const Table son = sonine_table(s, rs);
  const std::size_t r = row_of(son, "md");
  CHECK(number(son, r, "a2") == sa.mean);
  CHECK(number(son, r, "a2_se") == sa.between);
  CHECK(number(son, r, "a2_se_between") == sa.between);
  CHECK(number(son, r, "a2_se_within") == sa.within);
  CHECK(number(son, r, "a2_se_ratio") == sa.ratio);
  CHECK(number(son, r, "T_se_ratio") == sT.ratio);
  CHECK(std::isnan(number(son, row_of(son, "theory-hs"), "a2_se_between")));  // theory: empty
  // The comparison and its decomposition: md's SE is the between-replica SE.
  const Table cmp = comparison_table(s, rs, decomposition_inputs(s, ""));
  CHECK(number(cmp, 0, "a2_md_se") == sa.between);
  CHECK(number(cmp, 0, "a2_md_se_between") == sa.between);
  CHECK(number(cmp, 0, "a2_md_se_within") == sa.within);
  CHECK(number(cmp, 0, "md_minus_theory_hs_se") == sa.between);
  // MD's contact values (molecular chaos): the mean with the between SE, and its spread.
  REQUIRE(md->chaos.measured);
  std::vector<Estimate> pre;
  for (const auto& x : md->replica_runs) pre.push_back(x.chaos.pre_contact);
  CHECK(number(cmp, 0, "pre_contact") == spread_of(pre).mean);
  CHECK(number(cmp, 0, "pre_contact_se") == spread_of(pre).between);
  CHECK(number(cmp, 0, "pre_contact_se_within") == spread_of(pre).within);
  CHECK(column(cmp, "decay_exponent_se_ratio") >= 0);
}

TEST_CASE("Fitted structure and tail of replicas: mean of fits, their spread", "[analysis][replicas]") {
  const Scene s = scene(2);
  const auto rs = run(s);
  const MethodResult* md = nullptr;
  const MethodResult* dsmc = nullptr;
  for (const auto& r : rs) {
    if (r.method == Method::Md) md = &r;
    if (r.method == Method::DsmcHs) dsmc = &r;
  }
  REQUIRE(md);
  REQUIRE(dsmc);
  // The replicas' own fits, as structure_summaries gives them for one run each.
  const auto own = structure_summaries(md->replica_runs);
  REQUIRE(own.size() == 2);
  std::vector<Estimate> xi, sp;
  for (const auto& m : own) xi.push_back(m.xi_perp), sp.push_back(m.s_par_ratio_kmin);
  const Table t = structure_summary_table(s, rs);
  REQUIRE(t.rows().size() == 1);
  CHECK(number(t, 0, "xi_perp_md") == Approx(spread_of(xi).mean).epsilon(1e-14));
  CHECK(number(t, 0, "xi_perp_md_se") == spread_of(xi).between);
  CHECK(number(t, 0, "xi_perp_md_se_within") == spread_of(xi).within);
  CHECK(number(t, 0, "S_par_ratio_kmin_se_ratio") == spread_of(sp).ratio);
  for (const char* c : {"xi_par_md_se_ratio", "S_perp_ratio_kmin_se_ratio", "exponent_md_2_10_se_ratio"})
    CHECK(column(t, c) >= 0);
  // The tail: the fit of all replicas' batches pooled, A's spread from their own fits.
  const Table tail = tail_fit_table(s, rs);
  const std::size_t r = row_of(tail, "dsmc-hs");
  REQUIRE(dsmc->tail.fits.size() >= 1);
  std::vector<Estimate> A;
  for (const auto& x : dsmc->replica_runs) {
    REQUIRE(x.tail.fits.at(0).free);
    A.push_back({x.tail.fits[0].free->A, x.tail.fits[0].free->A_se, 1});
  }
  CHECK(number(tail, r, "A_se_between") == spread_of(A).between);
  CHECK(number(tail, r, "A_se_within") == spread_of(A).within);
  std::uint64_t snapshots = 0;
  for (const auto& x : dsmc->replica_runs) snapshots += x.tail.snapshots;
  CHECK(dsmc->tail.snapshots == snapshots);
  CHECK(dsmc->tail.counts.size() ==
        dsmc->replica_runs[0].tail.counts.size() + dsmc->replica_runs[1].tail.counts.size());
}

TEST_CASE("The report names the between-replica SE and flags ratios over 1.5", "[analysis][replicas]") {
  const Scene s = scene(2);
  auto rs = run(s);
  const auto section = [&](const std::vector<MethodResult>& results) {
    return granular::cli::report::part_section("replicas", "", s, results, 1.0, 0, "granular compare",
                                               {{}, "figures"});
  };
  const std::string md = section(rs);
  CHECK_THAT(md, Contains("standard errors of the mean over the 2 replicas"));
  CHECK_THAT(md, Contains("1/sqrt(2(M-1)) = 0.71"));
  CHECK_THAT(md, Contains("Between-replica SE / within-run SE"));
  CHECK_THAT(md, Contains("for the fitted structure"));
  // Replicas whose own SEs are ten times too small: every ratio of md's a2 is flagged.
  for (auto& r : rs)
    if (r.method == Method::Md)
      for (auto& x : r.replica_runs)
        x.a.at(0).standard_error =
            1e-3 * std::abs(r.replica_runs[0].a[0].value - r.replica_runs[1].a[0].value);
  CHECK_THAT(section(rs), Contains("(> 1.5)"));
  // One replica: the report of before.
  const Scene one = scene(1);
  const auto r1 = run(one);
  const std::string plain = granular::cli::report::part_section("replicas", "", one, r1, 1.0, 0,
                                                                "granular compare", {{}, "figures"});
  CHECK_THAT(plain, Contains("Errors are standard errors of the mean over snapshots."));
  CHECK_THAT(plain, !Contains("Between-replica"));
}

TEST_CASE("Hydro fields of replicas: each grid's values combined", "[analysis][replicas][fields]") {
  // Each replica's own grids; the combined result holds their mean and the between-replica SE
  // (combine_field), not replica 0's values.
  const Scene s = parse_scene(
      "[scene]\nmethods = md\ne = 0.5\nnu = 0.2\nseed = 5\nreplicas = 2\nobservables = a_k, "
      "hydro_fields\n[fields]\ncells = 1, 2\n[sampling]\nsnapshots = 8\ninterval = 2\ntransient = 5\n"
      "[md]\nparticles = 2000\n",
      "replica_fields.ini");
  const auto rs = run(s);
  REQUIRE(rs.size() == 1);
  const MethodResult& md = rs.front();
  REQUIRE(md.replica_runs.size() == 2);
  REQUIRE(md.hydro_fields.size() == 2);
  for (std::size_t i = 0; i < md.hydro_fields.size(); ++i) {
    std::vector<Estimate> local, temperature;
    for (const auto& x : md.replica_runs) {
      REQUIRE(x.hydro_fields.size() == 2);
      local.push_back(x.hydro_fields[i].a2_local);
      temperature.push_back(x.hydro_fields[i].a2_temperature);
    }
    CHECK(md.hydro_fields[i].a2_local.value == Approx(spread_of(local).mean).epsilon(1e-14));
    CHECK(md.hydro_fields[i].a2_local.standard_error == Approx(spread_of(local).between).epsilon(1e-14));
    CHECK(md.hydro_fields[i].a2_temperature.value == Approx(spread_of(temperature).mean).epsilon(1e-14));
  }
}
