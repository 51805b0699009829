// The rocks-crossing experiment (see rocks_crossing.h).
#include "tests/experiments/dog/rocks_crossing.h"

#include <cmath>
#include <utility>

namespace trajlib::dog {

StatusOr<Heightmap> CrossingCourse(uint64_t seed, const CrossingOptions& options) {
  StatusOr<Heightmap> board = GenerateTerrain(options.kind, seed, options.terrain);
  if (!board.ok()) return board.status();
  return AppendRunout(*board, options.runout);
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

  sim::WorldOptions wo;
  wo.model.hfield_resolution = options.physics_resolution;
  wo.seed = seed;
  wo.disturbances = options.disturbances;
  StatusOr<sim::DogWorld> world = sim::DogWorld::Create(r.course, wo);
  if (!world.ok()) return world.status();
  const Eigen::Vector2d start = CourseStart(options.terrain);
  world->Reset(start.x(), start.y(), 0.0);

  const double course_end = options.terrain.boards * options.terrain.board_size;
  FootstepRequest request;
  request.start = Stance(world->FootPositions());
  request.goal.center = {course_end + options.goal_beyond, 0.0};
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
