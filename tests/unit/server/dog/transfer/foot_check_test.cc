// Tests of algorithm 2's foot check: the foot points of demonstrated and planner steps, and what
// changes of the terrain under them make the check fail.
#include "server/dog/transfer/foot_check.h"

#include <gtest/gtest.h>

#include "tests/support/dog_placed_steps.h"

namespace trajlib::dog::transfer {
namespace {

using testing::AddSquare;
using testing::StandingStep;

// Flat ground at height 0: x in [0, 1.5], y in [−0.4, 0.4], 5 mm.
Heightmap Flat() { return Heightmap(0, -0.4, 0.005, 301, 161); }

TEST(FootCheckTest, ADemonstratedStepHasTouchDownAndLiftOffOfEveryFoot) {
  const Heightmap ground = Flat();
  const BehaviourStep step = StandingStep(ground, 0.6, 0.0, 0.0, kFL);
  const LocalFrame frame = StepFrame(step.start).value();
  const std::vector<FootPoint> points = BehaviourFootPoints(step, frame, ground).value();
  // FL lifts and lands: two contacts, four points; the others stand: two points each.
  ASSERT_EQ(points.size(), 10u);
  int fl = 0;
  for (const FootPoint& p : points) {
    if (p.leg == kFL) ++fl;
    EXPECT_NEAR(p.height, kFootRadius, 1e-6);
    // The frame's origin is the feet's centroid, so the points lie around it.
    EXPECT_NEAR(p.local.z(), 0.0, 1e-6);
    EXPECT_NEAR(p.local.y(), testing::HomeFootXy(p.leg).y(), 1e-3);
  }
  EXPECT_EQ(fl, 4);
  EXPECT_EQ(points.front().event, FootEvent::kTouchDown);
  EXPECT_EQ(points[1].event, FootEvent::kLiftOff);
  EXPECT_FALSE(BehaviourFootPoints(BehaviourStep{}, frame, ground).ok());
}

TEST(FootCheckTest, ARaisedBlockUnderOneFootFailsTheCheck) {
  const Heightmap source = Flat();
  const BehaviourStep step = StandingStep(source, 0.6, 0.0, 0.0, kFL);
  const LocalFrame frame = StepFrame(step.start).value();
  const std::vector<FootPoint> points = BehaviourFootPoints(step, frame, source).value();
  constexpr double kMaxChange = 0.01;

  // The same ground: nothing changes.
  const FootEvaluation same = EvaluateFeet(points, source, frame);
  EXPECT_NEAR(same.error, 0, 1e-9);
  EXPECT_NEAR(same.offset, 0, 1e-9);
  EXPECT_TRUE(FootCheckPasses(same, kMaxChange));

  // Ground 5 cm higher everywhere: the step moves up, the feet stand as well as before.
  Heightmap raised = source;
  for (double& h : raised.mutable_heights()) h += 0.05;
  const FootEvaluation up = EvaluateFeet(points, raised, frame);
  EXPECT_NEAR(up.offset, 0.05, 1e-9);
  EXPECT_NEAR(up.max_change, 0, 1e-9);
  EXPECT_TRUE(FootCheckPasses(up, kMaxChange));

  // A 3 cm block under HR only: HR would sink into it.
  const Eigen::Vector2d hr = step.start.foot_xy(kHR);
  Heightmap block = source;
  AddSquare(&block, hr.x(), hr.y(), 0.05, 0.03);
  const FootEvaluation under = EvaluateFeet(points, block, frame);
  EXPECT_GT(under.max_change, kMaxChange);
  EXPECT_GT(under.error, 0.005);
  EXPECT_FALSE(FootCheckPasses(under, kMaxChange));

  // The same block between the feet, under none of them: tolerated.
  Heightmap beside = source;
  AddSquare(&beside, frame.origin.x(), frame.origin.y(), 0.05, 0.03);
  EXPECT_TRUE(FootCheckPasses(EvaluateFeet(points, beside, frame), kMaxChange));

  // The step placed elsewhere on the block terrain, away from the block: passes again.
  LocalFrame away = frame;
  away.origin.x() += 0.4;
  EXPECT_TRUE(FootCheckPasses(EvaluateFeet(points, block, away), kMaxChange));
}

TEST(FootCheckTest, APlannerStepStandsOnItsFootholds) {
  Heightmap ground = Flat();
  Stance start;
  for (Leg leg : kAllLegs) {
    const Eigen::Vector2d p = Eigen::Vector2d(0.6, 0) + testing::HomeFootXy(leg);
    start.set_foot(leg, Eigen::Vector3d(p.x(), p.y(), kFootRadius));
  }
  const Step step{kFR, start.foot(kFR), start.foot(kFR) + Eigen::Vector3d(0.06, 0, 0)};
  const LocalFrame frame = StepFrame(start).value();
  const std::vector<FootPoint> points = PlannerStepFootPoints(start, step, frame, ground).value();
  ASSERT_EQ(points.size(), 10u);
  // A block where FR lands, and nowhere else, fails the check; where it lifted, too.
  for (const Eigen::Vector3d& at : {step.to, step.from}) {
    Heightmap block = ground;
    AddSquare(&block, at.x(), at.y(), 0.03, 0.03);
    EXPECT_FALSE(FootCheckPasses(EvaluateFeet(points, block, frame), 0.01));
  }
  Step bad = step;
  bad.to.x() = std::nan("");
  EXPECT_FALSE(PlannerStepFootPoints(start, bad, frame, ground).ok());
}

}  // namespace
}  // namespace trajlib::dog::transfer
