// Tests of the library metric.
#include "server/core/metric.h"

#include <gtest/gtest.h>

#include <cmath>

namespace trajlib::core {
namespace {

TEST(MetricTest, MazeWeightsFromTheThesis) {
  auto m = Metric::Make(DefaultMetric(records::ROBOT_MAZE), 4);
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  // 1 cm in position and 0.1 m/s in velocity each count as 1 (thesis 3.3.1).
  const double a[4] = {0.01, 0, 0.1, 0};
  const double b[4] = {0, 0, 0, 0};
  double sa[4], sb[4];
  m->Scale(a, sa);
  m->Scale(b, sb);
  EXPECT_NEAR(m->Distance(sa, sb), std::sqrt(2.0), 1e-12);
}

TEST(MetricTest, DogIsSumOfFootDistances) {
  auto m = Metric::Make(DefaultMetric(records::ROBOT_DOG), 12);
  ASSERT_TRUE(m.ok());
  double a[12] = {0}, b[12] = {0};
  b[0] = 0.03;                                  // FL moved 3 cm in x
  b[4] = 0.04;                                  // FR moved 4 cm in y
  b[11] = 0.05;                                 // HR moved 5 cm in z
  EXPECT_NEAR(m->Distance(a, b), 0.12, 1e-12);  // not sqrt(0.03^2 + 0.04^2 + 0.05^2)
}

TEST(MetricTest, RejectsBadMetrics) {
  records::Metric m;
  m.add_weights(1);
  EXPECT_EQ(Metric::Make(m, 4).status().code(), StatusCode::kInvalidArgument);  // count
  records::Metric neg = DefaultMetric(records::ROBOT_MAZE);
  neg.set_weights(1, -1);
  EXPECT_EQ(Metric::Make(neg, 4).status().code(), StatusCode::kInvalidArgument);
  records::Metric nan = DefaultMetric(records::ROBOT_MAZE);
  nan.set_weights(0, std::nan(""));
  EXPECT_EQ(Metric::Make(nan, 4).status().code(), StatusCode::kInvalidArgument);
  records::Metric group;
  group.set_group_size(5);
  EXPECT_EQ(Metric::Make(group, 12).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(Metric::Make({}, 0).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(Metric::Make({}, 65).status().code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(Metric::Make({}, 7).ok());  // unit weights, one group
}

}  // namespace
}  // namespace trajlib::core
