// Tests of describing solved mazes and the initial policy from the classifier.
#include "server/maze/dp/transfer.h"

#include <gtest/gtest.h>

#include "tests/unit/server/maze/dp/test_mazes.h"

namespace trajlib::maze::dp {
namespace {

// A corridor's own solution, transferred back onto it, reproduces its policy almost everywhere
// it was goal-valued (nearest neighbour of a state's own features is itself, up to states with
// identical features).
TEST(TransferTest, SelfTransferReproducesThePolicy) {
  const Layout l = testing::Corridor();
  const MazeMdp mdp = MazeMdp::Create(l).value();
  ValueIteration vi(mdp);
  for (int i = 0; i < 120; ++i) vi.Sweep();
  const LocalFeatures features(l);
  const LocalPairs pairs = DescribeSolvedMaze(mdp, features, vi.policy(), vi.value()).value();
  ASSERT_GT(pairs.size(), mdp.num_states() / 2);
  EXPECT_EQ(pairs.features.size(), pairs.size() * 7);
  PolicyClassifier c = PolicyClassifier::Create(7).value();
  ASSERT_TRUE(AddPairs(pairs, &c).ok());
  c.Build();
  const std::vector<uint8_t> policy = InitialPolicy(mdp, DescribeMaze(mdp, features), c).value();
  size_t agree = 0, counted = 0;
  for (uint32_t s = 0; s < mdp.num_states(); ++s) {
    if (vi.value().from_goal[s] < 0.5f) continue;
    ++counted;
    agree += policy[s] == vi.policy()[s] ? 1 : 0;
  }
  EXPECT_GT(static_cast<double>(agree) / counted, 0.9);
}

// Transfer to a longer corridor: the initial policy alone (no sweeps) pushes towards the goal
// in the middle of the corridor.
TEST(TransferTest, InitialPolicyOnANewCorridorPushesTowardsItsGoal) {
  const Layout a = testing::Corridor();
  const MazeMdp mdp_a = MazeMdp::Create(a).value();
  ValueIteration vi(mdp_a);
  for (int i = 0; i < 120; ++i) vi.Sweep();
  const LocalFeatures fa(a);
  PolicyClassifier c = PolicyClassifier::Create(7).value();
  ASSERT_TRUE(AddPairs(DescribeSolvedMaze(mdp_a, fa, vi.policy(), vi.value()).value(), &c).ok());
  c.Build();
  // The new corridor runs right to left.
  Layout b = testing::Corridor(0.12, 0.024);
  std::swap(b.start, b.goal_center);
  const MazeMdp mdp_b = MazeMdp::Create(b).value();
  const LocalFeatures fb(b);
  const std::vector<uint8_t> policy = InitialPolicy(mdp_b, DescribeMaze(mdp_b, fb), c).value();
  const ValueGrid& g = mdp_b.grid();
  int left = 0, total = 0;
  for (int col = 12; col < 28; ++col) {
    for (int ivx = 2; ivx < 6; ++ivx) {
      ++total;
      left += mdp_b.actions()[policy[g.Index(col, g.ny() / 2, ivx, 4)]].x() < 0 ? 1 : 0;
    }
  }
  EXPECT_GT(left, total * 3 / 4);
}

TEST(TransferTest, MismatchedSizesAreRefused) {
  const MazeMdp mdp = MazeMdp::Create(testing::Corridor()).value();
  const LocalFeatures f(testing::Corridor());
  ValueFunction v(3);
  const StatusOr<LocalPairs> described = DescribeSolvedMaze(mdp, f, std::vector<uint8_t>(3, 0), v);
  EXPECT_EQ(described.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(described.status().message(), "DescribeSolvedMaze: sizes do not match the MDP");
  PolicyClassifier c = PolicyClassifier::Create(10).value();
  LocalPairs p;
  p.dim = 7;
  EXPECT_EQ(AddPairs(p, &c), Status::InvalidArgument("AddPairs: dims differ"));
  // The initial policy needs a built classifier of the description's dimension.
  const MazeDescription d = DescribeMaze(mdp, f);
  EXPECT_EQ(InitialPolicy(mdp, d, c).status(),
            Status::InvalidArgument("InitialPolicy: description does not match"));
  PolicyClassifier unbuilt = PolicyClassifier::Create(7).value();
  EXPECT_EQ(InitialPolicy(mdp, d, unbuilt).status(),
            Status::FailedPrecondition("PolicyClassifier: Query before Build"));
}

}  // namespace
}  // namespace trajlib::maze::dp
