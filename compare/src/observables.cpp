#include "granular/compare/observables.hpp"

namespace granular::compare {

SnapshotObservables::SnapshotObservables(int max_order, bool distribution)
    : max_order_(max_order), a_(static_cast<std::size_t>(max_order - 1)) {
  if (distribution) histogram_.emplace(0.1, 6.0);
}

void SnapshotObservables::add(const VelocityView& v) {
  const SonineSample s = sonine_statistics(v, {.max_order = max_order_});
  temperature_.add(s.temperature);
  temperatures_.push_back(s.temperature);
  particles_ = v.size();
  a_.add(std::vector<double>(s.a_projection.begin() + 1, s.a_projection.end()));
  if (histogram_) {
    speeds_.resize(v.size());
    scaled_speeds(v, s.mean_velocity, s.temperature, speeds_);
    histogram_->add(speeds_);
  }
}

std::vector<Estimate> SnapshotObservables::a() const { return a_.estimates(); }

void SnapshotObservables::require_steady(const std::string& what) const {
  const DriftTest d = temperature_drift();
  if (d.drifting) throw NoSteadyState("no steady state: " + what + ": " + d.describe());
}

}  // namespace granular::compare
