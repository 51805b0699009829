// Value iteration over the marble maze MDP (thesis 2.3, eq. 2.1), counting every backup.
#pragma once

#include <cstdint>
#include <vector>

#include "drivers/maze/simulator.h"
#include "server/maze/dp/maze_mdp.h"

namespace trajlib::maze::dp {

/// A value per grid node and the goal flag of 2.3.3, propagated with the values. The flag is
/// kept as a fraction: a step into the goal has 1, into a hole 0, any other step the
/// interpolation of its successor's corners, exactly like the value; a state is goal-valued when
/// its fraction is at least 1/2 (most of its value came from the goal). A 0/1 flag thresholded
/// at every step would never advance: at 1/60 s the marble moves a tenth of a cell, so a node's
/// successor is mostly the node itself and its own 0 would hold it at 0 for ever. Both start at
/// 0.
struct ValueFunction {
  explicit ValueFunction(size_t states) : values(states, 0.0f), from_goal(states, 0.0f) {}
  std::vector<float> values;
  std::vector<float> from_goal;
};

/// The goal fraction of the successor of `t` (see ValueFunction).
float GoalFraction(const MazeMdp& mdp, const Transition& t, const std::vector<float>& from_goal);
/// Whether the successor of `t` is goal-valued: GoalFraction ≥ 1/2.
bool LeadsToGoalValue(const MazeMdp& mdp, const Transition& t, const std::vector<float>& from_goal);
/// The weight node `state` has in the interpolation of `t`'s successor (0 for a terminal
/// transition or when it is not a corner).
float SelfWeight(const MazeMdp& mdp, const Transition& t, uint32_t state);
/// The goal fraction `state` would settle at if it kept taking `t`: with w its own weight in
/// the successor, the fixed point (GoalFraction − w g(state)) / (1 − w) of its self-loop, i.e.
/// the goal fraction of the other corners. This is the test of the 2.3.3 filter: at 1/60 s the
/// successor is mostly the state itself, so the plain GoalFraction of a state on the frontier
/// of the goal-valued region would stay below 1/2 whatever it did.
float SettledGoalFraction(const MazeMdp& mdp, const Transition& t, uint32_t state,
                          const std::vector<float>& from_goal);

/// The action with the highest r + V over the stored transitions of node `state` (ties: the
/// lowest index).
int GreedyNodeAction(const MazeMdp& mdp, const std::vector<float>& values, uint32_t state);

/// The action with the highest r + V from a continuous state: each action is simulated once
/// with the MDP's noiseless model, the successor's value interpolated (the trial policy of 2.4).
int GreedyAction(const MazeMdp& mdp, const std::vector<float>& values, const MazeState& state);

/// Value iteration from V = 0. Sweeps are in place (Gauss-Seidel, node index order): each node
/// takes max_a r(s, a) + V(s(a)) with the values already updated in this sweep. Every (state,
/// action) evaluation is one backup. Not thread-safe; holds a reference to `mdp`, which must
/// outlive it.
class ValueIteration {
 public:
  explicit ValueIteration(const MazeMdp& mdp);
  ValueIteration(const ValueIteration&) = delete;
  ValueIteration& operator=(const ValueIteration&) = delete;

  /// One sweep over all states; returns the backups it made (states × actions). Keeps the
  /// greedy action of each node in policy().
  uint64_t Sweep();

  const ValueFunction& value() const { return value_; }
  /// The greedy action per node as of its last update.
  const std::vector<uint8_t>& policy() const { return policy_; }
  uint64_t backups() const { return backups_; }
  int sweeps() const { return sweeps_; }
  /// The largest |ΔV| of the last sweep.
  float last_change() const { return last_change_; }

 private:
  const MazeMdp& mdp_;
  ValueFunction value_;
  std::vector<uint8_t> policy_;
  uint64_t backups_ = 0;
  int sweeps_ = 0;
  float last_change_ = 0;
};

}  // namespace trajlib::maze::dp
