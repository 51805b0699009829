// Tests of clients/dog/step_backups.h: which step undoes the last one, and the limit in a row.
#include "clients/dog/step_backups.h"

#include <gtest/gtest.h>

namespace trajlib::dog {
namespace {

Stance Square() {
  Stance s;
  s.set_foot(kFL, {0.1, 0.08, 0.01});
  s.set_foot(kFR, {0.1, -0.08, 0.01});
  s.set_foot(kHL, {-0.1, 0.08, 0.01});
  s.set_foot(kHR, {-0.1, -0.08, 0.01});
  return s;
}

TEST(StepBackupsTest, NothingToUndoBeforeTheFirstStep) {
  const StepBackups b;
  EXPECT_FALSE(b.Next(Square()).has_value());
}

TEST(StepBackupsTest, UndoesTheStepsInReverseOrderFromWhereTheFeetAreNow) {
  StepBackups b(5);
  Stance s = Square();
  b.Took(kFL, s.foot(kFL));
  s.set_foot(kFL, {0.16, 0.08, 0.01});
  b.Took(kHR, s.foot(kHR));
  s.set_foot(kHR, {-0.04, -0.07, 0.01});
  Stance measured = s;
  measured.set_foot(kHR, {-0.041, -0.072, 0.011});  // landed a little off
  std::optional<Step> back = b.Next(measured);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->leg, kHR);
  EXPECT_EQ(back->from, measured.foot(kHR));
  EXPECT_EQ(back->to, Square().foot(kHR));
  b.BackedUp();
  measured.set_foot(kHR, Square().foot(kHR));
  back = b.Next(measured);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->leg, kFL);
  EXPECT_EQ(back->to, Square().foot(kFL));
  b.BackedUp();
  EXPECT_FALSE(b.Next(measured).has_value());  // back at the start
  EXPECT_EQ(b.total(), 2);
}

TEST(StepBackupsTest, AtMostMaxInARowUntilAStepIsTaken) {
  StepBackups b(1);
  const Stance s = Square();
  b.Took(kFL, s.foot(kFL));
  b.Took(kHR, s.foot(kHR));
  ASSERT_TRUE(b.Next(s).has_value());
  b.BackedUp();
  EXPECT_FALSE(b.Next(s).has_value());  // one in a row already
  b.Took(kHR, s.foot(kHR));             // a step: the count starts again
  EXPECT_EQ(b.in_row(), 0);
  ASSERT_TRUE(b.Next(s).has_value());
  EXPECT_EQ(b.Next(s)->leg, kHR);
  EXPECT_EQ(b.total(), 1);
}

TEST(StepBackupsTest, ZeroNeverBacksUp) {
  StepBackups b(0);
  b.Took(kFL, Square().foot(kFL));
  EXPECT_FALSE(b.Next(Square()).has_value());
}

}  // namespace
}  // namespace trajlib::dog
