// Tests of the nearest-neighbour policy: exactness against a linear scan, discounts, penalties,
// appends beside concurrent queries, and every documented error.
#include "server/core/policy_library.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <random>
#include <thread>
#include <vector>

#include "idl/segment_id.h"

namespace trajlib::core {
namespace {

records::Library MakeInfo(records::Robot robot) {
  records::Library info;
  info.set_name(robot == records::ROBOT_MAZE ? "maze-lib" : "dog-lib");
  info.set_robot(robot);
  info.set_kind("trajectory");
  info.set_version(1);
  info.set_state_dim(StateDim(robot));
  info.set_action_dim(ActionDim(robot));
  *info.mutable_metric() = DefaultMetric(robot);
  return info;
}

// A random trajectory of n segments: maze-like magnitudes (positions ~0.3 m, speeds ~0.1 m/s).
records::Trajectory RandomTrajectory(std::mt19937_64& rng, uint64_t id,
                                     const records::Library& info, int n) {
  std::uniform_real_distribution<double> pos(0, 0.3), vel(-0.1, 0.1), act(-0.007, 0.007);
  records::Trajectory t;
  t.set_id(id);
  t.set_state_dim(info.state_dim());
  t.set_action_dim(info.action_dim());
  for (int i = 0; i < n; ++i) {
    for (uint32_t d = 0; d < info.state_dim(); ++d) {
      t.add_states(info.robot() == records::ROBOT_MAZE && d >= 2 ? vel(rng) : pos(rng));
    }
    for (uint32_t d = 0; d < info.action_dim(); ++d) t.add_actions(act(rng));
  }
  return t;
}

records::LibraryFile RandomLibrary(records::Robot robot, int trajectories, int per, uint64_t seed) {
  std::mt19937_64 rng(seed);
  records::LibraryFile file;
  *file.mutable_library() = MakeInfo(robot);
  for (int k = 1; k <= trajectories; ++k) {
    *file.add_trajectories() = RandomTrajectory(rng, k, file.library(), per);
  }
  return file;
}

std::vector<double> RandomState(std::mt19937_64& rng, records::Robot robot) {
  std::uniform_real_distribution<double> pos(-0.05, 0.35), vel(-0.15, 0.15);
  std::vector<double> s(StateDim(robot));
  for (size_t d = 0; d < s.size(); ++d) {
    s[d] = robot == records::ROBOT_MAZE && d >= 2 ? vel(rng) : pos(rng);
  }
  return s;
}

void ExpectSameAsLinear(const PolicyLibrary& lib, records::Robot robot, int queries,
                        uint64_t seed) {
  std::mt19937_64 rng(seed);
  for (int q = 0; q < queries; ++q) {
    const std::vector<double> s = RandomState(rng, robot);
    PolicyAnswer tree, linear;
    ASSERT_TRUE(lib.Query(s, &tree).ok());
    ASSERT_TRUE(lib.QueryLinear(s, &linear).ok());
    ASSERT_NEAR(tree.distance, linear.distance, 1e-9) << "query " << q;
    if (std::abs(tree.distance - linear.distance) < 1e-12) continue;
    EXPECT_EQ(tree.segment, linear.segment) << "query " << q;
  }
}

TEST(PolicyLibraryTest, MazeQueryEqualsLinearScan) {
  auto lib = PolicyLibrary::Build(RandomLibrary(records::ROBOT_MAZE, 50, 200, 1));
  ASSERT_TRUE(lib.ok()) << lib.status().ToString();
  EXPECT_EQ((*lib)->pairs(), 10000u);
  EXPECT_EQ((*lib)->trajectories(), 50u);
  ExpectSameAsLinear(**lib, records::ROBOT_MAZE, 2000, 2);
}

TEST(PolicyLibraryTest, DogQueryEqualsLinearScanUnderFootMetric) {
  auto lib = PolicyLibrary::Build(RandomLibrary(records::ROBOT_DOG, 20, 100, 3));
  ASSERT_TRUE(lib.ok()) << lib.status().ToString();
  ExpectSameAsLinear(**lib, records::ROBOT_DOG, 1000, 4);
}

TEST(PolicyLibraryTest, AnswerCarriesActionSegmentAndDistance) {
  records::LibraryFile file;
  *file.mutable_library() = MakeInfo(records::ROBOT_MAZE);
  records::Trajectory* t = file.add_trajectories();
  t->set_id(7);
  t->set_state_dim(4);
  t->set_action_dim(2);
  for (double v : {0.0, 0.0, 0.0, 0.0, 0.1, 0.1, 0.0, 0.0}) t->add_states(v);
  for (double v : {0.001, 0.002, -0.003, -0.004}) t->add_actions(v);
  auto lib = PolicyLibrary::Build(file);
  ASSERT_TRUE(lib.ok());
  PolicyAnswer a;
  const std::vector<double> q = {0.09, 0.1, 0.0, 0.0};
  ASSERT_TRUE((*lib)->Query(q, &a).ok());
  EXPECT_EQ(a.segment, SegmentId(7, 1));
  EXPECT_EQ(SegmentTrajectory(a.segment), 7u);
  EXPECT_EQ(SegmentIndex(a.segment), 1u);
  EXPECT_EQ(a.action_dim, 2u);
  EXPECT_DOUBLE_EQ(a.action[0], -0.003);
  EXPECT_DOUBLE_EQ(a.action[1], -0.004);
  EXPECT_NEAR(a.distance, 1.0, 1e-9);  // 1 cm x 100
}

TEST(PolicyLibraryTest, DiscountAndPenaltyPushASegmentAway) {
  records::LibraryFile file;
  *file.mutable_library() = MakeInfo(records::ROBOT_MAZE);
  records::Trajectory* t = file.add_trajectories();
  t->set_id(1);
  t->set_state_dim(4);
  t->set_action_dim(2);
  // Two segments 1 cm and 1.5 cm from the query.
  for (double v : {0.01, 0.0, 0.0, 0.0, -0.015, 0.0, 0.0, 0.0}) t->add_states(v);
  for (double v : {1.0, 0.0, 2.0, 0.0}) t->add_actions(v);
  auto built = PolicyLibrary::Build(file);
  ASSERT_TRUE(built.ok());
  PolicyLibrary& lib = **built;
  const std::vector<double> q = {0, 0, 0, 0};
  PolicyAnswer a;
  ASSERT_TRUE(lib.Query(q, &a).ok());
  EXPECT_EQ(a.segment, SegmentId(1, 0));
  // Discount 1: the near segment's distance doubles to 2 > 1.5.
  const SegmentFactors d[] = {{SegmentId(1, 0), 1.0, 0.0}};
  ASSERT_TRUE(lib.SetSegments(d, 2).ok());
  ASSERT_TRUE(lib.Query(q, &a).ok());
  EXPECT_EQ(a.segment, SegmentId(1, 1));
  EXPECT_NEAR(a.distance, 1.5, 1e-9);
  EXPECT_EQ(lib.version(), 2u);
  // A penalty on the far one brings the near one back (2 < 1.5 + 1).
  const SegmentFactors p[] = {{SegmentId(1, 1), 0.0, 1.0}};
  ASSERT_TRUE(lib.SetSegments(p, 3).ok());
  ASSERT_TRUE(lib.Query(q, &a).ok());
  EXPECT_EQ(a.segment, SegmentId(1, 0));
  EXPECT_NEAR(a.distance, 2.0, 1e-9);
  auto f = lib.GetSegment(SegmentId(1, 1));
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->penalty, 1.0);
}

TEST(PolicyLibraryTest, DiscountedLibraryStillEqualsLinearScan) {
  auto built = PolicyLibrary::Build(RandomLibrary(records::ROBOT_MAZE, 30, 100, 5));
  ASSERT_TRUE(built.ok());
  std::mt19937_64 rng(6);
  std::uniform_int_distribution<int> traj(1, 30), idx(0, 99);
  std::uniform_real_distribution<double> amount(0, 3);
  std::vector<SegmentFactors> changes;
  for (int i = 0; i < 600; ++i) {
    changes.push_back({SegmentId(traj(rng), idx(rng)), amount(rng), amount(rng) * 0.3});
  }
  ASSERT_TRUE((*built)->SetSegments(changes, 2).ok());
  ExpectSameAsLinear(**built, records::ROBOT_MAZE, 2000, 7);
}

TEST(PolicyLibraryTest, AppendKeepsAnswersExactAcrossMerges) {
  PolicyLibraryOptions opts;
  opts.min_merge = 500;  // force several delta merges
  auto built = PolicyLibrary::Build(RandomLibrary(records::ROBOT_MAZE, 10, 100, 8), opts);
  ASSERT_TRUE(built.ok());
  PolicyLibrary& lib = **built;
  std::mt19937_64 rng(9);
  for (int k = 11; k <= 60; ++k) {
    ASSERT_TRUE(lib.Append({RandomTrajectory(rng, k, lib.info(), 50)}, k).ok());
  }
  EXPECT_EQ(lib.pairs(), 1000u + 50u * 50u);
  EXPECT_EQ(lib.trajectories(), 60u);
  EXPECT_EQ(lib.version(), 60u);
  ExpectSameAsLinear(lib, records::ROBOT_MAZE, 1000, 10);
  // Factors of appended segments can be set too, and survive the next merge.
  const SegmentFactors d[] = {{SegmentId(60, 3), 2.5, 0.5}};
  ASSERT_TRUE(lib.SetSegments(d, 61).ok());
  for (int k = 61; k <= 80; ++k)
    ASSERT_TRUE(lib.Append({RandomTrajectory(rng, k, lib.info(), 50)}, k).ok());
  auto f = lib.GetSegment(SegmentId(60, 3));
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->discount, 2.5);
  EXPECT_EQ(f->penalty, 0.5);
}

TEST(PolicyLibraryTest, QueriesRunWhileTrajectoriesAreAppended) {
  PolicyLibraryOptions opts;
  opts.min_merge = 1000;
  auto built = PolicyLibrary::Build(RandomLibrary(records::ROBOT_MAZE, 20, 100, 11), opts);
  ASSERT_TRUE(built.ok());
  PolicyLibrary& lib = **built;
  std::atomic<bool> done{false};
  std::atomic<long> bad{0}, answered{0};
  std::thread reader([&] {
    std::mt19937_64 rng(12);
    while (!done.load()) {
      const std::vector<double> s = RandomState(rng, records::ROBOT_MAZE);
      PolicyAnswer a;
      if (!lib.Query(s, &a).ok() || !std::isfinite(a.distance)) ++bad;
      ++answered;
    }
  });
  std::mt19937_64 rng(13);
  for (int k = 21; k <= 120; ++k) {
    ASSERT_TRUE(lib.Append({RandomTrajectory(rng, k, lib.info(), 40)}, k).ok());
  }
  done = true;
  reader.join();
  EXPECT_EQ(bad.load(), 0);
  EXPECT_GT(answered.load(), 0);
  EXPECT_EQ(lib.pairs(), 2000u + 100u * 40u);
}

TEST(PolicyLibraryTest, DocumentedErrors) {
  auto built = PolicyLibrary::Build(RandomLibrary(records::ROBOT_MAZE, 2, 10, 14));
  ASSERT_TRUE(built.ok());
  PolicyLibrary& lib = **built;
  PolicyAnswer a;
  EXPECT_EQ(lib.Query(std::vector<double>{0, 0, 0}, &a).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(lib.Query(std::vector<double>{0, NAN, 0, 0}, &a).message(), "state[1] is NaN");
  EXPECT_EQ(lib.Query(std::vector<double>{0, 0, INFINITY, 0}, &a).message(),
            "state[2] is infinite");
  const SegmentFactors missing[] = {{SegmentId(99, 0), 1, 0}};
  EXPECT_EQ(lib.SetSegments(missing, 2).code(), StatusCode::kNotFound);
  const SegmentFactors negative[] = {{SegmentId(1, 0), -1, 0}};
  EXPECT_EQ(lib.SetSegments(negative, 2).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(lib.version(), 1u);  // nothing applied
  EXPECT_EQ(lib.GetSegment(SegmentId(1, 10)).status().code(), StatusCode::kNotFound);
  std::mt19937_64 rng(15);
  records::Trajectory wrong = RandomTrajectory(rng, 3, lib.info(), 5);
  wrong.set_state_dim(12);
  EXPECT_EQ(lib.Append({wrong}, 2).code(), StatusCode::kInvalidArgument);
  records::Trajectory old_id = RandomTrajectory(rng, 1, lib.info(), 5);
  EXPECT_EQ(lib.Append({old_id}, 2).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(lib.pairs(), 20u);

  records::LibraryFile empty;
  *empty.mutable_library() = MakeInfo(records::ROBOT_MAZE);
  auto e = PolicyLibrary::Build(empty);
  ASSERT_TRUE(e.ok());
  EXPECT_EQ((*e)->Query(std::vector<double>{0, 0, 0, 0}, &a).code(),
            StatusCode::kFailedPrecondition);

  records::LibraryFile partial = RandomLibrary(records::ROBOT_MAZE, 1, 3, 16);
  partial.mutable_trajectories(0)->add_states(1.0);
  EXPECT_EQ(PolicyLibrary::Build(partial).status().code(), StatusCode::kInvalidArgument);
}

// Finite numbers too large for the metric (positions are weighted x100) are errors that say so,
// never an internal error, a NaN or an infinite distance.
TEST(PolicyLibraryTest, NumbersTooLargeForTheMetricAreInvalid) {
  auto built = PolicyLibrary::Build(RandomLibrary(records::ROBOT_MAZE, 2, 10, 14));
  ASSERT_TRUE(built.ok());
  PolicyAnswer a;
  // Scaled, the coordinate overflows.
  Status s = (*built)->Query(std::vector<double>{1e307, 0, 0, 0}, &a);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
  EXPECT_EQ(s.message(), "state[0] is too large for library 'maze-lib''s metric");
  // Scaled it is finite, but its squared distance to every segment overflows.
  s = (*built)->Query(std::vector<double>{1e160, 0, 0, 0}, &a);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
  EXPECT_NE(s.message().find("too far"), std::string::npos) << s.message();
  EXPECT_EQ((*built)->QueryLinear(std::vector<double>{1e160, 0, 0, 0}, &a).code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ((*built)
                ->SegmentDistance(std::vector<double>{1e307, 0, 0, 0}, SegmentId(1, 0))
                .status()
                .code(),
            StatusCode::kInvalidArgument);
  // 1e150 still answers.
  EXPECT_TRUE((*built)->Query(std::vector<double>{1e150, 0, 0, 0}, &a).ok());

  // A stored state that overflows the metric is refused when the library is built or appended.
  records::LibraryFile huge = RandomLibrary(records::ROBOT_MAZE, 1, 3, 17);
  huge.mutable_trajectories(0)->set_states(4, 1e307);
  EXPECT_EQ(PolicyLibrary::Build(huge).status().code(), StatusCode::kInvalidArgument);
  std::mt19937_64 rng(18);
  records::Trajectory more = RandomTrajectory(rng, 3, (*built)->info(), 2);
  more.set_states(1, 1e307);
  EXPECT_EQ((*built)->Append({more}, 2).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ((*built)->pairs(), 20u);
}

}  // namespace
}  // namespace trajlib::core

namespace trajlib::core {
namespace {

// Thesis 3.4.2's second-best step: the closest segment other than the excluded one, by the sum
// of the four foot distances, computed here by brute force.
TEST(PolicyLibraryTest, QueryExcludingGivesTheSecondBestByTheSumOfFootDistances) {
  const records::LibraryFile file = RandomLibrary(records::ROBOT_DOG, 5, 40, 11);
  auto lib = PolicyLibrary::Build(file);
  ASSERT_TRUE(lib.ok());
  std::mt19937_64 rng(12);
  for (int q = 0; q < 200; ++q) {
    const std::vector<double> s = RandomState(rng, records::ROBOT_DOG);
    PolicyAnswer best;
    ASSERT_TRUE((*lib)->Query(s, &best).ok());
    double want = std::numeric_limits<double>::infinity();
    uint64_t want_id = 0;
    for (const records::Trajectory& t : file.trajectories()) {
      for (int i = 0; i < t.states_size() / 12; ++i) {
        const uint64_t id = SegmentId(t.id(), static_cast<uint32_t>(i));
        if (id == best.segment) continue;
        double d = 0;
        for (int f = 0; f < 4; ++f) {
          double sq = 0;
          for (int k = 0; k < 3; ++k) {
            const double e = t.states(i * 12 + 3 * f + k) - s[3 * f + k];
            sq += e * e;
          }
          d += std::sqrt(sq);
        }
        if (d < want) want = d, want_id = id;
      }
    }
    PolicyAnswer second;
    ASSERT_TRUE((*lib)->QueryExcluding(s, best.segment, &second).ok());
    EXPECT_NEAR(second.distance, want, 1e-12);
    EXPECT_EQ(second.segment, want_id);
    EXPECT_GE(second.distance, best.distance);
    auto d = (*lib)->SegmentDistance(s, best.segment);
    ASSERT_TRUE(d.ok());
    EXPECT_NEAR(*d, best.distance, 1e-12);
  }
}

TEST(PolicyLibraryTest, QueryExcludingTheOnlySegmentIsAFailedPrecondition) {
  records::LibraryFile file;
  *file.mutable_library() = MakeInfo(records::ROBOT_DOG);
  records::Trajectory* t = file.add_trajectories();
  t->set_id(1);
  t->set_state_dim(12);
  t->set_action_dim(4);
  for (int d = 0; d < 12; ++d) t->add_states(0.1 * d);
  for (int d = 0; d < 4; ++d) t->add_actions(0.0);
  auto lib = PolicyLibrary::Build(file);
  ASSERT_TRUE(lib.ok());
  const std::vector<double> s(12, 0.0);
  PolicyAnswer a;
  EXPECT_EQ((*lib)->QueryExcluding(s, SegmentId(1, 0), &a).code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ((*lib)->SegmentDistance(s, SegmentId(2, 0)).status().code(), StatusCode::kNotFound);
  EXPECT_EQ((*lib)->SegmentDistance(std::vector<double>(3, 0.0), SegmentId(1, 0)).status().code(),
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace trajlib::core

namespace trajlib::core {
namespace {

// A step in place leaves the stance as it was: the segment before it and the one after it hold
// the same state. The later one answers, so the library skips the step in place (3.4.3).
TEST(PolicyLibraryTest, OfEquallyCloseSegmentsTheLaterAnswers) {
  records::LibraryFile file;
  *file.mutable_library() = MakeInfo(records::ROBOT_DOG);
  for (uint64_t id : {1, 2}) {
    records::Trajectory* t = file.add_trajectories();
    t->set_id(id);
    t->set_state_dim(12);
    t->set_action_dim(4);
    for (int i = 0; i < 3; ++i) {
      // Segments 0 and 1 share their state; segment 2 is elsewhere.
      for (int d = 0; d < 12; ++d) t->add_states(i == 2 ? 1.0 + d : 0.01 * d + 0.001 * id);
      for (int d = 0; d < 4; ++d) t->add_actions(static_cast<double>(i));
    }
  }
  auto lib = PolicyLibrary::Build(file);
  ASSERT_TRUE(lib.ok());
  std::vector<double> s(12);
  for (int d = 0; d < 12; ++d) s[d] = 0.01 * d + 0.001;  // exactly trajectory 1's states 0, 1
  PolicyAnswer tree, linear, excluding;
  ASSERT_TRUE((*lib)->Query(s, &tree).ok());
  ASSERT_TRUE((*lib)->QueryLinear(s, &linear).ok());
  EXPECT_EQ(tree.segment, SegmentId(1, 1));
  EXPECT_EQ(linear.segment, SegmentId(1, 1));
  EXPECT_EQ(tree.distance, 0.0);
  ASSERT_TRUE((*lib)->QueryExcluding(s, SegmentId(1, 1), &excluding).ok());
  EXPECT_EQ(excluding.segment, SegmentId(1, 0));
}

// The same, at a distance whose square root squares back one ulp low (sqrt(3)^2 <
// 3): the tree's bound must still let the tie through, within a block and from the base block
// to a later block of appended trajectories.
TEST(PolicyLibraryTest, OfEquallyCloseSegmentsTheLaterAnswersAlsoAtADistance) {
  auto stance = [](records::Trajectory* t, double offset) {
    t->set_state_dim(12);
    t->set_action_dim(4);
    for (int i = 0; i < 2; ++i) {
      for (int d = 0; d < 12; ++d) t->add_states(0.01 * d + offset);
      for (int d = 0; d < 4; ++d) t->add_actions(static_cast<double>(i));
    }
  };
  records::LibraryFile file;
  *file.mutable_library() = MakeInfo(records::ROBOT_DOG);
  records::Trajectory* first = file.add_trajectories();
  first->set_id(1);
  stance(first, 0.0);
  auto lib = PolicyLibrary::Build(file);
  ASSERT_TRUE(lib.ok());
  std::vector<double> s(12);
  for (int d = 0; d < 12; ++d) s[d] = 0.01 * d;
  for (int d = 0; d < 3; ++d) s[d] += 1.0;  // FL moved by (1, 1, 1): distance sqrt(3)
  PolicyAnswer tree, linear;
  ASSERT_TRUE((*lib)->Query(s, &tree).ok());
  ASSERT_TRUE((*lib)->QueryLinear(s, &linear).ok());
  EXPECT_EQ(linear.segment, SegmentId(1, 1));
  EXPECT_EQ(tree.segment, linear.segment);
  EXPECT_EQ(tree.distance, linear.distance);
  // A later trajectory standing the same: it answers, from its own block.
  records::Trajectory later;
  later.set_id(2);
  stance(&later, 0.0);
  ASSERT_TRUE((*lib)->Append({later}, 2).ok());
  ASSERT_TRUE((*lib)->Query(s, &tree).ok());
  ASSERT_TRUE((*lib)->QueryLinear(s, &linear).ok());
  EXPECT_EQ(linear.segment, SegmentId(2, 1));
  EXPECT_EQ(tree.segment, linear.segment);
}

}  // namespace
}  // namespace trajlib::core
