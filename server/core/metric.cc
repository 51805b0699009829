// The nearest-neighbour metric of a library.
#include "server/core/metric.h"

#include <string>

namespace trajlib::core {

StatusOr<Metric> Metric::Make(const records::Metric& m, uint32_t dim) {
  if (dim < 1 || dim > kMaxDim) {
    return Status::InvalidArgument("state dimension " + std::to_string(dim) + " is not in 1.." +
                                   std::to_string(kMaxDim));
  }
  if (m.weights_size() != 0 && static_cast<uint32_t>(m.weights_size()) != dim) {
    return Status::InvalidArgument("metric has " + std::to_string(m.weights_size()) +
                                   " weights for a state of " + std::to_string(dim));
  }
  const uint32_t group = m.group_size() == 0 ? dim : m.group_size();
  if (dim % group != 0) {
    return Status::InvalidArgument("metric group size " + std::to_string(group) +
                                   " does not divide the state dimension " + std::to_string(dim));
  }
  Metric metric;
  metric.dim_ = dim;
  metric.group_size_ = group;
  for (uint32_t i = 0; i < dim; ++i) {
    const double w = m.weights_size() == 0 ? 1.0 : m.weights(static_cast<int>(i));
    if (!std::isfinite(w) || w <= 0) {
      return Status::InvalidArgument("metric weight " + std::to_string(i) + " is " +
                                     std::to_string(w) + "; weights must be finite and positive");
    }
    metric.weights_[i] = w;
  }
  return metric;
}

records::Metric DefaultMetric(records::Robot robot) {
  records::Metric m;
  switch (robot) {
    case records::ROBOT_MAZE:
      for (double w : {100.0, 100.0, 10.0, 10.0}) m.add_weights(w);
      m.set_group_size(4);
      break;
    case records::ROBOT_DOG:
      for (int i = 0; i < 12; ++i) m.add_weights(1.0);
      m.set_group_size(3);
      break;
    default:
      break;
  }
  return m;
}

uint32_t StateDim(records::Robot robot) {
  switch (robot) {
    case records::ROBOT_MAZE:
      return 4;
    case records::ROBOT_DOG:
      return 12;
    default:
      return 0;
  }
}

uint32_t ActionDim(records::Robot robot) {
  switch (robot) {
    case records::ROBOT_MAZE:
      return 2;
    case records::ROBOT_DOG:
      return 4;
    default:
      return 0;
  }
}

}  // namespace trajlib::core
