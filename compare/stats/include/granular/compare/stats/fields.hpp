#pragma once
// Coarse-grained hydrodynamic fields of one periodic snapshot and the exact
// split of its global a2 into a local part (velocities relative to their
// cell's flow U_c and temperature T_c) and field parts (temperature field,
// flow field, their coupling). Source: docs/physics.md, "Hydrodynamic fields
// versus local molecular chaos" (the identity, its derivation and the
// finite-cell corrections are in its subsection "The split of a2 on cells").
//
// For each m of a list, the box of side L is cut into m^3 cubic cells of side
// ell = L/m; one O(N) pass per grid (two sweeps: cell means, then central
// moments about them). Weights are particle weights, w_c = n_c / N.
//   raw:       the split of the sample itself; the four parts add up to
//              a2_global to rounding (the identity, tested on random
//              snapshots).
//   corrected: the same parts with the O(1/n_c) bias of sample moments about
//              the cell's own mean removed (unbiased cell estimators of T_c,
//              T_c^2 and <|u|^4> for iid sampling of any isotropic
//              distribution within a cell, of |D|^2 and |D|^4 to O(a2/n_c)
//              for the cell mean's noise); coupling is the
//              remainder, so the corrected parts add up to a2_global too.
// A grid whose cells hold fewer than min_particles_per_cell on average is
// refused (ParameterError naming m and N), never reported as a number.
#include <cstddef>
#include <vector>

#include "granular/compare/stats/batch_means.hpp"
#include "granular/compare/stats/velocity_view.hpp"

namespace granular::compare {

/// Fewest particles per cell, on average, of a grid that is reported.
inline constexpr double fields_min_particles_per_cell = 20.0;

/// The four parts of a2_global (global mean velocity and T): they add up to it.
struct FieldSplit {
  double global = 0, local = 0, temperature = 0, flow = 0, coupling = 0;
};

/// One grid of one snapshot.
struct FieldsGrid {
  int m = 0;
  double ell = 0;                 ///< cell side L/m [sigma]
  double particles_per_cell = 0;  ///< N/m^3
  FieldSplit raw, corrected;
  double temperature = 0;             ///< global T (about the global mean velocity)
  double var_T_over_T2 = 0;           ///< Var_w(T_c)/<T_c>_w^2, corrected (= corrected.temperature)
  double var_n_over_n2 = 0;           ///< (Var(n_c) - multinomial variance)/<n_c>^2: 0 for an ideal gas
  double flow_energy_over_T = 0;      ///< <|U_c - U|^2>_w / (3T), corrected
  double local_enskog_frequency = 0;  ///< <nu_E(n_c, chi(n_c), T_c)>_w, particle-weighted
};

/// Unbiased estimates from n >= 3 iid samples of an isotropic 3D velocity
/// distribution (any shape, not only Gaussian), given s2 = sum |u_i - ubar|^2
/// and s4 = sum |u_i - ubar|^4 about the sample's own mean: t of T (the
/// variance per component), t2 of T^2 and m4 of <|u - U|^4>, so that
/// m4/(15 t2) - 1 estimates a2 with no O(1/n) bias (docs/physics.md, "The
/// split of a2 on cells").
struct UnbiasedMoments {
  double t = 0, t2 = 0, m4 = 0;
};
UnbiasedMoments unbiased_moments(double n, double s2, double s4);

/// Throws core::ParameterError naming "fields.cells", m and N unless m >= 1
/// and N/m^3 >= min_particles_per_cell.
void require_fields_grid(int m, std::size_t n, double min_particles_per_cell = fields_min_particles_per_cell);

/// The finest grid N particles resolve: the largest m with N/m^3 >=
/// min_particles_per_cell (0 when even m = 1 does not).
int finest_fields_grid(std::size_t n, double min_particles_per_cell = fields_min_particles_per_cell);

/// The fields of one snapshot on one grid (positions in any periodic image;
/// box > 0). Checks the grid with require_fields_grid; throws
/// std::invalid_argument for a non-finite position or velocity, sizes that
/// differ, or velocities without thermal spread.
FieldsGrid hydro_fields(const VelocityView& positions, const VelocityView& velocities, double box, int m,
                        double min_particles_per_cell = fields_min_particles_per_cell);

/// Per-snapshot values averaged over snapshots, SE from batch means.
struct FieldsEstimate {
  int m = 0;
  double ell = 0, particles_per_cell = 0;
  Estimate a2_global, a2_local, a2_temperature, a2_flow, a2_coupling;  ///< corrected parts
  Estimate var_T_over_T2, var_n_over_n2, flow_energy_over_T, local_enskog_frequency;
};

class HydroFieldsAccumulator {
 public:
  /// Throws std::invalid_argument unless box > 0 and cells is non-empty; the
  /// grids are checked against N at the first add().
  HydroFieldsAccumulator(double box, std::vector<int> cells);
  void add(const VelocityView& positions, const VelocityView& velocities);
  std::size_t snapshots() const noexcept { return snapshots_; }
  /// One per grid, in the order of `cells`.
  std::vector<FieldsEstimate> estimates() const;
  const std::vector<FieldsGrid>& last() const noexcept { return last_; }

 private:
  struct Series {
    BatchSeries g, l, t, f, c, vt, vn, fe, nu;
  };
  double box_;
  std::vector<int> cells_;
  std::vector<Series> series_;
  std::vector<FieldsGrid> last_;
  std::size_t snapshots_ = 0;
};

}  // namespace granular::compare
