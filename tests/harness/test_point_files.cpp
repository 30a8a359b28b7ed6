// Point result files (DIR/points/*.json) of the runner: a file that belongs
// to another task, was edited, or is damaged is recomputed, never used; two
// directories that disagree on a task are an error (issue 17, items 6-8, 10, 16).
#include <unistd.h>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>

#include "granular/compare/base/io.hpp"
#include "granular/compare/harness/runner.hpp"
#include "scratch_dir.hpp"

using namespace granular::compare;
namespace fs = std::filesystem;
using Catch::Matchers::Contains;

namespace {
fs::path fresh(const std::string& tag) { return granular::test::scratch_dir("points", tag); }
std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
void spit(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::trunc) << s; }
// Closed forms and moment equations: instant and exactly reproducible.
Scene scene() {
  return parse_scene("[scene]\nmethods = theory-hs, theory-mm\ne = 0.3, 0.8\nnu = 0.214\n", "points.ini");
}
const Task& task_at(const std::vector<Task>& tasks, Method m, double e) {
  for (const auto& t : tasks)
    if (t.method == m && t.point.e == e) return t;
  throw std::logic_error("no such task");
}
}  // namespace

TEST_CASE("Point files of another task, edited or damaged are recomputed", "[compare][points]") {
  const Scene s = scene();
  const auto tasks = scene_tasks(s, scene_points(s));
  const fs::path dir = fresh("damage");
  const RunOptions o{dir.string(), 1, false, false};
  const auto reference = run_tasks(s, tasks, o);
  const Task& low = task_at(tasks, Method::TheoryHs, 0.3);
  const Task& high = task_at(tasks, Method::TheoryHs, 0.8);
  const fs::path low_file = dir / "points" / result_file_name(low);
  const fs::path high_file = dir / "points" / result_file_name(high);
  const std::string original = slurp(low_file);
  MethodResult r;
  REQUIRE(result_from_json(s, low, original, r));

  // Each damage is a class: another task's file, an edited value, a short
  // list (with a valid checksum), truncation, another method's file.
  std::vector<std::pair<std::string, std::string>> damages;
  damages.push_back({"another point's file", slurp(high_file)});
  damages.push_back({"another method's file",
                     slurp(dir / "points" / result_file_name(task_at(tasks, Method::TheoryMm, 0.3)))});
  {
    std::string edited = original;
    const auto pos = edited.find("\"value\": ");
    REQUIRE(pos != std::string::npos);
    edited.insert(pos + 9, "1");  // one more digit in front of T
    damages.push_back({"an edited value", edited});
  }
  {
    MethodResult shortened = reference[0];
    for (std::size_t k = 0; k < tasks.size(); ++k)
      if (tasks[k].method == low.method && tasks[k].point.e == low.point.e) shortened = reference[k];
    shortened.a.pop_back();
    damages.push_back({"a short a list with a valid checksum", result_to_json(s, shortened)});
  }
  damages.push_back({"a truncated file", original.substr(0, original.size() / 2)});
  {
    // A format number no int can hold (found by fuzz_point_file): refused, and without
    // the float-to-int conversion that UBSan reports.
    std::string huge = original;
    const auto at = huge.find("\"format\": ");
    REQUIRE(at != std::string::npos);
    huge.replace(at, huge.find(',', at) - at, "\"format\": 8.9e120");
    damages.push_back({"a format no int can hold", huge});
  }
  damages.push_back({"an empty file", ""});
  for (const auto& [what, text] : damages) {
    INFO(what);
    MethodResult x;
    CHECK_FALSE(result_from_json(s, low, text, x));
    spit(low_file, text);
    const auto again = run_tasks(s, tasks, o);  // recomputes the damaged task only
    REQUIRE(again.size() == reference.size());
    for (std::size_t k = 0; k < again.size(); ++k) {
      CHECK(again[k].point.e == tasks[k].point.e);
      CHECK(again[k].method == tasks[k].method);
      CHECK(again[k].a.at(0).value == reference[k].a.at(0).value);
    }
    // The tables have one row per task, no duplicates.
    std::set<std::pair<std::string, double>> rows;
    for (const auto& x2 : again) rows.insert({method_name(x2.method), x2.point.e});
    CHECK(rows.size() == tasks.size());
    CHECK(slurp(low_file) != text);
    MethodResult y;
    CHECK(result_from_json(s, low, slurp(low_file), y));
  }
  fs::remove_all(dir);
}

TEST_CASE("merge: conflicting duplicates name both files, equal ones are fine", "[compare][points]") {
  const Scene s = scene();
  const auto tasks = scene_tasks(s, scene_points(s));
  const fs::path a = fresh("a"), b = fresh("b");
  const auto ra = run_tasks(s, tasks, {a.string(), 1, false, false});
  (void)run_tasks(s, tasks, {b.string(), 1, false, false});
  // Same values (another run, other wall times): merged.
  CHECK(load_results(s, tasks, {a.string(), b.string()}).size() == tasks.size());
  // A different value with a valid checksum (another program version, a
  // changed engine): refused, naming both files.
  MethodResult changed = ra[1];
  changed.a.at(0).value += 1e-3;
  const fs::path fb = b / "points" / result_file_name(tasks[1]);
  write_file_atomic(fb.string(), result_to_json(s, changed));
  try {
    (void)load_results(s, tasks, {a.string(), b.string()});
    FAIL("no error");
  } catch (const UsageError& e) {
    CHECK_THAT(e.what(),
               Contains((a / "points" / result_file_name(tasks[1])).string()) && Contains(fb.string()));
  }
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST_CASE("Temporaries: unique per process, only provably stale ones removed", "[compare][points]") {
  const fs::path dir = fresh("tmp");
  fs::create_directories(dir);
  char host[256] = {};
  REQUIRE(::gethostname(host, sizeof host - 1) == 0);
  std::string h(host);
  for (char& c : h)
    if (c == '.' || c == '/') c = '_';
  // A live process of this host (this one's parent), a dead one (a pid past
  // the kernel's limit), another host: only the dead one's file goes.
  const std::string live = ".tmp-x.json." + h + "." + std::to_string(::getppid()) + ".0";
  const std::string dead = ".tmp-x.json." + h + ".999999999.0";
  const std::string other = ".tmp-x.json.otherhost.12345.0";
  const std::string mine = ".tmp-x.json." + h + "." + std::to_string(::getpid()) + ".7";
  for (const auto& n : {live, dead, other, mine}) spit(dir / n, "partial");
  CHECK(remove_stale_temporaries(dir.string()) == 1);
  CHECK(fs::exists(dir / live));
  CHECK(!fs::exists(dir / dead));
  CHECK(fs::exists(dir / other));
  CHECK(fs::exists(dir / mine));
  // write_file_atomic leaves only the target.
  write_file_atomic((dir / "y.json").string(), "{}");
  std::size_t n = 0;
  for (const auto& f : fs::directory_iterator(dir))
    n += f.path().filename().string().find("y.json") != std::string::npos;
  CHECK(n == 1);
  fs::remove_all(dir);
}
