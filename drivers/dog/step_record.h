// A dog step library's records (thesis 3.4.2): how a footstep becomes the action of a library
// segment and a footstep plan a library trajectory.
#pragma once

#include <array>
#include <span>
#include <string>
#include <vector>

#include "drivers/dog/stance.h"
#include "idl/status.h"
#include "records.pb.h"

namespace trajlib::dog {

/// Numbers of a step library's state (the four foot centres) and action (a step).
inline constexpr int kStepStateDim = 12;
inline constexpr int kStepActionDim = 4;

/// A step as the action of a dog library segment: (leg index in Leg order, target x, y, z).
std::array<double, kStepActionDim> StepToAction(const Step& step);

/// The step an action describes when taken from `stance` (its `from` is the stance's foot of
/// the leg). kInvalidArgument when the action does not hold 4 numbers, the leg is not one of
/// 0, 1, 2, 3, or the target is not finite.
StatusOr<Step> StepFromAction(std::span<const double> action, const Stance& stance);

/// A footstep sequence from `start` as one library trajectory: segment i holds the stance
/// before steps[i] (12 numbers) and StepToAction(steps[i]). State and action dimensions set,
/// no id (the store assigns it).
records::Trajectory StepsToTrajectory(const Stance& start, const std::vector<Step>& steps,
                                      records::Origin origin, std::string note);

/// The steps of a library trajectory, in order, and the stance before each (stances[i] before
/// steps[i]). kInvalidArgument when its dimensions are not 12 and 4 or an action is malformed.
struct StoredSteps {
  std::vector<Stance> stances;
  std::vector<Step> steps;
};
StatusOr<StoredSteps> TrajectorySteps(const records::Trajectory& trajectory);

}  // namespace trajlib::dog
