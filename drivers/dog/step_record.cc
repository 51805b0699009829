// A dog step library's records (see step_record.h).
#include "drivers/dog/step_record.h"

#include <cmath>
#include <utility>

namespace trajlib::dog {

std::array<double, kStepActionDim> StepToAction(const Step& step) {
  return {static_cast<double>(step.leg), step.to.x(), step.to.y(), step.to.z()};
}

StatusOr<Step> StepFromAction(std::span<const double> action, const Stance& stance) {
  if (action.size() != kStepActionDim) {
    return Status::InvalidArgument("a step action has 4 numbers (leg, x, y, z), not " +
                                   std::to_string(action.size()));
  }
  const double leg = action[0];
  if (!(leg == 0 || leg == 1 || leg == 2 || leg == 3)) {
    return Status::InvalidArgument("a step action's leg must be 0 (FL), 1 (FR), 2 (HL) or 3 (HR)");
  }
  for (int i = 1; i < kStepActionDim; ++i) {
    if (!std::isfinite(action[i])) {
      return Status::InvalidArgument("a step action's target is not finite");
    }
  }
  Step step;
  step.leg = static_cast<Leg>(static_cast<int>(leg));
  step.from = stance.foot(step.leg);
  step.to = Eigen::Vector3d(action[1], action[2], action[3]);
  return step;
}

records::Trajectory StepsToTrajectory(const Stance& start, const std::vector<Step>& steps,
                                      records::Origin origin, std::string note) {
  records::Trajectory t;
  t.set_origin(origin);
  t.set_state_dim(kStepStateDim);
  t.set_action_dim(kStepActionDim);
  t.set_note(std::move(note));
  Stance stance = start;
  for (const Step& step : steps) {
    for (int i = 0; i < kStepStateDim; ++i) t.add_states(stance.feet[i]);
    for (double a : StepToAction(step)) t.add_actions(a);
    stance = Apply(stance, step);
  }
  return t;
}

StatusOr<StoredSteps> TrajectorySteps(const records::Trajectory& trajectory) {
  if (trajectory.state_dim() != kStepStateDim || trajectory.action_dim() != kStepActionDim) {
    return Status::InvalidArgument("trajectory " + std::to_string(trajectory.id()) +
                                   " is not a dog step trajectory (dimensions " +
                                   std::to_string(trajectory.state_dim()) + "/" +
                                   std::to_string(trajectory.action_dim()) + ", want 12/4)");
  }
  const int n = trajectory.states_size() / kStepStateDim;
  if (trajectory.states_size() != n * kStepStateDim ||
      trajectory.actions_size() != n * kStepActionDim) {
    return Status::InvalidArgument("trajectory " + std::to_string(trajectory.id()) +
                                   " does not hold whole segments");
  }
  StoredSteps out;
  for (int i = 0; i < n; ++i) {
    Vector12d feet;
    for (int d = 0; d < kStepStateDim; ++d) feet[d] = trajectory.states(i * kStepStateDim + d);
    out.stances.emplace_back(feet);
    StatusOr<Step> step = StepFromAction(
        std::span<const double>(trajectory.actions().data() + i * kStepActionDim, kStepActionDim),
        out.stances.back());
    if (!step.ok()) {
      return Status::InvalidArgument("trajectory " + std::to_string(trajectory.id()) + " segment " +
                                     std::to_string(i) + ": " + step.status().message());
    }
    out.steps.push_back(*step);
  }
  return out;
}

}  // namespace trajlib::dog
