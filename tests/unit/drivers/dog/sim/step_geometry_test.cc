// Tests of the appendix A geometry: triangles and margins, body targets and orientation, the
// convex hull and flight-foot trajectories over rough terrain.
#include "drivers/dog/sim/step_geometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "drivers/dog/body_pose.h"
#include "drivers/dog/kinematics.h"
#include "drivers/dog/stance.h"
#include "drivers/dog/terrain_generators.h"

namespace trajlib::dog::sim {
namespace {

const std::array<Eigen::Vector2d, 3> kTri = {Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0),
                                             Eigen::Vector2d(0, 1)};

Vector12d HomeFeet() {
  return FootPositions(Eigen::Isometry3d(Eigen::Translation3d(0, 0, kHomeTrunkHeight)),
                       HomeJointAngles());
}

TEST(DogStepGeometryTest, SupportLegsFollowTheThesisNames) {
  EXPECT_EQ(SupportOf(kFL).single, kHL);
  EXPECT_EQ(SupportOf(kFL).action, kFR);
  EXPECT_EQ(SupportOf(kFL).non_action, kHR);
  EXPECT_EQ(SupportOf(kHR).single, kFR);
  EXPECT_EQ(SupportOf(kHR).action, kHL);
  EXPECT_EQ(SupportOf(kHR).non_action, kFL);
  for (Leg leg : kAllLegs) {
    const SupportLegs s = SupportOf(leg);
    EXPECT_EQ(IsLeft(s.single), IsLeft(leg));
    EXPECT_NE(IsFront(s.single), IsFront(leg));
    EXPECT_EQ(IsFront(s.action), IsFront(leg));
    EXPECT_NE(IsLeft(s.action), IsLeft(leg));
    EXPECT_NE(s.non_action, leg);
  }
}

TEST(DogStepGeometryTest, TriangleMarginIsSignedDistanceToTheNearestEdge) {
  const double r = (2 - std::sqrt(2.0)) / 2;  // inradius of the unit right triangle
  EXPECT_NEAR(TriangleMargin(Incentre(kTri), kTri[0], kTri[1], kTri[2]), r, 1e-12);
  EXPECT_NEAR(TriangleMargin(Incentre(kTri), kTri[0], kTri[2], kTri[1]), r, 1e-12);  // CW
  EXPECT_NEAR(TriangleMargin({0.1, 0.5}, kTri[0], kTri[1], kTri[2]), 0.1, 1e-12);
  EXPECT_NEAR(TriangleMargin({-0.2, 0.5}, kTri[0], kTri[1], kTri[2]), -0.2, 1e-12);
  EXPECT_LE(TriangleMargin({0.5, 0}, {0, 0}, {1, 0}, {2, 0}), 0.0);  // degenerate
}

TEST(DogStepGeometryTest, EnterTriangleStopsAtTheMargin) {
  // From outside towards the incentre: first point 0.1 inside, on the segment.
  const Eigen::Vector2d from(-1, 0.25), to = Incentre(kTri);
  const Eigen::Vector2d p = EnterTriangle(from, to, kTri, 0.1);
  EXPECT_NEAR(TriangleMargin(p, kTri[0], kTri[1], kTri[2]), 0.1, 1e-6);
  EXPECT_NEAR((p - from).norm() + (to - p).norm(), (to - from).norm(), 1e-9);
  // Already inside: stay.
  EXPECT_EQ(EnterTriangle(to, from, kTri, 0.1), to);
  // A segment passing outside is redirected towards the incentre.
  const Eigen::Vector2d q = EnterTriangle({-1, -1}, {2, -1}, kTri, 0.1);
  EXPECT_NEAR(TriangleMargin(q, kTri[0], kTri[1], kTri[2]), 0.1, 1e-6);
  // A margin larger than the inradius gives the incentre.
  EXPECT_LT((EnterTriangle({-1, -1}, {2, -1}, kTri, 0.5) - Incentre(kTri)).norm(), 1e-12);
}

TEST(DogStepGeometryTest, StayInTriangleStopsAtTheMargin) {
  const Eigen::Vector2d from = Incentre(kTri), to(2, 2);
  const Eigen::Vector2d p = StayInTriangle(from, to, kTri, 0.05);
  EXPECT_NEAR(TriangleMargin(p, kTri[0], kTri[1], kTri[2]), 0.05, 1e-6);
  EXPECT_NEAR((p - from).norm() + (to - p).norm(), (to - from).norm(), 1e-9);
  EXPECT_EQ(StayInTriangle(from, {0.25, 0.3}, kTri, 0.05), Eigen::Vector2d(0.25, 0.3));
  EXPECT_EQ(StayInTriangle({5, 5}, from, kTri, 0.05), Eigen::Vector2d(5, 5));
}

TEST(DogStepGeometryTest, WeightedSupportPointOfEqualWeightsIsTheCentroid) {
  const Vector12d feet = HomeFeet();
  const Eigen::Vector2d c = WeightedSupportPoint(feet, kFL, {1, 1, 1});
  const Eigen::Vector2d expect =
      (feet.segment<2>(3 * kFR) + feet.segment<2>(3 * kHL) + feet.segment<2>(3 * kHR)) / 3;
  EXPECT_LT((c - expect).norm(), 1e-12);
  EXPECT_GT(SupportMargin(WeightedSupportPoint(feet, kFL), feet, kFL), 0.0);
}

TEST(DogStepGeometryTest, BodyOrientationFollowsTheFeet) {
  const Vector12d feet = HomeFeet();
  EXPECT_LT(BodyOrientation(feet).angularDistance(Eigen::Quaterniond::Identity()), 1e-9);
  // Feet rotated by a yaw of 0.4 and pitched (front feet 3 cm higher).
  const Eigen::Matrix3d yaw = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Vector12d turned;
  for (Leg leg : kAllLegs) {
    turned.segment<3>(3 * leg) = yaw * feet.segment<3>(3 * leg);
    if (IsFront(leg)) turned[3 * leg + 2] += 0.03;
  }
  const Eigen::Matrix3d r = BodyOrientation(turned).toRotationMatrix();
  EXPECT_NEAR(std::atan2(r(1, 0), r(0, 0)), 0.4, 1e-9);
  const double span = (feet.segment<2>(3 * kFL) - feet.segment<2>(3 * kHL)).norm();
  EXPECT_NEAR(std::asin(r(2, 0)), std::atan2(0.03, span), 1e-9);  // nose up
  EXPECT_GT(r(2, 2), 0.9);
  // On an uneven stance the body is the footstep planner's model (one foot 3 cm up).
  Vector12d uneven = feet;
  uneven[3 * kFL + 2] += 0.03;
  EXPECT_LT(BodyOrientation(uneven).angularDistance(StanceOrientation(Stance(uneven))), 1e-12);
}

TEST(DogStepGeometryTest, BodyHeightIsTerrainPlusNominal) {
  const Heightmap flat(-1, -1, 0.01, 201, 201, 0.07);
  EXPECT_NEAR(BodyHeight(flat, {0.1, 0.2}, Eigen::Quaterniond::Identity(), 0.146), 0.216, 1e-12);
}

// Flight-foot paths over modular rocks never go below the terrain and keep most of their
// clearance away from the ends.
TEST(DogStepGeometryTest, FlightTrajectoriesStayAboveRockyTerrain) {
  StatusOr<Heightmap> rocks = GenerateTerrain(TerrainKind::kModularRocks, 3);
  ASSERT_TRUE(rocks.ok()) << rocks.status().ToString();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> ux(0.4, 1.4), uy(-0.2, 0.2), ud(-0.12, 0.12);
  const double clearance = 0.025;
  for (int trial = 0; trial < 200; ++trial) {
    const double x = ux(rng), y = uy(rng);
    const Eigen::Vector3d a(x, y, rocks->Height(x, y) + kFootRadius);
    const double x2 = x + ud(rng), y2 = y + 0.3 * ud(rng);
    const Eigen::Vector3d b(x2, y2, rocks->Height(x2, y2) + kFootRadius);
    const FlightTrajectory f(*rocks, a, b, clearance);
    EXPECT_LT((f.Position(0) - a).norm(), 1e-12);
    EXPECT_LT((f.Position(1) - b).norm(), 1e-12);
    for (int i = 0; i <= 400; ++i) {
      const Eigen::Vector3d p = f.Position(i / 400.0);
      const double above = p.z() - rocks->Height(p.x(), p.y()) - kFootRadius;
      ASSERT_GT(above, -1e-3) << "trial " << trial << " u " << i / 400.0;
      const double from_ends = std::min((p - a).head<2>().norm(), (p - b).head<2>().norm());
      if (from_ends > 0.01 && (b - a).head<2>().norm() > 0.03) {
        EXPECT_GT(above, 0.5 * clearance) << "trial " << trial << " u " << i / 400.0;
      }
    }
  }
}

TEST(DogStepGeometryTest, BodyPathPassesThroughItsPointsAtRestAtTheEnds) {
  const Eigen::Vector3d p0(0, 0, 0), p1(1, 0, 0), p2(1, 1, 0);
  EXPECT_LT((BodyPath(p0, p1, p2, 1, 3, 0) - p0).norm(), 1e-12);
  EXPECT_LT((BodyPath(p0, p1, p2, 1, 3, 1) - p1).norm(), 1e-12);
  EXPECT_LT((BodyPath(p0, p1, p2, 1, 3, 3) - p2).norm(), 1e-12);
  EXPECT_LT((BodyPath(p0, p1, p2, 1, 3, 1e-4) - p0).norm(), 1e-6);
  EXPECT_LT((BodyPath(p0, p1, p2, 1, 3, 3 - 1e-4) - p2).norm(), 1e-6);
}

}  // namespace
}  // namespace trajlib::dog::sim
