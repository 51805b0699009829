// Tests of the local state descriptions on hand-made positions (after the two examples of
// thesis 2.3.1 and the quadrants of 2.5).
#include "server/maze/dp/local_features.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/unit/server/maze/dp/test_mazes.h"

namespace trajlib::maze::dp {
namespace {

Layout Board() {
  Layout l;
  l.width = 0.2;
  l.height = 0.12;
  l.ball_radius = 0.00635;
  l.wall_radius = 0.0025;
  l.goal_radius = 0.006;
  l.start = {0.02, 0.02};
  return l;
}

TEST(LocalFeaturesTest, SquashMapsZeroToZeroAndFarToOne) {
  EXPECT_EQ(Squash(0.0, 0.02), 0.0);
  EXPECT_EQ(Squash(-1.0, 0.02), 0.0);
  EXPECT_NEAR(Squash(1.0, 0.02), 1.0, 1e-9);
  EXPECT_NEAR(Squash(0.02, 0.02), std::tanh(0.5), 1e-12);
}

TEST(LocalFeaturesTest, FrameTurnsRightOfForward) {
  const LocalFrame f = LocalFrame::Along({0.0, 2.0});  // forward +y: right is +x
  EXPECT_NEAR(f.right.x(), 1.0, 1e-12);
  EXPECT_NEAR(f.ToLocal({1.0, 0.0}).y(), 1.0, 1e-12);
  const Eigen::Vector2d v(0.3, -0.7);
  EXPECT_NEAR((f.ToGlobal(f.ToLocal(v)) - v).norm(), 0.0, 1e-12);
}

// Example 1 of 2.3.1: rolling towards a hole ahead and slightly to the right, the closest
// wall ahead to the left, the goal to the left and slightly aft.
TEST(LocalFeaturesTest, RollingTowardsAHole) {
  Layout l = Board();
  l.walls.push_back({{0.11, 0.09}, {0.16, 0.09}});
  l.holes.push_back({{0.13, 0.05}, 0.0075});
  l.goal_center = {0.09, 0.11};
  const LocalFeatures lf(l);
  ASSERT_EQ(lf.dim(), 7);
  MazeState s;
  s.position = {0.1, 0.06};
  s.velocity = {0.037, 0.0};  // forward +x, right −y
  float f[7];
  const LocalFrame frame = lf.Compute(s, f);
  EXPECT_NEAR(frame.forward.x(), 1.0, 1e-12);
  EXPECT_NEAR(f[0], 0.037, 1e-6);
  // Goal: aft (slightly) and left, far enough to be almost unit length.
  EXPECT_LT(f[1], 0.0);
  EXPECT_GT(f[1], -0.5);
  EXPECT_LT(f[2], -0.6);
  // Wall: ahead and left, length Squash(clearance).
  const double wall_clearance = std::hypot(0.01, 0.03) - l.contact_distance();
  EXPECT_GT(f[3], 0.0);
  EXPECT_LT(f[4], 0.0);
  EXPECT_NEAR(std::hypot(f[3], f[4]), Squash(wall_clearance, 0.02), 1e-5);
  EXPECT_NEAR(f[4] / f[3], -3.0, 1e-3);
  // Hole: ahead, slightly right.
  const double hole_clearance = std::hypot(0.03, 0.01) - 0.0075;
  EXPECT_NEAR(f[5], Squash(hole_clearance, 0.02) * 3 / std::sqrt(10.0), 1e-5);
  EXPECT_NEAR(f[6], Squash(hole_clearance, 0.02) * 1 / std::sqrt(10.0), 1e-5);
}

// Example 2 of 2.3.1: the closest hole behind, the closest wall to the left, the goal to the
// right; and turning the velocity turns every vector with it.
TEST(LocalFeaturesTest, HoleBehindWallLeftGoalRight) {
  Layout l = Board();
  l.walls.push_back({{0.09, 0.085}, {0.13, 0.085}});
  l.holes.push_back({{0.07, 0.05}, 0.0075});
  l.goal_center = {0.11, 0.015};
  const LocalFeatures lf(l);
  MazeState s;
  s.position = {0.1, 0.06};
  s.velocity = {0.064, 0.0};
  float f[7];
  lf.Compute(s, f);
  EXPECT_NEAR(f[0], 0.064, 1e-6);
  EXPECT_GT(f[2], 0.6);  // goal to the right
  EXPECT_GT(f[1], 0.0);  // and a little ahead
  EXPECT_GT(f[2], 3 * f[1]);
  EXPECT_NEAR(f[3], 0.0, 1e-6);  // wall straight to the left
  EXPECT_LT(f[4], 0.0);
  EXPECT_LT(f[5], 0.0);  // hole behind
  EXPECT_GT(f[6], 0.0);  // slightly right
  EXPECT_LT(std::abs(f[6]), std::abs(f[5]));
  // Rolling the other way (−x): ahead and behind, left and right swap.
  s.velocity = {-0.064, 0.0};
  float g[7];
  lf.Compute(s, g);
  for (int i = 1; i < 7; ++i) EXPECT_NEAR(g[i], -f[i], 1e-6) << i;
}

TEST(LocalFeaturesTest, AtRestTheGoalDirectionIsForward) {
  Layout l = Board();
  l.goal_center = {0.17, 0.06};
  const LocalFeatures lf(l);
  MazeState s;
  s.position = {0.05, 0.06};
  float f[7];
  const LocalFrame frame = lf.Compute(s, f);
  EXPECT_NEAR(frame.forward.x(), 1.0, 0.01);  // off the 2 mm cell centres by 1 mm
  EXPECT_EQ(f[0], 0.0f);
  EXPECT_NEAR(f[2], 0.0, 0.05);
  EXPECT_NEAR(f[1], Squash(0.12, 0.02), 0.02);  // remaining path ≈ 12 cm
  // No holes: the hole vector reads as far ahead.
  EXPECT_EQ(f[5], 1.0f);
  EXPECT_EQ(f[6], 0.0f);
}

// 2.5: a corridor with the goal at the right; a hole ahead; a hole behind hidden by a wall.
// The marble sits on a 2 mm cell centre so that the path to the goal points exactly along +x.
TEST(LocalFeaturesTest, GoalAlignedQuadrants) {
  Layout l = testing::Corridor(0.12, 0.04);
  l.holes.push_back({{0.071, 0.031}, 0.0075});
  l.holes.push_back({{0.012, 0.02}, 0.004});
  FeatureParams p;
  p.description = Description::kGoalAligned;
  MazeState s;
  s.position = {0.041, 0.021};
  s.velocity = {0.03, 0.01};
  const double br = l.ball_radius;
  {
    const LocalFeatures lf(l, p);
    ASSERT_EQ(lf.dim(), 10);
    float f[10];
    const LocalFrame frame = lf.Compute(s, f);
    EXPECT_NEAR(frame.forward.x(), 1.0, 1e-9);
    EXPECT_NEAR(f[0], 0.03, 1e-6);
    EXPECT_NEAR(f[1], -0.01, 1e-6);  // +y is to the left
    // Ahead: the board's upper edge enters the 90° cone at x = 0.041 + 0.019.
    EXPECT_NEAR(f[2], Squash(std::hypot(0.019, 0.019) - br, 0.02), 1e-5);
    EXPECT_NEAR(f[3], Squash(std::hypot(0.03, 0.01) - 0.0075, 0.02), 1e-5);
    // Right (−y) and left: the corridor's edges.
    EXPECT_NEAR(f[4], Squash(0.021 - br, 0.02), 1e-5);
    EXPECT_NEAR(f[8], Squash(0.019 - br, 0.02), 1e-5);
    EXPECT_EQ(f[5], 1.0f);  // no hole to the right
    EXPECT_EQ(f[9], 1.0f);
    // Behind: the hole near the start.
    EXPECT_NEAR(f[7], Squash(std::hypot(0.029, 0.001) - 0.004, 0.02), 1e-5);
  }
  l.walls.push_back({{0.025, 0.012}, {0.025, 0.028}});
  const LocalFeatures lf(l, p);
  float f[10];
  lf.Compute(s, f);
  EXPECT_EQ(f[7], 1.0f);  // hidden behind the wall
  EXPECT_NEAR(f[6], Squash(0.016 - l.contact_distance(), 0.02), 1e-5);
}

}  // namespace
}  // namespace trajlib::maze::dp
