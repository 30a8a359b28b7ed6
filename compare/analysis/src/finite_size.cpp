#include "granular/compare/analysis/finite_size.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "granular/compare/base/table.hpp"
#include "granular/compare/harness/scene.hpp"

namespace granular::compare {

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream is(line);
  while (std::getline(is, cell, ',')) out.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

class RowReader {
 public:
  RowReader(const std::string& origin, int line, const std::vector<std::string>& cells)
      : origin_(origin), line_(line), cells_(cells) {}

  [[noreturn]] void fail(std::size_t col, const std::string& message) const {
    throw FiniteSizeError(origin_ + ":" + std::to_string(line_) + ": " + finite_size_columns().at(col) +
                          ": " + message);
  }
  const std::string& text(std::size_t col) const { return cells_.at(col); }
  double number(std::size_t col) const {
    const std::string& t = cells_.at(col);
    errno = 0;
    char* end = nullptr;
    const double x = std::strtod(t.c_str(), &end);
    if (t.empty() || end != t.c_str() + t.size() || errno == ERANGE || !std::isfinite(x))
      fail(col, "'" + t + "' is not a finite number");
    return x;
  }
  double non_negative(std::size_t col) const {
    const double x = number(col);
    if (x < 0) fail(col, format_double(x) + " is outside [0, inf)");
    return x;
  }
  std::uint64_t count(std::size_t col, std::uint64_t lo) const {
    const double x = number(col);
    if (x != std::floor(x) || x < static_cast<double>(lo) || x > 1e15)
      fail(col, "'" + text(col) + "' is not an integer in [" + std::to_string(lo) + ", 1e15]");
    return static_cast<std::uint64_t>(x);
  }

 private:
  const std::string& origin_;
  int line_;
  const std::vector<std::string>& cells_;
};

}  // namespace

const std::vector<std::string>& finite_size_columns() {
  static const std::vector<std::string> cols = {
      "e",     "nu",       "kick_scheme",      "kick_ratio", "model", "a2_inf", "a2_inf_se",
      "slope", "slope_se", "cov_a2_inf_slope", "n_min",      "n_max", "chi2",   "dof"};
  return cols;
}

std::vector<FiniteSizeFit> parse_finite_size(const std::string& text, const std::string& origin) {
  const auto& cols = finite_size_columns();
  std::vector<FiniteSizeFit> fits;
  std::istringstream is(text);
  std::string line;
  bool header = false;
  for (int number = 1; std::getline(is, line); ++number) {
    const std::string t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    const std::vector<std::string> cells = split(t);
    if (!header) {
      if (cells != cols) {
        std::string want;
        for (const auto& c : cols) want += (want.empty() ? "" : ",") + c;
        throw FiniteSizeError(origin + ":" + std::to_string(number) + ": header: '" + t + "' is not '" +
                              want + "'");
      }
      header = true;
      continue;
    }
    if (cells.size() != cols.size())
      throw FiniteSizeError(origin + ":" + std::to_string(number) + ": row: " + std::to_string(cells.size()) +
                            " cells, expected " + std::to_string(cols.size()));
    const RowReader r(origin, number, cells);
    FiniteSizeFit f;
    f.e = r.number(0);
    if (f.e < 0 || f.e > 1) r.fail(0, format_double(f.e) + " is outside [0, 1]");
    f.nu = r.number(1);
    if (!(f.nu > 0 && f.nu < 0.74)) r.fail(1, format_double(f.nu) + " is outside (0, 0.74)");
    f.kick_scheme = r.text(2);
    if (f.kick_scheme != "sync" && f.kick_scheme != "pairs")
      r.fail(2, "'" + f.kick_scheme + "' is not sync or pairs");
    f.kick_ratio = r.number(3);
    if (!(f.kick_ratio > 0)) r.fail(3, format_double(f.kick_ratio) + " is outside (0, inf)");
    if (r.text(4) != "1/N" && r.text(4) != "1/L") r.fail(4, "'" + r.text(4) + "' is not 1/N or 1/L");
    // R: MD's range (md/src/params.cpp, kick_ratio in [1e-3, 1e6]).
    if (f.kick_ratio < 1e-3 || f.kick_ratio > 1e6)
      r.fail(3, format_double(f.kick_ratio) + " is outside [0.001, 1e6]");
    f.n_min = r.count(10, 2);
    f.n_max = r.count(11, 2);
    // MD's particle range (md/src/params.cpp: [2, 2^31]).
    const std::uint64_t n_cap = std::uint64_t{1} << 31;
    if (f.n_min > n_cap) r.fail(10, std::to_string(f.n_min) + " is outside [2, 2147483648]");
    if (f.n_max > n_cap) r.fail(11, std::to_string(f.n_max) + " is outside [2, 2147483648]");
    if (f.n_max < f.n_min)
      r.fail(11, std::to_string(f.n_max) + " is below n_min = " + std::to_string(f.n_min));
    // a2 is a correction to the Maxwellian: <c^4> >= <c^2>^2 (Cauchy-Schwarz)
    // gives a2 >= -2/5 in d = 3; |a2| of a granular gas stays well below 1
    // (docs/physics.md), so [-0.4, 1] holds every physical fit. Its SE is
    // at most that range.
    f.a2_inf = r.number(5);
    if (f.a2_inf < -0.4 || f.a2_inf > 1) r.fail(5, format_double(f.a2_inf) + " is outside [-0.4, 1]");
    f.a2_inf_se = r.number(6);
    if (f.a2_inf_se < 0 || f.a2_inf_se > 1) r.fail(6, format_double(f.a2_inf_se) + " is outside [0, 1]");
    // The slope is bounded by what it does to a2: the finite-size part
    // slope x(N) at the smallest fitted size n_min (x largest there) is a
    // change of a2, so it lies in [-1, 1]; its SE likewise (a slope of 1e308
    // printed finite_size = 5e304).
    f.model = r.text(4) == "1/N" ? FiniteSizeFit::Model::InverseN : FiniteSizeFit::Model::InverseL;
    const double x_max = finite_size_x(f, f.n_min);
    const double slope_cap = 1.0 / x_max;
    f.slope = r.number(7);
    if (std::abs(f.slope) > slope_cap)
      r.fail(7, format_double(f.slope) + " is outside [" + format_double(-slope_cap) + ", " +
                    format_double(slope_cap) + "] (|slope x(n_min)| <= 1)");
    f.slope_se = r.number(8);
    if (f.slope_se < 0 || f.slope_se > slope_cap)
      r.fail(8, format_double(f.slope_se) + " is outside [0, " + format_double(slope_cap) +
                    "] (slope_se x(n_min) <= 1)");
    // A covariance is bounded by the product of the SEs (Cauchy-Schwarz); 1%
    // slack for the rounding of the printed values.
    f.cov_a2_inf_slope = r.number(9);
    const double cov_cap = 1.01 * f.a2_inf_se * f.slope_se;
    if (std::abs(f.cov_a2_inf_slope) > cov_cap)
      r.fail(9, format_double(f.cov_a2_inf_slope) + " is outside [" + format_double(-cov_cap) + ", " +
                    format_double(cov_cap) + "] (|cov| <= 1.01 a2_inf_se slope_se)");
    f.chi2 = r.non_negative(12);
    // chi2 of a fit over at most 2^31 sizes; dof likewise.
    if (f.chi2 > 1e15) r.fail(12, format_double(f.chi2) + " is outside [0, 1e15]");
    f.dof = static_cast<int>(r.count(13, 0));
    for (const auto& g : fits)
      if (g.e == f.e && g.nu == f.nu && g.kick_scheme == f.kick_scheme && g.kick_ratio == f.kick_ratio)
        r.fail(0, "a second row for e = " + format_double(f.e) + ", nu = " + format_double(f.nu) + ", " +
                      f.kick_scheme + ", R = " + format_double(f.kick_ratio));
    fits.push_back(f);
  }
  if (!header) throw FiniteSizeError(origin + ": header: missing (an empty file)");
  return fits;
}

std::vector<FiniteSizeFit> read_finite_size(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in || std::filesystem::is_directory(path))
    throw FiniteSizeError(path + ": cannot read the finite-size table");
  std::ostringstream os;
  os << in.rdbuf();
  return parse_finite_size(os.str(), path);
}

std::string default_finite_size_file() {
  return (std::filesystem::path(builtin_scene_dir()).parent_path() / "finite_size.csv").string();
}

const FiniteSizeFit* match_finite_size(const std::vector<FiniteSizeFit>& fits, double e, double nu,
                                       const std::string& kick_scheme, double kick_ratio,
                                       std::uint64_t particles) {
  for (const auto& f : fits)
    if (std::abs(f.e - e) <= 1e-9 && std::abs(f.nu - nu) <= 1e-9 && f.kick_scheme == kick_scheme &&
        std::abs(f.kick_ratio - kick_ratio) <= 1e-9 * kick_ratio && f.n_min <= particles)
      return &f;
  return nullptr;
}

double finite_size_x(const FiniteSizeFit& fit, std::uint64_t particles) {
  const double N = static_cast<double>(particles);
  if (fit.model == FiniteSizeFit::Model::InverseN) return 1.0 / N;
  // The box side at volume fraction nu: L^3 = N / n, n = 6 nu / pi.
  return 1.0 / std::cbrt(N * std::numbers::pi / (6.0 * fit.nu));
}

Estimate finite_size_part(const FiniteSizeFit& fit, std::uint64_t particles, double box) {
  const double x =
      fit.model == FiniteSizeFit::Model::InverseN ? 1.0 / static_cast<double>(particles) : 1.0 / box;
  return {fit.slope * x, std::abs(x) * fit.slope_se, 0};
}

}  // namespace granular::compare
