// The marble maze as a finite MDP for dynamic programming (thesis 2.3): grid states, a small
// set of force actions, rewards, and every (state, action)'s successor precomputed once.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "drivers/maze/layout.h"
#include "drivers/maze/simulator.h"
#include "idl/status.h"
#include "server/maze/dp/value_grid.h"

namespace trajlib::maze::dp {

/// The DP model of thesis 2.3. Rewards are per step: every action earns `step_reward`; a step
/// that reaches the goal earns `goal_reward` more and one that falls into a hole `hole_reward`
/// more, and both end the trial (the successor's value is 0).
struct DpParams {
  GridResolution grid;
  double max_force = 0.001475;  ///< N per axis (2.3: ±0.001475 N)
  /// Force levels per axis, evenly spaced in [−max_force, max_force]: 3 gives the thesis's 9
  /// actions, 5 the 25 of fig 2.6. Must be odd and ≥ 3 so that zero force is an action.
  int action_levels = 3;
  double period = 1.0 / 60.0;  ///< s (2.3)
  int substeps = 2;            ///< simulator integration steps per period
  /// The sliding block's friction coefficient (SimParams::friction). The driver's default,
  /// 0.02, makes a friction force of 1.65 mN, more than the largest force per axis (1.475 mN):
  /// from rest the marble would only move under the diagonal actions. 0.005 (0.41 mN) keeps
  /// every action effective, near the thesis's "maximal acceleration of about 176 mm/s²".
  double friction = 0.005;
  float step_reward = -1.0f;
  float goal_reward = 10000.0f;
  float hole_reward = -10000.0f;
};

/// A precomputed successor: the interpolant of the state reached, or a terminal marker in
/// `base`. Fractions are stored in 1/65535 units: 12 bytes per (state, action).
struct Transition {
  static constexpr uint32_t kGoal = 0xFFFFFFFFu;
  static constexpr uint32_t kHole = 0xFFFFFFFEu;
  uint32_t base = 0;
  uint16_t frac[4] = {0, 0, 0, 0};
  bool terminal() const { return base >= kHole; }
};

/// The actions as forces (N), zero force first: levels^2 of them, row-major in (fx, fy) after
/// the zero. kInvalidArgument for an even level count or one outside 3..15 (a policy stores an
/// action's index in a byte), or a non-positive force.
StatusOr<std::vector<Eigen::Vector2d>> MakeActions(double max_force, int levels);

/// The marble maze MDP on one layout. Construction simulates every (node, action) once with the
/// noiseless simulator (the model of 1.2.1 at `period`) and stores the successors; the sweeps of
/// value iteration and policy evaluation are then weighted sums over 16 stored values.
/// Immutable after construction; thread-safe to read. Owns copies of the layout and simulator.
class MazeMdp {
 public:
  /// kInvalidArgument for bad parameters (see ValueGrid, MakeActions) or a period or substep
  /// count that is not positive.
  static StatusOr<MazeMdp> Create(const Layout& layout, const DpParams& params = {});
  MazeMdp(const MazeMdp&) = delete;
  MazeMdp& operator=(const MazeMdp&) = delete;
  MazeMdp(MazeMdp&&) = default;
  MazeMdp& operator=(MazeMdp&&) = default;

  const Layout& layout() const { return sim_.layout(); }
  const DpParams& params() const { return params_; }
  const ValueGrid& grid() const { return grid_; }
  /// The noiseless model the transitions were computed with.
  const MazeSimulator& simulator() const { return sim_; }
  const std::vector<Eigen::Vector2d>& actions() const { return actions_; }
  int num_actions() const { return static_cast<int>(actions_.size()); }
  size_t num_states() const { return grid_.size(); }

  const Transition& transition(uint32_t state, int action) const {
    return transitions_[static_cast<size_t>(state) * actions_.size() + static_cast<size_t>(action)];
  }
  /// r(s, a) + V(s(a)) for a stored transition, V interpolated from `values`.
  float Backup(const Transition& t, const float* values) const {
    if (t.terminal()) {
      return params_.step_reward +
             (t.base == Transition::kGoal ? params_.goal_reward : params_.hole_reward);
    }
    return params_.step_reward + Interpolate(t, values);
  }
  /// V(s(a)) of a non-terminal transition; for a terminal one the terminal value given.
  float Interpolate(const Transition& t, const float* values) const {
    constexpr float kScale = 1.0f / 65535.0f;
    const float frac[4] = {t.frac[0] * kScale, t.frac[1] * kScale, t.frac[2] * kScale,
                           t.frac[3] * kScale};
    return grid_.Interpolate(values, t.base, frac);
  }
  /// The transition from a continuous state under action `a`, simulated now.
  Transition Simulate(const MazeState& s, int a) const;

  /// Bytes held by the transition table.
  size_t TransitionBytes() const { return transitions_.capacity() * sizeof(Transition); }

 private:
  // Simulates the transitions; checks nothing (Create does).
  MazeMdp(const Layout& layout, const DpParams& params, ValueGrid grid,
          std::vector<Eigen::Vector2d> actions);

  DpParams params_;
  ValueGrid grid_;
  MazeSimulator sim_;
  std::vector<Eigen::Vector2d> actions_;
  std::vector<Transition> transitions_;
};

}  // namespace trajlib::maze::dp
