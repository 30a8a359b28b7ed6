// The figures of sonine.csv (a_k against e and nu) and of convergence.csv.
#include <algorithm>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "figure_specs.hpp"

namespace granular::compare::figure_detail {

namespace {

// What the a_k figures read from sonine.csv.
struct SonineTable {
  Csv s;
  std::set<std::string> methods, es, nus;
  std::vector<std::string> sim_methods;  // simulation methods of sonine.csv, in a fixed order
  int kmax = 2;
  std::size_t method_index(const std::string& m) const {
    return static_cast<std::size_t>(std::find(sim_methods.begin(), sim_methods.end(), m) -
                                    sim_methods.begin());
  }
};

SonineTable sonine_table(const fs::path& dir) {
  SonineTable st;
  st.s = read_csv(dir / "sonine.csv");
  const Csv& s = st.s;
  std::set<std::string>& methods = st.methods;
  std::set<std::string>& es = st.es;
  std::set<std::string>& nus = st.nus;
  std::vector<std::string>& sim_methods = st.sim_methods;
  const std::size_t cm = s.need("method"), ce = s.need("e"), cn = s.need("nu");
  for (const auto& r : s.rows) {
    methods.insert(r[cm]);
    es.insert(r[ce]);
    nus.insert(r[cn]);
  }
  for (const auto& m : methods)
    if (m.rfind("theory", 0) != 0) sim_methods.push_back(m);
  int& kmax = st.kmax;
  while (s.col("a" + std::to_string(kmax + 1)) >= 0) ++kmax;
  return st;
}

// a2 versus e: the closed forms and moment equations as lines, every
// simulation method as points with their error bars.
void a2_vs_e(const fs::path& dir, const SonineTable& st, std::vector<Figure>& figures) {
  const auto& nus = st.nus;
  const auto& sim_methods = st.sim_methods;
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
  figures.push_back({"a2_vs_e", "a_2 versus restitution", "e [1]", "a_2 [1]", "sonine.csv, theory_curves.csv",
                     "set xrange [0:1]\n" + key("top right"), plot_of(c)});
}

// a_2 .. a_K versus e, one panel each: theory lines, simulation points.
void ak_vs_e(const SonineTable& st, std::vector<Figure>& figures) {
  const auto& methods = st.methods;
  const auto& sim_methods = st.sim_methods;
  const int kmax = st.kmax;
  if (sim_methods.empty()) return;
  const auto theory_line = [&](const std::string& m, const std::string& column, bool titled,
                               const std::string& x = "e", const std::string& extra = "") {
    const bool hs = m == "theory-hs";
    return "'../sonine.csv' using (strcol('method') eq '" + m + "'" + extra + " ? column('" + x +
           "') : NaN):'" + column + "' with lines lc '" + (hs ? "black" : "#777777") + "' dt " +
           (hs ? "1" : "2") +
           (titled ? " title " + q(method_label(m) + " (K = " + std::to_string(kmax) + ")")
                   : std::string(" notitle"));
  };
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
    legend.push_back("2 with points" + lt(st.method_index(m)) + " title " + q(method_label(m)));
  for (int k = 2; k <= kmax; ++k) {
    const std::string a = "a" + std::to_string(k);
    std::vector<std::string> c;
    for (const char* t : {"theory-hs", "theory-mm"})
      if (methods.count(t)) c.push_back(theory_line(t, a, false));
    for (const auto& m : sim_methods)
      c.push_back("'../sonine.csv' using (strcol('method') eq '" + m + "' ? column('e') : NaN):'" + a +
                  "':'" + a + "_se' with yerrorbars" + lt(st.method_index(m)) + " notitle");
    b << pl.panel(k - 2) << "  set xlabel 'e [1]'\n  set ylabel 'a_{" << k << "} [1]'\n"
      << plot_of(c) << "\n";
  }
  b << Panels::band(legend) << "  unset multiplot";
  figures.push_back({"ak_vs_e", "", "e [1]", "", "sonine.csv", "set xrange [0:1]\nset title ''\n", b.str()});
}

// a2 and a4 versus nu, one panel each: colour by e, symbol by method.
void a_vs_nu(const SonineTable& st, std::vector<Figure>& figures) {
  const Csv& s = st.s;
  const auto& methods = st.methods;
  const auto& es = st.es;
  if (st.nus.size() <= 1) return;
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
    b << pl.panel(panel++) << "  set xlabel 'ν [1]'\n  set ylabel '" << (first ? "a_2" : "a_4") << " [1]'\n"
      << plot_of(c) << "\n";
  }
  b << Panels::band(legend) << "  unset multiplot";
  figures.push_back({"a_vs_nu", "", "ν [1]", "", "sonine.csv", "set title ''\n", b.str()});
}

}  // namespace

void sonine_figures(const fs::path& dir, std::vector<Figure>& figures) {
  if (!fs::exists(dir / "sonine.csv")) return;
  const SonineTable st = sonine_table(dir);
  a2_vs_e(dir, st, figures);
  ak_vs_e(st, figures);
  a_vs_nu(st, figures);
}

void convergence_figures(const fs::path& dir, std::vector<Figure>& figures) {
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
}

}  // namespace granular::compare::figure_detail
