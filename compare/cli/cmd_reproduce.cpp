// granular reproduce: the observables of the reference study (Moon, Shattuck
// & Swift, PRE 64, 031303 (2001); docs/physics.md items 1-8), each scene's
// tables and figures, and a Markdown report that sets every measured number
// beside its theory value.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "commands.hpp"
#include "granular/compare/decomposition.hpp"
#include "granular/compare/figures.hpp"
#include "granular/compare/io.hpp"
#include "granular/compare/runner.hpp"
#include "granular/compare/scene.hpp"
#include "granular/theory/closed_forms.hpp"
#include "granular/theory/enskog.hpp"
#include "report_format.hpp"

namespace granular::cli {

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace {

struct Part {
  const char* scene;
  const char* items;  // observables of the brief ("" for a part beyond them)
  const char* title;
  std::vector<std::string> sets = {};        // every scale, after the scale's and before the user's --set
  std::vector<std::string> small_sets = {};  // --scale small only, after small_scale
};
// The last two are the decomposition of MD - theory (issue 19 item 4): the
// reference study's protocol (pair kicks, R = 10, its box) and the
// workbench's (synchronous kicks), each with DSMC driven alike and by exact
// white noise; the report sets them side by side (decomposition_section).
const std::vector<Part> parts = {
    {"fig-distribution",
     "1, 5",
     "Speed distribution f(c), g(c) and the high-energy tail",
     {},
     {"dsmc.tail_samples=1e6"}},
    {"fig-a2-vs-e", "2, 3", "a2 (and a3..a5) versus e at nu = 0.214"},
    {"fig-density", "4", "a2 and a4 versus nu"},
    {"fig-correlations", "6, 7", "Velocity correlations: long range and at contact"},
    {"decomposition",
     "",
     "The reference study's protocol: MD with pair kicks, R = 10",
     {},
     {"sampling.snapshots=50"}},
    {"decomposition",
     "",
     "The workbench's protocol: MD with synchronous kicks, R = 10",
     {"md.kick_scheme=sync", "scene.name=decomposition-sync"},
     {"sampling.snapshots=50"}},
};
constexpr std::size_t first_decomposition_part = 4;

// Reduced sizes for --scale small (every scene, before the user's --set).
const std::vector<std::string> small_scale = {"md.box=", "md.particles=2000", "dsmc.particles=20000",
                                              "sampling.snapshots=10", "sampling.transient=20"};

using report::find;
using report::fmt;
using report::pm;

// The report section of one part.
std::string section(const Part& part, const compare::Scene& s, const std::vector<compare::MethodResult>& rs,
                    double wall, std::size_t reused, const std::string& command) {
  using compare::Method;
  std::ostringstream md;
  // Tasks finished by an earlier invocation are reused: their own run times
  // and program versions, as recorded when they ran, are reported too.
  double task_seconds = 0;
  std::set<std::string> versions;
  for (const auto& r : rs) {
    task_seconds += r.seconds;
    if (!r.version.empty()) versions.insert(r.version);
  }
  std::string version_list;
  for (const auto& v : versions) version_list += (version_list.empty() ? "" : ", ") + v;
  md << "## " << part.title
     << (*part.items ? std::string(" (brief items ") + part.items + ")" : std::string()) << "\n\n"
     << "Scene `" << s.name << "`, seed " << s.seed << ", " << s.sampling.snapshots << " snapshots "
     << fmt(s.sampling.interval) << " collision times apart after " << fmt(s.sampling.transient)
     << "; wall time "
     << (reused > 0 ? "– (" + std::to_string(reused) + " of " + std::to_string(rs.size()) +
                          " tasks reused from an earlier invocation)"
                    : fmt(wall, 3) + " s")
     << ", task time " << fmt(task_seconds, 4) << " s (sum over tasks as each ran; version " << version_list
     << "). Tables and figures: `" << s.name << "/`. Command: `" << command << "`.\n\n"
     << "Errors are standard errors of the mean over snapshots.\n\n";
  int significant = 0, compared = 0, pre_nonzero = 0, pre_measured = 0, slow = 0;
  md << "| e | nu | a2 first Sonine | a2 theory (K = " << s.theory.order << ") |";
  for (Method m : s.methods)
    if (m != Method::TheoryHs && m != Method::TheoryMm) md << " a2 " << compare::method_name(m) << " |";
  const bool md_dsmc = s.has(Method::Md) && s.has(Method::DsmcHs);
  if (md_dsmc) md << " MD − DSMC [SE] |";
  if (s.has(Method::Md)) md << " ν_coll MD/Enskog |";
  md << "\n|---|---|---|---|";
  for (Method m : s.methods)
    if (m != Method::TheoryHs && m != Method::TheoryMm) md << "---|";
  if (md_dsmc) md << "---|";
  if (s.has(Method::Md)) md << "---|";
  md << "\n";
  for (const auto& p : compare::scene_points(s)) {
    md << "| " << fmt(p.e) << " | " << fmt(p.nu) << " | " << fmt(theory::a2_hard_spheres(3, p.e)) << " | ";
    const auto* th = find(rs, Method::TheoryHs, p.index);
    md << (th ? fmt(th->a.at(0).value) : "–") << " |";
    for (Method m : s.methods) {
      if (m == Method::TheoryHs || m == Method::TheoryMm) continue;
      const auto* r = find(rs, m, p.index);
      md << " " << (r ? pm(r->a.at(0)) : "–") << " |";
    }
    if (md_dsmc) {
      const auto *a = find(rs, Method::Md, p.index), *b = find(rs, Method::DsmcHs, p.index);
      if (a && b) {
        const double nse =
            (a->a[0].value - b->a[0].value) / std::hypot(a->a[0].standard_error, b->a[0].standard_error);
        md << " " << fmt(nse, 2) << " |";
        ++compared;
        if (std::abs(nse) > 3) ++significant;
      } else {
        md << " – |";
      }
    }
    if (s.has(Method::Md)) {
      const auto* r = find(rs, Method::Md, p.index);
      md << " " << (r ? fmt(r->collision_frequency.value / r->enskog_frequency) : "–") << " |";
    }
    md << "\n";
  }
  md << "\n";
  // Sonine coefficients a_2..a_K of the simulations (brief items 3, 4).
  md << "| method | e | nu |";
  for (int k = 2; k <= s.max_order; ++k) md << " a" << k << " |";
  md << "\n|---|---|---|";
  for (int k = 2; k <= s.max_order; ++k) md << "---|";
  md << "\n";
  for (const auto& r : rs) {
    if (r.method == Method::TheoryHs || r.method == Method::TheoryMm) continue;
    md << "| " << compare::method_name(r.method) << " | " << fmt(r.point.e) << " | " << fmt(r.point.nu)
       << " |";
    for (const auto& a : r.a) md << " " << pm(a) << " |";
    md << "\n";
  }
  md << "\n";
  if (s.wants("correlations")) {
    md << "| e | nu | pre-collisional at r = 1.053 | pre at contact | post at contact | decay exponent (fit "
          "range) | "
          "g(σ)/χ | <|g·n|>/(2√T) at collision | molecular chaos, measured f | molecular chaos, first Sonine "
          "|\n"
          "|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& p : compare::scene_points(s)) {
      const auto* r = find(rs, Method::Md, p.index);
      if (!r || !r->chaos.measured) continue;
      const auto& c = r->chaos;
      ++pre_measured;
      if (std::abs(c.pre_first_shell.value) > 3 * c.pre_first_shell.standard_error) ++pre_nonzero;
      if (c.mean_normal_speed_reference.value - c.mean_normal_speed.value >
          3 * std::hypot(c.mean_normal_speed.standard_error, c.mean_normal_speed_reference.standard_error))
        ++slow;
      md << "| " << fmt(p.e) << " | " << fmt(p.nu) << " | " << pm(c.pre_first_shell) << " | "
         << pm(c.pre_contact) << " | " << pm(c.post_contact) << " | " << fmt(c.decay_exponent, 3) << " ± "
         << fmt(c.decay_exponent_se, 2) << " (" << fmt(c.fit_from, 3) << "–" << fmt(c.fit_to, 3) << ") | "
         << fmt(c.g_contact.value / c.chi) << " | " << pm(c.mean_normal_speed) << " | "
         << pm(c.mean_normal_speed_reference) << " | " << fmt(c.mean_normal_speed_chaos, 4) << " |\n";
    }
    md << "\nThe contact values are least-squares fifth-order polynomials over 1 < r/σ < 2 extrapolated to r "
          "= σ; "
          "their error bars cover the noise only, not the model error of the extrapolation. The "
          "molecular-chaos "
          "mean normal speed at collision is measured for the simulated f (random pairs of the snapshots "
          "weighted by "
          "|g|) and given to first Sonine order, (√π/2)/(1 − a2/16) (Maxwellian: 0.8862); "
          "the distribution bin by bin is in `collision_speeds.csv` and the figure `collision_speeds`.\n\n";
  }
  if (s.wants("structure_factors")) md << report::structure_factor_section(rs);
  for (const auto& r : rs)
    if (r.failed)
      md << "- " << compare::method_name(r.method) << " at e = " << fmt(r.point.e)
         << ", nu = " << fmt(r.point.nu) << ": " << r.note << "\n";
  md << "\n**Findings.** ";
  if (md_dsmc)
    md << "a2(MD) differs from a2(DSMC) by more than 3 standard errors at " << significant << " of "
       << compared << " points. ";
  if (s.wants("correlations"))
    md << "The pre-collisional correlation in the first shell is non-zero beyond 3 standard errors at "
       << pre_nonzero << " of " << pre_measured
       << " points (molecular chaos says it is zero), and the mean normal "
       << "speed at collision is below the molecular-chaos value for the measured f by more than 3 standard "
          "errors "
       << "at " << slow << " of " << pre_measured << " points. ";
  if (s.wants("distribution")) md << "g(c) and the tail are in the figures `g_of_c` and `tail`. ";
  md << "\n\n";
  if (s.wants("tail")) md << report::tail_section(s, rs);
  return md.str();
}

// Estimated CPU seconds of one task on one core of the project's machine:
// collisions = N (transient + snapshots x interval) / 2 at the measured rates
// of md/README.md ("Current figures": reference box, lower ends of the
// ranges, 1.6e5 collisions/s with synchronous kicks and 1.0e5 with random
// pairs at R = 10, the latter measured at N = 95,495 and used for every N;
// smaller boxes run faster) and dsmc/README.md (1e7
// accepted collisions/s with exact forcing; kicks at R = 10 add 170 ns
// (sync) or 280 ns (pairs) per collision). Hard-sphere DSMC of a scene that
// wants the tail runs with the majorant 12 and a histogram per snapshot:
// 4.6e6 collisions/s (docs/measurements/tail.md), for its sampling and for
// the dsmc.tail_samples snapshots (N tail_interval / 2 collisions each).
// Theory: nothing. The correlation and structure-factor estimators are not included.
double estimated_seconds(const compare::Scene& s, const compare::Task& t) {
  using compare::Method;
  const double per_particle = s.sampling.transient + s.sampling.snapshots * s.sampling.interval;
  switch (t.method) {
    case Method::Md: {
      const double n = s.md.box ? std::round(theory::number_density(t.point.nu) * std::pow(*s.md.box, 3))
                                : static_cast<double>(*s.md.particles);
      return n * per_particle / 2 / (s.md.random_pairs ? 1.0e5 : 1.6e5);
    }
    case Method::DsmcHs:
    case Method::DsmcMm:
    case Method::DsmcMatched: {
      const double n = static_cast<double>(s.dsmc.particles);
      const double collisions = n * per_particle / 2 + static_cast<double>(compare::dsmc_tail_snapshots(s)) *
                                                           n * s.dsmc.tail_interval / 2;
      const double per_collision = s.wants("tail") && t.method != Method::DsmcMm ? 1 / 4.6e6 : 1 / 1.0e7;
      if (t.method != Method::DsmcMatched) return collisions * per_collision;
      return collisions * (per_collision + (s.md.random_pairs ? 280e-9 : 170e-9));
    }
    default:
      return 0.0;
  }
}

struct Cost {
  double md = 0, dsmc = 0;
  double total() const { return md + dsmc; }
};
Cost estimated_cost(const compare::Scene& s) {
  Cost c;
  for (const auto& t : compare::scene_tasks(s, compare::scene_points(s)))
    (t.method == compare::Method::Md ? c.md : c.dsmc) += estimated_seconds(s, t);
  return c;
}
std::string cost_line(const compare::Scene& s, int jobs) {
  const Cost c = estimated_cost(s);
  std::ostringstream os;
  os << "estimated CPU time " << fmt(c.total(), 3) << " s (MD " << fmt(c.md, 3) << " s, DSMC "
     << fmt(c.dsmc, 3) << " s), about " << fmt(c.total() / std::max(1, jobs), 3) << " s wall with " << jobs
     << " jobs"
     << (s.wants("correlations") || s.wants("structure_factors") ? ", plus the correlation estimators" : "");
  return os.str();
}

// The decomposition section: MD - theory at each point of both protocols,
// split into its causes (compare/include/granular/compare/decomposition.hpp).
struct DecompositionRun {
  const compare::Scene* scene;
  const std::vector<compare::MethodResult>* results;
  const compare::DecompositionInputs* inputs;
};
std::string decomposition_section(const std::vector<DecompositionRun>& runs,
                                  const std::string& finite_size_source) {
  using compare::Method;
  std::ostringstream md;
  md << "## MD − theory split into its causes: Sonine truncation, forcing, finite size, molecular chaos\n\n"
     << "Issue 19 item 4; definitions and the identity in docs/physics.md, \"Decomposition of MD − theory\". "
     << "In a2, ± standard errors of the mean over snapshots (parts in quadrature):\n\n"
     << "- MD − theory(K) = chaos + forcing − Sonine, and chaos = finite size + chaos(N = ∞);\n"
     << "- Sonine = theory(K) − DSMC(exact white noise); forcing = DSMC(MD's kicks) − DSMC(exact), beside "
        "the "
     << "discrete-forcing theory's a2(kicks, R) − a2(white noise); chaos = MD − DSMC(MD's kicks); finite "
        "size = "
     << "MD(N) − MD(N → ∞) from " << finite_size_source << ".\n\n"
     << "| kicks | e | nu | N (MD) | MD − theory | chaos | forcing | forcing, theory | Sonine | finite size "
        "| "
        "chaos at N = ∞ |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
  auto pmx = [](const compare::Estimate& x) {
    return std::isfinite(x.value)
               ? (std::isfinite(x.standard_error) ? fmt(x.value, 3) + " ± " + fmt(x.standard_error, 2)
                                                  : fmt(x.value, 3))
               : std::string("–");
  };
  int sonine_small = 0, points = 0, fs_measured = 0, md_points = 0;
  std::ostringstream per_scheme;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const DecompositionRun& run = runs[k];
    const compare::Scene& s = *run.scene;
    int f_ok = 0, f_n = 0, f_sig = 0, c_sig = 0, c_n = 0, share_n = 0;
    double share = 0;
    for (const auto& p : compare::scene_points(s)) {
      const compare::Decomposition d = compare::decompose(s, p, *run.results, *run.inputs);
      const auto* r = find(*run.results, Method::Md, p.index);
      md << "| " << compare::md_kick_scheme(s) << " | " << fmt(p.e) << " | " << fmt(p.nu) << " | "
         << (r && !r->failed ? std::to_string(r->particles) : "–") << " | " << pmx(d.md_minus_theory) << " | "
         << pmx(d.chaos) << " | " << pmx(d.forcing_bias) << " | " << fmt(d.forcing_bias_theory, 3) << " | "
         << pmx(d.sonine_truncation) << " | "
         << (d.finite_size_measured ? pmx(d.finite_size) : "not measured") << " | "
         << (d.finite_size_measured ? pmx(d.chaos_inf) : "not measured") << " |\n";
      if (std::isfinite(d.forcing_bias.value)) {
        if (std::abs(d.forcing_bias.value) > 3 * d.forcing_bias.standard_error) ++f_sig;
        if (std::isfinite(d.forcing_bias_theory)) {
          ++f_n;
          if (std::abs(d.forcing_bias.value - d.forcing_bias_theory) <= 2 * d.forcing_bias.standard_error)
            ++f_ok;
        }
      }
      // Every run has the same theory and exact-forcing DSMC (same seeds): counted once.
      if (k == 0 && std::isfinite(d.sonine_truncation.value)) {
        ++points;
        if (std::abs(d.sonine_truncation.value) <= 2 * d.sonine_truncation.standard_error) ++sonine_small;
      }
      if (!std::isfinite(d.chaos.value)) continue;
      ++c_n;
      if (d.finite_size_measured) ++fs_measured;
      if (std::abs(d.chaos.value) > 3 * d.chaos.standard_error) ++c_sig;
      if (std::isfinite(d.forcing_bias.value) &&
          std::abs(d.md_minus_theory.value) > 3 * d.md_minus_theory.standard_error) {
        share += d.forcing_bias.value / d.md_minus_theory.value;
        ++share_n;
      }
    }
    md_points += c_n;
    per_scheme << "With " << compare::md_kick_scheme(s) << " kicks (R = " << fmt(s.md.kick_ratio)
               << ") the forcing bias is resolved (> 3 SE) at " << f_sig << " of " << f_n
               << " points and within 2 SE of the discrete-forcing theory at " << f_ok << " of " << f_n
               << "; MD − DSMC(same kicks) exceeds 3 SE at " << c_sig << " of " << c_n
               << " points with an MD result";
    if (share_n > 0)
      per_scheme << "; where MD − theory is resolved (> 3 SE, " << share_n
                 << (share_n == 1 ? " point" : " points") << ") the forcing is on average "
                 << fmt(100 * share / share_n, 2) << " % of it (mean of forcing / (MD − theory))";
    per_scheme << ". ";
  }
  md << "\n**Findings.** " << per_scheme.str()
     << "The Sonine truncation (K = " << (runs.empty() ? 0 : runs[0].scene->theory.order)
     << ") is within 2 SE of zero at " << sonine_small << " of " << points
     << " points. The finite size is measured at " << fs_measured << " of " << md_points << " MD points"
     << (fs_measured < md_points
             ? " (a point without it has no row of the finite-size table for its (e, nu, kicks, R) "
               "with N >= its n_min)"
             : "")
     << ". Parts that share a run (the DSMC with exact forcing in Sonine and forcing, the kicked DSMC in "
        "forcing and chaos) are correlated, so their SEs do not add in quadrature to that of MD − "
        "theory.\n\n";
  return md.str();
}

}  // namespace

int reproduce_command(const std::vector<std::string>& args, std::ostream& out) {
  std::string scale = "small", out_dir, finite_size, part_list;
  std::vector<std::string> sets;
  int jobs = 0;
  po::options_description desc(
      "usage: granular reproduce [--scale small|full] --out DIR [--jobs J] [--set KEY=VALUE]...\n\n"
      "Runs the scenes of the reference study's observables (fig-distribution, fig-a2-vs-e, fig-density,\n"
      "fig-correlations) and the decomposition of MD - theory (scene decomposition: the reference\n"
      "protocol, pair kicks at R = 10 in the box L = 105.3, and again with synchronous kicks as\n"
      "decomposition-sync), writes each one's tables and figures into DIR/<scene>/ and a Markdown report\n"
      "DIR/report.md that sets each measured number beside its theory value, with the run time of every\n"
      "part. --scale full uses the scenes as they are (the reference box L = 105.3 where they say so);\n"
      "small replaces the sizes by md.particles=2000, dsmc.particles=20000, 10 snapshots (50 for the\n"
      "decomposition), a transient of 20 collision times, and dsmc.tail_samples=1e6 for fig-distribution.\n"
      "--set applies to every scene after the scale.\n"
      "The estimated CPU time of each part (one idle core) is printed on stderr before it runs (--estimate:\n"
      "only that). --parts runs some parts only, e.g. --parts decomposition for the decomposition alone.\n"
      "Defaults are shown as (=value).\n\noptions");
  desc.add_options()("help,h", "print this help and exit")(
      "scale", po::value(&scale)->default_value("small")->value_name("S"), "small or full")(
      "out", po::value(&out_dir)->value_name("DIR"), "output directory (required)")(
      "jobs,j", po::value(&jobs)->default_value(0)->value_name("J"),
      "tasks in parallel (0: one per hardware thread)")(
      "set", po::value(&sets)->value_name("KEY=VALUE")->composing(),
      "override a key of every scene (repeatable)")(
      "parts", po::value(&part_list)->value_name("LIST"),
      "run only these parts, comma separated: fig-distribution, fig-a2-vs-e, fig-density, fig-correlations, "
      "decomposition (both protocols); default all")(
      "finite-size", po::value(&finite_size)->value_name("FILE"),
      "finite-size fits for the decomposition (default: data/finite_size.csv when it exists)")(
      "estimate",
      "run nothing: print each part's tasks and estimated CPU time (from the collision counts and the "
      "measured rates of md/README.md and dsmc/README.md) and exit")(
      "report-only",
      "run nothing: write the tables, figures and report from the results already in DIR "
      "(tasks without one are listed as not run), e.g. while a long reproduction is unfinished");
  po::variables_map vm;
  if (parse_options(args, desc, vm, out)) return 0;
  if (scale != "small" && scale != "full")
    throw compare::UsageError("--scale: '" + scale + "' is not small or full");
  const bool estimate_only = vm.count("estimate") > 0;
  if (out_dir.empty() && !estimate_only) throw compare::UsageError("--out DIR is required");
  const bool report_only = vm.count("report-only") > 0;
  if (report_only && !fs::is_directory(out_dir))
    throw compare::UsageError("--report-only: '" + out_dir + "' is not a directory of an earlier run");
  if (jobs < 0) throw compare::UsageError("--jobs: " + std::to_string(jobs) + " is outside [0, inf)");
  const int j = jobs == 0 ? static_cast<int>(std::max(1u, std::thread::hardware_concurrency())) : jobs;
  // --parts: by scene file name (decomposition selects both of its parts).
  std::vector<std::size_t> chosen;
  {
    std::set<std::string> names;
    std::stringstream ls(part_list);
    for (std::string name; std::getline(ls, name, ',');) {
      name.erase(0, name.find_first_not_of(' '));
      name.erase(name.find_last_not_of(' ') + 1);
      bool known = false;
      for (const auto& part : parts) known = known || name == part.scene;
      if (!known)
        throw compare::UsageError("--parts: '" + name +
                                  "' is not one of fig-distribution, fig-a2-vs-e, fig-density, "
                                  "fig-correlations, decomposition");
      names.insert(name);
    }
    for (std::size_t k = 0; k < parts.size(); ++k)
      if (part_list.empty() || names.count(parts[k].scene)) chosen.push_back(k);
  }
  // Every scene is parsed before anything runs, so bad input writes nothing.
  std::vector<compare::Scene> scenes;
  std::vector<std::vector<std::string>> part_overrides;
  for (std::size_t k : chosen) {
    const Part& part = parts[k];
    std::vector<std::string> o = scale == "small" ? small_scale : std::vector<std::string>{};
    if (scale == "small") o.insert(o.end(), part.small_sets.begin(), part.small_sets.end());
    o.insert(o.end(), part.sets.begin(), part.sets.end());
    o.insert(o.end(), sets.begin(), sets.end());
    scenes.push_back(compare::load_scene(part.scene, o));
    part_overrides.push_back(std::move(o));
  }
  for (const auto& s : scenes) compare::validate_tasks(s, compare::scene_tasks(s, compare::scene_points(s)));
  if (estimate_only) {
    Cost all;
    for (const auto& s : scenes) {
      const Cost c = estimated_cost(s);
      all.md += c.md, all.dsmc += c.dsmc;
      out << s.name << ": " << compare::scene_tasks(s, compare::scene_points(s)).size() << " tasks, "
          << cost_line(s, j) << "\n";
    }
    out << "total: estimated CPU time " << fmt(all.total(), 3) << " s (" << fmt(all.total() / 3600, 2)
        << " h; MD " << fmt(all.md, 3) << " s), about " << fmt(all.total() / j / 3600, 2) << " h wall with "
        << j << " jobs\n";
    return 0;
  }
  std::vector<compare::DecompositionInputs> inputs;
  for (const auto& s : scenes) inputs.push_back(compare::decomposition_inputs(s, finite_size));
  const std::string finite_size_source = !finite_size.empty() ? "`" + finite_size + "`"
                                         : fs::is_regular_file(compare::default_finite_size_file())
                                             ? std::string("`data/finite_size.csv`")
                                             : std::string("`data/finite_size.csv` (absent)");
  compare::require_writable_dir(out_dir, "--out");

  compare::install_stop_handlers();
  std::ostringstream report;
  report
      << "# Reproduction of the reference study's observables\n\n"
      << "Moon, Shattuck & Swift, Phys. Rev. E 64, 031303 (2001): white-noise heated inelastic hard spheres; "
      << "observables as numbered in docs/physics.md. Scale: " << scale
      << ". Version: see each `run.json`.\n\n";
  double total = 0, task_total = 0;
  std::vector<std::vector<compare::MethodResult>> all_results;
  for (std::size_t k = 0; k < scenes.size(); ++k) {
    const compare::Scene& s = scenes[k];
    const std::string dir = (fs::path(out_dir) / s.name).string();
    const auto start = std::chrono::steady_clock::now();
    const auto tasks = compare::scene_tasks(s, compare::scene_points(s));
    if (!report_only) std::cerr << "granular: " << s.name << ": " << cost_line(s, j) << std::endl;
    // Tasks with a current result on disk are reused, not rerun: then this
    // invocation's wall time is not the part's.
    std::size_t reused = 0;
    if (!report_only)
      for (const auto& r : compare::available_results(s, tasks, dir)) reused += r.failed ? 0 : 1;
    // A point that fails (e.g. inelastic collapse in MD) is reported, not fatal.
    all_results.push_back(report_only ? compare::available_results(s, tasks, dir)
                                      : compare::run_tasks(s, tasks, {dir, j, true, true}));
    const auto& results = all_results.back();
    fs::create_directories(dir);
    compare::write_outputs(s, results, dir, inputs[k]);
    compare::render_figures(dir);
    // --report-only ran nothing, and a resumed part ran only some tasks:
    // their wall time would not be the part's (the task times in each
    // section are those recorded when the tasks ran).
    const double wall = report_only || reused > 0
                            ? std::nan("")
                            : std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    total += wall;
    for (const auto& r : results) task_total += r.failed ? 0.0 : r.seconds;
    const Part& part = parts[chosen[k]];
    std::string command = "granular compare " + std::string(part.scene);
    for (const auto& o : part_overrides[k]) command += " --set " + o;
    report << section(part, s, results, wall, reused, command);
  }
  std::vector<DecompositionRun> runs;
  for (std::size_t k = 0; k < scenes.size(); ++k)
    if (chosen[k] >= first_decomposition_part) runs.push_back({&scenes[k], &all_results[k], &inputs[k]});
  if (!runs.empty()) report << decomposition_section(runs, finite_size_source);
  report << "Total wall time: " << fmt(total, 4) << " s; total task time " << fmt(task_total, 4)
         << " s (sum over tasks of their own run times).\n";
  compare::write_file_atomic((fs::path(out_dir) / "report.md").string(), report.str());
  out << (fs::path(out_dir) / "report.md").string() << '\n';
  return 0;
}

}  // namespace granular::cli
