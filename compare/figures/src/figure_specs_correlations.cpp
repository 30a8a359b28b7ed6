// The velocity-correlation figures (grown bins, the r^-1 guide, the box
// theory) and the structure factors.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "figure_specs.hpp"

namespace granular::compare::figure_detail {

namespace {

const char* const guide_title = "r^{-1} (mode coupling)";

// The axes the long-range figures share, from the bins.
void set_axes(CorrelationBins& cb) {
  const auto& bins = cb.bins;
  // The r^-1 guide of mode-coupling theory (docs/physics.md, "Fluctuating
  // hydrodynamics", transverse mode): A/r through the data point nearest
  // r = 5 sigma (resolved at > 3 SE) of the series highest there.
  double& guide = cb.guide;
  for (const auto& [k, v] : bins) {
    const GrownBin* best = nullptr;
    for (const auto& b : v)
      if (b.r >= 3 && b.r <= 8 && b.value > 3 * b.se && (!best || std::abs(b.r - 5) < std::abs(best->r - 5)))
        best = &b;
    if (best && best->value * best->r > guide) guide = best->value * best->r;
  }
  // The r axis: from contact to beyond the last bin (not to the next decade).
  double r_top = 10;
  for (const auto& [k, v] : bins)
    if (!v.empty()) r_top = std::max(r_top, 1.3 * v.back().r_hi);
  cb.r_axis = "set xrange [1:" + fmt_num(std::ceil(r_top)) + "]\n";
  // The bottom of the C(r) axis: the decade below the smallest |C| drawn
  // (error bars reaching zero would otherwise stretch the log axis by decades).
  double c_min = std::numeric_limits<double>::infinity(), c_max = 0;
  for (const auto& [k, v] : bins)
    for (const auto& b : v)
      if (b.value != 0 && std::isfinite(b.value)) {
        c_min = std::min(c_min, std::abs(b.value));
        c_max = std::max(c_max, std::abs(b.value));
      }
  if (c_max > 0)
    cb.y_floor = "set yrange [" + fmt_num(std::pow(10.0, std::floor(std::log10(c_min / 1.5)))) + ":*]\n";
}

// r C(r) against log r: the r^-1 law is flat, its amplitude the guide's.
void correlation_theory_figure(const CorrelationBins& cb, std::vector<Figure>& figures) {
  const auto& bins = cb.bins;
  const auto& theory_series = cb.theory_series;
  const double guide = cb.guide;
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
                     "r [σ]", "r ⟨c_{1∥} c_{2∥}⟩ [σ]", "figures/correlation_bins.csv, correlation_theory.csv",
                     log_axis('x') + cb.r_axis + key("outside"), plot_of(p)});
}

// Local slopes: the table's fits use the shells within r/1.25..1.25 r, so
// neighbouring rows share shells; the points drawn are rows at least a
// factor 1.25^2 apart, whose windows do not overlap (independent points).
void correlation_slope_figure(const CorrelationBins& cb, FigureFiles& out, std::vector<Figure>& figures) {
  const Csv& c = *cb.corr_theory;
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
      t << k.first << ',' << k.second << ',' << fmt_num(x[0]) << ',' << fmt_num(x[1]) << ',' << fmt_num(x[2])
        << '\n';
  out.files["correlation_slopes.csv"] = t.str();
  std::vector<std::string> sl{"-1 with lines lc 'black' dt 2 lw 1.5 title 'r^{-1} (mode coupling)'"};
  std::size_t i = 0;
  for (const auto& k : cb.theory_series) {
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
                     "r [σ]", "d ln C / d ln r [1]", "figures/correlation_slopes.csv, correlation_theory.csv",
                     log_axis('x') + cb.r_axis + "set yrange [-5:1]\n" + key("outside"), plot_of(sl)});
}

}  // namespace

CorrelationBins correlation_bins(const fs::path& dir, FigureFiles& out) {
  CorrelationBins cb;
  auto& bins = cb.bins;
  auto& theory_series = cb.theory_series;
  auto& corr_theory = cb.corr_theory;
  cb.has_corr = fs::exists(dir / "correlations.csv");
  cb.has_theory = fs::exists(dir / "correlation_theory.csv");
  const bool has_corr = cb.has_corr, has_theory = cb.has_theory;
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
  set_axes(cb);
  return cb;
}

void correlation_figures(const fs::path& dir, const CorrelationBins& cb, std::vector<Figure>& figures) {
  const auto& bins = cb.bins;
  const auto& theory_series = cb.theory_series;
  const double guide = cb.guide;
  const bool has_corr = cb.has_corr, has_theory = cb.has_theory;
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
         log_axis('x') + cb.r_axis + log_axis('y') + cb.y_floor + key("outside"), plot_of(c)});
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
}

void structure_factor_figures(const fs::path& dir, std::vector<Figure>& figures) {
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
}

void correlation_theory_figures(const CorrelationBins& cb, FigureFiles& out, std::vector<Figure>& figures) {
  if (!cb.corr_theory) return;
  correlation_theory_figure(cb, figures);
  correlation_slope_figure(cb, out, figures);
}

}  // namespace granular::compare::figure_detail
