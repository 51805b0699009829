// The nearest-neighbour metric of a library (thesis 3.3.1 for the maze, 3.4.2 for the dog).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "idl/status.h"
#include "records.pb.h"

namespace trajlib::core {

/// The largest state or action a library holds (the wire bounds sequences at 64).
inline constexpr uint32_t kMaxDim = 64;

/// distance(a, b) = sum over groups g of || w_g (a_g - b_g) ||_2, the state cut into consecutive
/// groups of group_size coordinates. Coordinates are scaled by their weights once, when stored
/// or queried; Distance() then works on scaled coordinates.
///
/// Because a sum of group norms is at least the norm of all coordinates together, the plain
/// Euclidean distance of scaled coordinates is a lower bound of this metric: a kd-tree built in
/// the scaled space prunes correctly for every grouping.
class Metric {
 public:
  Metric() = default;

  /// kInvalidArgument unless 1 <= dim <= kMaxDim, weights empty (all 1) or one finite positive
  /// value per coordinate, and group_size 0 (one group) or a divisor of dim.
  static StatusOr<Metric> Make(const records::Metric& m, uint32_t dim);

  uint32_t dim() const { return dim_; }
  uint32_t group_size() const { return group_size_; }
  double weight(uint32_t i) const { return weights_[i]; }
  /// True when the metric is plain (weighted) Euclidean: one group.
  bool single_group() const { return group_size_ == dim_; }

  /// out[i] = weight[i] * in[i] for i < dim.
  void Scale(const double* in, double* out) const {
    for (uint32_t i = 0; i < dim_; ++i) out[i] = weights_[i] * in[i];
  }

  /// The metric between two scaled states.
  double Distance(const double* a, const double* b) const {
    double total = 0;
    for (uint32_t g = 0; g < dim_; g += group_size_) {
      double sq = 0;
      for (uint32_t i = g; i < g + group_size_; ++i) {
        const double d = a[i] - b[i];
        sq += d * d;
      }
      total += std::sqrt(sq);
    }
    return total;
  }

 private:
  uint32_t dim_ = 0;
  uint32_t group_size_ = 0;
  std::array<double, kMaxDim> weights_{};
};

/// The thesis's metric for a robot: maze positions x100 and velocities x10, one group (3.3.1);
/// dog: the sum of the Euclidean distances of the four feet, weights 1, groups of 3 (3.4.2).
records::Metric DefaultMetric(records::Robot robot);

/// State and action dimensions of a robot: maze 4 and 2; dog 12 (the four foot centres at the
/// start of a step) and 4 (a step: the moving leg's index in Leg order FL FR HL HR, then its
/// target foot centre x y z; drivers/dog/step_record.h). 0 for an unknown robot.
uint32_t StateDim(records::Robot robot);
uint32_t ActionDim(records::Robot robot);

}  // namespace trajlib::core
