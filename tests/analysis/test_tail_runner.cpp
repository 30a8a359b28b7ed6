// The runner's "tail" observable (granular/compare/harness/results.hpp, TailResult): the fits it
// stores are those of granular/compare/stats/tail.hpp on the histograms it stores, DSMC's
// tail-only snapshots (dsmc.tail_samples) leave the sampling's trajectory
// unchanged, point files carry the tail exactly and files without one read
// as "no tail", and the scene keys are validated.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "granular/compare/analysis/tables.hpp"
#include "granular/compare/harness/runner.hpp"
#include "granular/compare/harness/scene.hpp"
#include "granular/compare/stats/tail.hpp"
#include "granular/theory/tail.hpp"

using namespace granular::compare;
using Catch::Matchers::Contains;

namespace {
const std::string scene_text =
    "[scene]\nmethods = dsmc-hs, md\ne = 0.3\nnu = 0.1\nseed = 7\nobservables = a_k, tail\n"
    "[sampling]\nsnapshots = 4\ninterval = 2\ntransient = 5\n"
    "[dsmc]\nparticles = 2000\ntail_samples = 60000\ntail_interval = 1\n"
    "[md]\nparticles = 500\n";

Task task_of(const Scene& s, Method m) {
  for (const auto& t : scene_tasks(s, scene_points(s)))
    if (t.method == m) return t;
  throw std::logic_error("no such task");
}

void check_same_fit(const std::optional<TailFit>& a, const std::optional<TailFit>& b) {
  REQUIRE(a.has_value() == b.has_value());
  if (!a) return;
  CHECK(a->c_min == b->c_min);
  CHECK(a->c_max == b->c_max);
  CHECK(a->samples == b->samples);
  CHECK(a->b == b->b);
  CHECK(a->b_se == b->b_se);
  CHECK(a->A == b->A);
  CHECK(a->A_se == b->A_se);
  CHECK(a->B == b->B);
  CHECK(a->deviance == b->deviance);
  CHECK(a->batches == b->batches);
  CHECK(a->se_method == b->se_method);
}
}  // namespace

TEST_CASE("Runner tail: the stored fits are the fits of the stored histograms", "[compare][tail][runner]") {
  const Scene s = parse_scene(scene_text, "tail.ini");
  const std::uint64_t extra = dsmc_tail_snapshots(s);
  // 60,000 samples wanted, 8,000 in the sampling: 26 snapshots more, rounded up to 40 in all (20 batches of
  // 2).
  CHECK(extra == 36);
  for (Method m : {Method::DsmcHs, Method::Md}) {
    INFO(method_name(m));
    const MethodResult r = run_task(s, task_of(s, m));
    REQUIRE(r.tail.measured);
    const std::uint64_t snapshots = 4 + (m == Method::DsmcHs ? extra : 0);
    CHECK(r.tail.snapshots == snapshots);
    CHECK(r.tail.extra_snapshots == (m == Method::DsmcHs ? extra : 0));
    const auto batches = r.tail.histograms();
    CHECK(batches.size() == tail_batch_count(snapshots));
    for (const auto& h : batches) CHECK(h.total() == r.particles * snapshots / batches.size());
    CHECK(r.tail.total().total() == r.particles * snapshots);
    // A direct fit of the same histograms in the same windows gives the same numbers.
    const double kappa = granular::theory::tail_prefactor_exponent(r.point.e);
    CHECK(r.tail.kappa == kappa);
    const auto direct = fit_tail_windows(batches, parse_tail_windows(default_tail_windows), kappa);
    REQUIRE(direct.size() == r.tail.fits.size());
    for (std::size_t k = 0; k < direct.size(); ++k) {
      CHECK(direct[k].window.lo == r.tail.fits[k].window.lo);
      check_same_fit(direct[k].free, r.tail.fits[k].free);
      check_same_fit(direct[k].asym, r.tail.fits[k].asym);
    }
    REQUIRE(r.tail.fits.front().free);  // the first window (1.5-3) holds thousands of samples
    // tail_fit.csv's rows: b and A of the direct fit, the reach of the histogram.
    const Table t = tail_fit_table(s, {r});
    REQUIRE(t.rows().size() == direct.size());
    const auto& row = t.rows().front();
    CHECK(std::get<std::string>(row[0]) == method_name(m));
    CHECK(std::get<double>(row[5]) == direct.front().free->b);
    CHECK(std::get<double>(row[7]) == direct.front().free->A);
    CHECK(std::get<double>(row[9]) == granular::theory::tail_amplitude(r.point.e));
    CHECK(std::get<double>(row[19]) == tail_reach(r.tail.total(), 100));
  }
}

// Runner tail: DSMC's tail-only snapshots come after the sampling and leave it unchanged.
TEST_CASE("Runner tail: tail-only DSMC snapshots leave the sampling alone", "[compare][tail][runner]") {
  const Scene with = parse_scene(scene_text, "tail.ini");
  const Scene without = parse_scene(scene_text, "tail.ini", {"dsmc.tail_samples=0"});
  CHECK(dsmc_tail_snapshots(without) == 0);
  const MethodResult a = run_task(with, task_of(with, Method::DsmcHs));
  const MethodResult b = run_task(without, task_of(without, Method::DsmcHs));
  CHECK(a.temperature.value == b.temperature.value);
  REQUIRE(a.a.size() == b.a.size());
  for (std::size_t k = 0; k < a.a.size(); ++k) CHECK(a.a[k].value == b.a[k].value);
  CHECK(b.tail.total().total() == 4 * b.particles);
  CHECK(a.collisions > b.collisions);
  CHECK_THAT(a.note, Contains("36 snapshots for the tail"));
}

// Point files carry the tail exactly, and files without one have no tail.
TEST_CASE("Point files carry the tail exactly, files without one have none", "[compare][tail][points]") {
  const Scene s = parse_scene(scene_text, "tail.ini");
  const Task t = task_of(s, Method::DsmcHs);
  const MethodResult r = run_task(s, t);
  MethodResult back;
  REQUIRE(result_from_json(s, t, result_to_json(s, r), back));
  REQUIRE(back.tail.measured);
  CHECK(back.tail.counts == r.tail.counts);
  CHECK(back.tail.overflow == r.tail.overflow);
  CHECK(back.tail.snapshots == r.tail.snapshots);
  CHECK(back.tail.extra_snapshots == r.tail.extra_snapshots);
  CHECK(back.tail.extra_interval == r.tail.extra_interval);
  CHECK(back.tail.kappa == r.tail.kappa);
  REQUIRE(back.tail.fits.size() == r.tail.fits.size());
  for (std::size_t k = 0; k < r.tail.fits.size(); ++k) {
    check_same_fit(back.tail.fits[k].free, r.tail.fits[k].free);
    check_same_fit(back.tail.fits[k].asym, r.tail.fits[k].asym);
  }
  CHECK(tail_fit_table(s, {back}).to_csv() == tail_fit_table(s, {r}).to_csv());
  CHECK(tail_bin_table(s, {back}).to_csv() == tail_bin_table(s, {r}).to_csv());

  // Written before the runner fitted the tail (no "tail" key): read, without a tail.
  MethodResult old = r;
  old.tail = {};
  MethodResult read;
  REQUIRE(result_from_json(s, t, result_to_json(s, old), read));
  CHECK_FALSE(read.tail.measured);
  CHECK(tail_fit_table(s, {read}).rows().empty());

  // A tail whose counts do not match its binning is damage: recomputed, not read.
  MethodResult bad = r;
  bad.tail.counts.front().pop_back();
  CHECK_FALSE(result_from_json(s, t, result_to_json(s, bad), read));
}

TEST_CASE("Scene keys dsmc.tail_samples and dsmc.tail_interval", "[compare][tail][scene]") {
  const Scene s = parse_scene(scene_text, "tail.ini", {"dsmc.tail_samples=1e9"});
  CHECK(s.dsmc.tail_samples == 1000000000u);
  CHECK(s.dsmc.tail_interval == 1.0);
  CHECK(parse_scene("[scene]\nmethods = dsmc-hs\n", "x.ini").dsmc.tail_samples == 0);
  const auto fails = [](const std::vector<std::string>& sets, const std::string& what) {
    INFO(what);
    try {
      (void)parse_scene(scene_text, "tail.ini", sets);
      FAIL("accepted");
    } catch (const SceneError& e) {
      CHECK(e.key() == sets.back().substr(0, sets.back().find('=')));
      CHECK_THAT(std::string(e.what()), Contains(what));
    }
  };
  fails({"dsmc.tail_samples=1.5"}, "not an integer");
  fails({"dsmc.tail_samples=-1"}, "outside [0, 1e+12]");
  fails({"dsmc.tail_samples=2e12"}, "outside");
  fails({"dsmc.tail_interval=0"}, "outside (0, 1000]");
  fails({"scene.observables=a_k", "dsmc.tail_samples=1e6"}, "applies to scenes with the observable tail");
  fails({"scene.methods=md", "dsmc.tail_samples=1e6"}, "applies to DSMC methods");
}
