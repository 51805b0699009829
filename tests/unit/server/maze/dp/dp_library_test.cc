// Tests of DP grid policies as value-policy libraries.
#include "server/maze/dp/dp_library.h"

#include <gtest/gtest.h>

#include <array>
#include <memory>
#include <vector>

#include "idl/segment_id.h"
#include "server/core/metric.h"
#include "server/core/policy_library.h"
#include "server/maze/dp/trial.h"
#include "server/maze/dp/value_iteration.h"
#include "storage/store.h"
#include "tests/unit/server/maze/dp/test_mazes.h"

namespace trajlib::maze::dp {
namespace {

// A corridor with a hole, solved far enough that its greedy policy leads to the goal.
class DpLibraryTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    Layout l = testing::Corridor(0.12, 0.03);
    l.holes.push_back({{0.06, 0.008}, 0.004});
    mdp_ = new MazeMdp(MazeMdp::Create(l).value());
    ValueIteration vi(*mdp_);
    for (int i = 0; i < 150; ++i) vi.Sweep();
    values_ = new std::vector<float>(vi.value().values);
  }
  static void TearDownTestSuite() {
    delete values_;
    delete mdp_;
  }
  static const MazeMdp* mdp_;
  static const std::vector<float>* values_;
};
const MazeMdp* DpLibraryTest::mdp_ = nullptr;
const std::vector<float>* DpLibraryTest::values_ = nullptr;

size_t Pairs(const records::LibraryFile& f) {
  size_t n = 0;
  for (const records::Trajectory& t : f.trajectories())
    n += static_cast<size_t>(t.states_size()) / 4;
  return n;
}

TEST_F(DpLibraryTest, OneSegmentPerFreeNodeWithTheGreedyAction) {
  const MazeMdp& mdp = *mdp_;
  auto file = MakeDpLibraryFromValues(mdp, *values_);
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  const records::Library& lib = file->library();
  EXPECT_EQ(lib.robot(), records::ROBOT_MAZE);
  EXPECT_EQ(lib.kind(), "value-policy");
  EXPECT_EQ(lib.state_dim(), 4u);
  EXPECT_EQ(lib.action_dim(), 2u);
  EXPECT_EQ(lib.environment_id(), "corridor");
  EXPECT_EQ(lib.environment(), LayoutToJson(mdp.layout()));
  ASSERT_EQ(lib.metric().weights_size(), 4);
  EXPECT_EQ(lib.metric().weights(0), 100.0);
  EXPECT_EQ(lib.metric().weights(2), 10.0);

  const ValueGrid& g = mdp.grid();
  size_t free_nodes = 0;
  std::vector<uint32_t> kept;
  for (uint32_t i = 0; i < g.size(); ++i) {
    if (IsFreeNode(mdp.layout(), g.StateOf(i))) kept.push_back(i);
  }
  free_nodes = kept.size();
  ASSERT_GT(free_nodes, 0u);
  ASSERT_LT(free_nodes, g.size());  // the walls' and the hole's nodes are left out
  ASSERT_EQ(Pairs(*file), free_nodes);

  // Segments follow the kept nodes in index order; each action is GreedyNodeAction's force.
  size_t k = 0;
  uint64_t id = 0;
  for (const records::Trajectory& t : file->trajectories()) {
    EXPECT_EQ(t.id(), ++id);
    EXPECT_TRUE(storage::ValidateTrajectory(t, 4, 2).ok());
    for (int s = 0; s < t.states_size() / 4; ++s, ++k) {
      const MazeState node = g.StateOf(kept[k]);
      ASSERT_DOUBLE_EQ(t.states(4 * s), node.position.x());
      ASSERT_DOUBLE_EQ(t.states(4 * s + 1), node.position.y());
      ASSERT_DOUBLE_EQ(t.states(4 * s + 2), node.velocity.x());
      ASSERT_DOUBLE_EQ(t.states(4 * s + 3), node.velocity.y());
      const Eigen::Vector2d& f = mdp.actions()[GreedyNodeAction(mdp, *values_, kept[k])];
      ASSERT_EQ(t.actions(2 * s), f.x());
      ASSERT_EQ(t.actions(2 * s + 1), f.y());
    }
  }
  // One trajectory per y row that has a free node (the rows along the edges have none).
  std::vector<int> rows;
  for (uint32_t i : kept) {
    const int row = g.Coordinates(i)[1];
    if (rows.empty() || rows.back() != row) rows.push_back(row);
  }
  EXPECT_EQ(file->trajectories_size(), static_cast<int>(rows.size()));
  EXPECT_LT(rows.size(), static_cast<size_t>(g.ny()));
  records::Library named = lib;
  EXPECT_TRUE(storage::ValidateLibrary(named).ok());
}

TEST_F(DpLibraryTest, PolicyLibraryAnswersAGridNodeWithItsAction) {
  const MazeMdp& mdp = *mdp_;
  std::vector<uint8_t> actions(mdp.num_states());
  for (uint32_t i = 0; i < actions.size(); ++i) {
    actions[i] = static_cast<uint8_t>(GreedyNodeAction(mdp, *values_, i));
  }
  auto file = MakeDpLibrary(mdp, actions);
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  auto policy = core::PolicyLibrary::Build(*file);
  ASSERT_TRUE(policy.ok()) << policy.status().ToString();
  EXPECT_EQ((*policy)->pairs(), Pairs(*file));
  const ValueGrid& g = mdp.grid();
  int checked = 0;
  for (uint32_t i = 0; i < g.size(); i += 7) {
    const MazeState s = g.StateOf(i);
    if (!IsFreeNode(mdp.layout(), s)) continue;
    // A little off the node, well inside its cell: still that node's answer.
    const std::array<double, 4> q = {s.position.x() + 0.0004, s.position.y() - 0.0003,
                                     s.velocity.x() + 0.002, s.velocity.y() - 0.001};
    core::PolicyAnswer a;
    ASSERT_TRUE((*policy)->Query(q, &a).ok());
    const Eigen::Vector2d& f = mdp.actions()[actions[i]];
    ASSERT_EQ(a.action_dim, 2u);
    EXPECT_EQ(a.action[0], f.x()) << "node " << i;
    EXPECT_EQ(a.action[1], f.y()) << "node " << i;
    EXPECT_NEAR(a.distance, 0.0, 0.1);
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

TEST_F(DpLibraryTest, GreedyGridPolicySolvesTheMazeAsTheLibraryWouldServeIt) {
  // The nearest-node policy of the library is GridPolicy on the greedy actions.
  const MazeMdp& mdp = *mdp_;
  std::vector<uint8_t> actions(mdp.num_states());
  for (uint32_t i = 0; i < actions.size(); ++i) {
    actions[i] = static_cast<uint8_t>(GreedyNodeAction(mdp, *values_, i));
  }
  EXPECT_TRUE(RunTrial(mdp, GridPolicy(mdp, actions)).value().solved);
}

TEST_F(DpLibraryTest, LongRowsAreCutAndUnreachableNodesLeftOut) {
  const MazeMdp& mdp = *mdp_;
  DpLibraryOptions o;
  o.max_segments = 100;
  auto cut = MakeDpLibraryFromValues(mdp, *values_, o);
  ASSERT_TRUE(cut.ok());
  auto whole = MakeDpLibraryFromValues(mdp, *values_);
  ASSERT_TRUE(whole.ok());
  EXPECT_EQ(Pairs(*cut), Pairs(*whole));
  for (const records::Trajectory& t : cut->trajectories()) EXPECT_LE(t.states_size(), 400);
  EXPECT_GT(cut->trajectories_size(), whole->trajectories_size());

  // A wall across the corridor cuts its left end off the goal: no node left of it is kept,
  // unless unreachable nodes are asked for.
  Layout l = testing::Corridor(0.09, 0.024);
  l.walls.push_back({{0.03, 0.0}, {0.03, 0.024}, false});
  const MazeMdp blocked = MazeMdp::Create(l).value();
  const std::vector<float> zero(blocked.num_states(), 0.0f);
  auto reachable = MakeDpLibraryFromValues(blocked, zero);
  ASSERT_TRUE(reachable.ok());
  for (const records::Trajectory& t : reachable->trajectories()) {
    for (int s = 0; s < t.states_size(); s += 4) ASSERT_GT(t.states(s), 0.03);
  }
  o.skip_unreachable = false;
  o.max_segments = 100000;
  auto all = MakeDpLibraryFromValues(blocked, zero, o);
  ASSERT_TRUE(all.ok());
  EXPECT_GT(Pairs(*all), Pairs(*reachable));

  // A board whose every node is within contact distance of an edge keeps none.
  const MazeMdp narrow = MazeMdp::Create(testing::Corridor(0.09, 0.012)).value();
  EXPECT_EQ(MakeDpLibraryFromValues(narrow, std::vector<float>(narrow.num_states(), 0.0f))
                .status()
                .code(),
            StatusCode::kInvalidArgument);
}

TEST_F(DpLibraryTest, RejectsAPolicyOfTheWrongSize) {
  const MazeMdp& mdp = *mdp_;
  EXPECT_EQ(MakeDpLibrary(mdp, std::vector<uint8_t>(3, 0)).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(MakeDpLibraryFromValues(mdp, std::vector<float>(3, 0.0f)).status().code(),
            StatusCode::kInvalidArgument);
  std::vector<uint8_t> bad(mdp.num_states(), 0);
  const ValueGrid& g = mdp.grid();
  const uint32_t middle = g.Index(g.nx() / 2, g.ny() / 2, 0, 0);
  ASSERT_TRUE(IsFreeNode(mdp.layout(), g.StateOf(middle)));
  bad[middle] = 200;
  EXPECT_EQ(MakeDpLibrary(mdp, bad).status().code(), StatusCode::kInvalidArgument);
  DpLibraryOptions o;
  o.max_segments = 0;
  EXPECT_EQ(MakeDpLibrary(mdp, std::vector<uint8_t>(mdp.num_states(), 0), o).status().code(),
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace trajlib::maze::dp
