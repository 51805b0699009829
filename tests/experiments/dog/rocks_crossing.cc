// The rocks-crossing experiment (see rocks_crossing.h).
#include "tests/experiments/dog/rocks_crossing.h"

#include <cmath>
#include <string>
#include <utility>

namespace trajlib::dog {

StatusOr<Heightmap> CrossingCourse(uint64_t seed, const CrossingOptions& options) {
  StatusOr<Heightmap> board = GenerateTerrain(options.kind, seed, options.terrain);
  if (!board.ok()) return board.status();
  return AppendRunout(*board, options.runout);
}

CrossingStartPose CrossingStart(const CrossingOptions& options) {
  if (options.start.has_value()) return *options.start;
  const Eigen::Vector2d start = CourseStart(options.terrain);
  return {start.x(), start.y(), 0.0};
}

Eigen::Vector2d CrossingGoal(const CrossingOptions& options) {
  if (options.goal.has_value()) return *options.goal;
  return {options.terrain.boards * options.terrain.board_size + options.goal_beyond, 0.0};
}

std::vector<sim::Footstep> ToFootsteps(const FootstepPlan& plan) {
  std::vector<sim::Footstep> steps;
  steps.reserve(plan.steps.size());
  for (const Step& s : plan.steps) steps.push_back({s.leg, s.to});
  return steps;
}

StatusOr<CrossingResult> RunCrossing(uint64_t seed, const CrossingOptions& options) {
  CrossingResult r;
  r.seed = seed;
  StatusOr<Heightmap> course = CrossingCourse(seed, options);
  if (!course.ok()) return course.status();
  r.course = std::move(course).value();
  const CrossingStartPose start = CrossingStart(options);
  const Eigen::Vector2d goal = CrossingGoal(options);
  const auto on_course = [&r](double x, double y) {
    return std::isfinite(x) && std::isfinite(y) && r.course.Contains(x, y);
  };
  if (!on_course(start.x, start.y) || !std::isfinite(start.yaw)) {
    return Status::InvalidArgument("crossing start (" + std::to_string(start.x) + ", " +
                                   std::to_string(start.y) + ", " + std::to_string(start.yaw) +
                                   ") is not finite or off the course");
  }
  if (!on_course(goal.x(), goal.y())) {
    return Status::InvalidArgument("crossing goal (" + std::to_string(goal.x()) + ", " +
                                   std::to_string(goal.y()) + ") is not finite or off the course");
  }

  sim::WorldOptions wo;
  wo.model.hfield_resolution = options.physics_resolution;
  wo.seed = seed;
  wo.disturbances = options.disturbances;
  StatusOr<sim::DogWorld> world = sim::DogWorld::Create(r.course, wo);
  if (!world.ok()) return world.status();
  world->Reset(start.x, start.y, start.yaw);

  FootstepRequest request;
  request.start = Stance(world->FootPositions());
  request.goal.center = goal;
  request.goal.radius = options.goal_radius;
  request.first_leg = kFL;
  StatusOr<std::unique_ptr<FootstepPlanner>> planner =
      FootstepPlanner::Create(r.course, options.planner);
  if (!planner.ok()) return planner.status();
  r.plan = (*planner)->Plan(request, options.limits);
  if (r.plan.status != PlannerStatus::kExactSolution) return r;

  r.steps = ToFootsteps(r.plan);
  r.executed = true;
  r.walk = sim::RunWalk(*world, r.steps, options.walk);
  return r;
}

}  // namespace trajlib::dog
