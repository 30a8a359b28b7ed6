// granular compare / sweep / merge: run a scene's methods on its (e, nu)
// grid, in one process or as shards on many machines, and build the tables.
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "commands.hpp"
#include "granular/compare/decomposition.hpp"
#include "granular/compare/figures.hpp"
#include "granular/compare/io.hpp"
#include "granular/compare/runner.hpp"
#include "granular/compare/scene.hpp"

namespace granular::cli {

namespace po = boost::program_options;
namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {

struct CommonOptions {
  std::string scene = "quick";
  std::vector<std::string> sets;
  std::string out;
  int jobs = 0;
  std::string format = "table";
  std::string finite_size;
};

void add_common(po::options_description& desc, CommonOptions& o, bool out_required) {
  desc.add_options()("help,h", "print this help and exit")(
      "set", po::value(&o.sets)->value_name("KEY=VALUE")->composing(),
      "override a scene key, e.g. --set md.particles=20000 (repeatable; keys: granular scenes --help-keys)")(
      "out", po::value(&o.out)->value_name("DIR"),
      out_required ? "directory for the point results (required)"
                   : "write comparison.csv, sonine.csv, distribution.csv, run.json and points/ to DIR; "
                     "a rerun skips points already complete")(
      "jobs,j", po::value(&o.jobs)->default_value(0)->value_name("J"),
      "tasks run in parallel (0: one per hardware thread)")(
      "format", po::value(&o.format)->default_value("table")->value_name("FMT"),
      "output format: table, csv or json")(
      "progress",
      "one line per finished task with an ETA on stderr even when it is not a terminal (for logs; "
      "on a terminal always)")(
      "finite-size", po::value(&o.finite_size)->value_name("FILE"),
      "finite-size fits of MD's a2 for the decomposition (default: data/finite_size.csv when it exists; "
      "format in data/README.md)");
  if (!out_required)
    desc.add_options()("figures",
                       "also draw every table as SVG and PNG into DIR/figures (needs --out; gnuplot)");
}

void maybe_figures(const po::variables_map& vm, const std::string& dir) {
  if (!vm.count("figures")) return;
  if (dir.empty()) throw compare::UsageError("--figures needs --out DIR");
  compare::render_figures(dir);
}

int jobs_or_default(int jobs) {
  if (jobs < 0) throw compare::UsageError("--jobs: " + std::to_string(jobs) + " is outside [0, inf)");
  return jobs == 0 ? std::max(1u, std::thread::hardware_concurrency()) : jobs;
}

// The scene as a sweep directory records it, so that merge rebuilds it exactly.
json sweep_record(const compare::SceneSource& src, const std::vector<std::string>& sets,
                  const std::string& shard) {
  return {{"scene_path", src.path}, {"scene_text", src.text}, {"overrides", sets}, {"shard", shard}};
}

// A sweep directory's record, checked: a damaged file is named (exit 2).
json read_sweep_record(const std::string& file) {
  const json rec = json::parse(compare::read_file(file), nullptr, false);
  const bool ok = !rec.is_discarded() && rec.is_object() && rec.contains("scene_text") &&
                  rec["scene_text"].is_string() && rec.contains("scene_path") &&
                  rec["scene_path"].is_string() && rec.contains("overrides") && rec["overrides"].is_array() &&
                  std::all_of(rec["overrides"].begin(), rec["overrides"].end(),
                              [](const json& x) { return x.is_string(); });
  if (!ok) throw compare::UsageError(file + ": not a valid sweep record (damaged or empty; rerun the sweep)");
  return rec;
}

std::string render_with_decomposition(const compare::Scene& scene,
                                      const std::vector<compare::MethodResult>& results,
                                      const compare::DecompositionInputs& in, compare::Format format) {
  std::string text = compare::comparison_table(scene, results, in).render(format);
  // The decomposition is in comparison.csv's columns; as a table of its own
  // only in the text format (csv and json stay one table).
  if (format == compare::Format::Table && compare::has_decomposition(scene))
    text +=
        "\ndecomposition of a2(md) - a2(theory-hs) (value ± standard error; docs/physics.md, "
        "\"Decomposition of MD - theory\"):\n" +
        compare::decomposition_table(scene, results, in).render(format) + compare::decomposition_identity() +
        "\n";
  // The tail fits likewise (tail_fit.csv with --out).
  if (format == compare::Format::Table && scene.wants("tail")) {
    const compare::Table tail = compare::tail_fit_table(scene, results);
    if (!tail.rows().empty())
      text +=
          "\nhigh-energy tail: fits of -ln f~ = A c^b + B per window (jackknife SE; A_asym with b = 3/2 and "
          "c^kappa held; docs/physics.md, \"High-energy tail\"):\n" +
          tail.render(format);
  }
  return text;
}

}  // namespace

int compare_command(const std::vector<std::string>& args, std::ostream& out) {
  CommonOptions o;
  po::options_description desc(
      "usage: granular compare [SCENE] [--set KEY=VALUE]... [--out DIR] [--jobs J] [--format FMT]\n\n"
      "Runs every method of the scene (default: quick) at every (e, nu) point and prints one row per\n"
      "point: a2 of each method with standard errors (of the mean over snapshots), MD - DSMC in\n"
      "absolute terms, in percent and in standard errors, DSMC - theory, nu_coll(MD)/Enskog, and wall\n"
      "seconds per method. SCENE is a built-in name (granular scenes) or an .ini file.\n"
      "Defaults are shown as (=value).\n\noptions");
  add_common(desc, o, false);
  desc.add_options()("scene", po::value(&o.scene)->value_name("SCENE"),
                     "scene (also the positional argument)");
  po::positional_options_description pos;
  pos.add("scene", 1);
  po::variables_map vm;
  if (parse_options(args, desc, vm, out, &pos)) return 0;
  const compare::Format format = compare::parse_format(o.format);
  if (vm.count("figures") && o.out.empty()) throw compare::UsageError("--figures needs --out DIR");
  const compare::Scene scene = compare::load_scene(o.scene, o.sets);
  const auto tasks = compare::scene_tasks(scene, compare::scene_points(scene));
  compare::RunOptions ro{o.out, jobs_or_default(o.jobs), ::isatty(2) || vm.count("progress") > 0};
  compare::validate_tasks(scene, tasks);
  const compare::DecompositionInputs in = compare::decomposition_inputs(scene, o.finite_size);
  if (!o.out.empty()) compare::require_writable_dir(o.out, "--out");
  compare::install_stop_handlers();
  const auto results = compare::run_tasks(scene, tasks, ro);
  if (!o.out.empty()) compare::write_outputs(scene, results, o.out, in);
  maybe_figures(vm, o.out);
  out << render_with_decomposition(scene, results, in, format);
  return 0;
}

int sweep_command(const std::vector<std::string>& args, std::ostream& out) {
  CommonOptions o;
  std::string shard_text;
  po::options_description desc(
      "usage: granular sweep SCENE --shard I/N --out DIR [--set KEY=VALUE]... [--jobs J]\n\n"
      "Runs only shard I of N of the scene's (e, nu) points (point k belongs to shard k mod N + 1;\n"
      "each point's seed depends on the point alone, so any split gives the same numbers) and\n"
      "stores the results in DIR/points. Combine the shards with granular merge DIR....\n"
      "Shards may share one DIR (temporaries are unique per host and process). Slurm job array:\n"
      "  granular sweep SCENE --shard $((SLURM_ARRAY_TASK_ID+1))/$SLURM_ARRAY_TASK_COUNT --out run\n"
      "Defaults are shown as (=value).\n\noptions");
  add_common(desc, o, true);
  desc.add_options()("shard", po::value(&shard_text)->default_value("1/1")->value_name("I/N"),
                     "which shard to run, 1 <= I <= N")("scene", po::value(&o.scene)->value_name("SCENE"),
                                                        "scene (also the positional argument)");
  po::positional_options_description pos;
  pos.add("scene", 1);
  po::variables_map vm;
  if (parse_options(args, desc, vm, out, &pos)) return 0;
  if (o.out.empty()) throw compare::UsageError("--out DIR is required");
  const compare::Format format = compare::parse_format(o.format);
  const auto [i, n] = compare::parse_shard(shard_text);
  const compare::SceneSource src = compare::read_scene_source(o.scene);
  const compare::Scene scene = compare::parse_scene(src.text, src.path, o.sets);
  const auto points = compare::shard_points(compare::scene_points(scene), i, n);
  const auto tasks = compare::scene_tasks(scene, points);
  const int jobs = jobs_or_default(o.jobs);
  compare::validate_tasks(scene, tasks);
  compare::require_writable_dir(o.out, "--out");
  // Shards of one scene may share one directory (a job array on a shared
  // filesystem); a directory that holds another scene's sweep is refused.
  const std::string record_file = (fs::path(o.out) / "sweep.json").string();
  if (fs::exists(record_file)) {
    const json old = read_sweep_record(record_file);
    if (old["scene_text"] != src.text || old["overrides"] != json(o.sets))
      throw compare::UsageError("--out " + o.out +
                                " holds the sweep of another scene or other --set values (" + record_file +
                                "): use another directory");
  }
  compare::write_file_atomic(record_file, sweep_record(src, o.sets, shard_text).dump(2) + "\n");
  const compare::DecompositionInputs in = compare::decomposition_inputs(scene, o.finite_size);
  compare::RunOptions ro{o.out, jobs, ::isatty(2) || vm.count("progress") > 0};
  compare::install_stop_handlers();
  const auto results = compare::run_tasks(scene, tasks, ro);
  out << render_with_decomposition(scene, results, in, format);
  return 0;
}

int merge_command(const std::vector<std::string>& args, std::ostream& out) {
  std::vector<std::string> dirs;
  std::string out_dir, format_text, finite_size;
  po::options_description desc(
      "usage: granular merge DIR... [--out DIR] [--format FMT]\n\n"
      "Checks that the sweep directories hold every point of their (common) scene and builds the same\n"
      "tables as granular compare. Defaults are shown as (=value).\n\noptions");
  desc.add_options()("help,h", "print this help and exit")("dirs", po::value(&dirs)->value_name("DIR"),
                                                           "sweep directories (positional)")(
      "out", po::value(&out_dir)->value_name("DIR"), "write comparison.csv, sonine.csv, run.json there")(
      "format", po::value(&format_text)->default_value("table")->value_name("FMT"),
      "output format: table, csv or json")(
      "figures", "also draw the tables as SVG and PNG into OUT/figures (needs --out; gnuplot)")(
      "finite-size", po::value(&finite_size)->value_name("FILE"),
      "finite-size fits for the decomposition (default: data/finite_size.csv when it exists)");
  po::positional_options_description pos;
  pos.add("dirs", -1);
  po::variables_map vm;
  if (parse_options(args, desc, vm, out, &pos)) return 0;
  if (dirs.empty()) throw compare::UsageError("give at least one sweep directory");
  const compare::Format format = compare::parse_format(format_text);
  json first;
  for (const auto& d : dirs) {
    const std::string file = (fs::path(d) / "sweep.json").string();
    if (!fs::exists(file)) throw compare::UsageError(d + ": not a sweep directory (no sweep.json)");
    json rec = read_sweep_record(file);
    if (first.is_null()) {
      first = rec;
    } else if (rec["scene_text"] != first["scene_text"] || rec["overrides"] != first["overrides"]) {
      throw compare::UsageError(d + ": its scene differs from that of " + dirs.front());
    }
  }
  const compare::Scene scene =
      compare::parse_scene(first["scene_text"].get<std::string>(), first["scene_path"].get<std::string>(),
                           first["overrides"].get<std::vector<std::string>>());
  const auto tasks = compare::scene_tasks(scene, compare::scene_points(scene));
  const compare::DecompositionInputs in = compare::decomposition_inputs(scene, finite_size);
  if (!out_dir.empty()) compare::require_writable_dir(out_dir, "--out");
  const auto results = compare::load_results(scene, tasks, dirs);
  if (!out_dir.empty()) compare::write_outputs(scene, results, out_dir, in);
  maybe_figures(vm, out_dir);
  out << render_with_decomposition(scene, results, in, format);
  return 0;
}

int plot_command(const std::vector<std::string>& args, std::ostream& out) {
  std::string dir;
  po::options_description desc(
      "usage: granular plot DIR\n\n"
      "Draws every table of a result directory (written by compare --out or merge --out) as SVG and\n"
      "PNG into DIR/figures with gnuplot. Each figure's script DIR/figures/NAME.gp reads only the CSV\n"
      "files of DIR, so a figure can be redrawn or restyled from the data alone.\n\noptions");
  desc.add_options()("help,h", "print this help and exit")("dir", po::value(&dir)->value_name("DIR"),
                                                           "result directory (positional)");
  po::positional_options_description pos;
  pos.add("dir", 1);
  po::variables_map vm;
  if (parse_options(args, desc, vm, out, &pos)) return 0;
  if (dir.empty()) throw compare::UsageError("give the result directory");
  if (!fs::exists(fs::path(dir) / "sonine.csv"))
    throw compare::UsageError(dir + ": no sonine.csv (not a result directory)");
  for (const auto& name : compare::render_figures(dir))
    out << (fs::path(dir) / "figures" / (name + ".svg")).string() << '\n';
  return 0;
}

}  // namespace granular::cli
