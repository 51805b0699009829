// Tests of drivers/dog/step_record.h: steps as library actions and plans as trajectories.
#include "drivers/dog/step_record.h"

#include <gtest/gtest.h>

#include <limits>
#include <vector>

#include "tests/support/dog_stances.h"

namespace trajlib::dog {
namespace {

Stance Square() { return testing::RectangleStance(0.1, 0.07, 0.01); }

TEST(StepRecordTest, AStepRoundTripsThroughItsAction) {
  const Stance s = Square();
  const Step step{kHR, s.foot(kHR), {-0.02, -0.08, 0.015}};
  const auto a = StepToAction(step);
  EXPECT_EQ(a[0], 3.0);
  auto back = StepFromAction(a, s);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->leg, kHR);
  EXPECT_EQ(back->to, step.to);
  EXPECT_EQ(back->from, s.foot(kHR));
}

TEST(StepRecordTest, MalformedActionsAreRejected) {
  const Stance s = Square();
  EXPECT_FALSE(StepFromAction(std::vector<double>{0, 1, 2}, s).ok());
  EXPECT_FALSE(StepFromAction(std::vector<double>{4, 0, 0, 0}, s).ok());
  EXPECT_FALSE(StepFromAction(std::vector<double>{1.5, 0, 0, 0}, s).ok());
  EXPECT_FALSE(StepFromAction(std::vector<double>{-1, 0, 0, 0}, s).ok());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(StepFromAction(std::vector<double>{0, nan, 0, 0}, s).ok());
}

TEST(StepRecordTest, APlanBecomesOneTrajectoryWithTheStanceBeforeEachStep) {
  const Stance s = Square();
  const std::vector<Step> steps = {{kFL, s.foot(kFL), {0.2, 0.07, 0.01}},
                                   {kHR, s.foot(kHR), {0.0, -0.07, 0.01}},
                                   {kFR, s.foot(kFR), {0.2, -0.07, 0.01}}};
  const records::Trajectory t = StepsToTrajectory(s, steps, records::ORIGIN_PLANNER, "test");
  EXPECT_EQ(t.state_dim(), 12u);
  EXPECT_EQ(t.action_dim(), 4u);
  ASSERT_EQ(t.states_size(), 36);
  ASSERT_EQ(t.actions_size(), 12);
  auto stored = TrajectorySteps(t);
  ASSERT_TRUE(stored.ok()) << stored.status().ToString();
  ASSERT_EQ(stored->steps.size(), 3u);
  EXPECT_EQ(stored->stances[0], s);
  EXPECT_EQ(stored->stances[1], Apply(s, steps[0]));
  EXPECT_EQ(stored->stances[2], Apply(Apply(s, steps[0]), steps[1]));
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(stored->steps[i].leg, steps[i].leg);
    EXPECT_EQ(stored->steps[i].to, steps[i].to);
  }
  records::Trajectory maze = t;
  maze.set_action_dim(2);
  EXPECT_FALSE(TrajectorySteps(maze).ok());
}

}  // namespace
}  // namespace trajlib::dog
