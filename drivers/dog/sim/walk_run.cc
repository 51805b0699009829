// The walk loop (see walk_run.h).
#include "drivers/dog/sim/walk_run.h"

#include <algorithm>
#include <ctime>
#include <memory>
#include <utility>

namespace trajlib::dog::sim {
namespace {

WalkSample Sample(const DogWorld& world, double t0) {
  WalkSample s;
  s.time = world.time() - t0;
  const TrunkState trunk = world.TrueTrunk();
  s.trunk_position = trunk.pose.translation();
  s.trunk_orientation = Eigen::Quaterniond(trunk.pose.linear()).normalized();
  s.joints = world.JointAngles();
  s.stance = world.FootContacts();
  return s;
}

}  // namespace

WalkResult RunWalk(DogWorld& world, const std::vector<Footstep>& steps,
                   const WalkOptions& options) {
  WalkResult r;
  const double dt = world.command_period();
  const std::clock_t c0 = std::clock();
  StepExecutor executor(world.terrain(), options.step);
  if (options.bumpers) {
    StatusOr<VirtualBumpers> vb = VirtualBumpers::Create(world.terrain());
    // The world was built from the same terrain, so it is valid.
    if (vb.ok()) executor.SetBumpers(std::make_shared<const VirtualBumpers>(std::move(vb).value()));
  }
  r.setup_cpu_s = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  while (world.time() < options.settle_time - 1e-9) world.Step();
  const double t0 = world.time();
  executor.Start(world.Trunk().pose, world.FootPositions(), steps);
  std::vector<double> errors;
  int seen = 0;
  if (options.on_sample) options.on_sample(Sample(world, t0));
  while (!executor.done() && !world.fallen() && world.time() - t0 < options.time_limit) {
    world.SetDesiredJoints(executor.Update(world.Trunk().pose, world.JointAngles(), dt));
    world.Step();
    if (options.on_sample) options.on_sample(Sample(world, t0));
    while (seen < executor.step_index()) {
      const Footstep& s = steps[seen];
      errors.push_back((world.FootPositions().segment<3>(3 * s.leg) - s.target).norm());
      ++seen;
    }
  }
  r.fell = world.fallen();
  r.reached = executor.done() && !r.fell;
  r.time_s = world.time() - t0;
  r.steps = executor.step_index();
  r.ik_failures = executor.ik_failures();
  r.foot_errors_m = errors;
  if (!errors.empty()) {
    r.max_foot_error_m = *std::max_element(errors.begin(), errors.end());
    std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
    r.median_foot_error_m = errors[errors.size() / 2];
  }
  r.cpu_s = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  return r;
}

}  // namespace trajlib::dog::sim
