#pragma once
// The finite-size fits of MD's a2 (data/finite_size.csv; its source and the
// command that regenerates it: data/README.md): one row per (e, nu,
// kick_scheme, kick_ratio) with the weighted least-squares fit
// a2(N) = a2_inf + slope x(N), x = 1/N or 1/L.
// This is the one reader of that file; the decomposition of MD - theory
// (decomposition.hpp) takes its finite-size part from it.
#include <cstdint>
#include <string>
#include <vector>

#include "granular/compare/base/values.hpp"
#include "granular/compare/stats/batch_means.hpp"

namespace granular::compare {

/// A malformed finite-size file. what() reads "FILE:LINE: COLUMN: message".
class FiniteSizeError : public UsageError {
 public:
  using UsageError::UsageError;
};

struct FiniteSizeFit {
  enum class Model { InverseN, InverseL };  ///< "1/N" or "1/L" (L: box side [sigma])
  double e = 0, nu = 0;
  std::string kick_scheme;  ///< "sync" or "pairs" (md.kick_scheme of the fitted MD runs)
  double kick_ratio = 0;
  Model model = Model::InverseN;
  double a2_inf = 0, a2_inf_se = 0;
  double slope = 0, slope_se = 0;
  double cov_a2_inf_slope = 0;
  std::uint64_t n_min = 0, n_max = 0;  ///< the fit's range of particle numbers
  double chi2 = 0;
  int dof = 0;
};

/// The columns of the file, in order.
const std::vector<std::string>& finite_size_columns();

/// Parses the file's text (`origin` names it in errors). Lines starting with
/// '#' and blank lines are skipped; the first other line is the header and
/// must list finite_size_columns() in order. Every value is checked against
/// its physical range (finite numbers; e in [0, 1], nu in (0, 0.74),
/// kick_scheme sync or pairs, kick_ratio in (0, 1e6], model 1/N or 1/L;
/// 2 <= n_min <= n_max <= 2^31; a2_inf in [-0.4, 1], a2_inf_se in [0, 1];
/// |slope| and slope_se at most 1/x(n_min), so that the finite-size part
/// stays a change of a2 of at most 1; |cov| <= 1.01 a2_inf_se slope_se;
/// chi2 in [0, 1e15], dof >= 0); two rows for the same (e, nu, kick_scheme,
/// kick_ratio) are an error. Throws FiniteSizeError.
std::vector<FiniteSizeFit> parse_finite_size(const std::string& text, const std::string& origin);

/// Reads and parses a file; a missing or unreadable file is a FiniteSizeError.
std::vector<FiniteSizeFit> read_finite_size(const std::string& path);

/// data/finite_size.csv beside the built-in scenes (builtin_scene_dir()/..).
std::string default_finite_size_file();

/// The row that applies to an MD run: same (e, nu) to 1e-9, same kick scheme
/// and kick ratio (relative 1e-9), and particles >= n_min; nullptr when none
/// does (not measured). Beyond n_max the fit's own extrapolation towards
/// N = infinity applies (x(N) -> 0, the a2_inf the fit exists to give), e.g.
/// at L = 105.3 and nu = 0.0429 (N = 95,663) for a fit measured up to 95,495.
const FiniteSizeFit* match_finite_size(const std::vector<FiniteSizeFit>& fits, double e, double nu,
                                       const std::string& kick_scheme, double kick_ratio,
                                       std::uint64_t particles);

/// x(N) of the fit's model at N particles: 1/N, or 1/L with L the side of the
/// cubic box at the fit's nu, L^3 = N pi / (6 nu) [sigma].
double finite_size_x(const FiniteSizeFit& fit, std::uint64_t particles);

/// The finite-size part of MD at N particles in a box of side L [sigma]:
/// fs(N) = a2(N) - a2_inf = slope x(N), SE |x(N)| slope_se (the fit's own
/// error; independent of the run it is subtracted from).
Estimate finite_size_part(const FiniteSizeFit& fit, std::uint64_t particles, double box);

}  // namespace granular::compare
