#pragma once
// The decomposition of MD - theory at one (e, nu) point into its causes
// (docs/physics.md, "Decomposition of MD - theory"), in a2:
//
//   MD - theory(K) = chaos + forcing - sonine
//   chaos          = finite_size + chaos_inf          (where finite size is measured)
//
//   sonine      = theory(K) - DSMC(exact)            Sonine truncation   (theory-hs - dsmc-hs)
//   forcing     = DSMC(scheme, R) - DSMC(exact)      forcing bias        (dsmc-matched - dsmc-hs)
//   chaos       = MD(scheme, R) - DSMC(scheme, R)    molecular chaos     (md - dsmc-matched)
//   finite_size = MD(N) - MD(N = inf)                from data/finite_size.csv (finite_size.hpp)
//   chaos_inf   = MD(N = inf) - DSMC(scheme, R)      molecular chaos without the finite-size part
//
// and, in a scene with the observable hydro_fields, on its finest grid (cell
// side ell; docs/physics.md, "Hydrodynamic fields versus local molecular chaos"):
//
//   chaos       = chaos_fields + chaos_local
//   chaos_fields = MD - MD_local(ell)                the hydrodynamic fields resolved at ell
//   chaos_local  = MD_local(ell) - DSMC(scheme, R)   what remains within cells of side ell
//
// and beside the measured forcing bias the discrete-forcing theory's own
// a2_theory(scheme, R) - a2_theory(white noise) (theory/discrete_forcing.hpp).
// A part whose method is absent from the scene, failed or not run is NaN
// (an empty cell in the tables).
#include <map>
#include <vector>

#include "granular/compare/analysis/finite_size.hpp"
#include "granular/compare/harness/results.hpp"

namespace granular::compare {

/// What the decomposition needs besides the runs' results.
struct DecompositionInputs {
  std::vector<FiniteSizeFit> finite_size;  ///< rows of data/finite_size.csv (may be empty)
  /// Discrete-forcing theory a2(scheme, R) - a2(white) at the scene's MD
  /// forcing, by e (it does not depend on nu); a missing e: not computed.
  std::map<double, double> forcing_bias_theory;
};

/// a2(scheme, R) - a2(white) of the moment equations at the scene's theory
/// order for the forcing of the scene's MD: pairs (Forcing::Pairs, steady
/// state) or sync with every particle kicked (Forcing::Synchronous, cycle
/// average of the periodic orbit). NaN for sync with md.kicked_particles set
/// (not covered by the theory) and when the theory has no solution (e = 1).
double forcing_bias_theory(const Scene& s, double e);

/// The inputs for a scene: the given fits, and the theory's forcing bias at
/// every e of the scene when it has a decomposition (none otherwise).
DecompositionInputs decomposition_inputs(const Scene& s, std::vector<FiniteSizeFit> finite_size);

/// The same with the fits of `finite_size_file`, or when it is "" of
/// default_finite_size_file() if that exists (none if not). Throws
/// FiniteSizeError for a given file that is missing or malformed.
DecompositionInputs decomposition_inputs(const Scene& s, const std::string& finite_size_file);

/// "pairs" or "sync": md.kick_scheme, as data/finite_size.csv names it.
const char* md_kick_scheme(const Scene& s);

/// True when the scene has an MD - theory to decompose (md and theory-hs).
bool has_decomposition(const Scene& s);

struct Decomposition {
  Estimate md_minus_theory;    ///< a2(md) - a2(theory-hs); SE of md
  Estimate sonine_truncation;  ///< a2(theory-hs) - a2(dsmc-hs); SE of dsmc-hs
  Estimate forcing_bias;       ///< a2(dsmc-matched) - a2(dsmc-hs); SEs in quadrature
  double forcing_bias_theory = 0;
  Estimate chaos;        ///< a2(md) - a2(dsmc-matched); SEs in quadrature
  Estimate finite_size;  ///< slope x(N) of the matching fit; NaN when not measured
  Estimate chaos_inf;    ///< chaos - finite_size; SEs of md, dsmc-matched and the fit in quadrature
  bool finite_size_measured = false;
  /// hydro_fields: the split of chaos on the finest grid (NaN without it).
  /// chaos_fields has an SE only with replicas (between them): its two terms
  /// come from the same snapshots; chaos_local's SEs are in quadrature.
  Estimate chaos_fields;
  Estimate chaos_local;
  double fields_ell = 0;  ///< cell side of that grid [sigma]; NaN without it
};

/// The row of an MD result's hydro_fields with the finest grid (largest m,
/// smallest ell), where chaos is split and the verdict read; 0 if it has none.
std::size_t finest_fields_row(const MethodResult& md);

/// The fields part of chaos on grid `row` of an MD result, a2 - a2_local:
/// its value, and with replicas (M >= 2) its SE from the scatter of the
/// replicas' own differences (NaN for one run: the two terms share the
/// snapshots).
Estimate fields_part(const MethodResult& md, std::size_t row);

/// The parts at one point of the scene's grid.
Decomposition decompose(const Scene& s, const Point& p, const std::vector<MethodResult>& results,
                        const DecompositionInputs& in);

/// How the kick scheme moves MD and DSMC at one point: protocol a against
/// protocol b (the same (e, nu) under two kick schemes, e.g. pairs against
/// sync; docs/physics.md, "Decomposition of MD - theory", "Do forcing and
/// chaos add?"):
///   md     = a2(md, a) - a2(md, b)
///   dsmc   = a2(dsmc-matched, a) - a2(dsmc-matched, b)  (= forcing(a) - forcing(b))
///   excess = md - dsmc                                    (= chaos(a) - chaos(b))
/// The excess is zero when the forcing bias measured in DSMC adds to the
/// molecular-chaos failure in MD. SEs in quadrature: the two protocols' runs
/// are independent (other kicks; with equal seeds they decorrelate in the
/// transient). NaN where a method is absent, failed or not run.
struct SchemeContrast {
  Estimate md;
  Estimate dsmc;
  Estimate excess;
};
SchemeContrast scheme_contrast(const Scene& a, const std::vector<MethodResult>& results_a, const Point& pa,
                               const Scene& b, const std::vector<MethodResult>& results_b, const Point& pb);
/// A part's cell: the number, or an empty cell when it is not available
/// (NaN: a method absent, failed or not run, a fit not matching).
Cell part_cell(double x);

/// The comparison.csv columns of the decomposition (md_minus_dsmc_matched
/// itself is the chaos part and stays where it is), and one row's cells.
std::vector<Column> decomposition_columns(const Scene& s);
void append_decomposition_cells(std::vector<Cell>& row, const Scene& s, const Decomposition& d);

/// The "decomposition" table that granular compare prints: one row per
/// point, every part as "value ± SE", "not measured" for a finite size
/// without a matching fit.
Table decomposition_table(const Scene& s, const std::vector<MethodResult>& results,
                          const DecompositionInputs& in);

/// One line stating the identity the columns satisfy.
const char* decomposition_identity();

}  // namespace granular::compare
