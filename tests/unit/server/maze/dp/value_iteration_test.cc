// Tests of value iteration on hand-made layouts.
#include "server/maze/dp/value_iteration.h"

#include <gtest/gtest.h>

#include "server/maze/dp/maze_mdp.h"
#include "tests/unit/server/maze/dp/test_mazes.h"

namespace trajlib::maze::dp {
namespace {

// In a bare corridor with the goal at the right end, the converged policy pushes right from
// anywhere in the middle of the corridor, and the goal-valued region covers it. (Close to the
// left end, rolling left, bouncing off the end wall is faster than braking, so those states are
// left out.)
TEST(ValueIterationTest, CorridorPolicyPushesTowardsTheGoal) {
  const Layout l = testing::Corridor();
  const MazeMdp mdp = MazeMdp::Create(l).value();
  ValueIteration vi(mdp);
  for (int i = 0; i < 150; ++i) EXPECT_EQ(vi.Sweep(), mdp.num_states() * 9);
  EXPECT_EQ(vi.backups(), 150 * mdp.num_states() * 9);
  const ValueGrid& g = mdp.grid();
  const int row = g.ny() / 2;
  for (int col = 6; col < g.nx() / 2; ++col) {
    for (int ivx = 2; ivx < 6; ++ivx) {  // slowish, either direction
      const uint32_t s = g.Index(col, row, ivx, g.nvy() / 2);
      const Eigen::Vector2d& f = mdp.actions()[GreedyNodeAction(mdp, vi.value().values, s)];
      EXPECT_GT(f.x(), 0) << "col " << col << " ivx " << ivx;
      EXPECT_GE(vi.value().from_goal[s], 0.5f);
    }
  }
  // Values grow towards the goal.
  const uint32_t far = g.Index(2, row, 4, 4), near = g.Index(g.nx() - 6, row, 4, 4);
  EXPECT_GT(vi.value().values[near], vi.value().values[far]);
  EXPECT_GT(vi.value().values[far], 0.0f);
  // The continuous greedy policy at the start, at rest, pushes right too.
  MazeState start;
  start.position = l.start;
  EXPECT_GT(mdp.actions()[GreedyAction(mdp, vi.value().values, start)].x(), 0);
}

// A hole between start and goal in a wide board: next to the hole, rolling straight at it,
// the policy does not push towards it.
TEST(ValueIterationTest, PolicyAvoidsAHoleAhead) {
  Layout l = testing::Corridor(0.12, 0.06);
  l.holes.push_back({Eigen::Vector2d(0.06, 0.03), 0.0075});
  const MazeMdp mdp = MazeMdp::Create(l).value();
  ValueIteration vi(mdp);
  for (int i = 0; i < 120; ++i) vi.Sweep();
  MazeState s;
  s.position = {0.045, 0.03};
  s.velocity = {0.02, 0.0};
  const Eigen::Vector2d f = mdp.actions()[GreedyAction(mdp, vi.value().values, s)];
  EXPECT_LE(f.x(), 0);
}

}  // namespace
}  // namespace trajlib::maze::dp
