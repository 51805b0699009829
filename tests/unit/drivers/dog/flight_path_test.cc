// Tests of the flight-foot path shape shared by the step executor and the footstep planner.
#include "drivers/dog/flight_path.h"

#include <gtest/gtest.h>

#include "drivers/dog/model.h"

namespace trajlib::dog {
namespace {

TEST(DogFlightPathTest, UpperHullIsConcaveAndAboveAllPoints) {
  const std::vector<Eigen::Vector2d> pts = {{0, 0}, {1, 2}, {2, 1}, {3, 3}, {4, 0}, {5, 0.5}};
  const std::vector<Eigen::Vector2d> hull = UpperHull(pts);
  ASSERT_EQ(hull.size(), 4u);
  EXPECT_EQ(hull[1], Eigen::Vector2d(1, 2));
  EXPECT_EQ(hull[2], Eigen::Vector2d(3, 3));
  EXPECT_EQ(hull.back(), Eigen::Vector2d(5, 0.5));
}

TEST(DogFlightPathTest, OnFlatGroundThePathLiftsGoesAcrossAndSetsDown) {
  const Heightmap flat(-0.5, -0.5, 0.005, 201, 201, 0.0);
  const Eigen::Vector3d a(0, 0, kFootRadius), b(0.1, 0.02, kFootRadius);
  const std::vector<Eigen::Vector3d> p = FlightPathPoints(flat, a, b, 0.025);
  ASSERT_EQ(p.size(), 4u);
  EXPECT_EQ(p[0], a);
  EXPECT_LT((p[1] - (a + Eigen::Vector3d(0, 0, 0.025))).norm(), 1e-12);
  EXPECT_LT((p[2] - (b + Eigen::Vector3d(0, 0, 0.025))).norm(), 1e-12);
  EXPECT_EQ(p[3], b);
}

// A 3 cm block between the feet: the path's top points lie the clearance above the block's
// corners (foot centres resting on it), and the path is above every point of the terrain.
TEST(DogFlightPathTest, OverABlockThePathKeepsItsClearanceAboveTheHull) {
  Heightmap ground(-0.5, -0.5, 0.005, 201, 201, 0.0);
  for (int ix = 0; ix < ground.nx(); ++ix) {
    for (int iy = 0; iy < ground.ny(); ++iy) {
      const double x = -0.5 + 0.005 * ix;
      if (x >= 0.04 && x <= 0.06) ground.at(ix, iy) = 0.03;
    }
  }
  const double c = 0.025;
  const Eigen::Vector3d a(0, 0, kFootRadius), b(0.1, 0, kFootRadius);
  const std::vector<Eigen::Vector3d> p = FlightPathPoints(ground, a, b, c);
  ASSERT_GE(p.size(), 5u);
  EXPECT_EQ(p.front(), a);
  EXPECT_EQ(p.back(), b);
  double top = 0;
  for (size_t k = 1; k + 1 < p.size(); ++k) top = std::max(top, p[k].z());
  EXPECT_NEAR(top, 0.03 + kFootRadius + c, 1e-9);
  // Between consecutive points (straight segments), nothing of the ground within the clearance.
  for (size_t k = 1; k + 2 < p.size(); ++k) {
    for (int i = 0; i <= 20; ++i) {
      const Eigen::Vector3d x = p[k] + (i / 20.0) * (p[k + 1] - p[k]);
      EXPECT_GE(x.z() - ground.Height(x.x(), x.y()) - kFootRadius, c - 1e-9) << k << " " << i;
    }
  }
}

TEST(DogFlightPathTest, AStepInPlaceLiftsStraightUpAndDown) {
  const Heightmap flat(-0.5, -0.5, 0.005, 201, 201, 0.0);
  const Eigen::Vector3d a(0, 0, kFootRadius);
  const std::vector<Eigen::Vector3d> p = FlightPathPoints(flat, a, a, 0.025);
  ASSERT_EQ(p.size(), 3u);
  EXPECT_LT((p[1] - (a + Eigen::Vector3d(0, 0, 0.025))).norm(), 1e-12);
  EXPECT_EQ(p[2], a);
}

}  // namespace
}  // namespace trajlib::dog
