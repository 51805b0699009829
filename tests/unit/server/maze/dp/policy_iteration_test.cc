// Tests of generalized policy iteration and its goal-flag filter (thesis 2.3.3).
#include "server/maze/dp/policy_iteration.h"

#include <gtest/gtest.h>

#include "tests/unit/server/maze/dp/test_mazes.h"

namespace trajlib::maze::dp {
namespace {

class GpiTest : public ::testing::Test {
 protected:
  GpiTest() : mdp_(MazeMdp::Create(testing::Corridor()).value()) {
    const ValueGrid& g = mdp_.grid();
    state_ = g.Index(g.nx() / 2, g.ny() / 2, 4, 4);  // mid-corridor, slow
  }
  MazeMdp mdp_;
  uint32_t state_ = 0;
};

// The best action leads to high values that did not come from the goal: rejected, the policy
// keeps its action.
TEST_F(GpiTest, FilterRejectsAnUpdateLeadingToANonGoalValuedState) {
  const auto pi =
      GeneralizedPolicyIteration::Create(mdp_, std::vector<uint8_t>(mdp_.num_states(), 0)).value();
  ValueFunction* v = pi->mutable_value();
  std::fill(v->values.begin(), v->values.end(), 1000.0f);
  v->values[state_] = 0;
  std::fill(v->from_goal.begin(), v->from_goal.end(), 0.0f);
  EXPECT_FALSE(pi->FullUpdate(state_));
  EXPECT_EQ(pi->policy()[state_], 0);
  EXPECT_EQ(pi->backups(), 9u);
  EXPECT_EQ(pi->accepted(), 0u);
}

TEST_F(GpiTest, FilterAcceptsAnUpdateLeadingToAGoalValuedState) {
  // Every other state is goal-valued and those rolling right faster than state_ are
  // valuable: the best action pushes right and is accepted.
  const auto pi =
      GeneralizedPolicyIteration::Create(mdp_, std::vector<uint8_t>(mdp_.num_states(), 0)).value();
  ValueFunction* v = pi->mutable_value();
  const ValueGrid& g = mdp_.grid();
  for (uint32_t s = 0; s < g.size(); ++s) {
    v->values[s] = g.Coordinates(s)[2] > 4 ? 1000.0f : 0.0f;
    v->from_goal[s] = s == state_ ? 0.0f : 1.0f;
  }
  EXPECT_TRUE(pi->FullUpdate(state_));
  EXPECT_GT(mdp_.actions()[pi->policy()[state_]].x(), 0);
  EXPECT_GT(pi->value().values[state_], 100.0f);
  EXPECT_GT(pi->value().from_goal[state_], 0.0f);  // the plain fraction, settling over sweeps
  EXPECT_EQ(pi->accepted(), 1u);
}

// The settled fraction discounts the state's own weight in its successor: a state whose
// successor is mostly itself (unflagged) but otherwise goal-valued passes the filter.
TEST_F(GpiTest, SettledGoalFractionIgnoresTheStateItself) {
  std::vector<float> flags(mdp_.num_states(), 1.0f);
  flags[state_] = 0.0f;
  const Transition& t = mdp_.transition(state_, 0);
  ASSERT_GT(SelfWeight(mdp_, t, state_), 0.5f);
  EXPECT_LT(GoalFraction(mdp_, t, flags), 0.5f);
  EXPECT_NEAR(SettledGoalFraction(mdp_, t, state_, flags), 1.0f, 1e-4);
}

TEST_F(GpiTest, FilterRejectsWhenTheGoalValuedStatesAreNotTheBestOnes) {
  // Goal-valued but worthless states to the left (slower), valuable unflagged ones to the
  // right: the best action pushes right and is rejected.
  const auto pi =
      GeneralizedPolicyIteration::Create(mdp_, std::vector<uint8_t>(mdp_.num_states(), 0)).value();
  ValueFunction* v = pi->mutable_value();
  const ValueGrid& g = mdp_.grid();
  for (uint32_t s = 0; s < g.size(); ++s) {
    const int ivx = g.Coordinates(s)[2];
    v->values[s] = ivx > 4 ? 1000.0f : 0.0f;
    v->from_goal[s] = ivx < 4 ? 1.0f : 0.0f;
  }
  EXPECT_FALSE(pi->FullUpdate(state_));
  EXPECT_EQ(pi->policy()[state_], 0);
}

TEST_F(GpiTest, SweepCountsOneBackupPerStatePlusFullUpdates) {
  GpiOptions o;
  o.full_update_fraction = 0.01;
  const auto pi =
      GeneralizedPolicyIteration::Create(mdp_, std::vector<uint8_t>(mdp_.num_states(), 1), o)
          .value();
  const uint64_t b = pi->Sweep();
  const uint64_t n = mdp_.num_states();
  // k distinct full updates cost 9 each instead of 1.
  EXPECT_EQ(b, n + 8 * pi->attempted());
  EXPECT_GT(pi->attempted(), 0u);
  EXPECT_LE(pi->attempted(), static_cast<uint64_t>(0.01 * n + 1));
}

// Policy evaluation alone of the right-pushing policy solves the corridor: goal values reach
// the start.
TEST_F(GpiTest, EvaluationOfAGoodPolicyPropagatesGoalValues) {
  int right = 0;
  for (int a = 0; a < mdp_.num_actions(); ++a) {
    if (mdp_.actions()[a] == Eigen::Vector2d(mdp_.params().max_force, 0)) right = a;
  }
  GpiOptions o;
  o.full_update_fraction = 0;
  const auto pi =
      GeneralizedPolicyIteration::Create(mdp_, std::vector<uint8_t>(mdp_.num_states(), right), o)
          .value();
  for (int i = 0; i < 100; ++i) pi->Sweep();
  EXPECT_EQ(pi->backups(), 100 * mdp_.num_states());
  const ValueGrid& g = mdp_.grid();
  const uint32_t start = g.Index(3, g.ny() / 2, 4, 4);
  EXPECT_GE(pi->value().from_goal[start], 0.5f);
  EXPECT_GT(pi->value().values[start], 5000.0f);
}

TEST_F(GpiTest, BadInitialPoliciesAreRefused) {
  const auto short_policy = GeneralizedPolicyIteration::Create(mdp_, std::vector<uint8_t>(3, 0));
  EXPECT_EQ(short_policy.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(short_policy.status().message(),
            "GeneralizedPolicyIteration: one action per state needed");
  const auto bad_action =
      GeneralizedPolicyIteration::Create(mdp_, std::vector<uint8_t>(mdp_.num_states(), 9));
  EXPECT_EQ(bad_action.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(bad_action.status().message(), "GeneralizedPolicyIteration: action out of range");
}

}  // namespace
}  // namespace trajlib::maze::dp
