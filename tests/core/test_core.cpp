// granular_core: the Enskog relations against values worked by hand, the
// typed error's messages and checks, the random-stream registry and the two
// generator variants, and VelocityView. Every check is exact or at the
// rounding level of a few double operations (no statistics here).
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "granular/core/enskog.hpp"
#include "granular/core/error.hpp"
#include "granular/core/rng.hpp"
#include "granular/core/streams.hpp"
#include "granular/core/velocity_view.hpp"

using namespace granular::core;
using Catch::Matchers::Contains;

namespace {
constexpr double pi = std::numbers::pi;
double rel(double a, double b) { return std::fabs(a - b) / std::fabs(b); }
}  // namespace

TEST_CASE("chi and n: hand values", "[core][enskog]") {
  CHECK(chi_carnahan_starling(0.0) == 1.0);
  // nu = 1/2: (1 - 1/4) / (1/2)^3 = 6, exact in binary.
  CHECK(chi_carnahan_starling(0.5) == 6.0);
  // nu = 0.2: 0.9 / 0.512 = 1.7578125.
  CHECK(rel(chi_carnahan_starling(0.2), 1.7578125) < 1e-15);
  // nu = 0.2145 (the reference density): 0.89275 / 0.7855^3 = 1.842033...
  CHECK(rel(chi_carnahan_starling(0.2145), 0.89275 / (0.7855 * 0.7855 * 0.7855)) < 1e-15);
  CHECK(number_density(pi / 6.0) == Approx(1.0).epsilon(1e-15));
  CHECK(rel(number_density(0.2145), 1.287 / pi) < 1e-15);
  CHECK(number_density(0.0) == 0.0);
}

// Enskog collision frequency, cooling rate and steady temperature: hand values.
TEST_CASE("Enskog collision frequency, cooling rate, steady T: hand values", "[core][enskog]") {
  const double sp = std::sqrt(pi);
  // n = chi = T = 1, a2 = 0: nu_coll = 4 sqrt(pi); a2 = 0.16 takes 1% off.
  CHECK(rel(enskog_collision_frequency(1, 1, 1), 4 * sp) < 1e-15);
  CHECK(rel(enskog_collision_frequency(1, 1, 1, 0.16), 4 * sp * 0.99) < 1e-15);
  // T = 4 doubles it; n chi = 2.5 * 2 = 5 multiplies it by 5.
  CHECK(rel(enskog_collision_frequency(2.5, 2, 4), 40 * sp) < 1e-15);
  // zeta at e = 0.5: (4 sqrt(pi)/3)(3/4) = sqrt(pi); a2 = 16/3 * 0.01 adds 1%.
  CHECK(rel(enskog_cooling_rate(0.5, 1, 1, 1), sp) < 1e-15);
  CHECK(rel(enskog_cooling_rate(0.5, 1, 1, 1, 0.16 / 3.0), sp * 1.01) < 1e-15);
  CHECK(enskog_cooling_rate(1.0, 1, 1, 1) == 0.0);
  // Steady T: 2F = zeta T. F = sqrt(pi)/2, e = 0.5, n = chi = 1:
  // T^{3/2} = 3 (sqrt(pi)/2) / (2 sqrt(pi) 3/4) = 1.
  CHECK(steady_temperature(sp / 2, 0.5, 1, 1) == Approx(1.0).epsilon(1e-15));
  // Any point: the energy balance 2F = zeta(T) T holds at T = steady_temperature.
  for (const double a2 : {0.0, 0.05, -0.03}) {
    const double F = 0.7, e = 0.3, n = number_density(0.1), chi = chi_carnahan_starling(0.1);
    const double T = steady_temperature(F, e, n, chi, a2);
    CHECK(rel(enskog_cooling_rate(e, n, chi, T, a2) * T, 2 * F) < 1e-14);
  }
  // Pseudo-Maxwell kernel factor 4/3 on T^{3/2}: T is (4/3)^{2/3} larger.
  CHECK(rel(steady_temperature(1, 0.5, 1, 1, 0, 4.0 / 3.0) / steady_temperature(1, 0.5, 1, 1),
            std::pow(4.0 / 3.0, 2.0 / 3.0)) < 1e-14);
}

TEST_CASE("shortest: the shortest decimal that reads back", "[core][errors]") {
  CHECK(shortest(0.74) == "0.74");
  CHECK(shortest(2.0) == "2");
  CHECK(shortest(-0.1) == "-0.1");
  CHECK(shortest(1e-300) == "1e-300");
  CHECK(shortest(0.1 + 0.2) == "0.30000000000000004");
  CHECK(shortest(std::nan("")) == "nan");
  CHECK(shortest(INFINITY) == "inf");
  CHECK(shortest(-INFINITY) == "-inf");
  CHECK(shortest(-std::nan("")) == "nan");
  CHECK(shortest(1u << 31) == "2147483648");
}

TEST_CASE("ParameterError names the parameter, the value and the range", "[core][errors]") {
  const ParameterError a("restitution", 1.5, "[0, 1]");
  CHECK(std::string(a.what()) == "restitution = 1.5 is outside [0, 1]");
  CHECK(a.parameter() == "restitution");
  CHECK(a.value() == 1.5);
  CHECK(a.range() == "[0, 1]");
  const ParameterError b("kernel", std::string("'xx'"), "{hs, mm}");
  CHECK(std::string(b.what()) == "kernel = 'xx' is outside {hs, mm}");
  CHECK(std::isnan(b.value()));
  const ParameterError c("e = 1 with F > 0 has no steady state");
  CHECK(std::string(c.what()) == "e = 1 with F > 0 has no steady state");
  CHECK(c.parameter().empty());
  // It is an invalid_argument: the CLI turns those into one line and exit code 2.
  CHECK_THROWS_AS(require(false, "N", 1, "[2, 2^31]"), std::invalid_argument);
  CHECK_THROWS_WITH(require(false, "N", 1, "[2, 2^31]"), "N = 1 is outside [2, 2^31]");
  CHECK_NOTHROW(require(true, "N", 1, "[2, 2^31]"));
}

TEST_CASE("require helpers: bounds, NaN and infinity", "[core][errors]") {
  CHECK_NOTHROW(require_in_closed("e", 1.0, 0.0, 1.0));
  CHECK_THROWS_WITH(require_in_closed("e", 1.5, 0.0, 1.0), "e = 1.5 is outside [0, 1]");
  CHECK_THROWS_WITH(require_in_closed("e", std::nan(""), 0.0, 1.0), "e = nan is outside [0, 1]");
  CHECK_NOTHROW(require_in_half_open("nu", 0.0, 0.0, 0.74));
  CHECK_THROWS_WITH(require_in_half_open("nu", 0.74, 0.0, 0.74), "nu = 0.74 is outside [0, 0.74)");
  CHECK_THROWS_WITH(require_positive("F", 0.0), "F = 0 is outside (0, inf)");
  CHECK_THROWS_WITH(require_positive("F", INFINITY), "F = inf is outside (0, inf)");
  CHECK_NOTHROW(require_non_negative("T", 0.0));
  CHECK_THROWS_WITH(require_non_negative("T", -1e-3), "T = -0.001 is outside [0, inf)");
}

// Stream registry: ids unique per variant, names unique, first words distinct.
TEST_CASE("Stream registry: unique ids per variant, names and first words", "[core][rng]") {
  std::set<std::pair<stream::Variant, std::uint64_t>> ids;
  std::set<std::string_view> names;
  for (const auto& s : stream::all) {
    CHECK(ids.insert({s.variant, s.id}).second);
    CHECK(names.insert(s.name).second);
    CHECK(!s.draws.empty());
  }
  // The DSMC lanes are the ids dsmc_bulk_lane0 + L, L < dsmc_bulk_lanes: all listed.
  for (std::uint64_t L = 0; L < stream::dsmc_bulk_lanes; ++L)
    CHECK(ids.count({stream::Variant::Xoshiro256pp, stream::dsmc_bulk_lane0 + L}) == 1);
  // Each registered stream, built as its engine builds it from one seed,
  // starts with a different word.
  const std::uint64_t seed = 3;
  std::set<std::uint64_t> first;
  rng::Xoshiro256ppX4 lanes{rng::Xoshiro256pp(seed, 0)};
  std::uint64_t lane_words[4];
  lanes.fill(lane_words, 4);
  for (const auto& s : stream::all) {
    std::uint64_t w = 0;
    if (s.variant == stream::Variant::Xoshiro256ss)
      w = rng::Xoshiro256ss(seed, s.id)();
    else if (s.id == stream::dsmc_scalar)
      w = rng::Xoshiro256pp(seed, 0)();
    else
      w = lane_words[s.id - stream::dsmc_bulk_lane0];
    CHECK(first.insert(w).second);
  }
}

TEST_CASE("Generator variants: reference outputs and lane layout", "[core][rng]") {
  // splitmix64 from 0: the first output of the reference splitmix64.c.
  std::uint64_t x = 0;
  CHECK(rng::splitmix64(x) == 0xe220a8397b1dcdafULL);
  // xoshiro256** from the state {1, 2, 3, 4}, worked by hand from the
  // definition (Blackman & Vigna 2021): rotl(s1 * 5, 7) * 9 = 1280 * 9.
  rng::Xoshiro256ss ss(0, 0);
  ss.s[0] = 1, ss.s[1] = 2, ss.s[2] = 3, ss.s[3] = 4;
  CHECK(ss() == 11520);
  // The linear engine's step from {1, 2, 3, 4}: {7, 0, 262146, rotl(6, 45)}.
  CHECK(ss.s[0] == 7);
  CHECK(ss.s[1] == 0);
  CHECK(ss.s[2] == 262146);
  CHECK(ss.s[3] == rng::rotl(6, 45));
  // Lane L of the four-lane generator is the base moved by L + 1 long jumps.
  rng::Xoshiro256pp base(11, 2);
  rng::Xoshiro256ppX4 lanes(base);
  std::uint64_t w[8];
  lanes.fill(w, 8);
  for (int L = 0; L < 4; ++L) {
    rng::Xoshiro256pp g = base;
    for (int k = 0; k <= L; ++k) g.long_jump();
    CHECK(w[L] == g());
    CHECK(w[4 + L] == g());
  }
  // Replica r is r jumps of 2^128 from splitmix64(seed).
  rng::Xoshiro256pp r0(11, 0), r2(11, 2);
  r0.jump();
  r0.jump();
  CHECK(r0.state() == r2.state());
  // Conversions: exact edges.
  CHECK(rng::uniform01(0) == 0.0);
  CHECK(rng::uniform01(~0ULL) == 1.0 - 0x1.0p-53);
  CHECK(rng::uniform01_open0(0) == 0x1.0p-53);
  CHECK(rng::uniform01_open0(~0ULL) == 1.0);
  CHECK(rng::uniform_index(~0ULL, 10) == 9);
  CHECK(rng::uniform_index(0, 10) == 0);
  CHECK(rng::uniform_index(1ULL << 63, 10) == 5);
}

TEST_CASE("VelocityView reads every layout in place", "[core][velocity_view]") {
  const std::vector<std::array<double, 3>> aos = {{1, 2, 3}, {4, 5, 6}};
  const VelocityView a(aos);
  REQUIRE(a.size() == 2);
  CHECK(a(1, 0) == 4);
  CHECK(a(1, 2) == 6);
  const double xs[] = {1, 4}, ys[] = {2, 5}, zs[] = {3, 6};
  const VelocityView b(xs, ys, zs, 2);
  const double inter[] = {1, 2, 3, 4, 5, 6};
  const VelocityView c = VelocityView::interleaved(inter, 2);
  // Strided struct-of-arrays: every second entry.
  const double sx[] = {1, -1, 4, -1}, sy[] = {2, -1, 5, -1}, sz[] = {3, -1, 6, -1};
  const VelocityView d(sx, sy, sz, 2, 2);
  for (std::size_t i = 0; i < 2; ++i)
    for (int k = 0; k < 3; ++k) {
      CHECK(b(i, k) == a(i, k));
      CHECK(c(i, k) == a(i, k));
      CHECK(d(i, k) == a(i, k));
    }
  const std::vector<std::array<double, 3>> none;
  CHECK(VelocityView(none).size() == 0);
}
