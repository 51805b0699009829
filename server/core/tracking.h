// Tracking feedback of a policy (records::PolicyTracking): the stored action corrected towards
// the state the library planned for.
#pragma once

#include <cstdint>
#include <vector>

#include "idl/status.h"
#include "records.pb.h"
#include "server/core/metric.h"

namespace trajlib::core {

/// Ok for unset tracking (no gains, max_action 0). kInvalidArgument, naming the field, when the
/// gains are neither empty nor action_dim x state_dim numbers, a gain is not finite, or
/// max_action is not a finite positive number while gains are set (or set without gains).
Status ValidateTracking(const records::PolicyTracking& tracking, uint32_t state_dim,
                        uint32_t action_dim);

/// The gains of a library's tracking in the metric's scaled coordinates, so that a query applies
/// them to the scaled states it already holds: K (s_k - s) = (K W⁻¹) (W s_k - W s). Immutable
/// after Make; Apply allocates nothing and may run in any number of threads.
class Tracking {
 public:
  Tracking() = default;  ///< off
  /// kInvalidArgument as ValidateTracking.
  static StatusOr<Tracking> Make(const records::PolicyTracking& tracking, const Metric& metric,
                                 uint32_t action_dim);

  bool enabled() const { return !scaled_gains_.empty(); }

  /// action[i] += sum_j K[i][j] (segment[j] - query[j]) / w_j, then clipped to ±max_action;
  /// segment and query are scaled states (Metric::Scale). Does nothing when not enabled.
  void Apply(const double* scaled_segment, const double* scaled_query, double* action) const;

 private:
  uint32_t state_dim_ = 0;
  uint32_t action_dim_ = 0;
  double max_action_ = 0;
  std::vector<double> scaled_gains_;  // action_dim x state_dim, row-major
};

}  // namespace trajlib::core
