// Tests of clients/dog/dog_run.h PlaysRecordedSuccessor: when a demonstrated step's recorded
// successor is played instead of the policy query's answer.
#include <gtest/gtest.h>

#include <limits>

#include "clients/dog/dog_run.h"

namespace trajlib::dog {
namespace {

TEST(SuccessorRuleTest, TheSuccessorIsPlayedWhenItsDistanceIsWithinTheMarginOfTheAnswers) {
  DogRunOptions o;  // margin 0.03 m, behaviours within 0.12 m
  ASSERT_DOUBLE_EQ(o.successor_margin, 0.03);
  // The nearest answer skips a step: the successor 1 cm further still plays.
  EXPECT_TRUE(PlaysRecordedSuccessor(0.025, 0.015, o));
  EXPECT_TRUE(PlaysRecordedSuccessor(0.045, 0.015, o));
  EXPECT_FALSE(PlaysRecordedSuccessor(0.046, 0.015, o));
  // Too far from the feet for a behaviour.
  EXPECT_FALSE(PlaysRecordedSuccessor(0.125, 0.11, o));
  // Negative margin: the answer only.
  o.successor_margin = -1;
  EXPECT_FALSE(PlaysRecordedSuccessor(0.01, 0.01, o));
}

TEST(SuccessorRuleTest, AnAnswerFarBeyondANearerSuccessorStands) {
  // The server answered a step 8 cm away although the successor starts 7 mm away: it raised the
  // successor's distance (a penalty for a fall in an earlier run), and its answer stands.
  const DogRunOptions o;
  EXPECT_FALSE(PlaysRecordedSuccessor(0.007, 0.079, o));
  EXPECT_TRUE(PlaysRecordedSuccessor(0.007, 0.037, o));
  EXPECT_FALSE(PlaysRecordedSuccessor(0.007, std::numeric_limits<double>::infinity(), o));
}

}  // namespace
}  // namespace trajlib::dog
