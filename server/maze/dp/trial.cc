// Trials of maze policies in the simulator.
#include "server/maze/dp/trial.h"

#include "server/maze/dp/value_iteration.h"

namespace trajlib::maze::dp {

StatusOr<TrialResult> RunTrial(const MazeMdp& mdp, const TrialPolicy& policy,
                               const TrialOptions& options) {
  if (options.max_steps < 1) return Status::InvalidArgument("RunTrial: max_steps must be >= 1");
  SimParams params = mdp.simulator().params();
  params.noise = options.noise;
  SimulatorDriver driver(mdp.layout(), params, options.seed);
  MazeState start;
  start.position = mdp.layout().start;
  TrialResult out;
  out.final_state = driver.Reset(start);
  const DpParams& p = mdp.params();
  for (int step = 0; step < options.max_steps; ++step) {
    TRAJLIB_ASSIGN_OR_RETURN(const int a, policy(out.final_state));
    if (a < 0 || a >= mdp.num_actions()) return Status::InvalidArgument("RunTrial: bad action");
    const StepResult r = driver.Step(mdp.actions()[static_cast<size_t>(a)]);
    out.final_state = r.state;
    out.steps = step + 1;
    out.reward += p.step_reward;
    if (r.event != MazeEvent::kNone) {
      out.end = r.event;
      out.solved = r.event == MazeEvent::kGoal;
      out.reward += out.solved ? p.goal_reward : p.hole_reward;
      break;
    }
  }
  return out;
}

TrialPolicy GreedyPolicy(const MazeMdp& mdp, const std::vector<float>& values) {
  return
      [&mdp, &values](const MazeState& s) -> StatusOr<int> { return GreedyAction(mdp, values, s); };
}

TrialPolicy GridPolicy(const MazeMdp& mdp, const std::vector<uint8_t>& policy) {
  return [&mdp, &policy](const MazeState& s) -> StatusOr<int> {
    return static_cast<int>(policy[mdp.grid().Nearest(s)]);
  };
}

}  // namespace trajlib::maze::dp
