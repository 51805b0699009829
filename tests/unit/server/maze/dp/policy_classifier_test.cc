// Tests of local actions and the nearest-neighbour intermediate policy.
#include "server/maze/dp/policy_classifier.h"

#include <gtest/gtest.h>

#include <array>
#include <random>
#include <vector>

#include "server/maze/dp/maze_mdp.h"

namespace trajlib::maze::dp {
namespace {

TEST(LocalActionTest, RoundTripsThroughAFrame) {
  const double F = 0.001475;
  const auto actions = MakeActions(F, 5).value();
  const LocalFrame frame = LocalFrame::Along({0.3, -0.4});
  for (size_t i = 0; i < actions.size(); ++i) {
    const LocalAction l = ToLocalAction(frame, actions[i], F);
    EXPECT_EQ(NearestAction(actions, FromLocalAction(frame, l, F)), static_cast<int>(i));
  }
  // Pushing along the motion is (64, 0) in a frame along +x.
  EXPECT_EQ(ToLocalAction(LocalFrame::Along({1, 0}), {F, 0}, F), (LocalAction{64, 0}));
  EXPECT_EQ(ToLocalAction(LocalFrame::Along({1, 0}), {0, -F}, F), (LocalAction{0, 64}));
}

TEST(PolicyClassifierTest, AnswersTheNearestPair) {
  PolicyClassifier c = PolicyClassifier::Create(7).value();
  const float a[7] = {0, 0, 0, 0, 0, 0, 0};
  const float b[7] = {1, 1, 1, 1, 1, 1, 1};
  EXPECT_TRUE(c.Add(a, {64, 0}).ok());
  EXPECT_TRUE(c.Add(b, {0, -64}).ok());
  const StatusOr<LocalAction> unbuilt = c.Query(a);
  EXPECT_EQ(unbuilt.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(unbuilt.status().message(), "PolicyClassifier: Query before Build");
  c.Build();
  const float q[7] = {0.9f, 0.8f, 1, 1, 1, 1, 1.2f};
  EXPECT_EQ(c.Query(q).value(), (LocalAction{0, -64}));
  EXPECT_EQ(c.Query(a).value(), (LocalAction{64, 0}));
  EXPECT_TRUE(c.Add(q, {1, 1}).ok());
  EXPECT_FALSE(c.built());
  const StatusOr<PolicyClassifier> five = PolicyClassifier::Create(5);
  EXPECT_EQ(five.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(five.status().message(), "PolicyClassifier: dim must be 7 or 10");
}

TEST(PolicyClassifierTest, MemoryStaysWithinOneAndAHalfTimesTheData) {
  PolicyClassifier c = PolicyClassifier::Create(7).value();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> u(-1, 1);
  const size_t n = 200000;
  c.Reserve(n);
  float f[7];
  for (size_t i = 0; i < n; ++i) {
    for (float& x : f) x = u(rng);
    EXPECT_TRUE(c.Add(f, {static_cast<int8_t>(i % 7), 0}).ok());
  }
  c.Build();
  EXPECT_EQ(c.DataBytes(), n * 30);
  EXPECT_LE(c.MemoryBytes(), 1.5 * c.DataBytes());
}

TEST(PolicyClassifierTest, AgreesWithBruteForce) {
  PolicyClassifier c = PolicyClassifier::Create(10).value();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<float> u(-1, 1);
  std::vector<std::array<float, 10>> points(5000);
  for (size_t i = 0; i < points.size(); ++i) {
    for (float& x : points[i]) x = u(rng);
    EXPECT_TRUE(
        c.Add(points[i].data(), {static_cast<int8_t>(i % 100), static_cast<int8_t>(i / 100)}).ok());
  }
  c.Build();
  for (int k = 0; k < 50; ++k) {
    std::array<float, 10> q;
    for (float& x : q) x = u(rng);
    size_t best = 0;
    float best_d = 1e30f;
    for (size_t i = 0; i < points.size(); ++i) {
      float d = 0;
      for (size_t j = 0; j < 10; ++j) d += (points[i][j] - q[j]) * (points[i][j] - q[j]);
      if (d < best_d) {
        best_d = d;
        best = i;
      }
    }
    EXPECT_EQ(c.Query(q.data()).value(),
              (LocalAction{static_cast<int8_t>(best % 100), static_cast<int8_t>(best / 100)}));
  }
}

}  // namespace
}  // namespace trajlib::maze::dp
