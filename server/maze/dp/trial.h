// Running a maze policy in the simulator from the layout's start (thesis 2.4's trials).
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "drivers/maze/simulator.h"
#include "idl/status.h"
#include "server/maze/dp/maze_mdp.h"

namespace trajlib::maze::dp {

struct TrialOptions {
  int max_steps = 2100;  ///< give up after this many steps (2.4)
  /// Force noise of the executing simulator (SimParams::noise, N per m/s); 0 runs the
  /// noiseless model.
  double noise = 0.0;
  uint64_t seed = 1;  ///< for the noise
};

struct TrialResult {
  bool solved = false;  ///< reached the goal
  int steps = 0;
  /// Sum of the MDP's rewards: step rewards plus the goal or hole reward; −max_steps for a
  /// trial that gave up with the default step reward of −1.
  double reward = 0;
  MazeEvent end = MazeEvent::kNone;
  MazeState final_state;
};

/// An action index for a continuous state, or why the policy cannot answer (the trial ends
/// with that Status).
using TrialPolicy = std::function<StatusOr<int>(const MazeState&)>;

/// Runs `policy` from the layout's start at rest, one action per MDP period, in a simulator
/// with the MDP's physics (plus `options.noise`), until the goal, a hole or max_steps.
/// kInvalidArgument for max_steps < 1 or an action index out of range; the policy's error
/// when it gives one.
StatusOr<TrialResult> RunTrial(const MazeMdp& mdp, const TrialPolicy& policy,
                               const TrialOptions& options = {});

/// The greedy policy over `values` (GreedyAction: one simulated step per action); holds
/// references to both arguments.
TrialPolicy GreedyPolicy(const MazeMdp& mdp, const std::vector<float>& values);
/// The grid policy: the action stored at the node nearest to the state; holds references.
TrialPolicy GridPolicy(const MazeMdp& mdp, const std::vector<uint8_t>& policy);

}  // namespace trajlib::maze::dp
