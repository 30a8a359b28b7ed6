#pragma once
// What the figure families share (compare/figures/src/figures.cpp and the
// figure_specs_*.cpp files): the table reader, the gnuplot text helpers and
// the Figure a family appends. Private to compare/figures/src; the public side is
// granular/compare/figures/figures.hpp.
#include <cstddef>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "granular/compare/base/values.hpp"
#include "granular/compare/figures/figures.hpp"

namespace granular::compare::figure_detail {

namespace fs = std::filesystem;

// Minimal CSV reader for our own tables (comment line, header, no quoted commas
// in the columns used here).
struct Csv {
  std::string file;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    return -1;
  }
  /// A column the figure cannot do without: a table that lacks it is not one
  /// of ours (UsageError naming the file).
  std::size_t need(const std::string& name) const {
    const int i = col(name);
    if (i < 0) throw UsageError(file + ": no column '" + name + "' (not a table written by granular)");
    return static_cast<std::size_t>(i);
  }
  double num(const std::vector<std::string>& row, const std::string& name) const {
    return std::strtod(row[need(name)].c_str(), nullptr);
  }
};

// Tables are checked whole before any figure is drawn: a header, and every
// row as wide as it (a damaged file is named, exit 2).
Csv read_csv(const fs::path& p);

// ---- gnuplot text -----------------------------------------------------------

/// A single-quoted gnuplot string ('' stands for ').
std::string q(const std::string& s);

/// Literal text inside enhanced text (method names, column names).
std::string esc(const std::string& s);

std::string series_label(const std::string& e, const std::string& nu);

std::string method_label(const std::string& m);

std::string num_eq(const std::string& column, const std::string& value);

/// A series of one table: (e, nu).
using SeriesKey = std::pair<std::string, std::string>;

/// The gnuplot condition selecting the rows of one series.
std::string sel_of(const SeriesKey& k);

/// Logarithmic axis labelled in powers of ten. Major tics only at decades
/// (the 10^{%L} format would mislabel any other), the range extended to
/// whole decades by autoscaling, minor tics at 2..9.
std::string log_axis(char a);

/// The legend inside the plot, in the named corner (one the figure leaves
/// empty), or "below" the plot (outside, in columns) for figures with no
/// empty corner.
std::string key(const std::string& where, int maxcols = 0);

/// "plot a, \ b, \ c" from clauses.
std::string plot_of(const std::vector<std::string>& clauses);

/// Panels laid out by hand, rows x cols below a band at the top that holds
/// the figure's title and legend (outside every panel's data). `panel(i)`
/// places panel i and restores what the legend band turns off; `band`
/// draws the legend entries (clauses with titles, no data in range).
struct Panels {
  int rows = 1, cols = 1;
  std::string xtics = "set xtics out nomirror\n";
  static constexpr double top = 0.80;  // panels below, title and legend above
  std::string panel(int i) const {
    const double w = 1.0 / cols, h = top / rows;
    std::ostringstream o;
    o << "  set origin " << (i % cols) * w << "," << top - (i / cols + 1) * h << "\n  set size " << w << ","
      << h << "\n  set border 3 lw 1.2\n  " << xtics
      << "  set ytics out nomirror\n  set grid xtics ytics\n  unset key\n"
      << "  set autoscale y\n";
    return o.str();
  }
  static std::string band(const std::vector<std::string>& entries) {
    std::string s =
        "  set origin 0,0.8\n  set size 1,0.12\n  unset border\n  unset xtics\n  unset ytics\n  unset grid\n"
        "  unset xlabel\n  unset ylabel\n  set yrange [0:1]\n"
        "  set key center center horizontal maxcols 3 Left reverse noopaque nobox\n";
    return s + plot_of(entries) + "\n";
  }
};

struct Figure {
  std::string name, title, xlabel, ylabel;
  std::string reads;  ///< tables the script reads, for its header
  std::string setup;  ///< settings before the plot
  std::string body;   ///< plot (or multiplot) commands, run once per terminal
};

std::string lt(std::size_t i);
std::string lt_open(std::size_t i);

/// A legend entry with no data: explains a symbol or line style.
std::string legend_entry(const std::string& style, const std::string& title);

std::string fmt_num(double x);

// ---- the figure families, in the order figure_files draws them -------------
// Each appends its figures to `figures` (and its derived tables to
// `out.files`) if the tables it reads are in `dir`.

/// sonine.csv: a2_vs_e, ak_vs_e, a_vs_nu (figure_specs_sonine.cpp).
void sonine_figures(const fs::path& dir, std::vector<Figure>& figures);

/// distribution.csv: tail_c32, g_of_c, tail (figures.cpp).
void distribution_figures(const fs::path& dir, std::vector<Figure>& figures);

/// comparison.csv: the molecular-chaos heat maps over (e, nu)
/// (figure_specs_chaos.cpp).
void chaos_map_figures(const fs::path& dir, std::vector<Figure>& figures);

/// The correlation curves in grown bins and what their figures share
/// (figure_specs_correlations.cpp).
struct CorrelationBins {
  std::map<SeriesKey, std::vector<GrownBin>> bins;
  std::set<SeriesKey> theory_series;  ///< series of correlation_theory.csv
  bool has_corr = false, has_theory = false;
  std::optional<Csv> corr_theory;  ///< correlation_theory.csv, if there
  double guide = 0;                ///< amplitude of the r^-1 guide (0: none)
  std::string r_axis;              ///< the r range of the long-range figures
  std::string y_floor;             ///< the bottom of the log C(r) axis
};

/// Reads correlation_theory.csv and correlations.csv, merges their shells
/// into grown bins and writes figures/correlation_bins.csv.
CorrelationBins correlation_bins(const fs::path& dir, FigureFiles& out);

/// correlation_long (the bins) and correlation_short (correlations.csv).
void correlation_figures(const fs::path& dir, const CorrelationBins& cb, std::vector<Figure>& figures);

/// structure_factors.csv: structure_factor_S_perp, _S_par, _S_nn.
void structure_factor_figures(const fs::path& dir, std::vector<Figure>& figures);

/// correlation_theory.csv: correlation_theory and correlation_slope (with
/// figures/correlation_slopes.csv).
void correlation_theory_figures(const CorrelationBins& cb, FigureFiles& out, std::vector<Figure>& figures);

/// collision_speeds.csv: collision_speeds (figure_specs_chaos.cpp).
void collision_speed_figures(const fs::path& dir, std::vector<Figure>& figures);

/// hydro_fields.csv: hydro_fields_a2_local, beside sonine.csv's DSMC(matched)
/// and theory (figure_specs_chaos.cpp).
void hydro_fields_figures(const fs::path& dir, std::vector<Figure>& figures);

/// convergence.csv: convergence (figure_specs_sonine.cpp).
void convergence_figures(const fs::path& dir, std::vector<Figure>& figures);

}  // namespace granular::compare::figure_detail
