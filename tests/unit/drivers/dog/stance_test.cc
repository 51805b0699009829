// Tests of drivers/dog/stance.h.
#include "drivers/dog/stance.h"

#include <gtest/gtest.h>

#include <cmath>

namespace trajlib::dog {
namespace {

Stance Rectangle(double length, double width) {
  Stance s;
  s.set_foot(kFL, {length / 2, width / 2, 0.01});
  s.set_foot(kFR, {length / 2, -width / 2, 0.01});
  s.set_foot(kHL, {-length / 2, width / 2, 0.01});
  s.set_foot(kHR, {-length / 2, -width / 2, 0.01});
  return s;
}

TEST(StanceTest, FootAccessorsUseLegOrder) {
  Stance s = Rectangle(0.2, 0.1);
  EXPECT_DOUBLE_EQ(s.feet[0], 0.1);    // FL x
  EXPECT_DOUBLE_EQ(s.feet[4], -0.05);  // FR y
  EXPECT_DOUBLE_EQ(s.foot(kHR).x(), -0.1);
  EXPECT_TRUE(s.IsFinite());
  s.feet[7] = std::nan("");
  EXPECT_FALSE(s.IsFinite());
}

TEST(StanceTest, ApplyMovesOnlyTheSteppingFoot) {
  const Stance s = Rectangle(0.2, 0.1);
  const Stance t = Apply(s, {kHR, s.foot(kHR), {0.0, -0.05, 0.02}});
  EXPECT_EQ(t.foot(kHR), Eigen::Vector3d(0.0, -0.05, 0.02));
  for (Leg leg : {kFL, kFR, kHL}) EXPECT_EQ(t.foot(leg), s.foot(leg));
}

TEST(StanceTest, CrawlOrderAndDiagonals) {
  EXPECT_EQ(NextInCrawl(kFL), kHR);
  EXPECT_EQ(NextInCrawl(kHR), kFR);
  EXPECT_EQ(NextInCrawl(kFR), kHL);
  EXPECT_EQ(NextInCrawl(kHL), kFL);
  EXPECT_EQ(Diagonal(kFL), kHR);
  EXPECT_EQ(Diagonal(kHR), kFL);
  EXPECT_EQ(Diagonal(kFR), kHL);
  EXPECT_EQ(Diagonal(kHL), kFR);
}

TEST(StanceTest, InRadiusOfEquilateralAndRightTriangles) {
  // Equilateral with side a: r = a / (2 √3).
  const double a = 0.2;
  const Triangle2d eq = {Eigen::Vector2d(0, 0), Eigen::Vector2d(a, 0),
                         Eigen::Vector2d(a / 2, a * std::sqrt(3.0) / 2)};
  EXPECT_NEAR(InRadius(eq), a / (2 * std::sqrt(3.0)), 1e-12);
  EXPECT_NEAR((InCentre(eq) - Eigen::Vector2d(a / 2, a / (2 * std::sqrt(3.0)))).norm(), 0, 1e-12);
  // 3-4-5 right triangle: r = (3 + 4 − 5) / 2 = 1.
  const Triangle2d right = {Eigen::Vector2d(0, 0), Eigen::Vector2d(4, 0), Eigen::Vector2d(0, 3)};
  EXPECT_NEAR(InRadius(right), 1.0, 1e-12);
  EXPECT_NEAR((InCentre(right) - Eigen::Vector2d(1, 1)).norm(), 0, 1e-12);
  // Degenerate: collinear.
  const Triangle2d line = {Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0), Eigen::Vector2d(2, 0)};
  EXPECT_EQ(InRadius(line), 0.0);
}

TEST(StanceTest, TriangleMarginIsSignedAndOrientationFree) {
  const Triangle2d ccw = {Eigen::Vector2d(0, 0), Eigen::Vector2d(4, 0), Eigen::Vector2d(0, 3)};
  const Triangle2d cw = {ccw[0], ccw[2], ccw[1]};
  EXPECT_NEAR(TriangleMargin({1, 1}, ccw), 1.0, 1e-12);  // the incentre
  EXPECT_NEAR(TriangleMargin({1, 1}, cw), 1.0, 1e-12);
  EXPECT_NEAR(TriangleMargin({1, -0.5}, ccw), -0.5, 1e-12);
}

TEST(StanceTest, SupportTriangleCentroidAndDiagonal) {
  const Stance s = Rectangle(0.2, 0.1);
  const Triangle2d t = SupportTriangle(s, kFL);
  EXPECT_EQ(t[0], s.foot_xy(kFR));
  EXPECT_EQ(t[1], s.foot_xy(kHL));
  EXPECT_EQ(t[2], s.foot_xy(kHR));
  EXPECT_NEAR((Centroid(s) - Eigen::Vector3d(0, 0, 0.01)).norm(), 0, 1e-12);
  EXPECT_NEAR(DiagonalDistance(s, kFL), std::hypot(0.2, 0.1), 1e-12);
  EXPECT_NEAR(DiagonalDistance(s, kHL), std::hypot(0.2, 0.1), 1e-12);
}

TEST(StanceTest, FootDistanceSumsTheFourFeet) {
  const Stance a = Rectangle(0.2, 0.1);
  Stance b = a;
  for (Leg leg : kAllLegs) b.set_foot(leg, a.foot(leg) + Eigen::Vector3d(0.03, 0.04, 0));
  EXPECT_NEAR(FootDistance(a, b), 4 * 0.05, 1e-12);
  b.set_foot(kHR, a.foot(kHR));
  EXPECT_NEAR(FootDistance(a, b), 3 * 0.05, 1e-12);
}

TEST(StanceTest, ToStringNamesEveryLeg) {
  const std::string text = ToString(Rectangle(0.2, 0.1));
  EXPECT_EQ(text.substr(0, 24), "FL (0.100, 0.050, 0.010)");
  EXPECT_NE(text.find(" HR (-0.100, -0.050, 0.010)"), std::string::npos);
}

}  // namespace
}  // namespace trajlib::dog
