// The A* trajectory planner of thesis 3.3.1: inflated heuristic from the configuration-space
// distance, hole-distance costs, state-space pruning bins and the action multiplier.
#pragma once

#include <memory>
#include <vector>

#include "drivers/maze/cspace_grid.h"
#include "drivers/maze/simulator.h"
#include "idl/status.h"
#include "server/maze/planner.h"

namespace trajlib::maze {

struct AStarParams {
  /// Forces per axis: -max, -max + resolution, ..., max (3.3.1: +-0.007 N at 0.0035 N, 25
  /// actions in all).
  double max_force = 0.007;
  double force_resolution = 0.0035;
  /// Cost of one control period ("constant cost per time step").
  double step_cost = 1.0;
  /// Added per period: hole_cost / d^2, d the distance (m) from the marble's centre to the
  /// nearest hole's rim, at least 1 mm (0: off). 1e-3 makes 1 cm from a hole cost ten extra
  /// periods; the thesis gives no value (chosen by exp-maze-learning on brio-8-holes, with
  /// heuristic_weight 15; see tests/experiments/RESULTS.md).
  double hole_cost = 1e-3;
  /// When > 0 (m/s), the hole cost of a period is scaled by the marble's speed over this, so
  /// that it is a cost per distance travelled near a hole rather than per time spent there.
  /// Not in the thesis (0, the default, is its per-period cost): a per-period cost rewards
  /// rushing past a hole, while the force noise (SimParams::noise, 1.2.1) grows with speed, so
  /// the fastest pass is the least robust. Small values make the plan from the start slow
  /// (measured by exp-maze-learning; see tests/experiments/RESULTS.md).
  double hole_cost_speed = 0.0;
  /// With hole_cost_speed > 0, the speed factor is (speed / hole_cost_speed) ^ this. 1 (the
  /// default) is a cost per distance; 2 also charges a fast pass more per distance than a slow
  /// one, since with the force noise growing with speed a fast pass deviates more and, near a
  /// hole, has less room to brake. Not in the thesis. Must be >= 1, and with hole_heuristic
  /// above 1 only with step_cost > 0 (Validate refuses it otherwise).
  /// 2 was measured by exp-maze-learning (see tests/experiments/RESULTS.md).
  double hole_cost_speed_exponent = 1.0;
  /// Added per period: wall_cost / c^2, c the clearance (m) between the marble and the nearest
  /// wall (distance beyond contact), at least 1 mm. Not in the thesis (0 turns it off): plans
  /// that graze walls and round wall ends at contact are the fastest, and the least robust,
  /// since a millimetre decides whether and where the marble bounces.
  double wall_cost = 0.0;
  /// The heuristic's cost field. false: periods to the goal, the distance through free space
  /// over distance_per_period (3.3.1: "dividing the distance to the goal by an estimate of the
  /// distance that the marble can travel towards the goal in one time step"). true: that plus
  /// the least hole cost a path through free space collects on the way (a grid Dijkstra where
  /// a metre at a hole distance d costs 1 / distance_per_period periods and a hole cost of
  /// hole_cost / d^2 per distance_per_period, or, when the hole cost scales with speed, the
  /// least cost per metre over the speeds up to distance_per_period / period, each period
  /// charged at one speed; the search charges a period by its end speed, so on a braking
  /// period the bound is approximate). Not in the thesis:
  /// its heuristic leaves out the hole cost, which then has to be outweighed by an inflation that
  /// also makes the search greedy about holes. The field needs a positive cost per metre: with
  /// step_cost 0 on a layout without holes AStarPlanner::Create refuses it.
  bool hole_heuristic = false;
  /// The heuristic (periods to the goal, see hole_heuristic) is multiplied by this; > 1 is the
  /// inflated heuristic of 3.3.1. The thesis gives no value: 15 is what hole_cost 1e-3
  /// needs to plan brio-8-holes from the start within 10 s (see
  /// tests/experiments/RESULTS.md).
  double heuristic_weight = 15.0;
  /// Distance the marble covers towards the goal in one period, for the heuristic (m); 0:
  /// from the simulator, the distance covered at 0.25 m/s under full force.
  double distance_per_period = 0.0;
  /// Pruning bins (fig 3.2): 3 mm in position, 12.5 mm/s in velocity.
  double position_bin = 0.003;
  double velocity_bin = 0.0125;
  /// The action multiplier: a node expanded with multiplier k applies each action k times;
  /// its children get k + 1; when none of a node's children leads on, it is expanded again
  /// with k / 2.
  bool action_multiplier = true;

  /// kInvalidArgument when hole_cost_speed_exponent is below 1, or the hole heuristic is asked
  /// with hole_cost_speed_exponent > 1 and step_cost not positive.
  Status Validate() const;
};

/// A* over a model: the noiseless simulator, or the simulator corrected by observed state
/// changes (UpdatedModel). Thread-safe: Plan keeps its search state on its stack.
class AStarPlanner final : public MazePlanner {
 public:
  /// `model` and `grid` must outlive the planner. kInvalidArgument when params do not
  /// Validate() or, with hole_heuristic, the hole cost field has no positive cost per metre
  /// (step_cost 0 on a layout without holes).
  static StatusOr<std::unique_ptr<AStarPlanner>> Create(const MazeModel* model,
                                                        const CSpaceGrid* grid,
                                                        const AStarParams& params);

  PlanResult Plan(const MazeState& from, const PlannerLimits& limits) const override;
  std::string name() const override { return "astar"; }
  const AStarParams& params() const { return params_; }

  /// The heuristic: estimated periods to the goal from `p`, already weighted.
  double Heuristic(const Eigen::Vector2d& p) const;
  /// The cost of one period ending at `p` with velocity `v` (v matters only with
  /// hole_cost_speed).
  double StepCost(const Eigen::Vector2d& p, const Eigen::Vector2d& v) const;

 private:
  // Builds everything but the hole field; checks nothing (Create does both).
  AStarPlanner(const MazeModel* model, const CSpaceGrid* grid, const AStarParams& params);

  const MazeModel* model_;
  const CSpaceGrid* grid_;
  AStarParams params_;
  std::vector<Eigen::Vector2d> actions_;
  // hole_cost / d^2 at `p`, d its distance to the nearest hole's rim (at least 1 mm); 0 on a
  // layout without holes.
  double HoleTerm(const Eigen::Vector2d& p) const;
  // The least cost of a metre where a period's hole term is `hole`, over the speeds the
  // marble can reach (for the hole heuristic).
  double LeastCostPerMetre(double hole) const;

  std::vector<Wall> walls_;  // the layout's walls and edges, for wall_cost
  double distance_per_period_;
  std::vector<double> hole_field_;  // the grid's cost field when hole_heuristic, in periods
};

}  // namespace trajlib::maze
