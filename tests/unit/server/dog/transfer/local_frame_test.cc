// Tests of the step's local frame (thesis 4.4.1).
#include "server/dog/transfer/local_frame.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace trajlib::dog::transfer {
namespace {

// A stance whose feet form a rectangle 0.2 m long and 0.14 m wide around `c`, heading `yaw`.
Stance Rectangle(const Eigen::Vector3d& c, double yaw) {
  Stance s;
  const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  s.set_foot(kFL, c + r * Eigen::Vector3d(0.1, 0.07, 0));
  s.set_foot(kFR, c + r * Eigen::Vector3d(0.1, -0.07, 0));
  s.set_foot(kHL, c + r * Eigen::Vector3d(-0.1, 0.07, 0));
  s.set_foot(kHR, c + r * Eigen::Vector3d(-0.1, -0.07, 0));
  return s;
}

TEST(LocalFrameTest, OriginIsTheFeetCentroidAndXPointsFromHindToFront) {
  const Eigen::Vector3d c(0.4, -0.2, 0.05);
  for (double yaw : {0.0, 0.6, -2.5, std::numbers::pi}) {
    const StatusOr<LocalFrame> f = StepFrame(Rectangle(c, yaw));
    ASSERT_TRUE(f.ok());
    EXPECT_LT((f->origin - c).norm(), 1e-12);
    EXPECT_NEAR(std::remainder(f->yaw - yaw, 2 * std::numbers::pi), 0.0, 1e-12) << yaw;
  }
}

TEST(LocalFrameTest, UnevenFeetGiveTheCentroidHeightAndAHorizontalAxis) {
  Stance s = Rectangle(Eigen::Vector3d::Zero(), 0);
  // The front feet 4 cm higher and FL 2 cm further forward: the heading turns a little left
  // (front centre at (0.11, 0)), stays horizontal, and the origin rises by 2 cm.
  s.set_foot(kFL, s.foot(kFL) + Eigen::Vector3d(0.02, 0, 0.04));
  s.set_foot(kFR, s.foot(kFR) + Eigen::Vector3d(0, 0, 0.04));
  const StatusOr<LocalFrame> f = StepFrame(s);
  ASSERT_TRUE(f.ok());
  EXPECT_NEAR(f->origin.z(), 0.02, 1e-12);
  EXPECT_NEAR(f->origin.x(), 0.005, 1e-12);
  EXPECT_NEAR(f->yaw, 0.0, 1e-12);  // both centres on y = 0
  const Eigen::Vector3d up = f->Pose().linear() * Eigen::Vector3d::UnitZ();
  EXPECT_LT((up - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
}

TEST(LocalFrameTest, RefusesNonFiniteFeetAndNoHeading) {
  Stance s = Rectangle(Eigen::Vector3d::Zero(), 0);
  s.feet[4] = std::nan("");
  EXPECT_EQ(StepFrame(s).status().code(), StatusCode::kInvalidArgument);
  Stance squashed;  // all four feet on one point
  EXPECT_EQ(StepFrame(squashed).status().code(), StatusCode::kInvalidArgument);
}

TEST(LocalFrameTest, FrameMotionMovesAStanceOntoTheOtherFrame) {
  const Stance a = Rectangle(Eigen::Vector3d(0.3, 0.1, 0.0), 0.2);
  const LocalFrame from = StepFrame(a).value();
  const LocalFrame to{Eigen::Vector3d(1.0, -0.3, 0.05), -0.5};
  const Stance moved = MoveStance(a, FrameMotion(from, to));
  const Stance expected = Rectangle(to.origin, to.yaw);
  EXPECT_LT((moved.feet - expected.feet).norm(), 1e-12);
  // Local coordinates are kept.
  const Eigen::Vector3d p(0.5, 0.2, 0.1);
  EXPECT_LT((to.ToLocal(FrameMotion(from, to) * p) - from.ToLocal(p)).norm(), 1e-12);
  EXPECT_LT((from.ToWorld(from.ToLocal(p)) - p).norm(), 1e-12);
}

}  // namespace
}  // namespace trajlib::dog::transfer
