// Replicas (issue 31, items 1 and 5): scene.replicas splits a point's sampling
// over M independent tasks with their own seeds; one replica is the run of
// before bit for bit; the point files of replicas resume and go stale when M
// changes; the between- and within-replica SEs agree where the run's own SE
// is right.
#include <unistd.h>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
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
fs::path fresh(const std::string& tag) { return granular::test::scratch_dir("replicas", tag); }
std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
// A point file without what differs from run to run (wall seconds, version, checksum).
nlohmann::json values_of(const fs::path& p) {
  nlohmann::json j = nlohmann::json::parse(slurp(p));
  for (const char* key : {"seconds", "version", "checksum"}) j.erase(key);
  return j;
}
// Small DSMC and theory: seconds per run.
Scene small_scene(int replicas, int snapshots = 6) {
  return parse_scene("[scene]\nmethods = theory-hs, dsmc-hs\ne = 0.3\nnu = 0.1, 0.2\nseed = 7\nreplicas = " +
                         std::to_string(replicas) + "\n[sampling]\nsnapshots = " + std::to_string(snapshots) +
                         "\ninterval = 2\ntransient = 2\n[dsmc]\nparticles = 300\n",
                     "replicas.ini");
}
}  // namespace

TEST_CASE("Replica snapshots add up to the sampling, remainder first", "[compare][replicas]") {
  for (int s : {2, 7, 20, 101})
    for (int m = 1; m <= s / 2; ++m) {
      int sum = 0;
      for (int k = 0; k < m; ++k) {
        const int n = replica_snapshots(s, m, k);
        // The first s mod m replicas take one more.
        CHECK(n == s / m + (k < s % m ? 1 : 0));
        sum += n;
      }
      CHECK(sum == s);
    }
}

TEST_CASE("Replica seeds: replica 0 keeps the seed, none are shared", "[compare][replicas]") {
  CHECK(replica_seed(12345, 0) == 12345);
  const Scene s = small_scene(50, 100);
  std::set<std::uint64_t> seeds;
  std::size_t simulated = 0;
  for (const auto& t : scene_tasks(s, scene_points(s))) {
    if (t.method == Method::TheoryHs) continue;
    ++simulated;
    seeds.insert(task_seed(s, t));
    // The seed depends on the point, method and index alone: the same after any split.
    CHECK(task_seed(s, t) == replica_seed(point_seed(s.seed, t.point.e, t.point.nu, t.method), t.replica));
  }
  CHECK(simulated == 2 * 50);
  CHECK(seeds.size() == simulated);
  // Another scene seed gives other replica seeds (with --seed S each comes from S and its index).
  Scene s2 = s;
  s2.seed = 8;
  for (const auto& t : scene_tasks(s, scene_points(s)))
    if (t.method != Method::TheoryHs) CHECK(seeds.count(task_seed(s2, t)) == 0);
}

TEST_CASE("One replica: the tasks, file names and files of a plain run", "[compare][replicas]") {
  const Scene plain = parse_scene(
      "[scene]\nmethods = theory-hs, dsmc-hs\ne = 0.3\nnu = 0.1, 0.2\nseed = 7\n[sampling]\nsnapshots = "
      "6\ninterval = 2\ntransient = 2\n[dsmc]\nparticles = 300\n",
      "replicas.ini");
  const Scene one = small_scene(1);
  const auto a = scene_tasks(plain, scene_points(plain)), b = scene_tasks(one, scene_points(one));
  REQUIRE(a.size() == b.size());
  REQUIRE(a.size() == 4);
  for (std::size_t k = 0; k < a.size(); ++k) {
    CHECK(result_file_name(b[k]) == result_file_name(a[k]));
    CHECK(result_file_name(b[k]).find("_r") == std::string::npos);
  }
  // Bit for bit: the same point file (but for the wall time) and unchanged by combine_replicas.
  const fs::path da = fresh("plain"), db = fresh("one");
  const auto ra = run_tasks(plain, a, {da.string(), 1, false, false});
  const auto rb = run_tasks(one, b, {db.string(), 1, false, false});
  for (std::size_t k = 0; k < a.size(); ++k)
    CHECK(values_of(da / "points" / result_file_name(a[k])) ==
          values_of(db / "points" / result_file_name(b[k])));
  const auto combined = combine_replicas(one, rb);
  REQUIRE(combined.size() == rb.size());
  for (std::size_t k = 0; k < rb.size(); ++k) {
    CHECK(combined[k].a.at(0).value == ra[k].a.at(0).value);
    CHECK(combined[k].a.at(0).standard_error == ra[k].a.at(0).standard_error);
    CHECK(combined[k].replicas == 1);
  }
  fs::remove_all(da);
  fs::remove_all(db);
}

TEST_CASE("scene.replicas out of range is refused naming the key", "[compare][replicas][errors]") {
  for (const char* bad : {"0", "-1", "1.5", "10001", "x"}) {
    INFO(bad);
    try {
      (void)parse_scene("[scene]\nmethods = dsmc-hs\ne = 0.3\nreplicas = " + std::string(bad) +
                            "\n[sampling]\nsnapshots = 100000\n",
                        "bad.ini");
      FAIL("accepted");
    } catch (const SceneError& e) {
      CHECK(e.key() == "scene.replicas");
      CHECK_THAT(e.what(), Contains(bad));
    }
  }
  // Each replica needs two snapshots for its own SE.
  CHECK_THROWS_WITH(small_scene(4, 7), Contains("scene.replicas") && Contains("fewer than 2 snapshots"));
  for (const char* bad : {"0", "-3", "2.0", "1e2", "10001", ""})
    CHECK_THROWS_WITH(parse_replicas(bad, "--replicas"),
                      Contains("--replicas = " + std::string(bad) + " is not an integer in [1, 10000]"));
  CHECK(parse_replicas("10000", "--replicas") == 10000);
}

// Replicas resume: only the missing ones rerun; another M is stale
TEST_CASE("Replicas resume: only the missing rerun, another M stale", "[compare][replicas]") {
  const Scene s = small_scene(3);
  const auto tasks = scene_tasks(s, scene_points(s));
  REQUIRE(tasks.size() == 2 * (1 + 3));
  const fs::path dir = fresh("resume");
  const RunOptions o{dir.string(), 2, false, false};
  const auto first = combine_replicas(s, run_tasks(s, tasks, o));
  REQUIRE(first.size() == 4);
  // An interrupted run leaves some replicas' files and not others: remove two
  // and mark the others, so that a rerun that recomputed them would show.
  std::vector<fs::path> kept, removed;
  for (const auto& t : tasks) {
    const fs::path f = dir / "points" / result_file_name(t);
    REQUIRE(fs::exists(f));
    if (t.method == Method::DsmcHs && t.replica != 1)
      kept.push_back(f);
    else if (t.method == Method::DsmcHs)
      removed.push_back(f);
  }
  std::vector<nlohmann::json> removed_values;
  for (const auto& f : removed) {
    removed_values.push_back(values_of(f));
    fs::remove(f);
  }
  std::vector<fs::file_time_type> stamps;
  for (const auto& f : kept) {
    fs::last_write_time(f, fs::file_time_type::clock::now() - std::chrono::hours(1));
    stamps.push_back(fs::last_write_time(f));
  }
  const auto second = combine_replicas(s, run_tasks(s, tasks, o));
  for (std::size_t k = 0; k < kept.size(); ++k) CHECK(fs::last_write_time(kept[k]) == stamps[k]);
  for (std::size_t k = 0; k < removed.size(); ++k) CHECK(values_of(removed[k]) == removed_values[k]);
  REQUIRE(second.size() == first.size());
  for (std::size_t k = 0; k < first.size(); ++k) {
    CHECK(second[k].a.at(0).value == first[k].a.at(0).value);
    CHECK(second[k].a.at(0).standard_error == first[k].a.at(0).standard_error);
  }
  // M = 2 over the same directory: other snapshot counts, so none of M = 3's files is current.
  const Scene s2 = small_scene(2);
  const auto tasks2 = scene_tasks(s2, scene_points(s2));
  for (const auto& r : available_results(s2, tasks2, dir.string()))
    CHECK(r.failed == (r.method == Method::DsmcHs));
  fs::remove_all(dir);
}

TEST_CASE("Shards of replicas merge to the single run", "[compare][replicas][sweep]") {
  const Scene s = small_scene(3);
  const auto all = scene_tasks(s, scene_points(s));
  const fs::path one = fresh("single"), sharded = fresh("shards");
  const auto single = combine_replicas(s, run_tasks(s, all, {one.string(), 1, false, false}));
  // Shards split (point, replica) units: the replicas of one point land in different shards.
  std::size_t n = 0;
  std::vector<std::string> dirs;
  for (int i = 1; i <= 2; ++i) {
    const auto part = shard_tasks(all, i, 2);
    n += part.size();
    std::set<int> replicas_of_point0;
    for (const auto& t : part)
      if (t.point.index == 0 && t.method == Method::DsmcHs) replicas_of_point0.insert(t.replica);
    CHECK(replicas_of_point0.size() < 3);
    dirs.push_back((sharded / std::to_string(i)).string());
    (void)run_tasks(s, part, {dirs.back(), 1, false, false});
  }
  CHECK(n == all.size());
  const auto merged = combine_replicas(s, load_results(s, all, dirs));
  REQUIRE(merged.size() == single.size());
  for (std::size_t k = 0; k < single.size(); ++k) {
    CHECK(merged[k].method == single[k].method);
    CHECK(merged[k].replicas == single[k].replicas);
    for (std::size_t i = 0; i < single[k].a.size(); ++i) {
      CHECK(merged[k].a[i].value == single[k].a[i].value);
      CHECK(merged[k].a[i].standard_error == single[k].a[i].standard_error);
    }
    CHECK(merged[k].temperature.value == single[k].temperature.value);
  }
  fs::remove_all(one);
  fs::remove_all(sharded);
}

TEST_CASE("Between and within SE agree for independent synthetic replicas", "[compare][replicas][stats]") {
  // M replicas, each the mean of n Gaussian draws of SD sigma, reporting the
  // correct SE sigma/sqrt(n) (fixed seed). Then within = sigma/sqrt(nM)
  // exactly, and between is an estimate of the same quantity whose relative
  // SD is 1/sqrt(2(M-1)) (chi distribution): at M = 200 that is 0.050, and
  // the ratio must lie within 4 of those of 1.
  std::mt19937_64 rng(31);
  std::normal_distribution<double> g(0.0, 2.0);
  const int M = 200, n = 25;
  std::vector<Estimate> replicas;
  for (int k = 0; k < M; ++k) {
    double sum = 0;
    for (int i = 0; i < n; ++i) sum += g(rng);
    replicas.push_back({sum / n, 2.0 / std::sqrt(double(n)), std::size_t(n)});
  }
  const ReplicaSpread sp = replica_spread(replicas);
  CHECK(sp.within == Approx(2.0 / std::sqrt(double(n) * M)).epsilon(1e-12));
  CHECK(std::abs(sp.ratio - 1.0) < 4.0 / std::sqrt(2.0 * (M - 1)));
  // A run whose own SE is too small by 2 shows a ratio near 2: the test can fail.
  for (auto& r : replicas) r.standard_error /= 2;
  CHECK(replica_spread(replicas).ratio > 1.5);
  // One replica: no between SE.
  CHECK(std::isnan(replica_spread({replicas.front()}).between));
}

TEST_CASE("Between and within SE of a2 agree on small DSMC replicas", "[compare][replicas][stats]") {
  // 16 replicas of 8 snapshots 10 collision times apart (uncorrelated a2:
  // the batch-means SE of each run is right on average). The between SE is
  // uncertain by 1/sqrt(2(M-1)) = 0.18 relative, the pooled within SE by much
  // less (16 runs' 7 degrees of freedom each); the ratio must lie within 3.5
  // of those 0.18 of 1 (fixed seed: deterministic).
  const Scene s = parse_scene(
      "[scene]\nmethods = dsmc-hs\ne = 0.5\nnu = 0.1\nseed = 31\nreplicas = 16\n[sampling]\nsnapshots = "
      "128\ninterval = 10\ntransient = 5\n[dsmc]\nparticles = 1000\n",
      "se.ini");
  const auto results =
      combine_replicas(s, run_tasks(s, scene_tasks(s, scene_points(s)), {"", 2, false, false}));
  REQUIRE(results.size() == 1);
  const MethodResult& r = results.front();
  REQUIRE(r.replicas == 16);
  REQUIRE(r.replica_runs.size() == 16);
  std::vector<Estimate> a2;
  for (const auto& x : r.replica_runs) {
    CHECK(x.a.at(0).samples == 8);
    a2.push_back(x.a.at(0));
  }
  const ReplicaSpread sp = replica_spread(a2);
  INFO("between " << sp.between << " within " << sp.within);
  CHECK(std::abs(sp.ratio - 1.0) < 3.5 / std::sqrt(2.0 * 15));
  // The combined estimate is the mean with the between SE.
  CHECK(r.a.at(0).value == Approx(sp.mean).epsilon(1e-14));
  CHECK(r.a.at(0).standard_error == sp.between);
}

TEST_CASE("A point file with a replica index out of range is stale", "[compare][replicas][points]") {
  // Damage that keeps a valid checksum: a replica index that no task has
  // (negative, M or more, not an integer, a huge float whose conversion to
  // int would be undefined) is refused, not read.
  const Scene s = small_scene(2);
  const auto tasks = scene_tasks(s, scene_points(s));
  const fs::path dir = fresh("index");
  (void)run_tasks(s, tasks, {dir.string(), 1, false, false});
  const Task* t = nullptr;
  for (const auto& x : tasks)
    if (x.method == Method::DsmcHs && x.replica == 1) t = &x;
  REQUIRE(t);
  const std::string text = slurp(dir / "points" / result_file_name(*t));
  MethodResult r;
  REQUIRE(result_from_json(s, text, r));
  CHECK(r.replica == 1);
  for (const nlohmann::ordered_json& bad :
       {nlohmann::ordered_json(-1), nlohmann::ordered_json(10000), nlohmann::ordered_json(2.5),
        nlohmann::ordered_json(1e300), nlohmann::ordered_json("1")}) {
    INFO(bad.dump());
    nlohmann::ordered_json j = nlohmann::ordered_json::parse(text);
    j["replica"] = bad;
    j.erase("checksum");
    // The runner's checksum: FNV-1a 64 of the compact dump without it.
    std::uint64_t h = 0xcbf29ce484222325ull;
    for (unsigned char c : j.dump()) h = (h ^ c) * 0x100000001b3ull;
    char sum[17];
    std::snprintf(sum, sizeof sum, "%016llx", static_cast<unsigned long long>(h));
    j["checksum"] = sum;
    MethodResult parsed;
    CHECK_FALSE(result_from_json(s, j.dump(1) + "\n", parsed));
  }
  fs::remove_all(dir);
}
