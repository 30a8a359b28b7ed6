#pragma once
// FNV-1a (64 bit) over the bytes of the values fed in: the hash the pinned
// trajectory tests (MD and DSMC) record runs with.
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace granular::test {

struct Fnv {
  std::uint64_t h = 0xcbf29ce484222325ull;
  void bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (std::size_t k = 0; k < n; ++k) h = (h ^ c[k]) * 0x100000001b3ull;
  }
  void f64(double x) {
    std::uint64_t u;
    std::memcpy(&u, &x, sizeof u);
    bytes(&u, sizeof u);
  }
  void u64(std::uint64_t x) { bytes(&x, sizeof x); }
};

}  // namespace granular::test
