// granular convergence: error of a2 against run time for every method of a
// scene, at one (e, nu) point.
//   theory:  truncation order K = 2..10 (nonlinear), error against K = 10;
//   DSMC:    run length (snapshots S/8 .. S), error = standard error (the
//            event-driven scheme has no time step, hence no step bias);
//   MD:      kick interval (4, 2, 1, 1/2 times the scene's), a2 extrapolated
//            linearly in the interval to zero; error = sqrt(SE^2 + bias^2),
//            bias = a2(interval) - a2(0).
#include <chrono>
#include <cmath>
#include <ctime>
#include <string>
#include <vector>

#include "commands.hpp"
#include "granular/compare/base/io.hpp"
#include "granular/compare/figures/figures.hpp"
#include "granular/compare/harness/runner.hpp"
#include "granular/compare/harness/scene.hpp"

namespace granular::cli {

namespace po = boost::program_options;

namespace {

struct Rung {
  compare::Method method;
  std::string parameter;
  double value;
  compare::MethodResult result;
};

// Every method's ladder of runs at the point, in the scene's method order.
std::vector<Rung> run_ladders(const compare::Scene& scene, const compare::Point& pt) {
  std::vector<Rung> rungs;
  auto run = [&](compare::Scene s, compare::Method m, const std::string& parameter, double value) {
    rungs.push_back({m, parameter, value, compare::run_task(s, {m, pt})});
  };
  for (compare::Method m : scene.methods) {
    switch (m) {
      case compare::Method::TheoryHs:
      case compare::Method::TheoryMm:
        for (int K = 2; K <= 10; ++K) {
          compare::Scene s = scene;
          s.theory.order = K;
          s.theory.nonlinear = true;
          run(s, m, "order", K);
        }
        break;
      case compare::Method::DsmcHs:
      case compare::Method::DsmcMm:
      case compare::Method::DsmcMatched:
        for (int div : {8, 4, 2, 1}) {
          compare::Scene s = scene;
          s.sampling.snapshots = std::max(2, scene.sampling.snapshots / div);
          run(s, m, "snapshots", s.sampling.snapshots);
        }
        break;
      case compare::Method::Md:
        for (double f : {4.0, 2.0, 1.0, 0.5}) {
          compare::Scene s = scene;
          s.md.kick_ratio = scene.md.kick_ratio / f;
          run(s, m, "kick_ratio", s.md.kick_ratio);
        }
        break;
    }
  }
  return rungs;
}

// The error of each rung against its method's reference.
compare::Table convergence_table(const compare::Scene& scene, const compare::Point& pt,
                                 const std::vector<Rung>& rungs) {
  compare::Table t("convergence",
                   {{"method", "", ""},
                    {"parameter", "", "what the ladder varies"},
                    {"value", "", "its value (order; snapshots; kick ratio R, kicks per collision time)"},
                    {"e", "1", ""},
                    {"nu", "1", ""},
                    {"a2", "1", ""},
                    {"a2_se", "1", "standard error"},
                    {"reference", "1", "a2 the error is measured against"},
                    {"error", "1", "see granular convergence --help"},
                    {"seconds", "s", "wall seconds of the run"}});
  for (compare::Method m : scene.methods) {
    std::vector<const Rung*> mine;
    for (const auto& r : rungs)
      if (r.method == m) mine.push_back(&r);
    double reference = 0;
    const bool is_md = m == compare::Method::Md;
    const bool is_theory = m == compare::Method::TheoryHs || m == compare::Method::TheoryMm;
    if (is_theory) reference = mine.back()->result.a.at(0).value;
    if (is_md) {
      // Weighted least squares a2 = c0 + c1 / R (the kick bias goes as 1/R); reference c0.
      double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
      for (const auto* r : mine) {
        const double se = r->result.a.at(0).standard_error;
        const double w = se > 0 ? 1.0 / (se * se) : 1.0;
        const double x = 1.0 / r->value, y = r->result.a.at(0).value;
        sw += w, sx += w * x, sy += w * y, sxx += w * x * x, sxy += w * x * y;
      }
      const double den = sw * sxx - sx * sx;
      reference = den != 0 ? (sxx * sy - sx * sxy) / den : mine.back()->result.a.at(0).value;
    }
    for (const auto* r : mine) {
      const compare::Estimate a2 = r->result.a.at(0);
      double error = 0, ref = reference;
      if (is_theory)
        error = std::abs(a2.value - reference);
      else if (is_md)
        error = std::hypot(a2.standard_error, a2.value - reference);
      else {
        error = a2.standard_error;
        ref = std::nan("");
      }
      t.add_row({std::string(compare::method_name(m)), r->parameter, r->value, pt.e, pt.nu, a2.value,
                 a2.standard_error, ref, error, r->result.seconds});
    }
  }
  return t;
}

}  // namespace

int convergence_command(const std::vector<std::string>& args, std::ostream& out) {
  std::string scene_name = "quick", out_dir, format_text;
  std::vector<std::string> sets;
  std::size_t point = 0;
  po::options_description desc(
      "usage: granular convergence [SCENE] [--point I] [--set KEY=VALUE]... [--out DIR] [--format FMT]\n\n"
      "Error of a2 against run time, per method, at point I of the scene's (e, nu) grid:\n"
      "  theory-*  Sonine order K = 2..10 (nonlinear); error = |a2(K) - a2(10)|\n"
      "  dsmc-*    snapshots S/8, S/4, S/2, S; error = standard error (no time step, no step bias)\n"
      "  md        kick ratio R/4, R/2, R, 2R (R = md.kick_ratio, kicks per collision time); a2\n"
      "            extrapolated linearly in 1/R to 1/R = 0; error = sqrt(SE^2 + (a2 - a2(0))^2)\n"
      "seconds is the wall time of each run. Defaults are shown as (=value).\n\noptions");
  desc.add_options()("help,h", "print this help and exit")(
      "scene", po::value(&scene_name)->value_name("SCENE"),
      "scene (also the positional argument; default quick)")(
      "point", po::value(&point)->default_value(0)->value_name("I"),
      "index of the (e, nu) point (e-major order)")(
      "set", po::value(&sets)->value_name("KEY=VALUE")->composing(), "override a scene key (repeatable)")(
      "out", po::value(&out_dir)->value_name("DIR"),
      "write convergence.csv and its figure (figures/convergence.svg, .png)")(
      "format", po::value(&format_text)->default_value("table")->value_name("FMT"),
      "output format: table, csv or json");
  po::positional_options_description pos;
  pos.add("scene", 1);
  po::variables_map vm;
  if (parse_options(args, desc, vm, out, &pos)) return 0;
  const compare::Format format = compare::parse_format(format_text);
  const compare::Scene scene = compare::load_scene(scene_name, sets);
  const auto points = compare::scene_points(scene);
  if (point >= points.size())
    throw compare::UsageError("--point: " + std::to_string(point) + " is outside [0, " +
                              std::to_string(points.size() - 1) + "]");
  const compare::Point pt = points[point];
  if (!out_dir.empty()) compare::require_writable_dir(out_dir, "--out");

  const std::vector<Rung> rungs = run_ladders(scene, pt);
  const compare::Table t = convergence_table(scene, pt, rungs);
  if (!out_dir.empty()) {
    compare::write_file_atomic(out_dir + "/convergence.csv", t.to_csv());
    compare::render_figures(out_dir);
  }
  out << t.render(format);
  return 0;
}

}  // namespace granular::cli
