// Tests of algorithm 2's swept volume and clearance check: what the robot's lowest points are,
// and which terrain changes make the check fail.
#include "server/dog/transfer/swept_volume.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/dog_placed_steps.h"

namespace trajlib::dog::transfer {
namespace {

using testing::AddBlock;
using testing::StandingStep;

Heightmap Flat() { return Heightmap(0, -0.4, 0.005, 301, 161); }

// The trunk frame's height over flat ground, and the trunk box's bottom (SweptVolumeParams).
double TrunkBottom() { return testing::HomeStandingHeight() - 0.03; }

TEST(SweptVolumeTest, TheLowestPointsAreTheTrunkBottomAndTheFeet) {
  const Heightmap ground = Flat();
  const BehaviourStep step = StandingStep(ground, 0.6, 0.0, 0.0);
  const LocalFrame frame = StepFrame(step.start).value();
  const SweptVolume v = SweptVolume::OfBehaviour(step, frame, ground).value();
  ASSERT_GT(v.occupied(), 200u);
  auto cell_at = [&](double x, double y) {
    return Eigen::Vector2i(static_cast<int>(std::lround((x - v.x0()) / v.cell())),
                           static_cast<int>(std::lround((y - v.y0()) / v.cell())));
  };
  // Under the trunk's middle: its bottom (the frame's origin is one foot radius up).
  const Eigen::Vector2i mid = cell_at(0, 0);
  EXPECT_NEAR(v.Clearance(mid.x(), mid.y()), TrunkBottom(), 1e-3);
  EXPECT_NEAR(v.Lowest(mid.x(), mid.y()), TrunkBottom() - kFootRadius, 1e-3);
  // Under a foot: the ball touches the ground.
  const Eigen::Vector3d fl = frame.ToLocal(step.start.foot(kFL));
  const Eigen::Vector2i foot = cell_at(fl.x(), fl.y());
  EXPECT_NEAR(v.Clearance(foot.x(), foot.y()), 0, 2e-3);
  EXPECT_NEAR(v.MinClearance(), 0, 2e-3);
  // Nothing reaches far out to the side.
  EXPECT_EQ(v.Clearance(0, 0), std::numeric_limits<double>::infinity());
  // On its own ground the margin is zero: nothing came closer.
  EXPECT_NEAR(v.Margin(ground, frame), 0, 1e-9);
  EXPECT_TRUE(ClearancePasses(v.Margin(ground, frame), 0.01));
}

TEST(SweptVolumeTest, AWallAcrossTheSweptPathFailsTheClearanceCheck) {
  const Heightmap source = Flat();
  const BehaviourStep step = StandingStep(source, 0.6, 0.0, 0.0);
  const LocalFrame frame = StepFrame(step.start).value();
  const SweptVolume v = SweptVolume::OfBehaviour(step, frame, source).value();
  constexpr double kTolerance = 0.01;
  // A wall 4 cm thick across the whole path between the front and hind feet, higher than the
  // trunk's bottom: the trunk would hit it.
  Heightmap wall = source;
  AddBlock(&wall, 0.58, -0.4, 0.62, 0.4, TrunkBottom() + 0.03);
  const double margin = v.Margin(wall, frame);
  EXPECT_NEAR(margin, -0.03, 2e-3);
  EXPECT_FALSE(ClearancePasses(margin, kTolerance));
  // A low one the trunk passes over, 2 cm below its bottom: tolerated.
  Heightmap low = source;
  AddBlock(&low, 0.58, -0.4, 0.62, 0.4, TrunkBottom() - 0.02);
  EXPECT_NEAR(v.Margin(low, frame), 0.0, 1e-9);  // the feet's cells still decide
  EXPECT_TRUE(ClearancePasses(v.Margin(low, frame), kTolerance));
  // A tall wall beside the path, where no part of the robot goes: tolerated.
  Heightmap beside = source;
  AddBlock(&beside, 0.4, 0.2, 0.8, 0.4, 0.5);
  EXPECT_TRUE(ClearancePasses(v.Margin(beside, frame), kTolerance));
  // The wall within the tolerance of the trunk's bottom passes, beyond it fails.
  Heightmap close = source;
  AddBlock(&close, 0.58, -0.4, 0.62, 0.4, TrunkBottom() + 0.008);
  EXPECT_TRUE(ClearancePasses(v.Margin(close, frame), kTolerance));
}

TEST(SweptVolumeTest, RefusesStepsWithoutRowsAndBadParameters) {
  const Heightmap ground = Flat();
  const BehaviourStep step = StandingStep(ground, 0.6, 0.0, 0.0);
  const LocalFrame frame = StepFrame(step.start).value();
  EXPECT_FALSE(SweptVolume::OfBehaviour(BehaviourStep{}, frame, ground).ok());
  SweptVolumeParams bad;
  bad.cell = 0;
  EXPECT_FALSE(SweptVolume::OfBehaviour(step, frame, ground, bad).ok());
  BehaviourStep nan = step;
  nan.rows[3].q[4] = std::nan("");
  EXPECT_FALSE(SweptVolume::OfBehaviour(nan, frame, ground).ok());
  // A row 10,000 km away (a record's rows are finite, not bounded) would size a grid of 1e9
  // cells: refused.
  BehaviourStep far = step;
  far.rows[3].trunk_position.x() = 1e7;
  const StatusOr<SweptVolume> refused = SweptVolume::OfBehaviour(far, frame, ground);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("samples span"), std::string::npos)
      << refused.status().ToString();
  // A coarser stride sees the same standing robot.
  SweptVolumeParams coarse;
  coarse.row_stride = 7;
  const SweptVolume a = SweptVolume::OfBehaviour(step, frame, ground).value();
  const SweptVolume b = SweptVolume::OfBehaviour(step, frame, ground, coarse).value();
  EXPECT_NEAR(a.MinClearance(), b.MinClearance(), 1e-3);
}

}  // namespace
}  // namespace trajlib::dog::transfer
