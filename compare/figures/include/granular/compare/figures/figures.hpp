#pragma once
// Figures of a result directory, drawn by gnuplot from the CSV tables beside
// them: each figure has its script DIR/figures/NAME.gp, which reads the CSV
// files of DIR (and, for the correlation figures, the grown-bin table
// DIR/figures/correlation_bins.csv derived from them), and loads the one
// style file DIR/figures/style.gp (compare/figures/src/figure_style.gp), so every
// figure can be redrawn or restyled from the data with `gnuplot NAME.gp`.
#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace granular::compare {

/// One shell of a correlation curve as the tables give it: centre, value and
/// standard error.
struct CorrelationShell {
  double r = 0, value = 0, se = 0;
};

/// Consecutive shells merged into one bin.
struct GrownBin {
  double r_lo = 0, r = 0, r_hi = 0;  ///< bin edges, and the weighted mean of the shell centres
  double value = 0, se = 0;          ///< inverse-variance weighted mean and its standard error
  std::size_t shells = 0;            ///< shells merged (those with a finite value and SE > 0)
};

/// Bins whose width grows in proportion to r, so that the noise of the tail
/// (few shells' worth of signal, an SE that does not fall with r) is averaged
/// down while the short range keeps its resolution. Shells have width
/// `shell_width` (edges r -/+ width/2); a bin starting at r_lo takes every
/// following shell whose upper edge is <= ratio * r_lo (at least one), i.e.
/// log-spaced bins, ratio per bin. Within a bin the shells are combined with
/// weights w = 1/se^2: value = sum w v / sum w, se = (sum w)^-1/2, r = sum w r
/// / sum w. That SE treats the shells as independent; shells of one run share
/// its snapshots, so positively correlated shell errors would make the true
/// SE larger (a lower bound, then). Shells with a non-finite value or no
/// positive SE are left out; a bin with none left is not returned.
std::vector<GrownBin> grow_bins(const std::vector<CorrelationShell>& shells, double shell_width,
                                double ratio);

/// Bins per factor of r used by the figures: 10^(1/10), ten bins per decade.
inline constexpr double figure_bin_ratio = 1.2589254117941673;

/// What render_figures writes into DIR/figures, without running gnuplot:
/// file name (relative to DIR/figures) -> content, and the figure names (each
/// NAME.gp among the files). Throws UsageError naming a damaged table.
struct FigureFiles {
  std::map<std::string, std::string> files;
  std::vector<std::string> figures;
};
FigureFiles figure_files(const std::string& dir);

/// Writes the scripts for every figure the tables in `dir` support and runs
/// gnuplot on them, producing NAME.svg and NAME.png in dir/figures. Returns
/// the names of the figures drawn. A figure with no finite value to plot
/// (e.g. every task of a part not run yet) is not drawn: its NAME.log in
/// dir/figures says why. Throws std::runtime_error if gnuplot is missing or
/// fails otherwise (the message names the script).
std::vector<std::string> render_figures(const std::string& dir);

}  // namespace granular::compare
