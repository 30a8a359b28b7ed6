// libFuzzer target: the reader of point result files (DIR/points/*.json).
// Any input must be either accepted or refused (false: the task is then
// recomputed); an exception, a crash, a sanitizer report or a hang is a bug.
// An accepted result must be usable by the tables (sonine_table indexes a_k).
#include <cstddef>
#include <cstdint>
#include <string>

#include "granular/compare/analysis/tables.hpp"
#include "granular/compare/harness/runner.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const granular::compare::Scene scene = granular::compare::parse_scene(
      "[scene]\nmethods = theory-hs, dsmc-hs, md\ne = 0.5\nnu = 0.1\nobservables = a_k, distribution\n",
      "fuzz.ini");
  const std::string text(reinterpret_cast<const char*>(data), size);
  granular::compare::MethodResult r;
  if (granular::compare::result_from_json(scene, text, r)) {
    (void)granular::compare::sonine_table(scene, {r}).to_csv();
    (void)granular::compare::distribution_table(scene, {r}).to_csv();
    (void)granular::compare::comparison_table(scene, {r}).to_csv();
  }
  const auto tasks = granular::compare::scene_tasks(scene, granular::compare::scene_points(scene));
  for (const auto& t : tasks) (void)granular::compare::result_from_json(scene, t, text, r);
  return 0;
}
