// Benchmark: cost of the hydrodynamic fields and the a2 split
// (compare/stats/fields.hpp) on one snapshot of the reference size (N =
// 477,200 by default, L = 105.3 sigma), per grid m^3 of the list 1, 2, 4, 8,
// 16. Positions are uniform: the cost depends on N and m only. Prints seconds
// per snapshot per grid (best and median of `repeats` snapshots).
//   bench_fields [N] [repeats]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "granular/compare/stats/fields.hpp"
#include "ideal_gas_snapshot.hpp"

int main(int argc, char** argv) {
  const std::size_t n = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 477200;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 5;
  const double L = 105.3;
  const auto [p, v] = granular::compare::bench::ideal_gas_snapshot(n, L);
  std::printf("N = %zu, L = %.1f\n", n, L);
  double total = 0;
  for (int m : {1, 2, 4, 8, 16}) {
    std::vector<double> t;
    double sink = 0;
    for (int r = 0; r < repeats; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      sink += granular::compare::hydro_fields(p, v, L, m).corrected.local;
      t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(t.begin(), t.end());
    total += t[t.size() / 2];
    std::printf(
        "m = %2d (%7.1f particles per cell): seconds per snapshot best %.4f, median %.4f (a2_local %.4f)\n",
        m, double(n) / (m * m * m), t.front(), t[t.size() / 2], sink / repeats);
  }
  std::printf("all five grids: %.4f seconds per snapshot (median)\n", total);
  return 0;
}
