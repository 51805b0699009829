// Test support: checking a maze plan by replaying it in the simulator.
#pragma once

#include "drivers/maze/simulator.h"
#include "server/maze/planner.h"

namespace trajlib::testing {

/// Replays a plan's actions from its first state in `sim`; true if the last step reaches the
/// goal and no earlier step ends the trial.
inline bool ReachesGoal(const maze::MazeSimulator& sim, const maze::PlanResult& plan) {
  if (plan.steps.empty()) return false;
  maze::MazeState s = plan.steps.front().state;
  for (size_t i = 0; i < plan.steps.size(); ++i) {
    const maze::StepResult r = sim.Step(s, plan.steps[i].action);
    if (r.event == maze::MazeEvent::kGoal) return i + 1 == plan.steps.size();
    if (r.event == maze::MazeEvent::kHole) return false;
    s = r.state;
  }
  return false;
}

}  // namespace trajlib::testing
