// Tests of a policy's tracking feedback: validation of the gains, the corrected and clipped
// action against a hand computation, and a library's answers with and without it.
#include "server/core/tracking.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "server/core/policy_library.h"

namespace trajlib::core {
namespace {

records::PolicyTracking Gains(std::vector<double> gains, double max_action) {
  records::PolicyTracking t;
  for (double g : gains) t.add_gains(g);
  t.set_max_action(max_action);
  return t;
}

// fx from (x, dx), fy from (y, dy): the maze's proportional-derivative rows.
records::PolicyTracking MazePd(double kp, double kd, double max_action) {
  return Gains({kp, 0, kd, 0, 0, kp, 0, kd}, max_action);
}

TEST(ValidateTracking, UnsetIsOk) {
  EXPECT_TRUE(ValidateTracking(records::PolicyTracking(), 4, 2).ok());
}

TEST(ValidateTracking, RefusesWhatCannotBeApplied) {
  EXPECT_TRUE(ValidateTracking(MazePd(0.3, 0.07, 0.007), 4, 2).ok());
  // Wrong count for the dimensions.
  EXPECT_EQ(ValidateTracking(Gains({1, 2, 3}, 0.007), 4, 2).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ValidateTracking(MazePd(0.3, 0.07, 0.007), 12, 4).code(), StatusCode::kInvalidArgument);
  // A gain that is not a number.
  const Status nan =
      ValidateTracking(MazePd(std::numeric_limits<double>::quiet_NaN(), 0.07, 0.007), 4, 2);
  EXPECT_EQ(nan.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(nan.message().find("gains[0]"), std::string::npos) << nan.message();
  // No bound, a negative or infinite bound, a bound without gains.
  for (double bad : {0.0, -1.0, std::numeric_limits<double>::infinity()}) {
    EXPECT_EQ(ValidateTracking(MazePd(0.3, 0.07, bad), 4, 2).code(), StatusCode::kInvalidArgument)
        << bad;
  }
  EXPECT_EQ(ValidateTracking(Gains({}, 0.007), 4, 2).code(), StatusCode::kInvalidArgument);
}

TEST(Tracking, AppliesTheGainsInUnscaledUnitsAndClips) {
  const Metric metric = *Metric::Make(DefaultMetric(records::ROBOT_MAZE), 4);  // 100, 100, 10, 10
  const auto t = Tracking::Make(MazePd(0.5, 0.1, 0.007), metric, 2);
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  ASSERT_TRUE(t->enabled());
  const std::array<double, 4> segment = {0.10, 0.20, 0.05, -0.02};
  const std::array<double, 4> state = {0.102, 0.195, 0.04, -0.02};
  std::array<double, 4> ss, qs;
  metric.Scale(segment.data(), ss.data());
  metric.Scale(state.data(), qs.data());
  std::array<double, 2> action = {0.001, -0.002};
  t->Apply(ss.data(), qs.data(), action.data());
  // fx: 0.001 + 0.5 (0.10 - 0.102) + 0.1 (0.05 - 0.04) = 0.001; fy: -0.002 + 0.5 (0.005).
  EXPECT_NEAR(action[0], 0.001 - 0.001 + 0.001, 1e-12);
  EXPECT_NEAR(action[1], -0.002 + 0.0025, 1e-12);
  // Far from the segment the correction saturates at the bound, in both directions.
  const std::array<double, 4> far = {0.2, 0.1, 0.05, -0.02};
  metric.Scale(far.data(), qs.data());
  action = {0.0, 0.0};
  t->Apply(ss.data(), qs.data(), action.data());
  EXPECT_DOUBLE_EQ(action[0], -0.007);
  EXPECT_DOUBLE_EQ(action[1], 0.007);
}

TEST(Tracking, OffLeavesTheActionAlone) {
  const Metric metric = *Metric::Make(DefaultMetric(records::ROBOT_MAZE), 4);
  const auto t = Tracking::Make(records::PolicyTracking(), metric, 2);
  ASSERT_TRUE(t.ok());
  EXPECT_FALSE(t->enabled());
  std::array<double, 4> a = {1, 2, 3, 4}, b = {0, 0, 0, 0};
  std::array<double, 2> action = {0.5, -0.5};
  t->Apply(a.data(), b.data(), action.data());
  EXPECT_EQ(action[0], 0.5);  // not clipped either
  EXPECT_EQ(action[1], -0.5);
}

records::LibraryFile OneSegmentLibrary() {
  records::LibraryFile file;
  records::Library* info = file.mutable_library();
  info->set_name("tracked");
  info->set_robot(records::ROBOT_MAZE);
  info->set_kind("trajectory");
  info->set_version(1);
  info->set_state_dim(4);
  info->set_action_dim(2);
  *info->mutable_metric() = DefaultMetric(records::ROBOT_MAZE);
  records::Trajectory* t = file.add_trajectories();
  t->set_id(1);
  t->set_state_dim(4);
  t->set_action_dim(2);
  for (double v : {0.1, 0.1, 0.0, 0.0, 0.3, 0.1, 0.1, 0.0}) t->add_states(v);
  for (double v : {0.002, 0.0, -0.003, 0.001}) t->add_actions(v);
  return file;
}

TEST(PolicyLibraryTracking, AnswersCorrectTheStoredActionTowardsItsState) {
  records::LibraryFile file = OneSegmentLibrary();
  auto plain = PolicyLibrary::Build(file);
  ASSERT_TRUE(plain.ok());
  *file.mutable_library()->mutable_tracking() = MazePd(0.33, 0.074, 0.007);
  auto tracked = PolicyLibrary::Build(file);
  ASSERT_TRUE(tracked.ok()) << tracked.status().ToString();
  EXPECT_EQ((*tracked)->info().tracking().gains_size(), 8);

  const std::vector<double> state = {0.105, 0.097, 0.01, 0.0};  // near segment 0
  PolicyAnswer a, b, linear;
  ASSERT_TRUE((*plain)->Query(state, &a).ok());
  ASSERT_TRUE((*tracked)->Query(state, &b).ok());
  ASSERT_TRUE((*tracked)->QueryLinear(state, &linear).ok());
  EXPECT_EQ(a.segment, b.segment);
  EXPECT_EQ(a.distance, b.distance);  // tracking changes the action, not the choice
  EXPECT_DOUBLE_EQ(a.action[0], 0.002);
  EXPECT_NEAR(b.action[0], 0.002 + 0.33 * (0.1 - 0.105) + 0.074 * (0.0 - 0.01), 1e-12);
  EXPECT_NEAR(b.action[1], 0.0 + 0.33 * (0.1 - 0.097), 1e-12);
  EXPECT_EQ(linear.action, b.action);
}

TEST(PolicyLibraryTracking, BuildRefusesBadGains) {
  records::LibraryFile file = OneSegmentLibrary();
  *file.mutable_library()->mutable_tracking() = Gains({0.3, 0.07}, 0.007);
  auto lib = PolicyLibrary::Build(file);
  ASSERT_FALSE(lib.ok());
  EXPECT_EQ(lib.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(lib.status().message().find("tracked"), std::string::npos) << lib.status().message();
}

// Finite gains whose products overflow: the answer is an error, never a NaN action.
TEST(PolicyLibraryTracking, ACorrectionThatOverflowsIsAnErrorNotANaN) {
  records::LibraryFile file = OneSegmentLibrary();
  *file.mutable_library()->mutable_tracking() = Gains({1e308, -1e308, 0, 0, 0, 0, 0, 0}, 0.01);
  auto lib = PolicyLibrary::Build(file);
  ASSERT_TRUE(lib.ok()) << lib.status().ToString();
  PolicyAnswer a;
  const Status far = (*lib)->Query(std::vector<double>{3, 3, 0, 0}, &a);
  EXPECT_EQ(far.code(), StatusCode::kInvalidArgument) << far.ToString();
  EXPECT_NE(far.message().find("overflows"), std::string::npos) << far.message();
  // At the stored state the correction is zero and the answer the stored action.
  ASSERT_TRUE((*lib)->Query(std::vector<double>{0.1, 0.1, 0, 0}, &a).ok());
  EXPECT_EQ(a.action[0], 0.002);

  // Gains that overflow once divided by a tiny weight are refused when the library is built.
  records::LibraryFile tiny = OneSegmentLibrary();
  for (int i = 0; i < 4; ++i) tiny.mutable_library()->mutable_metric()->set_weights(i, 1e-10);
  *tiny.mutable_library()->mutable_tracking() = Gains({1e300, 0, 0, 0, 0, 0, 0, 0}, 0.01);
  auto refused = PolicyLibrary::Build(tiny);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace trajlib::core
