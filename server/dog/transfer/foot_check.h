// Algorithm 2's foot check (thesis 4.5.1): the touch-down and lift-off points of every foot of a
// step, kept in the step's local frame with their heights over the source terrain, and how much
// those heights change when the frame is placed elsewhere on a target terrain.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/model.h"
#include "drivers/dog/segmentation.h"
#include "drivers/dog/stance.h"
#include "idl/status.h"
#include "server/dog/transfer/local_frame.h"

namespace trajlib::dog::transfer {

/// Where a foot is on the ground during a step: the first row of one of its (debounced) contacts
/// (kTouchDown; at the step's first row the foot was put down before the step) or its last row
/// (kLiftOff; at the step's last row the foot lifts in a later step).
enum class FootEvent { kTouchDown, kLiftOff };

/// One foot point of a step.
struct FootPoint {
  Leg leg = kFL;
  FootEvent event = FootEvent::kTouchDown;
  /// The foot centre in the step's local frame (m).
  Eigen::Vector3d local = Eigen::Vector3d::Zero();
  /// Its height over the source terrain (m): the centre's z minus the terrain height under it
  /// (kFootRadius for a foot resting on level ground).
  double height = 0;
};

/// The foot points of a demonstrated step, in `frame` (the step's frame, StepFrame(step.start)):
/// for each leg, each stretch of rows in which its debounced contact (DebouncedContacts with
/// kTouchdownHoldPeriods and kLiftOffHoldPeriods) holds gives its first row's foot centre
/// (kTouchDown) and its last row's (kLiftOff), by forward kinematics (FootCentres); legs in leg
/// order, stretches in time order. A stance foot gives two points, a foot that steps four.
/// kInvalidArgument for a step without rows or a non-finite foot centre. Pure.
StatusOr<std::vector<FootPoint>> BehaviourFootPoints(const BehaviourStep& step,
                                                     const LocalFrame& frame,
                                                     const Heightmap& source);

/// The foot points of a planner step from `start`, by the same rule from its footholds: each
/// stance foot its start position twice (kTouchDown, kLiftOff), the stepping leg step.from
/// twice and step.to twice (it stands on both, one after the other). kInvalidArgument for a
/// non-finite foothold. Pure.
StatusOr<std::vector<FootPoint>> PlannerStepFootPoints(const Stance& start, const Step& step,
                                                       const LocalFrame& frame,
                                                       const Heightmap& source);

/// The foot check of one candidate frame on a target terrain.
struct FootEvaluation {
  /// How far (m) the step must move up (+) or down for its feet to stand on the target as well
  /// as they can: the offset that minimises the sum of the squared height changes (the mean of
  /// the changes at the candidate's own height). The step moves rigidly, so only the differences
  /// between the feet are an error: the terrain under all feet may sit higher or lower.
  double offset = 0;
  /// The foot error (m): the root mean square of the height changes after `offset`, over all
  /// points. 0 when the target has the same shape under every foot point.
  double error = 0;
  /// The largest absolute height change (m) after `offset`: what the check bounds.
  double max_change = 0;
};

/// The foot check of `points` (a step's, in its frame) with the frame placed at `candidate` on
/// `target`: each point's new height over the target (its world z at the candidate minus the
/// target height there, Heightmap's clamping beyond the edges) minus its source height, and
/// their offset, error and largest change as FootEvaluation says. All zeros for no points.
/// Allocates nothing; pure and thread-safe.
FootEvaluation EvaluateFeet(const std::vector<FootPoint>& points, const Heightmap& target,
                            const LocalFrame& candidate);

/// True when no foot point's height changes by more than `max_change` (m):
/// evaluation.max_change <= max_change.
inline bool FootCheckPasses(const FootEvaluation& evaluation, double max_change) {
  return evaluation.max_change <= max_change;
}

}  // namespace trajlib::dog::transfer
