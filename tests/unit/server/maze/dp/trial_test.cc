// Tests of policy trials in the simulator.
#include "server/maze/dp/trial.h"

#include <gtest/gtest.h>

#include "server/maze/dp/value_iteration.h"
#include "tests/unit/server/maze/dp/test_mazes.h"

namespace trajlib::maze::dp {
namespace {

TEST(TrialTest, GreedyPolicySolvesTheCorridor) {
  const MazeMdp mdp = MazeMdp::Create(testing::Corridor()).value();
  ValueIteration vi(mdp);
  for (int i = 0; i < 120; ++i) vi.Sweep();
  const TrialResult r = RunTrial(mdp, GreedyPolicy(mdp, vi.value().values)).value();
  EXPECT_TRUE(r.solved);
  EXPECT_EQ(r.end, MazeEvent::kGoal);
  EXPECT_LT(r.steps, 300);
  EXPECT_DOUBLE_EQ(r.reward, mdp.params().goal_reward - r.steps);
  const TrialResult g = RunTrial(mdp, GridPolicy(mdp, vi.policy())).value();
  EXPECT_TRUE(g.solved);
}

TEST(TrialTest, GivesUpAfterMaxSteps) {
  const MazeMdp mdp = MazeMdp::Create(testing::Corridor()).value();
  const TrialResult r = RunTrial(mdp, [](const MazeState&) { return 0; }).value();
  EXPECT_FALSE(r.solved);
  EXPECT_EQ(r.steps, 2100);
  EXPECT_DOUBLE_EQ(r.reward, -2100.0);
  const StatusOr<TrialResult> bad_action = RunTrial(mdp, [](const MazeState&) { return 9; });
  EXPECT_EQ(bad_action.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(bad_action.status().message(), "RunTrial: bad action");
  TrialOptions o;
  o.max_steps = 0;
  const StatusOr<TrialResult> no_steps = RunTrial(
      mdp, [](const MazeState&) { return 0; }, o);
  EXPECT_EQ(no_steps.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(no_steps.status().message(), "RunTrial: max_steps must be >= 1");
  // A policy's error ends the trial with it.
  const StatusOr<TrialResult> refused =
      RunTrial(mdp, [](const MazeState&) -> StatusOr<int> { return Status::Internal("no"); });
  EXPECT_EQ(refused.status(), Status::Internal("no"));
}

TEST(TrialTest, FallingIntoAHoleEndsTheTrial) {
  Layout l = testing::Corridor(0.12, 0.03);
  l.holes.push_back({{0.05, 0.015}, 0.006});
  const MazeMdp mdp = MazeMdp::Create(l).value();
  int right = 0;
  for (int a = 0; a < mdp.num_actions(); ++a) {
    if (mdp.actions()[a].x() > 0 && mdp.actions()[a].y() == 0) right = a;
  }
  const TrialResult r = RunTrial(mdp, [right](const MazeState&) { return right; }).value();
  EXPECT_EQ(r.end, MazeEvent::kHole);
  EXPECT_DOUBLE_EQ(r.reward, mdp.params().hole_reward - r.steps);
}

}  // namespace
}  // namespace trajlib::maze::dp
