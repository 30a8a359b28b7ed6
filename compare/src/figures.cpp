#include "granular/compare/figures.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

#include "figure_style.hpp"
#include "granular/compare/io.hpp"
#include "granular/compare/table.hpp"
#include "granular/compare/values.hpp"

namespace granular::compare {

namespace fs = std::filesystem;

std::vector<GrownBin> grow_bins(const std::vector<CorrelationShell>& shells, double shell_width,
                                double ratio) {
  if (!(ratio > 1.0)) throw UsageError("grow_bins: ratio " + std::to_string(ratio) + " must exceed 1");
  std::vector<GrownBin> out;
  const double half = 0.5 * shell_width;
  std::size_t i = 0;
  while (i < shells.size()) {
    const double lo = shells[i].r - half, top = ratio * lo;
    std::size_t j = i + 1;
    // Relative slack: edges computed from centres carry rounding.
    while (j < shells.size() && shells[j].r + half <= top * (1 + 1e-12)) ++j;
    double w = 0, wv = 0, wr = 0;
    std::size_t used = 0;
    for (std::size_t k = i; k < j; ++k) {
      const auto& s = shells[k];
      if (!std::isfinite(s.value) || !(s.se > 0) || !std::isfinite(s.se)) continue;
      const double wk = 1.0 / (s.se * s.se);
      w += wk;
      wv += wk * s.value;
      wr += wk * s.r;
      ++used;
    }
    if (used > 0) out.push_back({lo, wr / w, shells[j - 1].r + half, wv / w, 1.0 / std::sqrt(w), used});
    i = j;
  }
  return out;
}

namespace {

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
Csv read_csv(const fs::path& p) {
  Csv c;
  c.file = p.string();
  auto rows = split_csv(read_file(p.string()));
  if (rows.empty() || rows.front().empty())
    throw UsageError(c.file + ": empty or without a header (not a table written by granular)");
  c.header = rows.front();
  c.rows.assign(rows.begin() + 1, rows.end());
  for (std::size_t k = 0; k < c.rows.size(); ++k)
    if (c.rows[k].size() != c.header.size())
      throw UsageError(c.file + ": row " + std::to_string(k + 1) + " has " +
                       std::to_string(c.rows[k].size()) + " cells, the header " +
                       std::to_string(c.header.size()) + " (damaged, or not a table written by granular)");
  return c;
}

// ---- gnuplot text -----------------------------------------------------------

/// A single-quoted gnuplot string ('' stands for ').
std::string q(const std::string& s) {
  std::string o = "'";
  for (char ch : s) o += ch == '\'' ? std::string("''") : std::string(1, ch);
  return o + "'";
}

/// Literal text inside enhanced text (method names, column names).
std::string esc(const std::string& s) {
  std::string o;
  for (char ch : s) {
    if (std::string("_^{}@&~").find(ch) != std::string::npos) o += '\\';
    o += ch;
  }
  return o;
}

std::string series_label(const std::string& e, const std::string& nu) { return "e=" + e + ", ν=" + nu; }

std::string method_label(const std::string& m) {
  if (m == "md") return "MD";
  if (m == "dsmc-hs") return "DSMC hard spheres";
  if (m == "dsmc-mm") return "DSMC pseudo-Maxwell";
  if (m == "theory-hs") return "Sonine theory, hard spheres";
  if (m == "theory-mm") return "Sonine theory, pseudo-Maxwell";
  return esc(m);
}

std::string num_eq(const std::string& column, const std::string& value) {
  return "(abs(column('" + column + "') - " + value + ") < 1e-9)";
}

/// Logarithmic axis labelled in powers of ten. Major tics only at decades
/// (the 10^{%L} format would mislabel any other), the range extended to
/// whole decades by autoscaling, minor tics at 2..9.
std::string log_axis(char a) {
  const std::string x(1, a);
  return "set logscale " + x + "\nset format " + x + " '10^{%L}'\nset " + x + "tics 10\nset m" + x +
         "tics 10\n";
}

/// The legend inside the plot, in the named corner (one the figure leaves
/// empty), or "below" the plot (outside, in columns) for figures with no
/// empty corner.
std::string key(const std::string& where, int maxcols = 0) {
  if (where == "outside") return "set key outside right top vertical Left reverse width -2\n";
  if (where == "below")
    return "set key outside below center horizontal maxcols " + std::to_string(maxcols > 0 ? maxcols : 3) +
           " Left reverse\n";
  return "set key inside " + where + " vertical Left reverse\n";
}

/// "plot a, \ b, \ c" from clauses.
std::string plot_of(const std::vector<std::string>& clauses) {
  std::string s = "  plot ";
  for (std::size_t i = 0; i < clauses.size(); ++i) s += (i ? ", \\\n       " : "") + clauses[i];
  return s;
}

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

std::string script(const Figure& f) {
  std::ostringstream os;
  os << "# " << f.name << ": drawn by granular from " << f.reads << ".\n"
     << "# Redraw: cd DIR/figures && gnuplot " << f.name << ".gp   (the style of all figures: style.gp)\n"
     << "load 'style.gp'\n"
     << "set title " << q(f.title) << "\nset xlabel " << q(f.xlabel) << "\nset ylabel " << q(f.ylabel) << "\n"
     << f.setup << "do for [fmt in \"svg png\"] {\n"
     << "  eval(fmt eq \"svg\" ? terminal_svg : terminal_png)\n"
     << "  set output '" << f.name << ".'.fmt\n"
     << f.body << "\n}\nset output\n";
  return os.str();
}

std::string lt(std::size_t i) { return " lt " + std::to_string(i + 1); }
std::string lt_open(std::size_t i) { return " lt " + std::to_string(i % 8 + 9); }

/// A legend entry with no data: explains a symbol or line style.
std::string legend_entry(const std::string& style, const std::string& title) {
  return "NaN with " + style + " title " + q(title);
}

std::string fmt_num(double x) {
  std::ostringstream o;
  o.precision(6);
  o << x;
  return o.str();
}

}  // namespace

FigureFiles figure_files(const std::string& dir_text) {
  const fs::path dir(dir_text);
  FigureFiles out;
  std::vector<Figure> figures;

  std::vector<std::string> sim_methods;  // simulation methods of sonine.csv, in a fixed order
  if (fs::exists(dir / "sonine.csv")) {
    const Csv s = read_csv(dir / "sonine.csv");
    std::set<std::string> methods, es, nus;
    const std::size_t cm = s.need("method"), ce = s.need("e"), cn = s.need("nu");
    for (const auto& r : s.rows) {
      methods.insert(r[cm]);
      es.insert(r[ce]);
      nus.insert(r[cn]);
    }
    for (const auto& m : methods)
      if (m.rfind("theory", 0) != 0) sim_methods.push_back(m);
    int kmax = 2;
    while (s.col("a" + std::to_string(kmax + 1)) >= 0) ++kmax;
    const auto method_index = [&](const std::string& m) {
      return static_cast<std::size_t>(std::find(sim_methods.begin(), sim_methods.end(), m) -
                                      sim_methods.begin());
    };
    const auto theory_line = [&](const std::string& m, const std::string& column, bool titled,
                                 const std::string& x = "e", const std::string& extra = "") {
      const bool hs = m == "theory-hs";
      return "'../sonine.csv' using (strcol('method') eq '" + m + "'" + extra + " ? column('" + x +
             "') : NaN):'" + column + "' with lines lc '" + (hs ? "black" : "#777777") + "' dt " +
             (hs ? "1" : "2") +
             (titled ? " title " + q(method_label(m) + " (K = " + std::to_string(kmax) + ")")
                     : std::string(" notitle"));
    };

    // a2 versus e: the closed forms and moment equations as lines, every
    // simulation method as points with their error bars.
    {
      std::vector<std::string> c;
      if (fs::exists(dir / "theory_curves.csv")) {
        c.push_back(
            "'../theory_curves.csv' using 'e':'a2_hs_first_sonine' with lines lc 'black' dt 1 title "
            "'a_2^{HS}, first Sonine'");
        c.push_back(
            "'../theory_curves.csv' using 'e':'a2_hs_moments' with lines lc 'black' dt 3 title "
            "'hard spheres, moment equations'");
        c.push_back(
            "'../theory_curves.csv' using 'e':'a2_mm_small_inelasticity' with lines lc '#777777' dt 1 "
            "title 'a_2^{MM} = (1-e^2)^2/4'");
        c.push_back(
            "'../theory_curves.csv' using 'e':'a2_mm_moments' with lines lc '#777777' dt 3 title "
            "'pseudo-Maxwell, exact moments'");
      }
      std::size_t i = 0;
      for (const auto& m : sim_methods)
        if (nus.size() > 2) {
          // A density scan: one series per method here (the density
          // dependence is the figure a_vs_nu).
          c.push_back("'../sonine.csv' using (strcol('method') eq '" + m +
                      "' ? column('e') : NaN):'a2':'a2_se' with yerrorbars" + lt(i++) + " title " +
                      q(method_label(m) + ", ν = " + *nus.begin() + " … " + *nus.rbegin()));
        } else {
          for (const auto& nu : nus)
            c.push_back("'../sonine.csv' using (strcol('method') eq '" + m + "' && " + num_eq("nu", nu) +
                        " ? column('e') : NaN):'a2':'a2_se' with yerrorbars" + lt(i++) + " title " +
                        q(method_label(m) + (nus.size() > 1 ? ", ν = " + nu : "")));
        }
      figures.push_back({"a2_vs_e", "a_2 versus restitution", "e [1]", "a_2 [1]",
                         "sonine.csv, theory_curves.csv", "set xrange [0:1]\n" + key("top right"),
                         plot_of(c)});
    }
    // a_2 .. a_K versus e, one panel each: theory lines, simulation points.
    if (!sim_methods.empty()) {
      Panels pl;
      const int n = kmax - 1;
      pl.cols = n <= 2 ? n : (n <= 4 ? 2 : 3);
      pl.rows = (n + pl.cols - 1) / pl.cols;
      std::ostringstream b;
      b << "  set multiplot title 'Sonine coefficients versus restitution: theory (lines), simulations "
           "(points)'\n";
      std::vector<std::string> legend;
      for (const char* t : {"theory-hs", "theory-mm"})
        if (methods.count(t))
          legend.push_back("2 with lines lc '" +
                           std::string(t == std::string("theory-hs") ? "black' dt 1" : "#777777' dt 2") +
                           " title " + q(method_label(t) + " (K = " + std::to_string(kmax) + ")"));
      for (const auto& m : sim_methods)
        legend.push_back("2 with points" + lt(method_index(m)) + " title " + q(method_label(m)));
      for (int k = 2; k <= kmax; ++k) {
        const std::string a = "a" + std::to_string(k);
        std::vector<std::string> c;
        for (const char* t : {"theory-hs", "theory-mm"})
          if (methods.count(t)) c.push_back(theory_line(t, a, false));
        for (const auto& m : sim_methods)
          c.push_back("'../sonine.csv' using (strcol('method') eq '" + m + "' ? column('e') : NaN):'" + a +
                      "':'" + a + "_se' with yerrorbars" + lt(method_index(m)) + " notitle");
        b << pl.panel(k - 2) << "  set xlabel 'e [1]'\n  set ylabel 'a_{" << k << "} [1]'\n"
          << plot_of(c) << "\n";
      }
      b << Panels::band(legend) << "  unset multiplot";
      figures.push_back(
          {"ak_vs_e", "", "e [1]", "", "sonine.csv", "set xrange [0:1]\nset title ''\n", b.str()});
    }
    // a2 and a4 versus nu, one panel each: colour by e, symbol by method.
    if (nus.size() > 1) {
      Panels pl;
      pl.cols = s.col("a4") >= 0 ? 2 : 1;
      pl.xtics = "set xtics out nomirror 0.05\n";
      std::ostringstream b;
      b << "  set multiplot title 'density dependence: Sonine theory (lines), simulations (points)'\n";
      std::vector<std::string> legend;
      int panel = 0;
      for (const char* a : {"a2", "a4"}) {
        if (s.col(a) < 0) continue;
        const bool first = panel == 0;
        std::vector<std::string> c;
        std::size_t ie = 0;
        for (const auto& e : es) {
          for (const auto& m : methods) {
            const std::string sel = "strcol('method') eq '" + m + "' && " + num_eq("e", e);
            const std::string title = q(method_label(m) + ", e = " + e);
            if (m.rfind("theory", 0) == 0) {
              c.push_back("'../sonine.csv' using (" + sel + " ? column('nu') : NaN):'" + a + "' with lines" +
                          lt(ie) + " notitle");
              if (first) legend.push_back("2 with lines" + lt(ie) + " title " + title);
              continue;
            }
            const std::string pt = " pt " + std::to_string(m == "md" ? 7 : (m == "dsmc-hs" ? 4 : 8));
            c.push_back("'../sonine.csv' using (" + sel + " ? column('nu') : NaN):'" + a + "':'" + a +
                        "_se' with yerrorbars" + lt(ie) + pt + " notitle");
            if (first) legend.push_back("2 with points" + lt(ie) + pt + " title " + title);
          }
          ++ie;
        }
        b << pl.panel(panel++) << "  set xlabel 'ν [1]'\n  set ylabel '" << (first ? "a_2" : "a_4")
          << " [1]'\n"
          << plot_of(c) << "\n";
      }
      b << Panels::band(legend) << "  unset multiplot";
      figures.push_back({"a_vs_nu", "", "ν [1]", "", "sonine.csv", "set title ''\n", b.str()});
    }
  }

  if (fs::exists(dir / "distribution.csv")) {
    const Csv d = read_csv(dir / "distribution.csv");
    std::set<std::pair<std::string, std::pair<std::string, std::string>>> series;
    for (const auto& r : d.rows) series.insert({r[d.need("method")], {r[d.need("e")], r[d.need("nu")]}});
    // -ln f~ against c^{3/2}: the stretched exponential exp(-A c^{3/2}) of docs/physics.md,
    // "High-energy tail", is a straight line of slope A; the Maxwellian bends upwards.
    // The SE of -ln(tail) is f_se/f (tail is proportional to the bin's fraction, as f).
    std::vector<std::string> g{"0 with lines lc 'black' dt 2 title 'Maxwell-Boltzmann'"},
        t{"x**2 with lines lc 'black' dt 2 title 'Maxwell-Boltzmann: c^2'",
          "1.5*x**1.5 with lines lc '#777777' dt 3 title 'slope 3/2 (scale arbitrary)'"},
        t32{"x**(4.0/3.0) with lines lc 'black' dt 2 title 'Maxwell-Boltzmann: c^2'"};
    std::size_t i = 0;
    for (const auto& [m, en] : series) {
      const std::string sel =
          "strcol('method') eq '" + m + "' && " + num_eq("e", en.first) + " && " + num_eq("nu", en.second);
      const std::string title = " title " + q(method_label(m) + ", " + series_label(en.first, en.second));
      g.push_back("'../distribution.csv' using (" + sel + " ? column('c') : NaN):'g':'g_se' with yerrorbars" +
                  lt(i) + title);
      t.push_back(
          "'../distribution.csv' using (" + sel +
          " && column('tail') > 0 ? column('c') : NaN):(-log(column('tail'))):(column('f_se')/column('f'))"
          " with yerrorbars" +
          lt(i) + title);
      t32.push_back("'../distribution.csv' using (" + sel +
                    " && column('tail') > 0 ? column('c')**1.5 : NaN):(-log(column('tail'))):(column('f_se')/"
                    "column('f')) with yerrorbars" +
                    lt(i) + title);
      ++i;
    }
    figures.push_back({"tail_c32", "high-energy tail against c^{3/2}: exp(-A c^{3/2}) is a straight line",
                       "c^{3/2} [1]", "-ln(π^{3/2} f(c)) [1]", "distribution.csv",
                       "set xrange [0:*]\n" + key("top left"), plot_of(t32)});
    figures.push_back({"g_of_c", "deviation from Maxwell-Boltzmann: g(c) = f/f_{MB} - 1", "c [1]", "g(c) [1]",
                       "distribution.csv", "set xrange [0:4]\nset yrange [-1:3]\n" + key("top left"),
                       plot_of(g)});
    figures.push_back({"tail", "high-energy tail: -ln(π^{3/2} f(c)) versus c", "c [1]",
                       "-ln(π^{3/2} f(c)) [1]", "distribution.csv",
                       "set logscale xy\nset xrange [0.5:6]\nset xtics (0.5, 1, 2, 3, 4, 6)\nset mxtics 1\n"
                       "set format y '10^{%L}'\nset ytics 10\nset mytics 10\n" +
                           key("top left"),
                       plot_of(t)});
  }

  // Heat maps over the (e, nu) grid of the comparison table.
  if (fs::exists(dir / "comparison.csv")) {
    const Csv c = read_csv(dir / "comparison.csv");
    std::set<std::string> es, nus;
    for (const auto& r : c.rows) {
      es.insert(r[c.need("e")]);
      nus.insert(r[c.need("nu")]);
    }
    if (es.size() > 1 && nus.size() > 1)
      for (const char* column : {"md_minus_dsmc", "md_minus_dsmc_nse", "pre_contact"}) {
        if (c.col(column) < 0) continue;
        const std::string name = std::string("chaos_map_") + column;
        // Symmetric colour range: white is zero, the molecular-chaos value.
        double m = 0;
        for (const auto& r : c.rows) {
          const double x = std::strtod(r[c.need(column)].c_str(), nullptr);
          if (std::isfinite(x)) m = std::max(m, std::abs(x));
        }
        if (!(m > 0)) m = 1;
        const std::string what =
            std::string(column) == "md_minus_dsmc"
                ? "a_2(MD) - a_2(DSMC)"
                : (std::string(column) == "md_minus_dsmc_nse" ? "(a_2(MD) - a_2(DSMC)) / SE"
                                                              : "pre-collisional correlation at contact");
        figures.push_back({name, "molecular-chaos map: " + what + " (white: molecular chaos)", "e [1]",
                           "ν [1]", "comparison.csv",
                           "set palette defined (-1 '#2166AC', 0 'white', 1 '#B2182B')\nset offsets 0.05, "
                           "0.05, 0.02, 0.02\n"
                           "set cbrange [" +
                               fmt_num(-m) + ":" + fmt_num(m) + "]\nset cblabel " + q(what) + "\n",
                           "  unset key\n  plot '../comparison.csv' using 'e':'nu':'" + std::string(column) +
                               "' with points pt 5 ps 6 palette notitle"});
      }
  }

  // ---- velocity correlations: grown bins, the r^-1 guide, the box theory ----
  using SeriesKey = std::pair<std::string, std::string>;  // (e, nu)
  std::map<SeriesKey, std::vector<GrownBin>> bins;
  std::set<SeriesKey> theory_series;
  const bool has_corr = fs::exists(dir / "correlations.csv"),
             has_theory = fs::exists(dir / "correlation_theory.csv");
  std::optional<Csv> corr_theory;
  if (has_theory) corr_theory = read_csv(dir / "correlation_theory.csv");
  if (has_corr || has_theory) {
    const Csv c = has_corr ? read_csv(dir / "correlations.csv") : *corr_theory;
    std::map<SeriesKey, std::vector<CorrelationShell>> shells;
    for (const auto& r : c.rows)
      shells[{r[c.need("e")], r[c.need("nu")]}].push_back(
          {c.num(r, "r"), c.num(r, "parallel"), c.num(r, "parallel_se")});
    for (auto& [k, v] : shells) {
      std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.r < b.r; });
      // Shell width: the spacing of the shell centres.
      double w = std::numeric_limits<double>::infinity();
      for (std::size_t i = 1; i < v.size(); ++i)
        if (v[i].r > v[i - 1].r) w = std::min(w, v[i].r - v[i - 1].r);
      bins[k] = grow_bins(v, std::isfinite(w) ? w : 0.0, figure_bin_ratio);
    }
    if (corr_theory)
      for (const auto& r : corr_theory->rows)
        theory_series.insert({r[corr_theory->need("e")], r[corr_theory->need("nu")]});
    std::ostringstream t;
    t << "# units: e [1], nu [1], r_lo [sigma], r [sigma], r_hi [sigma], parallel [1], parallel_se [1], "
         "shells [1]\n"
      << "# grown bins of <c1|| c2||>(r) from ../"
      << (has_corr ? "correlations.csv" : "correlation_theory.csv")
      << " (compare::grow_bins: 10 bins per decade, inverse-variance weighted mean of the shells)\n"
      << "e,nu,r_lo,r,r_hi,parallel,parallel_se,shells\n";
    for (const auto& [k, v] : bins)
      for (const auto& b : v)
        t << k.first << ',' << k.second << ',' << fmt_num(b.r_lo) << ',' << fmt_num(b.r) << ','
          << fmt_num(b.r_hi) << ',' << fmt_num(b.value) << ',' << fmt_num(b.se) << ',' << b.shells << '\n';
    out.files["correlation_bins.csv"] = t.str();
  }
  // The r^-1 guide of mode-coupling theory (docs/physics.md, "Fluctuating
  // hydrodynamics", transverse mode): A/r through the data point nearest
  // r = 5 sigma (resolved at > 3 SE) of the series highest there.
  double guide = 0;
  for (const auto& [k, v] : bins) {
    const GrownBin* best = nullptr;
    for (const auto& b : v)
      if (b.r >= 3 && b.r <= 8 && b.value > 3 * b.se && (!best || std::abs(b.r - 5) < std::abs(best->r - 5)))
        best = &b;
    if (best && best->value * best->r > guide) guide = best->value * best->r;
  }
  const std::string guide_title = "r^{-1} (mode coupling)";
  // The r axis: from contact to beyond the last bin (not to the next decade).
  double r_top = 10;
  for (const auto& [k, v] : bins)
    if (!v.empty()) r_top = std::max(r_top, 1.3 * v.back().r_hi);
  const std::string r_axis = "set xrange [1:" + fmt_num(std::ceil(r_top)) + "]\n";
  // The bottom of the C(r) axis: the decade below the smallest |C| drawn
  // (error bars reaching zero would otherwise stretch the log axis by decades).
  double c_min = std::numeric_limits<double>::infinity(), c_max = 0;
  for (const auto& [k, v] : bins)
    for (const auto& b : v)
      if (b.value != 0 && std::isfinite(b.value)) {
        c_min = std::min(c_min, std::abs(b.value));
        c_max = std::max(c_max, std::abs(b.value));
      }
  std::string y_floor;
  if (c_max > 0)
    y_floor = "set yrange [" + fmt_num(std::pow(10.0, std::floor(std::log10(c_min / 1.5)))) + ":*]\n";
  const auto sel_of = [](const SeriesKey& k) {
    return num_eq("e", k.first) + " && " + num_eq("nu", k.second);
  };
  if (!bins.empty()) {
    std::vector<std::string> c;
    if (guide > 0)
      c.push_back("(x >= 1.5 ? " + fmt_num(guide) + "/x : NaN) with lines lc 'black' dt 2 lw 1.5 title " +
                  q(guide_title));
    std::size_t i = 0;
    for (const auto& [k, v] : bins) {
      const std::string sel = sel_of(k);
      c.push_back("'correlation_bins.csv' using (" + sel +
                  " && column('parallel') > 0 ? column('r') : NaN):'parallel':'parallel_se' with yerrorbars" +
                  lt(i) + " title " + q(series_label(k.first, k.second)));
      c.push_back("'correlation_bins.csv' using (" + sel +
                  " && column('parallel') < 0 ? column('r') : NaN):(-column('parallel')):'parallel_se' with "
                  "yerrorbars" +
                  lt_open(i) + " notitle");
      if (theory_series.count(k))
        c.push_back("'../correlation_theory.csv' using (" + sel +
                    " && column('parallel_theory') > 0 ? column('r') : NaN):'parallel_theory' with lines" +
                    lt(i) + " notitle");
      ++i;
    }
    c.push_back(legend_entry("points lt 15", "open: -C (C < 0)"));
    if (!theory_series.empty()) c.push_back(legend_entry("lines lc 'black'", "box theory (lines)"));
    figures.push_back(
        {"correlation_long", "parallel velocity correlation, bins growing with r (10 per decade)", "r [σ]",
         "⟨c_{1∥} c_{2∥}⟩ [1]",
         "figures/correlation_bins.csv" + std::string(has_theory ? ", correlation_theory.csv" : ""),
         log_axis('x') + r_axis + log_axis('y') + y_floor + key("outside"), plot_of(c)});
  }
  if (has_corr) {
    const Csv c = read_csv(dir / "correlations.csv");
    std::set<SeriesKey> series;
    for (const auto& r : c.rows) series.insert({r[c.need("e")], r[c.need("nu")]});
    std::vector<std::string> sr{"0 with lines lc 'black' dt 2 title 'molecular chaos (approaching pairs)'"};
    std::size_t i = 0;
    for (const auto& k : series) {
      const std::string sel = sel_of(k);
      sr.push_back("'../correlations.csv' using (" + sel +
                   " ? column('r') : NaN):'approaching':'approaching_se' with yerrorbars" + lt(i) +
                   " title " + q(series_label(k.first, k.second)));
      sr.push_back("'../correlations.csv' using (" + sel +
                   " ? column('r') : NaN):'separating':'separating_se' with yerrorbars" + lt_open(i) +
                   " notitle");
      ++i;
    }
    sr.push_back(legend_entry("points lt 7", "filled: approaching (pre-collisional)"));
    sr.push_back(legend_entry("points lt 15", "open: separating"));
    figures.push_back({"correlation_short", "short range: approaching and separating pairs", "r [σ]",
                       "⟨c_{1∥} c_{2∥}⟩ [1]", "correlations.csv", "set xrange [1:2]\n" + key("top right"),
                       plot_of(sr)});
  }

  // Structure factors (MD with error bars, fluctuating-hydrodynamics lines).
  if (fs::exists(dir / "structure_factors.csv")) {
    const Csv c = read_csv(dir / "structure_factors.csv");
    std::set<SeriesKey> series;
    for (const auto& r : c.rows) series.insert({r[c.need("e")], r[c.need("nu")]});
    for (const char* qn : {"S_perp", "S_par", "S_nn"}) {
      const std::string col = qn;
      c.need(col);
      const std::string sym = col == "S_perp" ? "S_⊥" : (col == "S_par" ? "S_∥" : "S_{nn}");
      std::vector<std::string> p;
      std::size_t i = 0;
      for (const auto& k : series) {
        const std::string sel = sel_of(k);
        p.push_back("'../structure_factors.csv' using (" + sel + " ? column('k') : NaN):'" + col + "':'" +
                    col + "_se' with yerrorbars" + lt(i) + " title " + q(series_label(k.first, k.second)));
        p.push_back("'../structure_factors.csv' using (" + sel + " ? column('k') : NaN):'" + col +
                    "_theory' with lines" + lt(i) + " notitle");
        ++i;
      }
      p.push_back(legend_entry("points lt 7", "MD (points)"));
      p.push_back(legend_entry("lines lc 'black'", "theory (lines)"));
      figures.push_back({"structure_factor_" + col, sym + "(k): MD and linear fluctuating hydrodynamics",
                         "k [1/σ]", sym + (col == "S_nn" ? "(k) [1]" : "(k) [m σ^2/t^2]"),
                         "structure_factors.csv", log_axis('x') + log_axis('y') + key("outside"),
                         plot_of(p)});
    }
  }
  if (corr_theory) {
    const Csv& c = *corr_theory;
    // r C(r) against log r: the r^-1 law is flat, its amplitude the guide's.
    std::vector<std::string> p{"0 with lines lc '#777777' dt 1 lw 1 notitle"};
    if (guide > 0) p.push_back(fmt_num(guide) + " with lines lc 'black' dt 2 lw 1.5 title " + q(guide_title));
    std::size_t i = 0;
    for (const auto& [k, v] : bins) {
      const std::string sel = sel_of(k);
      p.push_back(
          "'correlation_bins.csv' using (" + sel +
          " ? column('r') : NaN):(column('r')*column('parallel')):(column('r')*column('parallel_se')) with "
          "yerrorbars" +
          lt(i) + " title " + q(series_label(k.first, k.second)));
      if (theory_series.count(k))
        p.push_back("'../correlation_theory.csv' using (" + sel +
                    " ? column('r') : NaN):(column('r')*column('parallel_theory')) with lines" + lt(i) +
                    " notitle");
      ++i;
    }
    p.push_back(legend_entry("lines lc 'black'", "box theory (lines)"));
    figures.push_back({"correlation_theory",
                       "r ⟨c_{1∥} c_{2∥}⟩: MD (grown bins) and fluctuating hydrodynamics in the same box",
                       "r [σ]", "r ⟨c_{1∥} c_{2∥}⟩ [σ]",
                       "figures/correlation_bins.csv, correlation_theory.csv",
                       log_axis('x') + r_axis + key("outside"), plot_of(p)});
    // Local slopes: the table's fits use the shells within r/1.25..1.25 r, so
    // neighbouring rows share shells; the points drawn are rows at least a
    // factor 1.25^2 apart, whose windows do not overlap (independent points).
    std::map<SeriesKey, std::vector<std::array<double, 3>>> slopes;
    for (const auto& r : c.rows) {
      const double rr = c.num(r, "r"), s = c.num(r, "slope"), se = c.num(r, "slope_se");
      auto& v = slopes[{r[c.need("e")], r[c.need("nu")]}];
      if (std::isfinite(s) && std::isfinite(se) && (v.empty() || rr >= 1.5625 * v.back()[0] * (1 - 1e-12)))
        v.push_back({rr, s, se});
    }
    std::ostringstream t;
    t << "# units: e [1], nu [1], r [sigma], slope [1], slope_se [1]\n"
      << "# rows of ../correlation_theory.csv whose fit windows [r/1.25, 1.25 r] do not overlap\n"
      << "e,nu,r,slope,slope_se\n";
    for (const auto& [k, v] : slopes)
      for (const auto& x : v)
        t << k.first << ',' << k.second << ',' << fmt_num(x[0]) << ',' << fmt_num(x[1]) << ','
          << fmt_num(x[2]) << '\n';
    out.files["correlation_slopes.csv"] = t.str();
    std::vector<std::string> sl{"-1 with lines lc 'black' dt 2 lw 1.5 title 'r^{-1} (mode coupling)'"};
    i = 0;
    for (const auto& k : theory_series) {
      const std::string sel = sel_of(k);
      sl.push_back("'correlation_slopes.csv' using (" + sel +
                   " ? column('r') : NaN):'slope':'slope_se' with yerrorbars" + lt(i) + " title " +
                   q(series_label(k.first, k.second)));
      sl.push_back("'../correlation_theory.csv' using (" + sel +
                   " ? column('r') : NaN):'slope_theory' with lines" + lt(i) + " notitle");
      ++i;
    }
    sl.push_back(legend_entry("lines lc 'black'", "box theory (lines)"));
    figures.push_back({"correlation_slope", "local slope d ln C / d ln r (non-overlapping fit windows)",
                       "r [σ]", "d ln C / d ln r [1]",
                       "figures/correlation_slopes.csv, correlation_theory.csv",
                       log_axis('x') + r_axis + "set yrange [-5:1]\n" + key("outside"), plot_of(sl)});
  }

  if (fs::exists(dir / "collision_speeds.csv")) {
    // Measured collision fractions over the molecular-chaos ones for the
    // measured f: 1 everywhere if the colliding pairs are uncorrelated.
    const Csv c = read_csv(dir / "collision_speeds.csv");
    std::set<SeriesKey> series;
    for (const auto& r : c.rows) series.insert({r[c.need("e")], r[c.need("nu")]});
    std::vector<std::string> p{"1 with lines lc 'black' dt 2 title 'molecular chaos'"};
    std::size_t i = 0;
    for (const auto& k : series)
      p.push_back("'../collision_speeds.csv' using (" + sel_of(k) +
                  " && column('chaos_a2') > 1e-5 ? column('x') : NaN):'ratio':'ratio_se' with yerrorbars" +
                  lt(i++) + " title " + q(series_label(k.first, k.second)));
    figures.push_back({"collision_speeds",
                       "normal relative speed at collision over molecular chaos (measured f)",
                       "x = |g·n|/(2 √T) [1]", "P(x) / P_{chaos}(x) [1]", "collision_speeds.csv",
                       "set xrange [0:3.5]\nset yrange [0:4]\n" + key("top center"), plot_of(p)});
  }

  if (fs::exists(dir / "convergence.csv")) {
    // The error column is itself an SE (DSMC) or an SE and a bias combined
    // (MD, theory truncation): no error bars on it; points joined per ladder.
    const Csv c = read_csv(dir / "convergence.csv");
    std::set<std::string> methods;
    for (const auto& r : c.rows) methods.insert(r[c.need("method")]);
    std::vector<std::string> p;
    std::size_t i = 0;
    for (const auto& m : methods)
      p.push_back("'../convergence.csv' using (strcol('method') eq '" + m +
                  "' ? column('seconds') : NaN):'error' with linespoints" + lt(i++) + " title " +
                  q(method_label(m)));
    figures.push_back({"convergence", "error of a_2 versus run time", "CPU seconds [s]", "error of a_2 [1]",
                       "convergence.csv", log_axis('x') + log_axis('y') + key("top right"), plot_of(p)});
  }

  if (!figures.empty()) out.files["style.gp"] = figure_style;
  for (const auto& f : figures) {
    out.files[f.name + ".gp"] = script(f);
    out.figures.push_back(f.name);
  }
  return out;
}

std::vector<std::string> render_figures(const std::string& dir_text) {
  const fs::path figs = fs::path(dir_text) / "figures";
  const FigureFiles files = figure_files(dir_text);
  if (files.figures.empty()) return {};
  fs::create_directories(figs);
  for (const auto& [name, content] : files.files) write_file_atomic((figs / name).string(), content);
  for (const auto& name : files.figures) {
    const std::string cmd =
        "cd '" + figs.string() + "' && gnuplot '" + name + ".gp' >'" + name + ".log' 2>&1";
    if (std::system(cmd.c_str()) != 0)
      throw std::runtime_error("gnuplot failed on " + (figs / (name + ".gp")).string() + " (see " +
                               (figs / (name + ".log")).string() + "; is gnuplot-nox installed?)");
    fs::remove(figs / (name + ".log"));
  }
  return files.figures;
}

}  // namespace granular::compare
