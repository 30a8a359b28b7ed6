// The tail of one run as the point files keep it (results.hpp).
#include <cstdint>
#include <utility>
#include <vector>

#include "granular/compare/harness/results.hpp"
#include "granular/theory/tail.hpp"

namespace granular::compare {

std::vector<TailHistogram> TailResult::histograms() const {
  std::vector<TailHistogram> out;
  for (std::size_t i = 0; i < counts.size(); ++i) {
    TailHistogram h(c0, ratio, c_max);
    h.assign(counts[i], overflow.at(i));
    out.push_back(std::move(h));
  }
  return out;
}

TailHistogram TailResult::total() const {
  TailHistogram t(c0, ratio, c_max);
  for (const auto& h : histograms()) t.merge(h);
  return t;
}

TailResult tail_result(const TailSampler& sampler, double e) {
  TailResult r;
  r.measured = true;
  r.c0 = sampler.batches().front().lo(1);
  r.ratio = sampler.batches().front().lo(2) / r.c0;
  r.c_max = tail_c_max;
  for (const TailHistogram& h : sampler.batches()) {
    std::vector<std::uint64_t> n(h.bins());
    for (std::size_t k = 0; k < h.bins(); ++k) n[k] = h.count(k);
    r.counts.push_back(std::move(n));
    r.overflow.push_back(h.overflow());
  }
  r.snapshots = sampler.snapshots_added();
  // -ln f~ = A c^{3/2} - kappa ln c + B (docs/physics.md, "High-energy tail").
  r.kappa = theory::tail_prefactor_exponent(e);
  const std::vector<TailWindow> windows = parse_tail_windows(default_tail_windows);
  r.fits = fit_tail_windows(sampler.batches(), windows, r.kappa);
  return r;
}

}  // namespace granular::compare
