// Tests of clients/dog/step_repeats.h: the step library's slow-down, penalty, stuck and
// no-progress rules (thesis 3.4.2) on hand-made steps and segment ids.
#include "clients/dog/step_repeats.h"

#include <gtest/gtest.h>

#include "idl/segment_id.h"
#include "tests/support/dog_stances.h"

namespace trajlib::dog {
namespace {

Stance Standing() { return testing::RectangleStance(0.10, 0.07); }

Step Move(const Stance& s, Leg leg, double dx, double dy = 0) {
  return {leg, s.foot(leg), s.foot(leg) + Eigen::Vector3d(dx, dy, 0)};
}

TEST(StepRepeatsTest, AStepTakenAgainAmongTheLastFewIsSlowed) {
  StepRepeats r({.recent_steps = 2, .max_repeats = 10, .min_move = 0.005});
  const Stance s = Standing();
  const Step fl = Move(s, kFL, 0.05), hr = Move(s, kHR, 0.05), fr = Move(s, kFR, 0.05);
  EXPECT_FALSE(r.Take(fl, SegmentId(1, 0)).slow);
  EXPECT_TRUE(r.Take(fl, SegmentId(1, 0)).slow);  // the same step again
  EXPECT_FALSE(r.Take(hr, SegmentId(1, 1)).slow);
  EXPECT_FALSE(r.Take(fr, SegmentId(1, 2)).slow);
  // FL's step is no longer among the last two.
  EXPECT_FALSE(r.Take(fl, SegmentId(1, 0)).slow);
}

TEST(StepRepeatsTest, StepsOfOtherPlansToTheSameFootholdAreTheSameStep) {
  StepRepeats r;
  const Stance s = Standing();
  const Step a = Move(s, kFL, 0.05);
  Step b = a;
  b.to += Eigen::Vector3d(0.003, -0.002, 0.01);  // within the same centimetre
  b.from += Eigen::Vector3d(0.01, 0, 0);
  EXPECT_FALSE(r.Take(a, SegmentId(1, 4)).slow);
  EXPECT_TRUE(r.Take(b, SegmentId(7, 2)).slow);
  EXPECT_EQ(r.Count(a), 2);
  EXPECT_EQ(r.Count(b), 2);
  // Another leg to the same place, or the same leg 2 cm away, is another step.
  Step c = a;
  c.leg = kFR;
  EXPECT_EQ(r.Count(c), 0);
  EXPECT_EQ(r.Count(Move(s, kFL, 0.07)), 0);
}

TEST(StepRepeatsTest, PenaltyAfterMaxRepeatsThenTheFootholdIsRefusedAsStuck) {
  StepRepeats r({.recent_steps = 4, .max_repeats = 2, .min_move = 0.005});
  const Stance s = Standing();
  const Step fl = Move(s, kFL, 0.06);
  EXPECT_EQ(r.Refusal(fl, SegmentId(3, 5), s), "");
  EXPECT_FALSE(r.Take(fl, SegmentId(3, 5)).penalize);
  EXPECT_FALSE(r.Take(fl, SegmentId(3, 5)).penalize);
  EXPECT_EQ(r.Refusal(fl, SegmentId(3, 5), s), "");
  EXPECT_TRUE(r.Take(fl, SegmentId(3, 5)).penalize);  // the third time: penalised
  // The server's second best from another plan asks for the same foothold: stuck.
  const std::string why = r.Refusal(fl, SegmentId(4, 9), s);
  EXPECT_NE(why.find("stuck"), std::string::npos) << why;
  EXPECT_NE(why.find("3 times"), std::string::npos) << why;
  // Other steps are still fine.
  EXPECT_EQ(r.Refusal(Move(s, kHR, 0.06), SegmentId(4, 10), s), "");
}

TEST(StepRepeatsTest, AStepThatLeavesItsFootInPlaceOnlyFollowsItsPlan) {
  StepRepeats r;
  const Stance s = Standing();
  const Step in_place = Move(s, kHR, 0.002);
  // Nothing followed yet: no progress.
  std::string why = r.Refusal(in_place, SegmentId(2, 7), s);
  EXPECT_NE(why.find("no progress"), std::string::npos) << why;
  r.Take(Move(s, kFL, 0.06), SegmentId(2, 6));
  // The next step of the plan being followed: a step in place, taken.
  EXPECT_EQ(r.Refusal(in_place, SegmentId(2, 7), s), "");
  // The same step offered out of order (the plan's last step again, another plan's): refused.
  EXPECT_NE(r.Refusal(in_place, SegmentId(2, 6), s).find("no progress"), std::string::npos);
  EXPECT_NE(r.Refusal(in_place, SegmentId(5, 7), s).find("no progress"), std::string::npos);
  EXPECT_NE(r.Refusal(in_place, SegmentId(2, 8), s).find("no progress"), std::string::npos);
}

TEST(StepRepeatsTest, SkippedStepsOfTheFollowedPlanAreCounted) {
  StepRepeats r;
  const Stance s = Standing();
  EXPECT_EQ(r.Take(Move(s, kFL, 0.05), SegmentId(1, 3)).skipped, 0);
  EXPECT_EQ(r.Take(Move(s, kHR, 0.05), SegmentId(1, 4)).skipped, 0);
  EXPECT_EQ(r.Take(Move(s, kHL, 0.05), SegmentId(1, 7)).skipped, 2);
  EXPECT_EQ(r.Take(Move(s, kFR, 0.05), SegmentId(2, 9)).skipped, 0);  // another plan
  EXPECT_EQ(r.Take(Move(s, kFL, 0.09), SegmentId(2, 3)).skipped, 0);  // backwards
}

TEST(StepRepeatsTest, PlannedStepsOutsideTheLibraryAreNotCounted) {
  StepRepeats r({.recent_steps = 4, .max_repeats = 1, .min_move = 0.005});
  const Stance s = Standing();
  const Step fl = Move(s, kFL, 0.05);
  const StepRepeatDecision d = r.Take(fl, 0);
  EXPECT_FALSE(d.slow);
  EXPECT_FALSE(d.penalize);
  EXPECT_EQ(r.Count(fl), 0);
  EXPECT_FALSE(r.Take(fl, SegmentId(1, 0)).slow);
}

}  // namespace
}  // namespace trajlib::dog
