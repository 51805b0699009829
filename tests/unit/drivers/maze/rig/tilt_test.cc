// Tests of drivers/maze/rig/tilt.h.
#include "drivers/maze/rig/tilt.h"

#include <gtest/gtest.h>

#include <cmath>

namespace trajlib::maze::rig {
namespace {

constexpr double kMass = 0.0084, kG = 9.81, kMaxTilt = 0.1745;

TEST(ForceToTiltTest, SlidingBlockGivesTheForceAsGravityAlongTheBoard) {
  for (const Eigen::Vector2d& f :
       {Eigen::Vector2d(0.007, 0), Eigen::Vector2d(0, -0.0035), Eigen::Vector2d(0.007, 0.007)}) {
    const Tilt t = ForceToTilt(f, kMass, kG, TiltConversion::kSlidingBlock, kMaxTilt);
    EXPECT_TRUE((BoardGravity(t, kG) * kMass).isApprox(f, 1e-12)) << f.transpose();
  }
}

TEST(ForceToTiltTest, RollingBallTiltsSevenFifthsMore) {
  const Eigen::Vector2d f(0.003, -0.002);
  const Tilt t = ForceToTilt(f, kMass, kG, TiltConversion::kRollingBall, kMaxTilt);
  // A rolling solid ball feels 5/7 of gravity along the board: exactly force / mass.
  EXPECT_TRUE((5.0 / 7.0 * BoardGravity(t, kG) * kMass).isApprox(f, 1e-12));
}

TEST(ForceToTiltTest, SignsFollowTheBoardAxes) {
  const Tilt px = ForceToTilt({0.005, 0}, kMass, kG, TiltConversion::kSlidingBlock, kMaxTilt);
  EXPECT_GT(px.about_y, 0);  // lower the +x side
  EXPECT_DOUBLE_EQ(px.about_x, 0);
  const Tilt py = ForceToTilt({0, 0.005}, kMass, kG, TiltConversion::kSlidingBlock, kMaxTilt);
  EXPECT_LT(py.about_x, 0);  // lower the +y side
}

TEST(ForceToTiltTest, LargeForcesAreLimitedKeepingTheirDirection) {
  const Tilt t = ForceToTilt({0.1, 0.05}, kMass, kG, TiltConversion::kSlidingBlock, kMaxTilt);
  EXPECT_LE(std::abs(t.about_x), kMaxTilt + 1e-12);
  EXPECT_LE(std::abs(t.about_y), kMaxTilt + 1e-12);
  const Eigen::Vector2d g = BoardGravity(t, kG);
  EXPECT_NEAR(std::atan2(g.y(), g.x()), std::atan2(0.05, 0.1), 0.02);
}

}  // namespace
}  // namespace trajlib::maze::rig
