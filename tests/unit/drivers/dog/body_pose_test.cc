// Tests of drivers/dog/body_pose.h.
#include "drivers/dog/body_pose.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

namespace trajlib::dog {
namespace {

// Feet of the home pose around a trunk at (x, y) with heading yaw, on flat ground at height h.
Stance HomeStance(double x, double y, double yaw, double h = 0.0) {
  Eigen::Isometry3d trunk = Eigen::Isometry3d::Identity();
  trunk.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  trunk.translation() << x, y, h + kHomeTrunkHeight;
  Stance s;
  for (Leg leg : kAllLegs) {
    Eigen::Vector3d p = trunk * NominalFoot(leg);
    p.z() = h + kFootRadius;
    s.set_foot(leg, p);
  }
  return s;
}

TEST(BodyPoseTest, HomeStanceImpliesTheHomeTrunkPose) {
  const Heightmap flat(-1.0, -1.0, 0.01, 201, 201, 0.0);
  const double yaw = 0.4;
  const Stance s = HomeStance(0.2, -0.1, yaw);
  const Eigen::Isometry3d pose = ImpliedBodyPose(flat, s);
  EXPECT_NEAR(pose.translation().x(), 0.2, 1e-12);
  EXPECT_NEAR(pose.translation().y(), -0.1, 1e-12);
  EXPECT_NEAR(pose.translation().z(), kHomeTrunkHeight, 1e-12);
  const Eigen::Vector3d x = pose.linear().col(0);
  EXPECT_NEAR(std::atan2(x.y(), x.x()), yaw, 1e-9);
  EXPECT_NEAR(pose.linear().col(2).z(), 1.0, 1e-9);
  EXPECT_TRUE(CheckReachable(pose, s).ok()) << CheckReachable(pose, s).ToString();
}

TEST(BodyPoseTest, HeightFollowsTheTerrainUnderTheTrunk) {
  const Heightmap raised(-1.0, -1.0, 0.01, 201, 201, 0.05);
  const Stance s = HomeStance(0.0, 0.0, 0.0, 0.05);
  const Eigen::Isometry3d pose = ImpliedBodyPose(raised, s);
  EXPECT_NEAR(pose.translation().z(), 0.05 + kHomeTrunkHeight, 1e-12);
  BodyPoseParams params;
  params.nominal_height = 0.12;
  EXPECT_NEAR(BodyPoseAt(raised, s, {0.01, 0.0}, params).translation().z(), 0.17, 1e-12);
}

TEST(BodyPoseTest, PitchFollowsTheFeet) {
  // Front feet 4 cm higher than the hind ones: the trunk x axis points up by atan(0.04 / 0.133).
  const Heightmap flat(-1.0, -1.0, 0.01, 201, 201, 0.0);
  Stance s = HomeStance(0.0, 0.0, 0.0);
  for (Leg leg : {kFL, kFR}) s.feet[3 * leg + 2] += 0.04;
  const Eigen::Vector3d x = StanceOrientation(s).toRotationMatrix().col(0);
  const double length = s.foot(kFL).x() - s.foot(kHL).x();
  EXPECT_NEAR(std::atan2(x.z(), x.head<2>().norm()), std::atan2(0.04, length), 1e-9);
}

TEST(BodyPoseTest, FarFeetAreOutOfReach) {
  const Heightmap flat(-1.0, -1.0, 0.01, 201, 201, 0.0);
  Stance s = HomeStance(0.0, 0.0, 0.0);
  const Eigen::Isometry3d pose = ImpliedBodyPose(flat, s);
  // The front-left foot 13 cm ahead of its home place: beyond a 0.165 m leg extension.
  const Eigen::Vector3d far = s.foot(kFL) + Eigen::Vector3d(0.13, 0.0, 0.0);
  EXPECT_FALSE(Reachable(pose, kFL, far));
  EXPECT_TRUE(Reachable(pose, kFL, s.foot(kFL) + Eigen::Vector3d(0.1, 0.0, 0.0)));
  BodyPoseParams lax;
  lax.max_leg_extension = 0.18;
  EXPECT_TRUE(Reachable(pose, kFL, far, lax));
  s.set_foot(kHR, s.foot(kHR) + Eigen::Vector3d(0.0, -0.15, 0.0));  // far outwards
  const Status status = CheckReachable(pose, s);
  EXPECT_FALSE(status.ok());
  EXPECT_EQ(status.code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(status.message().rfind("HR out of reach", 0), 0u) << status.message();
}

TEST(BodyPoseTest, ReachableAgreesWithCheckReachableAndNamesEveryReason) {
  // Reachable (no message) and CheckReachable (with one) give the same verdict, foot by foot,
  // over targets spread across and beyond the reach; and every reason occurs.
  const Heightmap flat(-1.0, -1.0, 0.01, 201, 201, 0.0);
  const Stance home = HomeStance(0.0, 0.0, 0.3);
  const Eigen::Isometry3d pose = ImpliedBodyPose(flat, home);
  BodyPoseParams params;
  params.hip_roll_margin = 0.05;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> offset(-0.15, 0.15);
  int ok = 0, ik = 0, roll = 0, stretched = 0;
  for (int i = 0; i < 20000; ++i) {
    const Leg leg = kAllLegs[static_cast<size_t>(i % kNumLegs)];
    Stance s = home;
    s.set_foot(leg, home.foot(leg) + Eigen::Vector3d(offset(rng), offset(rng), offset(rng)));
    const bool fast = Reachable(pose, leg, s.foot(leg), params);
    const Status full = CheckReachable(pose, s, params);
    ASSERT_EQ(fast, full.ok()) << full.ToString();
    if (fast) {
      ++ok;
    } else if (full.message().find("hip roll") != std::string::npos) {
      ++roll;
    } else if (full.message().find("stretched") != std::string::npos) {
      ++stretched;
    } else {
      ++ik;
    }
  }
  EXPECT_GT(ok, 100);
  EXPECT_GT(ik, 100);
  EXPECT_GT(roll, 100);
  EXPECT_GT(stretched, 100);
}

TEST(BodyPoseTest, NominalFeetAreSymmetric) {
  const Eigen::Vector3d fl = NominalFoot(kFL);
  EXPECT_NEAR(NominalFoot(kFR).y(), -fl.y(), 1e-12);
  EXPECT_NEAR(NominalFoot(kHL).x(), -fl.x(), 1e-12);
  EXPECT_NEAR(fl.z(), -(kHomeTrunkHeight - kFootRadius), 0.001);
}

}  // namespace
}  // namespace trajlib::dog
