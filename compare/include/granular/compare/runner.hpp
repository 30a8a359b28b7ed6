#pragma once
// The comparison runner: a scene's (method, e, nu) tasks, run in parallel,
// each result stored in its own file so that reruns skip finished work and
// shards of one scene can run on different machines and be merged.
#include <csignal>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "granular/compare/base/table.hpp"
#include "granular/compare/scene.hpp"
#include "granular/compare/stats/batch_means.hpp"
#include "granular/compare/stats/collision_stats.hpp"
#include "granular/compare/stats/distribution.hpp"
#include "granular/compare/stats/tail.hpp"

namespace granular::compare {

struct Point {
  std::size_t index = 0;  ///< position in the scene's grid (e-major)
  double e = 0;
  double nu = 0;
};

/// All grid points, e-major: index = i_e * nu.size() + i_nu.
std::vector<Point> scene_points(const Scene& s);

/// Shard i of n (1-based): the points whose index % n == i - 1. The split is
/// deterministic and seeds do not depend on it (point_seed).
std::vector<Point> shard_points(const std::vector<Point>& points, int i, int n);

/// Parses "I/N" (1 <= I <= N); throws UsageError.
std::pair<int, int> parse_shard(const std::string& text);

struct Task {
  Method method{};
  Point point;
};
std::vector<Task> scene_tasks(const Scene& s, const std::vector<Point>& points);

/// What molecular chaos predicts directly, measured in MD (scene observable
/// "correlations"; docs/physics.md items 6, 7 and "Beyond the reference").
struct ChaosSummary {
  bool measured = false;
  Estimate pre_first_shell;   ///< approaching-pair <c1|| c2||> in the first shell (r = 1.053)
  Estimate post_first_shell;  ///< separating pairs, same shell
  Estimate pre_contact;       ///< approaching pairs, degree-5 least squares over 1 < r < 2 at r = 1
  Estimate post_contact;      ///< separating pairs, same
  double decay_exponent = 0;  ///< C(r) ~ r^{-alpha}
  double decay_exponent_se = 0;
  double fit_from = 0, fit_to = 0;  ///< range of the power-law fit [sigma]
  Estimate g_contact;               ///< g(r) extrapolated to r = 1 (degree 5 over 1 < r < 2)
  double chi = 0;                   ///< Carnahan-Starling chi(nu)
  Estimate mean_normal_speed;       ///< <|g.n|> / (2 sqrt(T)) at collision
  /// Molecular chaos with the measured a2: (sqrt(pi)/2)/(1 - a2/16) (collision_stats.hpp).
  double mean_normal_speed_chaos = 0;
  /// Molecular chaos for the measured f (random pairs of the snapshots, collision_stats.hpp).
  Estimate mean_normal_speed_reference;
};

/// One shell of the correlation tables.
struct CorrelationRow {
  double r;  ///< shell centre [sigma]
  Estimate parallel, approaching, separating, g;
};

/// One shell of the structure factors (compare/structure_factors.hpp).
struct StructureFactorRow {
  double k = 0;  ///< [1/sigma]
  int vectors = 0;
  Estimate s_perp, s_par, s_nn;
  double tau_perp = 1, tau_par = 1, tau_nn = 1;  ///< autocorrelation times [snapshot intervals]
  bool se_resolved = true;                       ///< StructureFactorShell::se_resolved
};

/// The high-energy tail of one run (scene observable "tail"; compare/tail.hpp):
/// the batch histograms and the fits in the default windows. MD and DSMC feed
/// it from every snapshot; DSMC adds the snapshots of dsmc.tail_samples.
struct TailResult {
  bool measured = false;
  double c0 = tail_c0, ratio = tail_ratio, c_max = tail_c_max;  ///< binning (TailHistogram)
  std::vector<std::vector<std::uint64_t>> counts;               ///< per batch, per bin
  std::vector<std::uint64_t> overflow;                          ///< per batch
  std::uint64_t snapshots = 0;                                  ///< snapshots in the histogram
  std::uint64_t extra_snapshots = 0;  ///< of them taken for the tail only (dsmc.tail_samples)
  double extra_interval = 0;          ///< their spacing [reference collision times]
  double kappa = 0;                   ///< prefactor exponent held in the A_asym fits (theory/tail.hpp)
  std::vector<TailWindowFit> fits;    ///< one per window of default_tail_windows
  /// The batches as histograms (from c0, ratio, c_max and the counts).
  std::vector<TailHistogram> histograms() const;
  TailHistogram total() const;
};
/// Hard-sphere majorant kappa (g_max = kappa sqrt(2T)) of DSMC in scenes that
/// want the tail, as `granular tail` (run_dsmc.cpp says why).
inline constexpr double dsmc_tail_majorant = 12.0;
/// The tail of a sampler's batches: histograms, fits (kappa of theory at e).
TailResult tail_result(const TailSampler& sampler, double e);

/// The result of one method at one point.
struct MethodResult {
  Method method{};
  Point point;
  std::uint64_t seed = 0;
  std::uint64_t particles = 0;   ///< 0 for theory
  Estimate temperature;          ///< T [m sigma^2/t^2]
  Estimate collision_frequency;  ///< nu_coll per particle [1/t]
  double enskog_frequency = 0;   ///< Enskog nu_coll at the measured T and a2 [1/t]
  std::vector<Estimate> a;       ///< a_2..a_K (element k-2); theory: standard_error 0
  std::uint64_t collisions = 0;
  double seconds = 0;                                 ///< wall-clock seconds of this task
  std::vector<DistributionBin> distribution;          ///< when the scene asks for it
  ChaosSummary chaos;                                 ///< MD with the "correlations" observable
  std::vector<CorrelationRow> correlations;           ///< same; approaching/separating/g only for r < 2
  std::vector<CollisionBin> collision_speeds;         ///< same: normal relative speed at collision
  std::vector<StructureFactorRow> structure_factors;  ///< MD with the "structure_factors" observable
  double structure_factor_seconds = 0;                ///< wall seconds spent on them
  TailResult tail;                                    ///< with the "tail" observable (MD and DSMC)
  std::string note;     ///< e.g. the solver or scheme used; the error when failed
  std::string version;  ///< version of the program that computed it (git describe)
  bool failed = false;  ///< the task threw (RunOptions::keep_going)
};

/// Runs one task (builds only the engine that task needs).
MethodResult run_task(const Scene& s, const Task& t);

/// JSON of a result, including the settings fingerprint of its method.
std::string result_to_json(const Scene& s, const MethodResult& r);
/// Parses a result file; returns false if its fingerprint differs from the
/// scene's current settings for that method (the result is stale).
/// Also false (damaged, recomputed) when the checksum does not match the
/// content or a list is short.
bool result_from_json(const Scene& s, const std::string& json, MethodResult& r);
/// The same, and false unless the file's method, point and seed are the task's.
bool result_from_json(const Scene& s, const Task& t, const std::string& json, MethodResult& r);
/// File name of a task's result inside DIR/points/.
std::string result_file_name(const Task& t);

/// JSON description of the resolved scene (every key's value).
std::string scene_to_json(const Scene& s);

/// Stop requests (SIGINT/SIGTERM): install_stop_handlers() makes both set a
/// flag; run_tasks starts no new task once it is set, engines that can stop
/// mid-run (MD) return early, unfinished tasks write nothing, and run_tasks
/// throws Interrupted after the running tasks have ended.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
void install_stop_handlers();
/// The flag itself (for engines that poll it); non-zero once a stop was asked.
const volatile std::sig_atomic_t* stop_flag();
bool stop_requested();
/// True once SIGINT or SIGTERM set the flag (request_stop() alone does not).
bool stop_signalled();
/// Sets the flag as a signal would (e.g. when a collision limit is reached).
void request_stop() noexcept;
/// The same handlers for the length of one command (cli::dispatch wraps every
/// command in one): the flag is cleared on entry and the previous handlers come
/// back on exit.
class StopSignalScope {
 public:
  StopSignalScope();
  ~StopSignalScope();
  StopSignalScope(const StopSignalScope&) = delete;
  StopSignalScope& operator=(const StopSignalScope&) = delete;
};

struct RunOptions {
  std::string out_dir;  ///< "" = keep nothing on disk
  int jobs = 1;
  bool progress = false;  ///< progress and ETA lines on stderr
  /// false: the first failed task makes run_tasks throw (after the others
  /// ended). true: a failed task gives a result with NaN values and
  /// `failed` set (nothing stored, so a rerun tries it again).
  bool keep_going = false;
};

/// Throws UsageError naming the task when an engine refuses its parameters.
void validate_tasks(const Scene& s, const std::vector<Task>& tasks);
/// Runs the tasks (skipping those with a valid result file in out_dir/points),
/// `jobs` at a time, and returns all results in task order.
std::vector<MethodResult> run_tasks(const Scene& s, const std::vector<Task>& tasks, const RunOptions& o);

/// Loads every result of the scene's tasks from the given directories;
/// throws UsageError listing what is missing, or naming both files when two
/// directories hold different values for the same task.
std::vector<MethodResult> load_results(const Scene& s, const std::vector<Task>& tasks,
                                       const std::vector<std::string>& dirs);

struct DecompositionInputs;  // decomposition.hpp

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
/// the measured T and a2 (compare/src/structure_factor_tables.cpp).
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

/// A result with NaN values, `failed` set and the given note, for a task
/// that failed or has not run.
MethodResult placeholder_result(const Scene& s, const Task& t, const std::string& note);
/// The results stored in DIR/points for the tasks; a task without a current
/// result file gets a placeholder_result ("not run: ..."). Runs nothing.
std::vector<MethodResult> available_results(const Scene& s, const std::vector<Task>& tasks,
                                            const std::string& dir);

/// Writes DIR/comparison.csv, DIR/sonine.csv, DIR/distribution.csv (if any),
/// DIR/tail_fit.csv and DIR/tail_bins.csv (if any tail was measured),
/// and DIR/run.json (scene, seeds, version, machine, timings), atomically.
/// `in`: the decomposition's inputs (comparison_table).
void write_outputs(const Scene& s, const std::vector<MethodResult>& results, const std::string& dir,
                   const DecompositionInputs& in);

}  // namespace granular::compare
