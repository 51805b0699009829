// Growing a maze trajectory library (thesis 3.3.1): which states to plan from, and turning the
// plans into stored trajectories.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "drivers/maze/cspace_grid.h"
#include "drivers/maze/layout.h"
#include "drivers/maze/simulator.h"
#include "idl/status.h"
#include "records.pb.h"
#include "server/maze/astar_planner.h"

namespace trajlib::maze {

/// What one growth request did.
struct GrowthReport {
  std::vector<records::Trajectory> trajectories;  ///< to add (ids unset)
  uint32_t tried = 0;                             ///< plans attempted
  PlannerStatus last_status = PlannerStatus::kInfeasible;
  double planning_s = 0;
};

/// The planning side of one maze: its layout, the noiseless simulator as the model, the
/// configuration-space grid and the A* planner. Immutable once built; Initial and From may run
/// from several threads at once.
///
/// The model's physics are `sim` (default: the driver's SimParams, the world of trajlib-maze);
/// other worlds, e.g. the ch. 2 DP world of exp-maze-compare, pass their own. Its noise is
/// ignored: the model steps without noise.
class MazeGrower {
 public:
  MazeGrower(const MazeGrower&) = delete;
  MazeGrower& operator=(const MazeGrower&) = delete;

  /// Builds the grower for a layout given as JSON (records.Library.environment).
  /// kInvalidArgument when the layout does not parse or validate, or AStarPlanner::Create
  /// refuses `params`.
  static StatusOr<std::unique_ptr<MazeGrower>> Create(const std::string& layout_json,
                                                      const AStarParams& params = {},
                                                      const SimParams& sim = {});

  /// An initial trajectory from the layout's start (at rest), then `extra` more from random
  /// states near that first path (within 1 cm and 0.05 m/s of one of its states, in free
  /// space), seeded. When the plan from the start runs out of time, it is tried once more with
  /// the heuristic inflated three times as much (at most 100) for three times the time (within
  /// the request's deadline). kFailedPrecondition when neither finds a plan: the message says
  /// what was tried and how close to the goal the search came (m, through free space). The
  /// `extra` near-path plans share one plan's time limit (limits.time) in all, so an initial
  /// growth takes at most about five plans' time limits.
  ///
  /// `model` (Initial and From): what to plan on instead of the noiseless simulator, e.g. an
  /// UpdatedModel over model(); nullptr plans on model(). It must be of this layout.
  StatusOr<GrowthReport> Initial(uint32_t extra, uint64_t seed, const PlannerLimits& limits,
                                 const MazeModel* model = nullptr) const;

  /// Plans from `states` (x, y, dx, dy each) in order and returns the first plan found: a stall
  /// sends the state it stalled in, a failed trial its last states, latest first, so planning
  /// backs up to earlier states until one admits a plan. A state that is impossible (NaN, in a
  /// wall or a hole) is skipped. The report holds no trajectory when none admits a plan. With
  /// `extra` > 0, planning goes on along the later (earlier in time) states after the first plan
  /// until `extra` more are found, so that one failure covers more of the way that led to it.
  StatusOr<GrowthReport> From(std::span<const double> states, const PlannerLimits& limits,
                              uint32_t extra = 0, const MazeModel* model = nullptr) const;

  const Layout& layout() const { return layout_; }
  const MazeSimulator& model() const { return model_; }
  const CSpaceGrid& grid() const { return grid_; }

 private:
  MazeGrower(Layout layout, CSpaceGrid grid, const AStarParams& params, const SimParams& sim);
  records::Trajectory ToTrajectory(const PlanResult& plan, const MazeModel* model) const;
  /// The planner on `model`: planner_ for nullptr, otherwise one made for the call (cheap) and
  /// held in *own; AStarPlanner::Create's errors.
  StatusOr<const AStarPlanner*> PlannerFor(const MazeModel* model,
                                           std::unique_ptr<AStarPlanner>* own) const;

  Layout layout_;
  MazeSimulator model_;
  CSpaceGrid grid_;
  AStarParams params_;
  std::unique_ptr<AStarPlanner> planner_;  // set by Create, never null after
};

}  // namespace trajlib::maze
