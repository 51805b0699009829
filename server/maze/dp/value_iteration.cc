// Value iteration (thesis eq. 2.1) on the precomputed transitions.
#include "server/maze/dp/value_iteration.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace trajlib::maze::dp {

float GoalFraction(const MazeMdp& mdp, const Transition& t, const std::vector<float>& from_goal) {
  if (t.terminal()) return t.base == Transition::kGoal ? 1.0f : 0.0f;
  return mdp.Interpolate(t, from_goal.data());
}

bool LeadsToGoalValue(const MazeMdp& mdp, const Transition& t,
                      const std::vector<float>& from_goal) {
  return GoalFraction(mdp, t, from_goal) >= 0.5f;
}

float SelfWeight(const MazeMdp& mdp, const Transition& t, uint32_t state) {
  if (t.terminal()) return 0.0f;
  const ValueGrid& g = mdp.grid();
  const std::array<int, 4> b = g.Coordinates(t.base), s = g.Coordinates(state);
  float w = 1.0f;
  for (size_t d = 0; d < 4; ++d) {
    const float f = t.frac[d] * (1.0f / 65535.0f);
    const int diff = s[d] - b[d];
    if (diff == 0) {
      w *= 1.0f - f;
    } else if (diff == 1) {
      w *= f;
    } else {
      return 0.0f;
    }
  }
  return w;
}

float SettledGoalFraction(const MazeMdp& mdp, const Transition& t, uint32_t state,
                          const std::vector<float>& from_goal) {
  const float g = GoalFraction(mdp, t, from_goal);
  const float w = SelfWeight(mdp, t, state);
  if (w > 0.999f) return from_goal[state];
  return (g - w * from_goal[state]) / (1.0f - w);
}

int GreedyNodeAction(const MazeMdp& mdp, const std::vector<float>& values, uint32_t state) {
  int best = 0;
  float best_q = -INFINITY;
  for (int a = 0; a < mdp.num_actions(); ++a) {
    const float q = mdp.Backup(mdp.transition(state, a), values.data());
    if (q > best_q) {
      best_q = q;
      best = a;
    }
  }
  return best;
}

int GreedyAction(const MazeMdp& mdp, const std::vector<float>& values, const MazeState& state) {
  int best = 0;
  float best_q = -INFINITY;
  for (int a = 0; a < mdp.num_actions(); ++a) {
    const float q = mdp.Backup(mdp.Simulate(state, a), values.data());
    if (q > best_q) {
      best_q = q;
      best = a;
    }
  }
  return best;
}

ValueIteration::ValueIteration(const MazeMdp& mdp)
    : mdp_(mdp), value_(mdp.num_states()), policy_(mdp.num_states(), 0) {}

uint64_t ValueIteration::Sweep() {
  const uint32_t n = static_cast<uint32_t>(mdp_.num_states());
  const int na = mdp_.num_actions();
  float* v = value_.values.data();
  float change = 0;
  for (uint32_t s = 0; s < n; ++s) {
    const Transition* t = &mdp_.transition(s, 0);
    int best = 0;
    float best_q = mdp_.Backup(t[0], v);
    for (int a = 1; a < na; ++a) {
      const float q = mdp_.Backup(t[a], v);
      if (q > best_q) {
        best_q = q;
        best = a;
      }
    }
    change = std::max(change, std::abs(best_q - v[s]));
    v[s] = best_q;
    policy_[s] = static_cast<uint8_t>(best);
    value_.from_goal[s] = GoalFraction(mdp_, t[best], value_.from_goal);
  }
  const uint64_t backups = static_cast<uint64_t>(n) * static_cast<uint64_t>(na);
  backups_ += backups;
  ++sweeps_;
  last_change_ = change;
  return backups;
}

}  // namespace trajlib::maze::dp
