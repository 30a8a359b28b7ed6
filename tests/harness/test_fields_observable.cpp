// The scene observable hydro_fields (issue 30, item 3): fields.cells is read
// and checked like every scene key, a grid too fine for the MD particle
// number is refused before anything runs, an MD run fills one row per grid
// whose parts add up to its a2, and the rows survive a point file.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "granular/compare/harness/result_files.hpp"
#include "granular/compare/harness/runner.hpp"
#include "granular/compare/harness/scene.hpp"

using namespace granular::compare;
using Catch::Matchers::Contains;

namespace {
const std::string small_md =
    "[scene]\nmethods = md\ne = 0.5\nnu = 0.1\nobservables = a_k, hydro_fields\n"
    "[sampling]\nsnapshots = 16\ninterval = 1\ntransient = 5\n[md]\nparticles = 2000\n";
}

TEST_CASE("fields.cells: default, list and errors", "[compare][scene][fields]") {
  CHECK(parse_scene(small_md, "f.ini").field_cells == std::vector<int>{1, 2, 4, 8, 16});
  CHECK(parse_scene(small_md, "f.ini", {"fields.cells=3, 1"}).field_cells == std::vector<int>{3, 1});
  CHECK_THROWS_WITH(parse_scene(small_md, "f.ini", {"fields.cells=1,0"}),
                    Contains("fields.cells") && Contains("'0' is not an integer in [1, 1000]"));
  CHECK_THROWS_WITH(parse_scene(small_md, "f.ini", {"fields.cells=2,2"}), Contains("'2' is listed twice"));
  CHECK_THROWS_WITH(parse_scene(small_md, "f.ini", {"fields.cells=2", "scene.observables=a_k"}),
                    Contains("applies to scenes with the observable hydro_fields"));
  // A coarse transient leaves the longitudinal modes, the density and flow fields, unrelaxed.
  CHECK_THROWS_WITH(
      parse_scene(small_md, "f.ini", {"md.transient_kick_ratio=2"}),
      Contains("md.transient_kick_ratio") && Contains("longitudinal") && Contains("hydro_fields"));
}

TEST_CASE("hydro_fields refuses a grid of < 20 MD particles per cell", "[compare][fields]") {
  // N = 2000: m = 4 holds 31 per cell, m = 5 holds 16.
  const Scene s = parse_scene(small_md, "f.ini", {"fields.cells=1,5"});
  CHECK_THROWS_WITH(validate_tasks(s, scene_tasks(s, scene_points(s))),
                    Contains("fields.cells = 5") && Contains("N = 2000") && Contains("[1, 4]"));
  const Scene ok = parse_scene(small_md, "f.ini", {"fields.cells=1,4"});
  CHECK_NOTHROW(validate_tasks(ok, scene_tasks(ok, scene_points(ok))));
}

TEST_CASE("hydro_fields: an MD run fills one row per grid and a point file", "[compare][fields]") {
  const Scene s = parse_scene(small_md, "f.ini", {"fields.cells=1,2,4"});
  const auto tasks = scene_tasks(s, scene_points(s));
  REQUIRE(tasks.size() == 1);
  const MethodResult r = run_task(s, tasks[0]);
  REQUIRE(r.hydro_fields.size() == 3);
  for (std::size_t j = 0; j < 3; ++j) {
    const auto& q = r.hydro_fields[j];
    INFO("m = " << q.m);
    CHECK(q.m == s.field_cells[j]);
    CHECK(q.particles_per_cell == 2000.0 / (q.m * q.m * q.m));
    CHECK(q.a2_global.samples == 16);
    // The corrected parts add up to a2_global snapshot by snapshot, so their means do too.
    CHECK(std::abs(q.a2_local.value + q.a2_temperature.value + q.a2_flow.value + q.a2_coupling.value -
                   q.a2_global.value) < 1e-12);
    CHECK(q.nu_coll_over_local_enskog.value > 0.5);
    CHECK(q.nu_coll_over_local_enskog.standard_error > 0);
  }
  // One cell: all of a2 is local, and the global a2 is the run's (within the O(1/N) correction).
  CHECK(r.hydro_fields[0].a2_local.value == Approx(r.hydro_fields[0].a2_global.value).margin(1e-12));
  CHECK(r.hydro_fields[0].a2_global.value == Approx(r.a.at(0).value).margin(1e-3));

  const std::string text = result_to_json(s, r);
  MethodResult back;
  REQUIRE(result_from_json(s, tasks[0], text, back));
  REQUIRE(back.hydro_fields.size() == 3);
  CHECK(back.hydro_fields[2].m == 4);
  CHECK(back.hydro_fields[2].a2_local.value == r.hydro_fields[2].a2_local.value);
  CHECK(back.hydro_fields[2].nu_coll_over_local_enskog.standard_error ==
        r.hydro_fields[2].nu_coll_over_local_enskog.standard_error);
  // Another list of grids is another result: the stored one is stale.
  const Scene other = parse_scene(small_md, "f.ini", {"fields.cells=1,2"});
  CHECK_FALSE(result_from_json(other, scene_tasks(other, scene_points(other))[0], text, back));
}

TEST_CASE("fields.cells = max: the finest grid each point's N resolves", "[compare][scene][fields]") {
  const Scene s = parse_scene(small_md, "f.ini", {"fields.cells=1,2,max"});
  CHECK(s.field_cells == std::vector<int>{1, 2, 0});
  // N/m^3 >= 20: the reference box holds 95,663 particles at nu = 0.0429 (m = 16: 23.4 per
  // cell, m = 17: 19.5) and 477,200 at nu = 0.214 (m = 28: 21.7, m = 29: 19.6).
  CHECK(fields_grids(s, 95663) == std::vector<int>{1, 2, 16});
  CHECK(fields_grids(s, 477200) == std::vector<int>{1, 2, 28});
  // max equal to a listed grid is that grid once: N = 160 resolves m = 2 only.
  CHECK(fields_grids(s, 160) == std::vector<int>{1, 2});
  CHECK(fields_grids(parse_scene(small_md, "f.ini"), 2000) == std::vector<int>{1, 2, 4, 8, 16});
  // N = 2000 resolves m = 4: the run measures grids 1, 2, 4.
  const auto tasks = scene_tasks(s, scene_points(s));
  CHECK_NOTHROW(validate_tasks(s, tasks));
  CHECK(run_task(s, tasks[0]).hydro_fields.back().m == 4);
  CHECK_THROWS_WITH(parse_scene(small_md, "f.ini", {"fields.cells=1,maximum"}),
                    Contains("'maximum' is not an integer in [1, 1000] or max"));
  CHECK_THROWS_WITH(parse_scene(small_md, "f.ini", {"fields.cells=max,max"}),
                    Contains("'max' is listed twice"));
}
