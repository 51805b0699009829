// What a footstep planning request gets back: an OMPL-style status, the steps and the stances.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "drivers/dog/stance.h"

namespace trajlib::dog {

/// How a footstep planning request ended (named after ompl::base::PlannerStatus, as the maze
/// planner's PlannerStatus in server/maze/planner.h).
enum class PlannerStatus {
  kExactSolution,        ///< a plan that brings the body into the goal region
  kApproximateSolution,  ///< the budget ran out first; the plan to the state closest to the goal
  kTimeout,              ///< the budget ran out before any state closer to the goal was found
  kInfeasible,           ///< the search space was exhausted without reaching the goal
  kInvalidStart,         ///< the start is not a stance the dog can stand in (NaN, off the
                         ///< terrain, feet in the air or in the ground, out of reach)
  kInvalidGoal,          ///< the goal region is malformed (not finite, radius not positive)
};

/// "EXACT_SOLUTION", "APPROXIMATE_SOLUTION", "TIMEOUT", "INFEASIBLE", "INVALID_START",
/// "INVALID_GOAL".
const char* PlannerStatusName(PlannerStatus status);

/// One point on the anytime curve: a better plan was found.
struct PlanImprovement {
  uint64_t expansions = 0;  ///< expansions when it was found
  double seconds = 0;
  double cost = 0;
  double epsilon = 0;  ///< the heuristic inflation of the search that found it
  int steps = 0;
};

struct FootstepPlan {
  PlannerStatus status = PlannerStatus::kInfeasible;
  std::string message;  ///< why, for statuses other than kExactSolution
  /// The steps of the plan, from the start (empty for kTimeout, kInfeasible, kInvalid*).
  std::vector<Step> steps;
  /// stances[0] is the start, stances[i + 1] the stance after steps[i]; empty when steps is.
  std::vector<Stance> stances;
  double cost = 0;  ///< Σ over steps of step_cost + foothold cost of the target + support cost
  /// The suboptimality bound of the plan returned (cost ≤ epsilon × the optimum within the
  /// discretisation; 1: optimal): ARA*'s ε' — the least of the inflation of the last search
  /// that completed with a plan and the plan's cost over the best lower bound on the optimum
  /// (h of the start, raised after each completed search to the least g + h over OPEN ∪
  /// INCONS). Against the optimum of the graph this search builds: a lattice cell holds the
  /// stance that reached it first, replaced by cheaper arrivals, so that graph depends a little
  /// on the search order. For kApproximateSolution the inflation of the search cut short; 0
  /// without a plan.
  double epsilon = 0;
  double goal_distance = 0;  ///< m, from the end stance's body centroid to the goal region
  uint64_t expansions = 0;
  int searches = 0;  ///< ARA* searches (one per epsilon) begun
  double seconds = 0;
  std::vector<PlanImprovement> improvements;  ///< in the order found

  bool solved() const {
    return status == PlannerStatus::kExactSolution || status == PlannerStatus::kApproximateSolution;
  }
};

}  // namespace trajlib::dog
