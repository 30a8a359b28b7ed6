#pragma once
// An MD snapshot as one vector of doubles (positions, velocities, time,
// window pressure and temperature, collision and kick counts), for the
// bit-for-bit comparisons of the engine tests.
#include <cstddef>
#include <vector>

#include "granular/md/simulation.hpp"

namespace granular::test {

inline std::vector<double> md_state(const md::Snapshot& s) {
  std::vector<double> v;
  for (std::size_t i = 0; i < s.particles; ++i)
    for (const double* a : {s.x, s.y, s.z, s.vx, s.vy, s.vz}) v.push_back(a[i * s.stride]);
  v.push_back(s.time);
  v.push_back(s.pressure);
  v.push_back(s.mean_temperature);
  v.push_back(static_cast<double>(s.counters.collisions));
  v.push_back(static_cast<double>(s.counters.kicks));
  return v;
}

}  // namespace granular::test
