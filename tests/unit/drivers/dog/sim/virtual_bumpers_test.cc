// Tests of the appendix E virtual bumpers: sphere placement, penetration against the FCL terrain
// mesh, summed forces, and the step executor lifting the body off an obstacle.
#include "drivers/dog/sim/virtual_bumpers.h"

#include <gtest/gtest.h>

#include <cmath>

#include "drivers/dog/kinematics.h"
#include "drivers/dog/sim/step_execution.h"

namespace trajlib::dog::sim {
namespace {

// Flat at z = 0 with a ridge of height `h` for |x| < 0.02 across the whole width.
Heightmap Ridge(double h) {
  Heightmap m(-0.4, -0.3, 0.005, 161, 121, 0.0);
  for (int iy = 0; iy < m.ny(); ++iy) {
    for (int ix = 0; ix < m.nx(); ++ix) {
      if (std::abs(m.NodePosition(ix, iy).x()) < 0.02 + 1e-9) m.at(ix, iy) = h;
    }
  }
  return m;
}

Eigen::Isometry3d TrunkAt(double x, double z) {
  return Eigen::Isometry3d(Eigen::Translation3d(x, 0, z));
}

TEST(DogVirtualBumpersTest, SpheresSitOnTrunkKneesAndShins) {
  const std::vector<Bumper> s = BumperSpheres(TrunkAt(0, kHomeTrunkHeight), HomeJointAngles());
  ASSERT_EQ(s.size(), 14u);
  for (const Bumper& b : s) {
    EXPECT_GT(b.centre.z() - b.radius, kFootRadius);  // nothing but the feet near the ground
  }
  const LegPoints p = LegPointsInTrunk(kFL, HomeAngles(kFL));
  EXPECT_LT((s[6].centre - (p.knee + Eigen::Vector3d(0, 0, kHomeTrunkHeight))).norm(), 1e-12);
}

TEST(DogVirtualBumpersTest, PenetrationOfSpheresAgainstTheMesh) {
  StatusOr<VirtualBumpers> vb = VirtualBumpers::Create(Ridge(0.05));
  ASSERT_TRUE(vb.ok()) << vb.status().ToString();
  Eigen::Vector3d dir;
  EXPECT_NEAR(vb->Penetration({{0.2, 0, 0.01}, 0.025}, &dir), 0.015, 1e-6);
  EXPECT_LT((dir - Eigen::Vector3d::UnitZ()).norm(), 1e-6);
  EXPECT_NEAR(vb->Penetration({{0.2, 0, -0.01}, 0.025}, &dir), 0.035, 1e-6);  // centre below
  EXPECT_GT(dir.z(), 0.99);
  EXPECT_EQ(vb->Penetration({{0.2, 0, 0.03}, 0.025}, &dir), 0.0);
  // Beside the ridge's wall (x = -0.02 .. -0.025 is the ramp of the last cell): pushed back -x.
  EXPECT_GT(vb->Penetration({{-0.04, 0, 0.03}, 0.02}, &dir), 0.0);
  EXPECT_LT(dir.x(), -0.5);
  EXPECT_FALSE(VirtualBumpers::Create(Heightmap(0, 0, 0.01, 1, 3)).ok());
}

TEST(DogVirtualBumpersTest, HomePoseOnFlatGroundTouchesNothingALowTrunkIsPushedUp) {
  StatusOr<VirtualBumpers> vb = VirtualBumpers::Create(Ridge(0.0));
  ASSERT_TRUE(vb.ok());
  const Eigen::Isometry3d home = TrunkAt(0, kHomeTrunkHeight);
  EXPECT_EQ(vb->Evaluate(BumperSpheres(home, HomeJointAngles()), home.translation()).touching, 0);
  const Eigen::Isometry3d low = TrunkAt(0, 0.03);
  const BumperForce f = vb->Evaluate(BumperSpheres(low, HomeJointAngles()), low.translation());
  EXPECT_GE(f.touching, 6);
  EXPECT_GT(f.force.z(), 0.05);
  EXPECT_LT(f.force.head<2>().norm(), 1e-6);
  EXPECT_LT(f.torque.norm(), 1e-6);  // symmetric
}

// Standing over a 13 cm ridge, the trunk bumpers touch its top and the executor lifts the body.
TEST(DogVirtualBumpersTest, ExecutorLiftsTheBodyOffAnObstacle) {
  const Heightmap ridge = Ridge(0.13);
  auto vb = VirtualBumpers::Create(ridge);
  ASSERT_TRUE(vb.ok());
  const Eigen::Isometry3d trunk = TrunkAt(0, kHomeTrunkHeight);
  const Vector12d feet = FootPositions(trunk, HomeJointAngles());
  StepParams p;
  p.body_gain = 0;
  p.flight_foot_gain = 0;
  StepExecutor ex(ridge, p);
  ex.Start(trunk, feet, {});
  Vector12d q = HomeJointAngles();
  for (int i = 0; i < 100; ++i) q = ex.Update(ex.desired_trunk(), q, 0.01);
  EXPECT_DOUBLE_EQ(ex.bumper_lift(), 0.0);  // no bumpers yet
  ex.SetBumpers(std::make_shared<VirtualBumpers>(std::move(vb).value()));
  for (int i = 0; i < 100; ++i) q = ex.Update(ex.desired_trunk(), q, 0.01);
  EXPECT_GT(ex.bumper_lift(), 0.01);
  EXPECT_LT(ex.bumper_lift(), p.bumper_max_lift);
  EXPECT_GT(ex.desired_trunk().translation().z(), kHomeTrunkHeight + 0.01);
  // The feet stay where they were.
  for (Leg leg : kAllLegs) {
    EXPECT_LT(
        (FootPosition(ex.desired_trunk(), leg, q.segment<3>(3 * leg)) - feet.segment<3>(3 * leg))
            .norm(),
        1e-6);
  }
}

}  // namespace
}  // namespace trajlib::dog::sim
