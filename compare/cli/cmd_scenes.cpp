// granular scenes: list the built-in scenes, document every scene key, or
// show a scene as it resolves (with --set overrides applied).
#include <string>
#include <vector>

#include "commands.hpp"
#include "granular/compare/base/table.hpp"
#include "granular/compare/harness/scene.hpp"

namespace granular::cli {

namespace po = boost::program_options;

namespace {
std::string join(const std::vector<double>& v) {
  std::string s;
  for (double x : v) {
    if (!s.empty()) s += ',';
    s += compare::format_double(x);
  }
  return s;
}
}  // namespace

int scenes_command(const std::vector<std::string>& args, std::ostream& out) {
  std::string format_text, show;
  std::vector<std::string> sets;
  po::options_description desc(
      "usage: granular scenes [--help-keys] [--show SCENE [--set KEY=VALUE]...] [--format FMT]\n\n"
      "Without options, lists the built-in scenes (data/scenes/*.ini). A scene is an INI file:\n"
      "[section] headers, 'key = value' lines, '#' comments. Defaults are shown as (=value).\n\noptions");
  desc.add_options()("help,h", "print this help and exit")(
      "help-keys", "document every scene key: type, default, unit, accepted range")(
      "show", po::value(&show)->value_name("SCENE"), "print the resolved settings of a scene (name or file)")(
      "set", po::value(&sets)->value_name("KEY=VALUE")->composing(),
      "override a key of --show's scene, e.g. md.particles=20000 (repeatable)")(
      "format", po::value(&format_text)->default_value("table")->value_name("FMT"),
      "output format: table, csv or json");
  po::variables_map vm;
  if (parse_options(args, desc, vm, out)) return 0;
  const compare::Format format = compare::parse_format(format_text);
  if (vm.count("show") && show.empty())
    throw compare::UsageError("--show: give a scene name or file, not ''");
  if (!sets.empty() && show.empty()) throw compare::UsageError("--set needs --show SCENE");
  if (vm.count("help-keys")) {
    compare::Table t("scene_keys", {{"key", "", "section.key"},
                                    {"type", "", ""},
                                    {"default", "", ""},
                                    {"unit", "", ""},
                                    {"range", "", "accepted values"},
                                    {"description", "", ""}});
    for (const auto& k : compare::scene_keys())
      t.add_row({k.name, k.type, k.default_text.empty() ? std::string("-") : k.default_text,
                 k.unit.empty() ? std::string("1") : k.unit, k.range.empty() ? std::string("-") : k.range,
                 k.description});
    out << t.render(format);
    return 0;
  }
  if (!show.empty()) {
    const compare::Scene s = compare::load_scene(show, sets);
    std::string methods;
    for (auto m : s.methods) {
      if (!methods.empty()) methods += ',';
      methods += compare::method_name(m);
    }
    compare::Table t("scene", {{"key", "", ""}, {"value", "", ""}});
    t.add_row({std::string("scene.name"), s.name});
    t.add_row({std::string("scene.source"), s.source});
    t.add_row({std::string("scene.methods"), methods});
    t.add_row({std::string("scene.e"), join(s.e)});
    t.add_row({std::string("scene.nu"), join(s.nu)});
    t.add_row({std::string("scene.seed"), std::to_string(s.seed)});
    t.add_row({std::string("forcing.F"), compare::format_double(s.forcing)});
    t.add_row({std::string("sampling.snapshots"), std::to_string(s.sampling.snapshots)});
    t.add_row({std::string("sampling.interval"), compare::format_double(s.sampling.interval)});
    t.add_row({std::string("sampling.transient"), compare::format_double(s.sampling.transient)});
    t.add_row({std::string("dsmc.particles"), std::to_string(s.dsmc.particles)});
    t.add_row({std::string("dsmc.tail_samples"), std::to_string(s.dsmc.tail_samples)});
    t.add_row({std::string("dsmc.tail_interval"), compare::format_double(s.dsmc.tail_interval)});
    t.add_row(
        {std::string("md.particles"), s.md.particles ? std::to_string(*s.md.particles) : std::string("-")});
    t.add_row({std::string("md.box"), s.md.box ? compare::format_double(*s.md.box) : std::string("-")});
    out << t.render(format);
    return 0;
  }
  compare::Table t("scenes", {{"scene", "", "built-in scene name"}, {"description", "", ""}});
  for (const auto& name : compare::builtin_scenes()) {
    const compare::Scene s = compare::load_scene(name);
    t.add_row({name, s.description});
  }
  out << t.render(format);
  return 0;
}

}  // namespace granular::cli
