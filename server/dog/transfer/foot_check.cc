// Algorithm 2's foot check (see foot_check.h).
#include "server/dog/transfer/foot_check.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>

#include "drivers/dog/recording.h"

namespace trajlib::dog::transfer {
namespace {

FootPoint PointAt(Leg leg, FootEvent event, const Eigen::Vector3d& world, const LocalFrame& frame,
                  const Heightmap& source) {
  return {leg, event, frame.ToLocal(world), world.z() - source.Height(world.x(), world.y())};
}

}  // namespace

StatusOr<std::vector<FootPoint>> BehaviourFootPoints(const BehaviourStep& step,
                                                     const LocalFrame& frame,
                                                     const Heightmap& source) {
  if (step.rows.empty()) return Status::InvalidArgument("foot points: the step has no rows");
  const std::vector<std::array<bool, kNumLegs>> contact =
      DebouncedContacts(step.rows, kTouchdownHoldPeriods, kLiftOffHoldPeriods);
  std::vector<Vector12d> feet(step.rows.size());
  for (std::size_t i = 0; i < step.rows.size(); ++i) {
    feet[i] = FootCentres(step.rows[i]);
    if (!feet[i].allFinite()) {
      return Status::InvalidArgument("foot points: row " + std::to_string(i) +
                                     " has a non-finite foot centre");
    }
  }
  std::vector<FootPoint> points;
  const std::size_t n = step.rows.size();
  for (Leg leg : kAllLegs) {
    for (std::size_t i = 0; i < n; ++i) {
      if (!contact[i][leg]) continue;
      std::size_t last = i;
      while (last + 1 < n && contact[last + 1][leg]) ++last;
      points.push_back(
          PointAt(leg, FootEvent::kTouchDown, feet[i].segment<3>(3 * leg), frame, source));
      points.push_back(
          PointAt(leg, FootEvent::kLiftOff, feet[last].segment<3>(3 * leg), frame, source));
      i = last;
    }
  }
  return points;
}

StatusOr<std::vector<FootPoint>> PlannerStepFootPoints(const Stance& start, const Step& step,
                                                       const LocalFrame& frame,
                                                       const Heightmap& source) {
  if (!start.IsFinite() || !step.from.allFinite() || !step.to.allFinite()) {
    return Status::InvalidArgument("foot points: a foothold of the step is not finite");
  }
  std::vector<FootPoint> points;
  for (Leg leg : kAllLegs) {
    if (leg == step.leg) {
      for (const Eigen::Vector3d& p : {step.from, step.to}) {
        points.push_back(PointAt(leg, FootEvent::kTouchDown, p, frame, source));
        points.push_back(PointAt(leg, FootEvent::kLiftOff, p, frame, source));
      }
    } else {
      points.push_back(PointAt(leg, FootEvent::kTouchDown, start.foot(leg), frame, source));
      points.push_back(PointAt(leg, FootEvent::kLiftOff, start.foot(leg), frame, source));
    }
  }
  return points;
}

FootEvaluation EvaluateFeet(const std::vector<FootPoint>& points, const Heightmap& target,
                            const LocalFrame& candidate) {
  FootEvaluation e;
  if (points.empty()) return e;
  // The change of every point at the candidate's own height; the offset is minus their mean.
  const double c = std::cos(candidate.yaw), s = std::sin(candidate.yaw);
  auto change_at = [&](const FootPoint& p) {
    const double x = candidate.origin.x() + c * p.local.x() - s * p.local.y();
    const double y = candidate.origin.y() + s * p.local.x() + c * p.local.y();
    const double z = candidate.origin.z() + p.local.z();
    return (z - target.Height(x, y)) - p.height;
  };
  // One pass over the terrain when the points fit the buffer (a step has a dozen or so), two
  // otherwise.
  constexpr std::size_t kBuffer = 64;
  double changes[kBuffer];
  const bool buffered = points.size() <= kBuffer;
  double sum = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double d = change_at(points[i]);
    if (buffered) changes[i] = d;
    sum += d;
  }
  const double mean = sum / static_cast<double>(points.size());
  double squares = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double d = (buffered ? changes[i] : change_at(points[i])) - mean;
    squares += d * d;
    e.max_change = std::max(e.max_change, std::abs(d));
  }
  e.offset = -mean;
  e.error = std::sqrt(squares / static_cast<double>(points.size()));
  return e;
}

}  // namespace trajlib::dog::transfer
