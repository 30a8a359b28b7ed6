// --threads of granular md and the scene key md.threads (issue 31, items 2
// and 5): the same numbers for every value, and a bad value refused by name
// with exit code 2, one line on stderr and nothing written.
#include <unistd.h>
#include <catch2/catch.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "run_command.hpp"
#include "scratch_dir.hpp"

using Catch::Matchers::Contains;
using granular::test::count_lines;
using granular::test::run_command;
namespace fs = std::filesystem;

namespace {
const std::string exe = GRANULAR_EXE;
// Synchronous kicks (the default), so that the threaded sweep runs.
const std::string small =
    " md --particles 2000 --nu 0.2 --e 0.3 --snapshots 4 --interval 2 --transient 5 --seed 3 --format json";

nlohmann::json row_without_seconds(const std::string& json_text) {
  auto row = nlohmann::json::parse(json_text)["rows"][0];
  row.erase("seconds");
  return row;
}

fs::path fresh(const std::string& tag) { return granular::test::scratch_dir("cli_threads", tag); }

// 4 x the hardware threads, as md::max_threads() counts them.
int max_threads() { return 4 * static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }
}  // namespace

// granular md --threads 2 and 3 print the numbers of --threads 1
TEST_CASE("md on 2 and 3 threads prints the numbers of 1 thread", "[cli][md][threads]") {
  const auto one = run_command(exe + small + " --threads 1");
  REQUIRE(one.exit_code == 0);
  const auto def = run_command(exe + small);
  REQUIRE(def.exit_code == 0);
  CHECK(row_without_seconds(def.out) == row_without_seconds(one.out));
  for (const char* t : {"2", "3"}) {
    INFO(t);
    const auto r = run_command(exe + small + " --threads " + t);
    REQUIRE(r.exit_code == 0);
    CHECK(row_without_seconds(r.out) == row_without_seconds(one.out));
  }
}

// granular md --threads out of range: exit 2, one line, nothing written
TEST_CASE("md threads out of range: exit 2, nothing written", "[cli][md][threads]") {
  const fs::path dir = fresh("bad");
  fs::create_directories(dir);
  const std::string ck = (dir / "ck").string(), xyz = (dir / "f.xyz").string();
  for (const std::string& t :
       std::vector<std::string>{"0", "-1", "1.5", std::to_string(max_threads() + 1), "x"}) {
    INFO(t);
    const auto r = run_command(exe + small + " --checkpoint " + ck + " --xyz " + xyz + " --threads " + t);
    CHECK(r.exit_code == 2);
    CHECK(r.out.empty());
    CHECK(count_lines(r.err) == 1);
    CHECK_THAT(r.err, Contains("--threads") && Contains(t == "x" ? "x" : t));
    CHECK(fs::is_empty(dir));
  }
  // The largest accepted value runs.
  CHECK(run_command(exe + small + " --threads " + std::to_string(max_threads())).exit_code == 0);
  fs::remove_all(dir);
}

// Scene key md.threads: same results, bad values refused by name
TEST_CASE("Scene key md.threads: same results, bad values refused", "[cli][compare][threads]") {
  const std::string args =
      " compare quick --set scene.methods=md --set scene.e=0.5 --set scene.nu=0.1 --set md.particles=1000"
      " --set sampling.snapshots=3 --set sampling.transient=3 --set sampling.interval=1 --format json";
  const auto rows = [](const std::string& text) {
    auto j = nlohmann::json::parse(text);
    // Wall times (seconds, seconds_md) differ; every other column must not.
    nlohmann::json kept = nlohmann::json::array();
    for (const auto& r : j["rows"]) {
      nlohmann::json k;
      for (auto it = r.begin(); it != r.end(); ++it)
        if (it.key().rfind("seconds", 0) != 0) k[it.key()] = it.value();
      kept.push_back(k);
    }
    return kept;
  };
  const fs::path a = fresh("a"), b = fresh("b");
  const auto one = run_command(exe + args + " --out " + a.string());
  INFO(one.err);
  REQUIRE(one.exit_code == 0);
  const auto two = run_command(exe + args + " --set md.threads=2 --out " + b.string());
  INFO(two.err);
  REQUIRE(two.exit_code == 0);
  CHECK(rows(two.out) == rows(one.out));
  // No part of a result's identity: the stored points of the first run
  // are reused, not recomputed, with md.threads = 2.
  const auto reused = run_command(exe + args + " --set md.threads=2 --out " + a.string());
  REQUIRE(reused.exit_code == 0);
  CHECK(rows(reused.out) == rows(one.out));
  fs::remove_all(a);
  fs::remove_all(b);
  for (const std::string& t : std::vector<std::string>{"0", "1.5", std::to_string(max_threads() + 1)}) {
    INFO(t);
    const fs::path c = fresh("c");
    const auto e = run_command(exe + args + " --set md.threads=" + t + " --out " + c.string());
    CHECK(e.exit_code == 2);
    CHECK(e.out.empty());
    CHECK(count_lines(e.err) == 1);
    CHECK_THAT(e.err, Contains("md.threads") && Contains(t));
    CHECK(!fs::exists(c));
  }
}
