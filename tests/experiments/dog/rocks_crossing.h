// The rocks-crossing experiment (exp-dog-rocks): plan a footstep sequence over a seeded course with
// the footstep planner, fix it, then execute it in the MuJoCo world and score the run.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/sim/dog_world.h"
#include "drivers/dog/sim/step_execution.h"
#include "drivers/dog/sim/walk_run.h"
#include "drivers/dog/terrain_generators.h"
#include "idl/status.h"
#include "server/dog/footstep_planner.h"

namespace trajlib::dog {

/// Where the trunk stands at the start of a crossing: DogWorld::Reset(x, y, yaw) (m, m, rad).
struct CrossingStartPose {
  double x = 0, y = 0, yaw = 0;
};

/// Everything one crossing depends on besides its seed.
struct CrossingOptions {
  TerrainKind kind = TerrainKind::kModularRocks;
  TerrainOptions terrain;  ///< boards, board size, resolution, start area
  /// Flat ground (z = 0, the level of the boards' edges) appended after the last board, so that
  /// the goal can lie beyond the rocks with all four feet on the terrain (m).
  double runout = 0.3;
  /// The goal: the feet's centroid within goal_radius of (course end + goal_beyond, 0), i.e.
  /// every foot past the last rock.
  double goal_beyond = 0.15;
  double goal_radius = 0.05;
  /// A start other than CourseStart facing +x, and a goal centre (world x, y, m) other than
  /// (course end + goal_beyond, 0): crossings in other directions (the reverse one, diagonals,
  /// other lateral lines). Both must lie on the course (RunCrossing refuses them otherwise).
  std::optional<CrossingStartPose> start;
  std::optional<Eigen::Vector2d> goal;
  FootstepPlannerParams planner;
  /// Deterministic by default: the expansion budget binds, the time never does.
  FootstepPlannerLimits limits = DefaultLimits();
  /// World disturbances; the defaults are trajlib-dog walk's: servo and motion-capture noise
  /// seeded by the crossing's seed, no foot slip.
  sim::Disturbances disturbances = DefaultDisturbances();
  sim::WalkOptions walk;
  /// Spacing of MuJoCo's heightfield (sim::MjcfOptions::hfield_resolution; 0: the course's).
  double physics_resolution = sim::MjcfOptions{}.hfield_resolution;

  static FootstepPlannerLimits DefaultLimits() {
    FootstepPlannerLimits l;
    l.time = std::chrono::seconds(600);
    l.max_expansions = 20000;
    return l;
  }
  static sim::Disturbances DefaultDisturbances() {
    sim::Disturbances d;
    d.servo_noise = true;
    d.mocap_noise = true;
    return d;
  }
};

/// The course of one crossing: GenerateTerrain(kind, seed, terrain) with `runout` m of flat
/// ground appended along +x. kInvalidArgument as GenerateTerrain, or for a negative runout.
StatusOr<Heightmap> CrossingCourse(uint64_t seed, const CrossingOptions& options = {});

/// options.start, or CourseStart(options.terrain) with yaw 0.
CrossingStartPose CrossingStart(const CrossingOptions& options);
/// options.goal, or (boards * board_size + goal_beyond, 0).
Eigen::Vector2d CrossingGoal(const CrossingOptions& options);

/// The planner's steps as the step executor takes them (each target is the planned foot
/// centre).
std::vector<sim::Footstep> ToFootsteps(const FootstepPlan& plan);

/// What one seed gave.
struct CrossingResult {
  uint64_t seed = 0;
  Heightmap course;
  FootstepPlan plan;  ///< the given sequence, fixed before execution
  std::vector<sim::Footstep> steps;
  bool executed = false;  ///< false when planning gave no sequence that reaches the goal
  sim::WalkResult walk;
  bool crossed() const { return executed && walk.reached && !walk.fell; }
};

/// Builds the course for `seed`, stands the dog at CrossingStart in the world, plans from its
/// standing stance (feet as the simulator reports them, first leg FL) to CrossingGoal, and —
/// when the plan is an exact solution — executes it with RunWalk. Errors: those of
/// CrossingCourse, DogWorld::Create and FootstepPlanner::Create (options.planner out of range);
/// kInvalidArgument when the start or the goal is not finite or off the course. A plan that is
/// not exact is a result (executed false), not an error.
StatusOr<CrossingResult> RunCrossing(uint64_t seed, const CrossingOptions& options = {});

}  // namespace trajlib::dog
