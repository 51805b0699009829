// The generalized policy iteration of thesis 2.3.3: policy evaluation sweeps from an initial
// policy, with full updates in a few random states accepted only on goal-valued evidence.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "idl/status.h"
#include "server/maze/dp/maze_mdp.h"
#include "server/maze/dp/value_iteration.h"

namespace trajlib::maze::dp {

struct GpiOptions {
  /// Fraction of the states given a full update (all actions) per sweep: 0.005 in 2.3.3.
  double full_update_fraction = 0.005;
  uint64_t seed = 1;  ///< for the choice of the fully updated states
};

/// Generalized policy iteration (2.3.3). Each sweep is in place over all states in index order:
/// a state takes r(s, π(s)) + V(s(π(s))) and the goal flag of that successor (one backup); in a
/// random round(fraction × states) of them per sweep (drawn with replacement) it instead makes a
/// full update (one backup per action) and adopts the best action only when that action leads
/// to a goal-valued state (SettledGoalFraction ≥ 1/2: the successor's corners other than the
/// state itself are mostly goal-valued), so the policy changes only on information from the
/// goal. States that cannot reach the goal keep their policy and get no value from it.
/// Not thread-safe; holds a reference to `mdp`, which must outlive it.
class GeneralizedPolicyIteration {
 public:
  /// kInvalidArgument when `initial_policy` does not hold one valid action per state or the
  /// fraction is outside [0, 1]. Not movable (it refers to `mdp`): held by pointer.
  static StatusOr<std::unique_ptr<GeneralizedPolicyIteration>> Create(
      const MazeMdp& mdp, std::vector<uint8_t> initial_policy, const GpiOptions& options = {});
  GeneralizedPolicyIteration(const GeneralizedPolicyIteration&) = delete;
  GeneralizedPolicyIteration& operator=(const GeneralizedPolicyIteration&) = delete;

  /// One sweep; returns the backups it made.
  uint64_t Sweep();
  /// The full update of one state (counted in backups()); returns whether the policy was
  /// changed to or confirmed as the best action (it led to a goal-valued state).
  bool FullUpdate(uint32_t state);

  const ValueFunction& value() const { return value_; }
  /// Mutable access, for tests and for starting from given values.
  ValueFunction* mutable_value() { return &value_; }
  const std::vector<uint8_t>& policy() const { return policy_; }
  uint64_t backups() const { return backups_; }
  int sweeps() const { return sweeps_; }
  /// Full updates accepted so far, of those attempted.
  uint64_t accepted() const { return accepted_; }
  uint64_t attempted() const { return attempted_; }

 private:
  // Checks nothing: Create does.
  GeneralizedPolicyIteration(const MazeMdp& mdp, std::vector<uint8_t> initial_policy,
                             const GpiOptions& options);
  void Evaluate(uint32_t state);

  const MazeMdp& mdp_;
  GpiOptions options_;
  ValueFunction value_;
  std::vector<uint8_t> policy_;
  std::mt19937_64 rng_;
  std::vector<uint32_t> chosen_;
  uint64_t backups_ = 0;
  int sweeps_ = 0;
  uint64_t accepted_ = 0;
  uint64_t attempted_ = 0;
};

}  // namespace trajlib::maze::dp
