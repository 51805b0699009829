// Tests of the LittleDog model constants and joint conventions (drivers/dog/model.h).
#include "drivers/dog/model.h"

#include <gtest/gtest.h>

namespace trajlib::dog {
namespace {

TEST(DogModelTest, JointIndicesAreLegMajor) {
  EXPECT_EQ(JointIndex(kFL, kHipRoll), 0);
  EXPECT_EQ(JointIndex(kFL, kKnee), 2);
  EXPECT_EQ(JointIndex(kFR, kHipRoll), 3);
  EXPECT_EQ(JointIndex(kHR, kKnee), 11);
  for (int i = 0; i < kNumJoints; ++i) {
    EXPECT_EQ(JointIndex(LegOfJoint(i), JointOfIndex(i)), i);
  }
  EXPECT_EQ(LegName(kHL), "HL");
  EXPECT_EQ(JointName(kHipPitch), "hip_pitch");
}

TEST(DogModelTest, TotalMassIsAboutTwoPointSevenFiveKilograms) {
  EXPECT_NEAR(kTotalMass, 2.7464, 1e-4);
}

TEST(DogModelTest, GeometryIsMirrored) {
  EXPECT_EQ(HipPosition(kFL), Eigen::Vector3d(0.101, 0.03625, 0));
  EXPECT_EQ(HipPosition(kHR), Eigen::Vector3d(-0.101, -0.03625, 0));
  EXPECT_EQ(PitchOffset(kFR), Eigen::Vector3d(0, -0.0236, 0));
  EXPECT_EQ(FootOffset(kFL), Eigen::Vector3d(-0.0265, 0, -0.0985));
  EXPECT_EQ(FootOffset(kHL), Eigen::Vector3d(0.0265, 0, -0.0985));
}

TEST(DogModelTest, HomePoseIsWithinLimitsWithTheDocumentedSigns) {
  EXPECT_EQ(HomeAngles(kFL), Eigen::Vector3d(0.1, 1.0, -1.55));
  EXPECT_EQ(HomeAngles(kFR), Eigen::Vector3d(-0.1, 1.0, -1.55));
  EXPECT_EQ(HomeAngles(kHL), Eigen::Vector3d(0.1, -1.0, 1.55));
  EXPECT_EQ(HomeAngles(kHR), Eigen::Vector3d(-0.1, -1.0, 1.55));
  const Vector12d q = HomeJointAngles();
  for (int i = 0; i < kNumJoints; ++i) {
    const JointLimit lim = Limit(LegOfJoint(i), JointOfIndex(i));
    EXPECT_LT(lim.lower, q[i]) << i;
    EXPECT_GT(lim.upper, q[i]) << i;
  }
  // The published unsigned knee angle would violate the front knee limit.
  EXPECT_GT(kHomeKnee, Limit(kFL, kKnee).upper);
}

}  // namespace
}  // namespace trajlib::dog
