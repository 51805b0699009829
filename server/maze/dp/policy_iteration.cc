// Generalized policy iteration with goal-filtered full updates (thesis 2.3.3).
#include "server/maze/dp/policy_iteration.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace trajlib::maze::dp {

StatusOr<std::unique_ptr<GeneralizedPolicyIteration>> GeneralizedPolicyIteration::Create(
    const MazeMdp& mdp, std::vector<uint8_t> initial_policy, const GpiOptions& options) {
  if (initial_policy.size() != mdp.num_states()) {
    return Status::InvalidArgument("GeneralizedPolicyIteration: one action per state needed");
  }
  for (uint8_t a : initial_policy) {
    if (a >= mdp.num_actions()) {
      return Status::InvalidArgument("GeneralizedPolicyIteration: action out of range");
    }
  }
  if (!(options.full_update_fraction >= 0 && options.full_update_fraction <= 1)) {
    return Status::InvalidArgument("GeneralizedPolicyIteration: fraction outside [0, 1]");
  }
  return std::unique_ptr<GeneralizedPolicyIteration>(
      new GeneralizedPolicyIteration(mdp, std::move(initial_policy), options));
}

GeneralizedPolicyIteration::GeneralizedPolicyIteration(const MazeMdp& mdp,
                                                       std::vector<uint8_t> initial_policy,
                                                       const GpiOptions& options)
    : mdp_(mdp),
      options_(options),
      value_(mdp.num_states()),
      policy_(std::move(initial_policy)),
      rng_(options.seed) {}

void GeneralizedPolicyIteration::Evaluate(uint32_t s) {
  const Transition& t = mdp_.transition(s, policy_[s]);
  value_.values[s] = mdp_.Backup(t, value_.values.data());
  value_.from_goal[s] = GoalFraction(mdp_, t, value_.from_goal);
}

bool GeneralizedPolicyIteration::FullUpdate(uint32_t s) {
  const int na = mdp_.num_actions();
  const Transition* t = &mdp_.transition(s, 0);
  const float* v = value_.values.data();
  int best = 0;
  float best_q = -INFINITY;
  for (int a = 0; a < na; ++a) {
    const float q = mdp_.Backup(t[a], v);
    if (q > best_q) {
      best_q = q;
      best = a;
    }
  }
  backups_ += static_cast<uint64_t>(na);
  ++attempted_;
  if (SettledGoalFraction(mdp_, t[best], s, value_.from_goal) >= 0.5f) {
    policy_[s] = static_cast<uint8_t>(best);
    value_.values[s] = best_q;
    value_.from_goal[s] = GoalFraction(mdp_, t[best], value_.from_goal);
    ++accepted_;
    return true;
  }
  // Rejected: the policy's own action was among those evaluated; keep its backup.
  const Transition& own = t[policy_[s]];
  value_.values[s] = mdp_.Backup(own, v);
  value_.from_goal[s] = GoalFraction(mdp_, own, value_.from_goal);
  return false;
}

uint64_t GeneralizedPolicyIteration::Sweep() {
  const uint32_t n = static_cast<uint32_t>(mdp_.num_states());
  const size_t k = static_cast<size_t>(std::llround(options_.full_update_fraction * n));
  chosen_.resize(k);
  std::uniform_int_distribution<uint32_t> pick(0, n - 1);
  for (uint32_t& c : chosen_) c = pick(rng_);
  std::sort(chosen_.begin(), chosen_.end());
  chosen_.erase(std::unique(chosen_.begin(), chosen_.end()), chosen_.end());
  const uint64_t before = backups_;
  size_t next = 0;
  uint64_t evaluated = 0;
  for (uint32_t s = 0; s < n; ++s) {
    if (next < chosen_.size() && chosen_[next] == s) {
      ++next;
      FullUpdate(s);
    } else {
      Evaluate(s);
      ++evaluated;
    }
  }
  backups_ += evaluated;
  ++sweeps_;
  return backups_ - before;
}

}  // namespace trajlib::maze::dp
