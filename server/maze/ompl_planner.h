// OMPL's control-based planners (SST, RRT, ...) on the marble maze model, behind MazePlanner.
#pragma once

#include <map>
#include <memory>
#include <string>

#include "drivers/maze/cspace_grid.h"
#include "drivers/maze/simulator.h"
#include "idl/status.h"
#include "server/maze/planner.h"

namespace trajlib::maze {

struct OmplPlannerOptions {
  /// "sst" or "rrt" (ompl::control::SST, ompl::control::RRT). RRT returns its first plan;
  /// SST is anytime and spends the whole time limit improving its plan.
  std::string planner = "sst";
  /// Planner parameters by OMPL name, e.g. {"goal_bias", "0.1"}, {"selection_radius", "0.2"};
  /// an unknown name is an error.
  std::map<std::string, std::string> params;
  /// Forces per axis are sampled in [-max_force, max_force] (continuous, unlike A*'s 25).
  double max_force = 0.007;
  /// Controls are held for 1..max_periods control periods.
  unsigned max_periods = 10;
  /// Velocity bounds of the state space (m/s).
  double max_speed = 0.6;
  /// OMPL seeds once per process: the first planner created in a process sets it.
  uint64_t seed = 1;
};

/// An OMPL control planner over the (noiseless) simulator: the simulator is OMPL's state
/// propagator, one control period per propagation step; states are valid on free c-space
/// cells; the goal is the layout's goal zone. Each Plan builds its own OMPL problem, so Plan
/// may run in several threads.
class OmplPlanner final : public MazePlanner {
 public:
  /// kInvalidArgument for an unknown planner name or parameter.
  static StatusOr<std::unique_ptr<OmplPlanner>> Create(const MazeModel* model,
                                                       const CSpaceGrid* grid,
                                                       const OmplPlannerOptions& options);

  PlanResult Plan(const MazeState& from, const PlannerLimits& limits) const override;
  std::string name() const override { return options_.planner; }

 private:
  OmplPlanner(const MazeModel* model, const CSpaceGrid* grid, OmplPlannerOptions options)
      : model_(model), grid_(grid), options_(std::move(options)) {}
  const MazeModel* model_;
  const CSpaceGrid* grid_;
  OmplPlannerOptions options_;
};

}  // namespace trajlib::maze
