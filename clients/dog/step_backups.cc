// Undoing steps when no plan is found (see step_backups.h).
#include "clients/dog/step_backups.h"

namespace trajlib::dog {

void StepBackups::Took(Leg leg, const Eigen::Vector3d& from) {
  taken_.emplace_back(leg, from);
  in_row_ = 0;
}

std::optional<Step> StepBackups::Next(const Stance& measured) const {
  if (taken_.empty() || in_row_ >= max_in_row_) return std::nullopt;
  const auto& [leg, from] = taken_.back();
  return Step{leg, measured.foot(leg), from};
}

void StepBackups::BackedUp() {
  if (!taken_.empty()) taken_.pop_back();
  ++in_row_;
  ++total_;
}

}  // namespace trajlib::dog
