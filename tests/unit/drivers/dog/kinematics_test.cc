// Tests of LittleDog leg kinematics: FK of the home pose, IK∘FK, Jacobians, limits, errors.
#include "drivers/dog/kinematics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

namespace trajlib::dog {
namespace {

Eigen::Vector3d RandomAngles(Leg leg, std::mt19937_64& rng) {
  Eigen::Vector3d q;
  for (int j = 0; j < kJointsPerLeg; ++j) {
    const JointLimit lim = Limit(leg, static_cast<Joint>(j));
    q[j] = std::uniform_real_distribution<double>(lim.lower, lim.upper)(rng);
  }
  return q;
}

// The published trunk height, 0.146 m, is rounded to the millimetre; the model's own numbers
// give 0.14563 m, so the tolerance is half a millimetre (the rounding of the published figure).
TEST(DogKinematicsTest, HomePoseStandsAtThePublishedTrunkHeight) {
  for (Leg leg : kAllLegs) {
    const Eigen::Vector3d foot = FootPosition(leg, HomeAngles(leg));
    EXPECT_NEAR(-foot.z() + kFootRadius, kHomeTrunkHeight, 5e-4) << LegName(leg);
  }
}

TEST(DogKinematicsTest, HomePoseSplaysFeetOutwardsAndIsSymmetric) {
  const Eigen::Vector3d fl = FootPosition(kFL, HomeAngles(kFL));
  const Eigen::Vector3d fr = FootPosition(kFR, HomeAngles(kFR));
  const Eigen::Vector3d hl = FootPosition(kHL, HomeAngles(kHL));
  const Eigen::Vector3d hr = FootPosition(kHR, HomeAngles(kHR));
  // Outwards of the pitch joint (hip y + 0.0236).
  EXPECT_GT(fl.y(), kHipY + kPitchOffsetY + 0.01);
  EXPECT_NEAR(fr.y(), -fl.y(), 1e-12);
  EXPECT_NEAR(hl.x(), -fl.x(), 1e-12);
  EXPECT_NEAR(hr.z(), fl.z(), 1e-12);
  // Front feet stand behind their hips, hind feet ahead of theirs (knees bent towards the body
  // centre line of the leg pairs as the signs dictate).
  EXPECT_LT(fl.x(), kHipX);
  EXPECT_GT(hl.x(), -kHipX);
}

TEST(DogKinematicsTest, LegPointsChainHasTheLinkLengths) {
  for (Leg leg : kAllLegs) {
    const LegPoints p = LegPointsInTrunk(leg, HomeAngles(leg));
    EXPECT_NEAR((p.pitch - p.hip).norm(), kPitchOffsetY, 1e-12);
    EXPECT_NEAR((p.knee - p.pitch).norm(), kUpperLegLength, 1e-12);
    EXPECT_NEAR((p.foot - p.knee).norm(), FootOffset(leg).norm(), 1e-12);
  }
}

TEST(DogKinematicsTest, InverseOfForwardIsIdentityInsideTheLimits) {
  std::mt19937_64 rng(20080501);
  for (Leg leg : kAllLegs) {
    int exact = 0;
    for (int i = 0; i < 2000; ++i) {
      const Eigen::Vector3d q = RandomAngles(leg, rng);
      const Eigen::Vector3d foot = FootPosition(leg, q);
      // q is one of all the solutions.
      const auto all = InverseKinematicsAll(leg, foot);
      bool found = false;
      for (const auto& s : all) found = found || (s - q).norm() < 1e-7;
      EXPECT_TRUE(found) << LegName(leg) << " q=" << q.transpose();
      // The branch IK reaches the same foot position within the limits.
      auto sol = InverseKinematics(leg, foot, BranchOf(leg, q[2]));
      ASSERT_TRUE(sol.ok()) << LegName(leg) << " q=" << q.transpose() << " "
                            << sol.status().ToString();
      EXPECT_TRUE(WithinLimits(leg, *sol));
      EXPECT_LT((FootPosition(leg, *sol) - foot).norm(), 1e-9);
      if ((*sol - q).norm() < 1e-7) ++exact;
    }
    // Only the rare poses with two valid roll solutions may come back as the other one.
    EXPECT_GT(exact, 1900) << LegName(leg);
  }
}

TEST(DogKinematicsTest, InverseKinematicsReturnsTheHomePose) {
  for (Leg leg : kAllLegs) {
    auto q = InverseKinematics(leg, FootPosition(leg, HomeAngles(leg)));
    ASSERT_TRUE(q.ok()) << q.status().ToString();
    EXPECT_LT((*q - HomeAngles(leg)).norm(), 1e-10) << LegName(leg);
    EXPECT_EQ(BranchOf(leg, HomeAngles(leg)[2]), KneeBranch::kHome);
  }
  EXPECT_NEAR(KneeStraight(kFL), -0.2628, 1e-4);
  EXPECT_NEAR(KneeStraight(kHR), 0.2628, 1e-4);
}

TEST(DogKinematicsTest, WorldFrameUsesTheTrunkPose) {
  Eigen::Isometry3d trunk = Eigen::Isometry3d::Identity();
  trunk.translate(Eigen::Vector3d(0.3, -0.2, 0.15));
  trunk.rotate(Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.2, 0.3, 1).normalized()));
  const Vector12d q = HomeJointAngles();
  const Vector12d feet = FootPositions(trunk, q);
  for (Leg leg : kAllLegs) {
    const Eigen::Vector3d qi = q.segment<3>(JointIndex(leg, kHipRoll));
    EXPECT_LT((Eigen::Vector3d(feet.segment<3>(3 * leg)) - trunk * FootPosition(leg, qi)).norm(),
              1e-12);
  }
  auto back = InverseKinematics(trunk, feet);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_LT((*back - q).norm(), 1e-9);
}

TEST(DogKinematicsTest, JacobianMatchesFiniteDifferences) {
  std::mt19937_64 rng(7);
  Eigen::Isometry3d trunk = Eigen::Isometry3d::Identity();
  trunk.rotate(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()));
  for (Leg leg : kAllLegs) {
    for (int i = 0; i < 50; ++i) {
      const Eigen::Vector3d q = RandomAngles(leg, rng);
      const Eigen::Matrix3d j = FootJacobian(leg, q);
      const Eigen::Matrix3d jw = FootJacobian(trunk, leg, q);
      constexpr double h = 1e-6;
      for (int k = 0; k < 3; ++k) {
        Eigen::Vector3d dq = Eigen::Vector3d::Zero();
        dq[k] = h;
        const Eigen::Vector3d fd =
            (FootPosition(leg, q + dq) - FootPosition(leg, q - dq)) / (2 * h);
        EXPECT_LT((j.col(k) - fd).norm(), 1e-8) << LegName(leg) << " joint " << k;
        const Eigen::Vector3d fdw =
            (FootPosition(trunk, leg, q + dq) - FootPosition(trunk, leg, q - dq)) / (2 * h);
        EXPECT_LT((jw.col(k) - fdw).norm(), 1e-8);
      }
    }
  }
}

TEST(DogKinematicsTest, UnreachablePointsAreErrors) {
  const Eigen::Vector3d hip = HipPosition(kFL);
  // Far below the hip.
  auto far = InverseKinematics(kFL, hip + Eigen::Vector3d(0, 0.0236, -0.5));
  ASSERT_FALSE(far.ok());
  EXPECT_EQ(far.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(far.status().message().find("FL"), std::string::npos);
  EXPECT_NE(far.status().message().find("reachable"), std::string::npos);
  // On the roll axis.
  auto axis = InverseKinematics(kHR, HipPosition(kHR) + Eigen::Vector3d(0.05, 0, 0));
  ASSERT_FALSE(axis.ok());
  EXPECT_NE(axis.status().message().find("roll axis"), std::string::npos);
  // Too close to the pitch axis (knee folded beyond its reach).
  auto close = InverseKinematics(kFR, HipPosition(kFR) + Eigen::Vector3d(0, -0.0236, -0.01));
  ASSERT_FALSE(close.ok());
  // Reachable in space but only with the roll far beyond ±0.6 (foot out to the side).
  auto side = InverseKinematics(kFL, hip + Eigen::Vector3d(0, 0.12, -0.01));
  ASSERT_FALSE(side.ok());
  EXPECT_NE(side.status().message().find("joint limit"), std::string::npos);
  EXPECT_TRUE(InverseKinematicsAll(kFL, hip + Eigen::Vector3d(0, 0.0236, -0.5)).empty());
  // Not a number.
  auto nan = InverseKinematics(kHL, Eigen::Vector3d(std::nan(""), 0, 0));
  ASSERT_FALSE(nan.ok());
  EXPECT_EQ(nan.status().code(), StatusCode::kInvalidArgument);
}

TEST(DogKinematicsTest, WrapToPiIsRemainderToTheBit) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> wide(-40.0, 40.0);
  std::vector<double> angles = {0.0,
                                -0.0,
                                std::numbers::pi,
                                -std::numbers::pi,
                                2 * std::numbers::pi,
                                3 * std::numbers::pi,
                                -3 * std::numbers::pi,
                                1e-300,
                                1e6,
                                0x1p49,
                                -0x1p50,
                                3.6e16,
                                1e18,
                                -1e18,
                                1e20};
  // The halves, where the quotient's rounding decides, and their neighbours.
  for (int k = -7; k <= 7; k += 2) {
    const double half = k * std::numbers::pi;
    double a = half;
    for (int i = 0; i < 4; ++i) a = std::nextafter(a, -1e9);
    for (int i = 0; i < 9; ++i, a = std::nextafter(a, 1e9)) angles.push_back(a);
  }
  for (int i = 0; i < 200000; ++i) angles.push_back(wide(rng));
  for (double a : angles) {
    const double want = std::remainder(a, 2 * std::numbers::pi);
    const double got = WrapToPi(a);
    ASSERT_EQ(std::signbit(got), std::signbit(want)) << a;
    ASSERT_EQ(got, want) << std::hexfloat << a;
  }
  EXPECT_TRUE(std::isnan(WrapToPi(std::numeric_limits<double>::infinity())));
  EXPECT_TRUE(std::isnan(WrapToPi(std::nan(""))));
}

TEST(DogKinematicsTest, SolveInverseKinematicsAgreesWithInverseKinematics) {
  // Targets around each hip, reachable or not, on both branches: the allocation-free solver
  // answers exactly when InverseKinematics does, with the same angles.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> offset(-0.2, 0.2);
  int solved = 0, refused = 0;
  for (Leg leg : kAllLegs) {
    for (KneeBranch branch : {KneeBranch::kHome, KneeBranch::kFlipped}) {
      for (int i = 0; i < 5000; ++i) {
        const Eigen::Vector3d foot =
            HipPosition(leg) + Eigen::Vector3d(offset(rng), offset(rng), offset(rng) - 0.05);
        const auto want = InverseKinematics(leg, foot, branch);
        Eigen::Vector3d q;
        const bool got = SolveInverseKinematics(leg, foot, branch, &q);
        ASSERT_EQ(got, want.ok()) << want.status().ToString();
        if (got) {
          ASSERT_EQ(q, *want);
          ++solved;
        } else {
          ++refused;
        }
      }
    }
  }
  EXPECT_GT(solved, 1000);
  EXPECT_GT(refused, 1000);
  Eigen::Vector3d q;
  EXPECT_FALSE(
      SolveInverseKinematics(kHL, Eigen::Vector3d(std::nan(""), 0, 0), KneeBranch::kHome, &q));
}

TEST(DogKinematicsTest, JointLimitChecksNameTheJoint) {
  EXPECT_TRUE(CheckJointLimits(HomeJointAngles()).ok());
  Vector12d q = HomeJointAngles();
  q[JointIndex(kHL, kKnee)] = -1.5;  // hind knee lower limit is −1.0
  const Status s = CheckJointLimits(q);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("HL knee"), std::string::npos) << s.message();
  EXPECT_FALSE(WithinLimits(kFL, Eigen::Vector3d(0.7, 0, -1)));
  EXPECT_TRUE(WithinLimits(kFL, Eigen::Vector3d(0.61, 0, -1), 0.02));
  EXPECT_EQ(ClampToLimits(kFR, Eigen::Vector3d(-1, 3, 2)), Eigen::Vector3d(-0.6, 2.4, 1.0));
}

TEST(DogKinematicsTest, UprightFrameIsOrthonormalAndUpright) {
  const Eigen::Quaterniond level = UprightFrame(Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY());
  EXPECT_TRUE(level.toRotationMatrix().isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  // Nose up by 0.1 rad, y given the wrong way round: x keeps the pitch, z stays up.
  const Eigen::Vector3d x(std::cos(0.1), 0, std::sin(0.1));
  const Eigen::Matrix3d r = UprightFrame(3 * x, -Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_TRUE(r.col(0).isApprox(x, 1e-12));
  EXPECT_GT(r.col(2).z(), 0.9);
  EXPECT_TRUE((r.transpose() * r).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  // A sideways vector that leans is counted at half its height (against body roll).
  const Eigen::Matrix3d rolled =
      UprightFrame(Eigen::Vector3d::UnitX(), Eigen::Vector3d(0, 1, 0.2)).toRotationMatrix();
  EXPECT_NEAR(std::atan2(rolled.col(1).z(), rolled.col(1).y()), std::atan(0.1), 1e-12);
  // Degenerate input falls back to the level frame.
  const Eigen::Matrix3d fallback =
      UprightFrame(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()).toRotationMatrix();
  EXPECT_TRUE(fallback.isApprox(Eigen::Matrix3d::Identity(), 1e-12));
}

}  // namespace
}  // namespace trajlib::dog
