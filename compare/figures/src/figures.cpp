#include "granular/compare/figures/figures.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include <unistd.h>

#include "figure_specs.hpp"
#include "figure_style.hpp"
#include "granular/compare/base/io.hpp"
#include "granular/compare/base/table.hpp"
#include "granular/compare/base/values.hpp"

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

namespace figure_detail {

// ---- tables and gnuplot text (declared in figure_specs.hpp) ----------------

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

std::string q(const std::string& s) {
  std::string o = "'";
  for (char ch : s) o += ch == '\'' ? std::string("''") : std::string(1, ch);
  return o + "'";
}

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

std::string log_axis(char a) {
  const std::string x(1, a);
  return "set logscale " + x + "\nset format " + x + " '10^{%L}'\nset " + x + "tics 10\nset m" + x +
         "tics 10\n";
}

std::string key(const std::string& where, int maxcols) {
  if (where == "outside") return "set key outside right top vertical Left reverse width -2\n";
  if (where == "below")
    return "set key outside below center horizontal maxcols " + std::to_string(maxcols > 0 ? maxcols : 3) +
           " Left reverse\n";
  return "set key inside " + where + " vertical Left reverse\n";
}

std::string plot_of(const std::vector<std::string>& clauses) {
  std::string s = "  plot ";
  for (std::size_t i = 0; i < clauses.size(); ++i) s += (i ? ", \\\n       " : "") + clauses[i];
  return s;
}

std::string sel_of(const SeriesKey& k) { return num_eq("e", k.first) + " && " + num_eq("nu", k.second); }

std::string lt(std::size_t i) { return " lt " + std::to_string(i + 1); }
std::string lt_open(std::size_t i) { return " lt " + std::to_string(i % 8 + 9); }

std::string legend_entry(const std::string& style, const std::string& title) {
  return "NaN with " + style + " title " + q(title);
}

std::string fmt_num(double x) {
  std::ostringstream o;
  o.precision(6);
  o << x;
  return o.str();
}

// ---- the distribution and tail family --------------------------------------

void distribution_figures(const fs::path& dir, std::vector<Figure>& figures) {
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
}

namespace {

// The columns a figure's script reads from the tables of the result
// directory: in each plot clause that starts with '../FILE' (clauses are one
// line each, plot_of), column('X') and the using specifiers 'X' (after
// "using " or ':') are numbers, strcol('X') is text.
struct TableUse {
  std::set<std::string> numeric, text;
};

void collect(const std::string& clause, const std::string& open, std::set<std::string>& into) {
  for (std::size_t at = clause.find(open); at != std::string::npos; at = clause.find(open, at + 1)) {
    const std::size_t from = at + open.size(), to = clause.find('\'', from);
    if (to != std::string::npos) into.insert(clause.substr(from, to - from));
  }
}

std::map<std::string, TableUse> table_uses(const std::string& body) {
  std::map<std::string, TableUse> uses;
  const std::string mark = "'../";
  for (std::size_t at = body.find(mark); at != std::string::npos; at = body.find(mark, at + 1)) {
    const std::size_t name_end = body.find('\'', at + mark.size());
    if (name_end == std::string::npos) break;
    const std::string file = body.substr(at + mark.size(), name_end - at - mark.size());
    const std::size_t end = std::min(body.find('\n', name_end), body.find(mark, name_end));
    const std::string clause =
        body.substr(name_end, end == std::string::npos ? std::string::npos : end - name_end);
    TableUse& u = uses[file];
    collect(clause, "column('", u.numeric);
    collect(clause, "using '", u.numeric);
    collect(clause, ":'", u.numeric);
    collect(clause, "strcol('", u.text);
  }
  return uses;
}

// Every table a figure reads is checked before anything is written: the
// columns its script uses exist (gnuplot drew a figure without them, exit 0
// and no message), and each cell it reads as a number is one. NaN (and an
// empty cell) marks a missing value and is left out by gnuplot; text and
// +-inf are refused, naming file, row and column (inf made gnuplot fail
// half-way through the figures).
void check_tables(const fs::path& dir, const std::vector<Figure>& figures) {
  std::map<std::string, Csv> tables;
  for (const Figure& f : figures)
    for (const auto& [file, use] : table_uses(f.body)) {
      auto it = tables.find(file);
      if (it == tables.end()) it = tables.emplace(file, read_csv(dir / file)).first;
      const Csv& c = it->second;
      for (const std::string& name : use.text) (void)c.need(name);
      for (const std::string& name : use.numeric) {
        const std::size_t col = c.need(name);
        for (std::size_t k = 0; k < c.rows.size(); ++k) {
          const std::string& t = c.rows[k][col];
          if (t.empty()) continue;
          char* end = nullptr;
          const double x = std::strtod(t.c_str(), &end);
          const std::string where = c.file + ": row " + std::to_string(k + 1) + ", column " + name + ": ";
          if (end != t.c_str() + t.size()) throw UsageError(where + "'" + t + "' is not a number");
          if (std::isinf(x))
            throw UsageError(where + t +
                             " is not finite (figures draw finite values; nan marks a missing one)");
        }
      }
    }
}

// gnuplot on PATH, as std::system's shell would find it.
bool gnuplot_found() {
  const char* path = std::getenv("PATH");
  std::string p = path ? path : "";
  std::size_t start = 0;
  while (start <= p.size()) {
    const std::size_t end = std::min(p.find(':', start), p.size());
    const fs::path candidate = fs::path(start == end ? "." : p.substr(start, end - start)) / "gnuplot";
    if (::access(candidate.c_str(), X_OK) == 0) return true;
    start = end + 1;
  }
  return false;
}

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

}  // namespace

}  // namespace figure_detail

FigureFiles figure_files(const std::string& dir_text) {
  using namespace figure_detail;
  const fs::path dir(dir_text);
  FigureFiles out;
  std::vector<Figure> figures;
  sonine_figures(dir, figures);
  distribution_figures(dir, figures);
  chaos_map_figures(dir, figures);
  const CorrelationBins cb = correlation_bins(dir, out);
  correlation_figures(dir, cb, figures);
  structure_factor_figures(dir, figures);
  correlation_theory_figures(cb, out, figures);
  collision_speed_figures(dir, figures);
  hydro_fields_figures(dir, figures);
  convergence_figures(dir, figures);

  check_tables(dir, figures);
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
  if (!figure_detail::gnuplot_found())
    throw std::runtime_error("gnuplot is not on PATH: install gnuplot-nox to draw the figures of " +
                             dir_text);
  fs::create_directories(figs);
  for (const auto& [name, content] : files.files) write_file_atomic((figs / name).string(), content);
  std::vector<std::string> drawn;
  for (const auto& name : files.figures) {
    const fs::path log = figs / (name + ".log");
    const std::string cmd =
        "cd '" + figs.string() + "' && gnuplot '" + name + ".gp' >'" + name + ".log' 2>&1";
    if (std::system(cmd.c_str()) != 0) {
      // A figure whose series hold no finite value (every task of a part not
      // run yet, or failed) is left out, its log saying why; any other
      // failure is an error.
      const std::string text = fs::exists(log) ? read_file(log.string()) : std::string();
      const bool empty = text.find("no valid points") != std::string::npos &&
                         (text.find("value undefined") != std::string::npos ||
                          text.find("range is invalid") != std::string::npos);
      if (empty) {
        for (const char* ext : {".svg", ".png"}) fs::remove(figs / (name + ext));
        continue;
      }
      // Never a partial set: the figures drawn so far go too.
      for (const auto& done : drawn)
        for (const char* ext : {".svg", ".png"}) fs::remove(figs / (done + ext));
      for (const char* ext : {".svg", ".png"}) fs::remove(figs / (name + ext));
      throw std::runtime_error("gnuplot failed on " + (figs / (name + ".gp")).string() + " (see " +
                               log.string() + ")");
    }
    fs::remove(log);
    drawn.push_back(name);
  }
  return drawn;
}

}  // namespace granular::compare
