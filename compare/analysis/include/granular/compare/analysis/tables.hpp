#pragma once
// The result tables of finished runs (comparison, sonine, distribution,
// correlations, structure factors and their summary, tail, collision
// speeds) and the files a result directory holds (write_outputs).
#include <functional>
#include <string>
#include <vector>

#include "granular/compare/base/table.hpp"
#include "granular/compare/harness/results.hpp"

namespace granular::compare {

struct DecompositionInputs;  // decomposition.hpp

/// The result of method `m` at point `index`, or nullptr: the one look-up of
/// the tables, the decomposition and the reports. find_result also finds a
/// failed task's placeholder (NaN values), so that its row is there;
/// find_finished skips it, for what is computed from the values.
const MethodResult* find_result(const std::vector<MethodResult>& results, Method m, std::size_t index);
const MethodResult* find_finished(const std::vector<MethodResult>& results, Method m, std::size_t index);

/// The comparison table: one row per (e, nu). With a decomposition
/// (decomposition.hpp: md and theory-hs in the scene) its columns too, with
/// the finite-size fits and the discrete-forcing theory of `in`; without
/// `in`, those two are empty.
Table comparison_table(const Scene& s, const std::vector<MethodResult>& results);
Table comparison_table(const Scene& s, const std::vector<MethodResult>& results,
                       const DecompositionInputs& in);
/// a_2..a_K of every method, one row per (method, e, nu).
Table sonine_table(const Scene& s, const std::vector<MethodResult>& results);
/// g(c) per bin, one row per (method, e, nu, bin); empty if no distribution.
Table distribution_table(const Scene& s, const std::vector<MethodResult>& results);
/// Correlations per shell, one row per (method, e, nu, shell); empty unless measured.
Table correlation_table(const Scene& s, const std::vector<MethodResult>& results);
/// structure_factors.csv: MD shells with the fluctuating-hydrodynamics theory at
/// the measured T and a2 (compare/analysis/src/structure_factor_tables.cpp).
Table structure_factor_table(const Scene& s, const std::vector<MethodResult>& results);
/// correlation_theory.csv: <c1|| c2||>(r) and its local slope, MD and box theory.
Table correlation_theory_table(const Scene& s, const std::vector<MethodResult>& results);
/// structure_summary.csv: per point, fitted and theoretical correlation lengths,
/// MD/theory at the smallest k, local slopes at r = 5 and 15 sigma, and the
/// power-law exponent over a fixed range, MD against the box theory.
Table structure_summary_table(const Scene& s, const std::vector<MethodResult>& results);
/// One row of structure_summary.csv: MD at one point against linear
/// fluctuating hydrodynamics at its measured T and a2, in the same box
/// (docs/physics.md, "Fluctuating hydrodynamics"). Theory values carry no SE.
struct StructureSummary {
  Method method{};
  Point point;
  double T = 0;
  Estimate xi_perp;  ///< fit of S_perp/T - 1 = (k xi)^-2 over k <= 1/sigma
  double xi_perp_theory = 0;
  Estimate xi_par;                               ///< same fit of S_par
  double xi_par_theory_fit = 0;                  ///< same fit through the theory's S_par
  double xi_par_theory = 0;                      ///< the k -> 0 limit sqrt(2 D/zeta)
  double k_min = 0;                              ///< 2 pi/L
  Estimate s_perp_ratio_kmin, s_par_ratio_kmin;  ///< MD/theory at k_min
  double s_perp_tau_kmin = 1;    ///< autocorrelation time of S_perp(k_min) [snapshot intervals]
  bool se_resolved_kmin = true;  ///< the batches resolve that time (StructureFactorRow::se_resolved)
  Estimate slope_r5, slope_r15;  ///< d ln C/d ln r, MD (NaN without correlations)
  double slope_theory_r5 = 0, slope_theory_r15 = 0;
  /// C(r) ~ r^-alpha fitted over 2-10 and 2-20 sigma (compare::fit_power_law),
  /// MD and the box theory through the same shells with the same weights:
  /// the reference study's "1 + delta". The MD SE treats shells as independent.
  Estimate exponent_2_10, exponent_2_20;
  double exponent_theory_2_10 = 0, exponent_theory_2_20 = 0;
  double sf_seconds = 0, run_seconds = 0;
  /// With replicas (MethodResult::replica_runs): each replica's own summary;
  /// then the fitted estimates above are the mean of the replicas' fits with
  /// the between-replica SE.
  std::vector<StructureSummary> replica_summaries;
};
/// The rows of structure_summary_table, for reports.
std::vector<StructureSummary> structure_summaries(const std::vector<MethodResult>& results);
/// tail_fit.csv: per simulation, point and window, the fits of the tail
/// against theory (tail_fit_columns); empty unless the scene wants "tail".
Table tail_fit_table(const Scene& s, const std::vector<MethodResult>& results);
/// tail_bins.csv: the counts per bin of every tail histogram (tail_table).
Table tail_bin_table(const Scene& s, const std::vector<MethodResult>& results);
/// Normal relative speed at collision per bin against molecular chaos, one
/// row per (method, e, nu, bin); empty unless measured.
Table collision_speed_table(const Scene& s, const std::vector<MethodResult>& results);

/// hydro_fields.csv: one row per (method, e, nu, m) of the observable
/// hydro_fields (MD): the split of a2 and the fields (fields_tables.cpp).
Table hydro_fields_table(const Scene& s, const std::vector<MethodResult>& results);
/// Replicas (scene.replicas >= 2): the columns NAME_se_between, NAME_se_within
/// and NAME_se_ratio of one observable, and their cells (results.hpp,
/// ReplicaSpread). Tables add them only with replicas, so that the tables of
/// one run keep their columns.
void add_replica_columns(std::vector<Column>& cols, const std::string& name, const std::string& unit);
void add_replica_cells(std::vector<Cell>& row, const ReplicaSpread& sp);
/// The spread of get(.) over a combined result's replica_runs (one run: between NaN, within its SE;
/// theory: NaN).
ReplicaSpread result_spread(const MethodResult& r, const std::function<Estimate(const MethodResult&)>& get);

/// Writes DIR/comparison.csv, DIR/sonine.csv, DIR/distribution.csv (if any),
/// DIR/tail_fit.csv and DIR/tail_bins.csv (if any tail was measured),
/// DIR/hydro_fields.csv (if the fields were measured),
/// and DIR/run.json (scene, seeds, version, machine, timings), atomically.
/// `in`: the decomposition's inputs (comparison_table).
void write_outputs(const Scene& s, const std::vector<MethodResult>& results, const std::string& dir,
                   const DecompositionInputs& in);

}  // namespace granular::compare
