#include "granular/compare/figures.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "granular/compare/io.hpp"
#include "granular/compare/table.hpp"
#include "granular/compare/values.hpp"

namespace granular::compare {

namespace fs = std::filesystem;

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

std::string preamble(const std::string& name, const std::string& title, const std::string& xlabel,
                     const std::string& ylabel) {
  std::ostringstream os;
  os << "# Redraw with: cd "
     << "figures && gnuplot " << name << ".gp\n"
     << "set datafile separator ','\nset datafile columnheaders\nset datafile missing 'nan'\n"
     << "set title '" << title << "' noenhanced\nset xlabel '" << xlabel << "'\nset ylabel '" << ylabel
     << "'\n"
     << "set key outside right top noenhanced\nset grid\n";
  return os.str();
}

// The same plot commands are rendered twice: SVG and PNG.
std::string both_terminals(const std::string& name, const std::string& setup, const std::string& plot) {
  std::ostringstream os;
  os << setup << "set terminal svg size 900,600 dynamic background rgb 'white'\nset output '" << name
     << ".svg'\n"
     << plot << "\nset terminal pngcairo size 900,600\nset output '" << name << ".png'\nreplot\nset output\n";
  return os.str();
}

std::string num_eq(const std::string& column, const std::string& value) {
  return "(abs(column('" + column + "') - " + value + ") < 1e-9)";
}

}  // namespace

std::vector<std::string> render_figures(const std::string& dir_text) {
  const fs::path dir(dir_text);
  const fs::path figs = dir / "figures";
  std::map<std::string, std::string> scripts;

  if (fs::exists(dir / "sonine.csv")) {
    const Csv s = read_csv(dir / "sonine.csv");
    std::set<std::string> methods, es, nus;
    const std::size_t cm = s.need("method"), ce = s.need("e"), cn = s.need("nu");
    for (const auto& r : s.rows) {
      methods.insert(r[cm]);
      es.insert(r[ce]);
      nus.insert(r[cn]);
    }
    int kmax = 2;
    while (s.col("a" + std::to_string(kmax + 1)) >= 0) ++kmax;

    // a2 versus e: every method with its error bars, theory curves as lines.
    {
      std::ostringstream p;
      p << "plot ";
      bool first = true;
      if (fs::exists(dir / "theory_curves.csv")) {
        p << "'../theory_curves.csv' using 'e':'a2_hs_first_sonine' with lines lw 2 title 'a2^{HS} first "
             "Sonine', "
          << "'../theory_curves.csv' using 'e':'a2_mm_small_inelasticity' with lines lw 2 dt 2 title "
             "'a2^{MM} (1-e^2)^2/4', "
          << "'../theory_curves.csv' using 'e':'a2_hs_moments' with lines lw 2 dt 4 title 'hard spheres, "
             "moment equations', "
          << "'../theory_curves.csv' using 'e':'a2_mm_moments' with lines lw 2 dt 5 title 'pseudo-Maxwell, "
             "exact moments'";
        first = false;
      }
      for (const auto& m : methods) {
        if (m.rfind("theory", 0) == 0) continue;
        for (const auto& nu : nus) {
          p << (first ? "" : ", \\\n     ") << "'../sonine.csv' using (strcol('method') eq '" << m << "' && "
            << num_eq("nu", nu) << " ? column('e') : NaN):'a2':'a2_se' with yerrorbars pt 7 title '" << m
            << " nu=" << nu << "'";
          first = false;
        }
      }
      scripts["a2_vs_e"] = both_terminals(
          "a2_vs_e", preamble("a2_vs_e", "a2 versus restitution", "e [1]", "a2 [1]") + "set xrange [0:1]\n",
          p.str());
    }
    // a_2..a_K versus e for each simulation method.
    {
      std::ostringstream p;
      p << "plot ";
      bool first = true;
      for (const auto& m : methods) {
        if (m.rfind("theory", 0) == 0) continue;
        for (int k = 2; k <= kmax; ++k) {
          const std::string a = "a" + std::to_string(k);
          p << (first ? "" : ", \\\n     ") << "'../sonine.csv' using (strcol('method') eq '" << m
            << "' ? column('e') : NaN):'" << a << "':'" << a << "_se' with yerrorbars title '" << m << " "
            << a << "'";
          first = false;
        }
      }
      if (!first)
        scripts["ak_vs_e"] = both_terminals(
            "ak_vs_e", preamble("ak_vs_e", "Sonine coefficients versus restitution", "e [1]", "a_k [1]"),
            p.str());
    }
    // a2 and a4 versus nu, per e and simulation method.
    if (nus.size() > 1) {
      std::ostringstream p;
      p << "plot ";
      bool first = true;
      for (const auto& m : methods)
        for (const auto& e : es)
          for (const char* a : {"a2", "a4"}) {
            if (s.col(a) < 0) continue;
            p << (first ? "" : ", \\\n     ") << "'../sonine.csv' using (strcol('method') eq '" << m
              << "' && " << num_eq("e", e) << " ? column('nu') : NaN):'" << a << "':'" << a
              << "_se' with yerrorlines title '" << m << " e=" << e << " " << a << "'";
            first = false;
          }
      scripts["a_vs_nu"] = both_terminals(
          "a_vs_nu", preamble("a_vs_nu", "a2 and a4 versus volume fraction", "nu [1]", "a_k [1]"), p.str());
    }
  }

  if (fs::exists(dir / "distribution.csv")) {
    const Csv d = read_csv(dir / "distribution.csv");
    std::set<std::pair<std::string, std::pair<std::string, std::string>>> series;
    for (const auto& r : d.rows) series.insert({r[d.need("method")], {r[d.need("e")], r[d.need("nu")]}});
    std::ostringstream g, t, t32;
    g << "plot ";
    // -ln f~ against c^{3/2}: the stretched exponential exp(-A c^{3/2}) of docs/physics.md,
    // "High-energy tail", is a straight line of slope A; the Maxwellian bends upwards.
    t32 << "plot x**(4.0/3.0) with lines dt 2 lc 'black' title 'Maxwell-Boltzmann: c^2'";
    t << "plot x**2 with lines dt 2 lc 'black' title 'Maxwell-Boltzmann: c^2', "
      << "1.5*x**1.5 with lines dt 3 lc 'gray' title 'slope 3/2 (scale arbitrary)'";
    bool first = true;
    for (const auto& [m, en] : series) {
      const std::string sel =
          "strcol('method') eq '" + m + "' && " + num_eq("e", en.first) + " && " + num_eq("nu", en.second);
      const std::string label = m + " e=" + en.first + " nu=" + en.second;
      g << (first ? "" : ", \\\n     ") << "'../distribution.csv' using (" << sel
        << " ? column('c') : NaN):'g':'g_se' with yerrorbars title '" << label << "'";
      t << ", \\\n     '../distribution.csv' using (" << sel
        << " && column('tail') > 0 ? column('c') : NaN):(-log(column('tail'))) with points title '" << label
        << "'";
      t32 << ", \\\n     '../distribution.csv' using (" << sel
          << " && column('tail') > 0 ? column('c')**1.5 : NaN):(-log(column('tail'))) with points title '"
          << label << "'";
      first = false;
    }
    scripts["tail_c32"] = both_terminals(
        "tail_c32",
        preamble("tail_c32", "high-energy tail against c^{3/2}: exp(-A c^{3/2}) is a straight line",
                 "c^{3/2} [1]", "-ln(pi^{3/2} f~) [1]") +
            "set xrange [0:15]\n",
        t32.str());
    scripts["g_of_c"] = both_terminals(
        "g_of_c",
        preamble("g_of_c", "deviation from Maxwell-Boltzmann g(c) = f/f_MB - 1", "c [1]", "g [1]") +
            "set xrange [0:4]\nset yrange [-1:3]\n",
        g.str());
    scripts["tail"] = both_terminals(
        "tail",
        preamble("tail", "high-energy tail: -ln(pi^{3/2} f~(c)) versus c", "c [1]", "-ln(pi^{3/2} f~) [1]") +
            "set logscale xy\nset xrange [0.5:6]\n",
        t.str());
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
        std::ostringstream range;
        range << "set cbrange [" << -m << ":" << m << "]\n";
        std::ostringstream p;
        p << "plot '../comparison.csv' using 'e':'nu':'" << column
          << "' with points pt 5 ps 6 palette title '" << column << "'";
        scripts[name] = both_terminals(
            name,
            preamble(name, std::string("molecular-chaos map: ") + column, "e [1]", "nu [1]") +
                "set palette defined (-1 'blue', 0 'white', 1 'red')\nset offsets 0.05, 0.05, 0.02, 0.02\n" +
                range.str() + "set key off\n",
            p.str());
      }
  }

  if (fs::exists(dir / "correlations.csv")) {
    const Csv c = read_csv(dir / "correlations.csv");
    std::set<std::pair<std::string, std::string>> series;  // (e, nu)
    for (const auto& r : c.rows) series.insert({r[c.need("e")], r[c.need("nu")]});
    std::ostringstream lr, sr;
    lr << "plot ";
    sr << "plot 0 with lines lc 'black' dt 2 notitle";
    bool first = true;
    for (const auto& [e, nu] : series) {
      const std::string sel = num_eq("e", e) + " && " + num_eq("nu", nu);
      const std::string label = "e=" + e + " nu=" + nu;
      lr << (first ? "" : ", \\\n     ") << "'../correlations.csv' using (" << sel
         << " && column('parallel') > 0 ? column('r') : NaN):'parallel' with points title '" << label << "'";
      sr << ", \\\n     '../correlations.csv' using (" << sel
         << " ? column('r') : NaN):'approaching':'approaching_se' with yerrorlines title 'approaching "
         << label << "', \\\n     '../correlations.csv' using (" << sel
         << " ? column('r') : NaN):'separating':'separating_se' with yerrorlines title 'separating " << label
         << "'";
      first = false;
    }
    scripts["correlation_long"] =
        both_terminals("correlation_long",
                       preamble("correlation_long", "parallel velocity correlation <c1|| c2||>(r)",
                                "r [sigma]", "<c1|| c2||> [1]") +
                           "set logscale xy\n",
                       lr.str());
    scripts["correlation_short"] = both_terminals(
        "correlation_short",
        preamble("correlation_short", "short range: approaching (pre-collisional) and separating pairs",
                 "r [sigma]", "<c1|| c2||> [1]") +
            "set xrange [1:2]\n",
        sr.str());
  }

  // Structure factors (MD with error bars, fluctuating-hydrodynamics lines)
  // and C(r) with the box theory drawn through the data.
  for (const char* q : {"S_perp", "S_par", "S_nn"}) {
    if (!fs::exists(dir / "structure_factors.csv")) break;
    const Csv c = read_csv(dir / "structure_factors.csv");
    std::set<std::pair<std::string, std::string>> series;  // (e, nu)
    for (const auto& r : c.rows) series.insert({r[c.col("e")], r[c.col("nu")]});
    const std::string col = q;
    std::ostringstream p;
    p << "plot ";
    bool first = true;
    for (const auto& [e, nu] : series) {
      const std::string sel = num_eq("e", e) + " && " + num_eq("nu", nu);
      const std::string label = "e=" + e + " nu=" + nu;
      p << (first ? "" : ", \\\n     ") << "'../structure_factors.csv' using (" << sel
        << " ? column('k') : NaN):'" << col << "':'" << col << "_se' with yerrorbars title 'MD " << label
        << "', \\\n     '../structure_factors.csv' using (" << sel << " ? column('k') : NaN):'" << col
        << "_theory' with lines title 'theory " << label << "'";
      first = false;
    }
    const std::string name = "structure_factor_" + col;
    scripts[name] = both_terminals(
        name,
        preamble(name, col + "(k): MD and linear fluctuating hydrodynamics", "k [1/sigma]", col) +
            "set logscale xy\n",
        p.str());
  }
  if (fs::exists(dir / "correlation_theory.csv")) {
    const Csv c = read_csv(dir / "correlation_theory.csv");
    std::set<std::pair<std::string, std::string>> series;  // (e, nu)
    for (const auto& r : c.rows) series.insert({r[c.col("e")], r[c.col("nu")]});
    std::ostringstream p, sl;
    p << "plot ";
    sl << "plot -1 with lines lc 'black' dt 2 title 'r^{-1}'";
    bool first = true;
    for (const auto& [e, nu] : series) {
      const std::string sel = num_eq("e", e) + " && " + num_eq("nu", nu);
      const std::string label = "e=" + e + " nu=" + nu;
      p << (first ? "" : ", \\\n     ") << "'../correlation_theory.csv' using (" << sel
        << " && column('parallel') > 0 ? column('r') : NaN):'parallel':'parallel_se' with yerrorbars title "
           "'MD "
        << label << "', \\\n     '../correlation_theory.csv' using (" << sel
        << " && column('parallel_theory') > 0 ? column('r') : NaN):'parallel_theory' with lines title 'box "
           "theory "
        << label << "'";
      sl << ", \\\n     '../correlation_theory.csv' using (" << sel
         << " ? column('r') : NaN):'slope':'slope_se'"
         << " with yerrorbars title 'MD " << label << "', \\\n     '../correlation_theory.csv' using (" << sel
         << " ? column('r') : NaN):'slope_theory' with lines title 'box theory " << label << "'";
      first = false;
    }
    scripts["correlation_theory"] = both_terminals(
        "correlation_theory",
        preamble("correlation_theory", "<c1|| c2||>(r): MD and fluctuating hydrodynamics in the same box",
                 "r [sigma]", "<c1|| c2||> [1]") +
            "set logscale xy\n",
        p.str());
    scripts["correlation_slope"] = both_terminals(
        "correlation_slope",
        preamble("correlation_slope", "local slope d ln C / d ln r", "r [sigma]", "slope [1]") +
            "set logscale x\nset yrange [-5:1]\n",
        sl.str());
  }

  if (fs::exists(dir / "collision_speeds.csv")) {
    // Measured collision fractions over the molecular-chaos ones for the
    // measured f: 1 everywhere if the colliding pairs are uncorrelated.
    const Csv c = read_csv(dir / "collision_speeds.csv");
    std::set<std::pair<std::string, std::string>> series;  // (e, nu)
    for (const auto& r : c.rows) series.insert({r[c.need("e")], r[c.need("nu")]});
    std::ostringstream p;
    p << "plot 1 with lines lc 'black' dt 2 title 'molecular chaos'";
    for (const auto& [e, nu] : series)
      p << ", \\\n     '../collision_speeds.csv' using (" << num_eq("e", e) << " && " << num_eq("nu", nu)
        << " && column('chaos_a2') > 1e-5 ? column('x') : NaN):'ratio':'ratio_se'"
        << " with yerrorlines title 'e=" << e << " nu=" << nu << "'";
    scripts["collision_speeds"] = both_terminals(
        "collision_speeds",
        preamble("collision_speeds", "normal relative speed at collision over molecular chaos (measured f)",
                 "x = |g.n|/(2 sqrt(T)) [1]", "P(x) / P_{chaos}(x) [1]") +
            "set xrange [0:3.5]\nset yrange [0:4]\n",
        p.str());
  }

  if (fs::exists(dir / "convergence.csv")) {
    const Csv c = read_csv(dir / "convergence.csv");
    std::set<std::string> methods;
    for (const auto& r : c.rows) methods.insert(r[c.need("method")]);
    std::ostringstream p;
    p << "plot ";
    bool first = true;
    for (const auto& m : methods) {
      p << (first ? "" : ", \\\n     ") << "'../convergence.csv' using (strcol('method') eq '" << m
        << "' ? column('seconds') : NaN):'error' with linespoints title '" << m << "'";
      first = false;
    }
    scripts["convergence"] = both_terminals(
        "convergence",
        preamble("convergence", "error of a2 versus run time", "CPU seconds [s]", "error of a2 [1]") +
            "set logscale xy\n",
        p.str());
  }

  std::vector<std::string> names;
  if (scripts.empty()) return names;
  fs::create_directories(figs);
  for (const auto& [name, script] : scripts) {
    write_file_atomic((figs / (name + ".gp")).string(), script);
    const std::string cmd =
        "cd '" + figs.string() + "' && gnuplot '" + name + ".gp' >'" + name + ".log' 2>&1";
    if (std::system(cmd.c_str()) != 0)
      throw std::runtime_error("gnuplot failed on " + (figs / (name + ".gp")).string() + " (see " +
                               (figs / (name + ".log")).string() + "; is gnuplot-nox installed?)");
    fs::remove(figs / (name + ".log"));
    names.push_back(name);
  }
  return names;
}

}  // namespace granular::compare
