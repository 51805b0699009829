// Tests of the maze MDP: actions, terminal transitions, the transition table.
#include "server/maze/dp/maze_mdp.h"

#include <gtest/gtest.h>

#include "tests/unit/server/maze/dp/test_mazes.h"

namespace trajlib::maze::dp {
namespace {

TEST(MazeMdpTest, ActionsAreZeroAndTheForceGrid) {
  const auto a9 = MakeActions(0.001475, 3).value();
  ASSERT_EQ(a9.size(), 9u);
  EXPECT_EQ(a9[0], Eigen::Vector2d(0, 0));
  EXPECT_EQ(MakeActions(0.001475, 5).value().size(), 25u);
  const auto even = MakeActions(0.001475, 4);
  EXPECT_EQ(even.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(even.status().message(), "MakeActions: levels must be odd and within 3..15");
  // A policy holds an action's index in a byte: 17 levels (289 actions) would wrap.
  EXPECT_EQ(MakeActions(0.001475, 15).value().size(), 225u);
  EXPECT_EQ(MakeActions(0.001475, 17).status().code(), StatusCode::kInvalidArgument);
  const auto no_force = MakeActions(0.0, 3);
  EXPECT_EQ(no_force.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(no_force.status().message(), "MakeActions: max_force must be positive");
}

TEST(MazeMdpTest, HoleAndGoalNodesAreTerminal) {
  Layout l = testing::Corridor();
  l.holes.push_back({Eigen::Vector2d(0.045, 0.012), 0.006});
  const MazeMdp mdp = MazeMdp::Create(l).value();
  MazeState in_hole;
  in_hole.position = {0.045, 0.012};
  in_hole.velocity = {0.006, 0.006};
  EXPECT_EQ(mdp.Simulate(in_hole, 0).base, Transition::kHole);
  MazeState in_goal = in_hole;
  in_goal.position = l.goal_center;
  EXPECT_EQ(mdp.Simulate(in_goal, 0).base, Transition::kGoal);
  EXPECT_EQ(mdp.TransitionBytes(), mdp.num_states() * 9 * sizeof(Transition));
  EXPECT_EQ(sizeof(Transition), 12u);
}

TEST(MazeMdpTest, StoredTransitionMatchesASimulatedStep) {
  const MazeMdp mdp = MazeMdp::Create(testing::Corridor()).value();
  const uint32_t s = mdp.grid().Index(10, 4, 5, 2);
  for (int a = 0; a < mdp.num_actions(); ++a) {
    const Transition stored = mdp.transition(s, a);
    const Transition again = mdp.Simulate(mdp.grid().StateOf(s), a);
    EXPECT_EQ(stored.base, again.base);
    for (int d = 0; d < 4; ++d) EXPECT_EQ(stored.frac[d], again.frac[d]);
  }
  // Pushing right from rest-ish moves the successor's velocity up.
  MazeState st = mdp.grid().StateOf(s);
  const StepResult r = mdp.simulator().Step(st, mdp.actions()[7]);
  EXPECT_GT(r.state.velocity.x(), st.velocity.x());
  EXPECT_EQ(mdp.simulator().params().period, 1.0 / 60.0);
}

}  // namespace
}  // namespace trajlib::maze::dp
