#pragma once
// The DSMC engine's particle records (internal to dsmc/): the velocity and
// forcing clock of one particle, their huge-page store, and the compensated
// sum of the energy bookkeeping.
#include <cmath>
#include <cstdlib>
#include <new>
#include <type_traits>

#ifdef __linux__
#include <sys/mman.h>
#endif

#include "granular/dsmc/gas.hpp"

namespace granular::dsmc::detail {

/// Neumaier's compensated sum: bookkeeping of ~1e9 terms closes to rounding.
struct CompensatedSum {
  double sum = 0, c = 0;
  void add(double x) noexcept {
    const double t = sum + x;
    c += (std::fabs(sum) >= std::fabs(x)) ? (sum - t) + x : (x - t) + sum;
    sum = t;
  }
  double value() const noexcept { return sum + c; }
};

struct alignas(32) Particle {
  double v[3];  ///< stored velocity u; true velocity u - C
  double t;     ///< time up to which the forcing has been applied
};
static_assert(sizeof(Particle) == Gas::bytes_per_particle());

/// The particle store: N records in one block aligned to 2 MiB and, on Linux,
/// marked for transparent huge pages. At N = 1e6 (32 MB) random access with
/// 4 KiB pages misses the TLB on most candidates; with 2 MiB pages it does not.
class ParticleStore {
 public:
  explicit ParticleStore(std::size_t n) : n_(n) {
    constexpr std::size_t huge = std::size_t{1} << 21;
    const std::size_t bytes = (n * sizeof(Particle) + huge - 1) / huge * huge;
    p_ = static_cast<Particle*>(std::aligned_alloc(huge, bytes));
    if (!p_) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
    madvise(p_, bytes, MADV_HUGEPAGE);  // advice only: failure leaves 4 KiB pages
#endif
    for (std::size_t i = 0; i < n; ++i) new (p_ + i) Particle{};
  }
  ~ParticleStore() { std::free(p_); }
  ParticleStore(const ParticleStore&) = delete;
  ParticleStore& operator=(const ParticleStore&) = delete;
  Particle* data() noexcept { return p_; }
  Particle* begin() noexcept { return p_; }
  Particle* end() noexcept { return p_ + n_; }
  const Particle* begin() const noexcept { return p_; }
  const Particle* end() const noexcept { return p_ + n_; }
  Particle& operator[](std::size_t i) noexcept { return p_[i]; }

 private:
  Particle* p_ = nullptr;
  std::size_t n_;
};
static_assert(std::is_trivially_destructible_v<Particle>);

}  // namespace granular::dsmc::detail
