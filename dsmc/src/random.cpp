#include "random.hpp"

namespace granular::dsmc::detail {

namespace {

// Layer recurrence of Marsaglia & Tsang (2000), section 2, with their 256-layer
// constants r (start of the tail) and v (area of every layer).
template <class F, class Finv>
ZigguratTables make_tables(double r, double v, F f, Finv finv) {
  ZigguratTables t;
  t.x[0] = v / f(r);
  t.f[0] = 0.0;
  t.x[1] = r;
  t.f[1] = f(r);
  for (int i = 1; i < 256; ++i) {
    const double fnext = t.f[i] + v / t.x[i];
    t.f[i + 1] = fnext < 1.0 ? fnext : 1.0;
    t.x[i + 1] = fnext < 1.0 ? finv(fnext) : 0.0;
  }
  t.x[256] = 0.0;
  t.f[256] = 1.0;
  return t;
}

}  // namespace

const ZigguratTables& normal_tables() {
  static const ZigguratTables t = make_tables(
      3.6541528853610088, 0.00492867323399, [](double x) { return std::exp(-0.5 * x * x); },
      [](double y) { return std::sqrt(-2.0 * std::log(y)); });
  return t;
}

const ZigguratTables& exponential_tables() {
  static const ZigguratTables t = make_tables(
      7.69711747013104972, 0.0039496598225815571993, [](double x) { return std::exp(-x); },
      [](double y) { return -std::log(y); });
  return t;
}

}  // namespace granular::dsmc::detail
