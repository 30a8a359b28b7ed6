// The molecular-chaos figures: heat maps of comparison.csv over the (e, nu)
// grid, and the collision speeds of collision_speeds.csv.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "figure_specs.hpp"

namespace granular::compare::figure_detail {

void chaos_map_figures(const fs::path& dir, std::vector<Figure>& figures) {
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
                               fmt_num(-m) + ":" + fmt_num(m) + "]\nset cblabel " + q(what) +
                               "\n"
                               // The automatic right margin leaves no room for the colour bar's
                               // rotated label beyond its tic labels: it was cut off at the edge.
                               "set rmargin 14\n",
                           "  unset key\n  plot '../comparison.csv' using 'e':'nu':'" + std::string(column) +
                               "' with points pt 5 ps 6 palette notitle"});
      }
  }
}

void collision_speed_figures(const fs::path& dir, std::vector<Figure>& figures) {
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
}

void hydro_fields_figures(const fs::path& dir, std::vector<Figure>& figures) {
  if (!fs::exists(dir / "hydro_fields.csv")) return;
  // MD's local a2 (about each cell's U_c and T_c) against the cell side, with
  // DSMC(matched) and the hard-sphere theory at the same point as lines: the
  // homogeneous descriptions have no space, so their a2 is local at every ell
  // (docs/physics.md, "Hydrodynamic fields versus local molecular chaos").
  const Csv c = read_csv(dir / "hydro_fields.csv");
  std::set<SeriesKey> series;
  for (const auto& r : c.rows)
    if (r[c.need("method")] == "md") series.insert({r[c.need("e")], r[c.need("nu")]});
  if (series.empty()) return;
  std::map<std::pair<std::string, SeriesKey>, double> a2;  // (method, point) -> a2 of sonine.csv
  if (fs::exists(dir / "sonine.csv")) {
    const Csv s = read_csv(dir / "sonine.csv");
    for (const auto& r : s.rows)
      a2[{r[s.need("method")], {r[s.need("e")], r[s.need("nu")]}}] = s.num(r, "a2");
  }
  std::vector<std::string> p;
  std::size_t i = 0;
  for (const auto& k : series) {
    const std::string label = series_label(k.first, k.second);
    p.push_back("'../hydro_fields.csv' using (strcol('method') eq 'md' && " + sel_of(k) +
                " ? column('ell') : NaN):'a2_local':'a2_local_se' with yerrorbars" + lt(i) + " title " +
                q("MD, local, " + label));
    for (const auto& [method, style, name] : {std::tuple{"dsmc-matched", " dt 2", "DSMC(matched), "},
                                              std::tuple{"theory-hs", " dt 3", "theory, "}})
      if (const auto it = a2.find({method, k}); it != a2.end() && std::isfinite(it->second))
        p.push_back(fmt_num(it->second) + " with lines" + lt(i) + style + " title " + q(name + label));
    ++i;
  }
  figures.push_back(
      {"hydro_fields_a2_local",
       "local a_2 of MD (velocities about their cell's flow and temperature) against the cell side", "ℓ [σ]",
       "a_{2,local} [1]", "hydro_fields.csv, sonine.csv", log_axis('x') + key("outside"), plot_of(p)});
}

}  // namespace granular::compare::figure_detail
