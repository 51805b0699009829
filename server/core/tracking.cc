// Tracking feedback of a policy.
#include "server/core/tracking.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace trajlib::core {

Status ValidateTracking(const records::PolicyTracking& tracking, uint32_t state_dim,
                        uint32_t action_dim) {
  const size_t n = static_cast<size_t>(tracking.gains_size());
  if (n == 0) {
    if (tracking.max_action() != 0) {
      return Status::InvalidArgument("tracking: max_action is set but there are no gains");
    }
    return Status::Ok();
  }
  if (n != static_cast<size_t>(state_dim) * action_dim) {
    return Status::InvalidArgument("tracking: " + std::to_string(n) + " gains; the library needs " +
                                   std::to_string(action_dim) + " x " + std::to_string(state_dim) +
                                   " = " + std::to_string(state_dim * action_dim));
  }
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(tracking.gains(static_cast<int>(i)))) {
      return Status::InvalidArgument("tracking: gains[" + std::to_string(i) + "] is not finite");
    }
  }
  if (!std::isfinite(tracking.max_action()) || !(tracking.max_action() > 0)) {
    return Status::InvalidArgument("tracking: max_action must be a positive number");
  }
  return Status::Ok();
}

StatusOr<Tracking> Tracking::Make(const records::PolicyTracking& tracking, const Metric& metric,
                                  uint32_t action_dim) {
  TRAJLIB_RETURN_IF_ERROR(ValidateTracking(tracking, metric.dim(), action_dim));
  Tracking t;
  if (tracking.gains_size() == 0) return t;
  t.state_dim_ = metric.dim();
  t.action_dim_ = action_dim;
  t.max_action_ = tracking.max_action();
  t.scaled_gains_.resize(static_cast<size_t>(t.state_dim_) * action_dim);
  for (uint32_t i = 0; i < action_dim; ++i) {
    for (uint32_t j = 0; j < t.state_dim_; ++j) {
      const size_t k = static_cast<size_t>(i) * t.state_dim_ + j;
      t.scaled_gains_[k] = tracking.gains(static_cast<int>(k)) / metric.weight(j);
      if (!std::isfinite(t.scaled_gains_[k])) {
        return Status::InvalidArgument("tracking: gains[" + std::to_string(k) +
                                       "] over the metric's weight overflows");
      }
    }
  }
  return t;
}

void Tracking::Apply(const double* scaled_segment, const double* scaled_query,
                     double* action) const {
  if (scaled_gains_.empty()) return;
  for (uint32_t i = 0; i < action_dim_; ++i) {
    const double* row = &scaled_gains_[static_cast<size_t>(i) * state_dim_];
    double a = action[i];
    for (uint32_t j = 0; j < state_dim_; ++j) a += row[j] * (scaled_segment[j] - scaled_query[j]);
    action[i] = std::clamp(a, -max_action_, max_action_);
  }
}

}  // namespace trajlib::core
