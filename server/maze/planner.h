// Trajectory planners for the marble maze: the interface every planner meets, OMPL-style.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "drivers/maze/simulator.h"

namespace trajlib::maze {

/// How a planning request ended (named after ompl::base::PlannerStatus).
enum class PlannerStatus {
  kExactSolution,  ///< a trajectory that reaches the goal in the model
  kTimeout,        ///< the time or expansion budget ran out first
  kInfeasible,     ///< the search space was exhausted: no plan from this state
  kInvalidStart,   ///< the start is not a state the marble can be in (NaN, in a wall or hole)
};

const char* PlannerStatusName(PlannerStatus status);

/// One control period of a plan: the state and the force applied in it.
struct PlannedStep {
  MazeState state;
  Eigen::Vector2d action = Eigen::Vector2d::Zero();
};

struct PlanResult {
  PlannerStatus status = PlannerStatus::kInfeasible;
  std::string message;             ///< why, for statuses other than kExactSolution
  std::vector<PlannedStep> steps;  ///< from the start; the state after the last step is the goal
  MazeState final_state;
  uint64_t expansions = 0;  ///< search nodes expanded
  double seconds = 0;
  /// The least distance to the goal through free space (m) of a state the search reached: how
  /// close a plan that ended short got. 0 for an exact solution; infinity when unknown (a
  /// planner that does not track it, or a start it refused).
  double closest_to_goal = std::numeric_limits<double>::infinity();
};

/// Budget of one request.
struct PlannerLimits {
  std::chrono::duration<double> time = std::chrono::seconds(5);
  uint64_t max_expansions = 500000;
  /// When set and true, the plan ends as if its time had run out (kTimeout): how a server that
  /// stops ends the plans in progress. Read with relaxed order; must outlive the call.
  const std::atomic<bool>* stop = nullptr;
  /// The end of the whole request a plan belongs to (a growth request of many plans): a plan
  /// still running then ends as at its time limit, and no further plan starts.
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
  bool Stopped() const { return stop != nullptr && stop->load(std::memory_order_relaxed); }
  bool PastDeadline() const { return std::chrono::steady_clock::now() >= deadline; }
  /// Stopped or past the deadline: plan no more.
  bool Ended() const { return Stopped() || PastDeadline(); }
};

/// Plans a trajectory from a state to the layout's goal on a model (the noiseless simulator).
/// Plan may be called from several threads at once on one planner.
class MazePlanner {
 public:
  MazePlanner() = default;
  MazePlanner(const MazePlanner&) = delete;
  MazePlanner& operator=(const MazePlanner&) = delete;
  virtual ~MazePlanner() = default;

  virtual PlanResult Plan(const MazeState& from, const PlannerLimits& limits) const = 0;
  virtual std::string name() const = 0;
};

}  // namespace trajlib::maze
