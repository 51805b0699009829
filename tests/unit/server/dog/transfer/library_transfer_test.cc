// Tests of library transfer: behaviours and planner steps moved onto a shifted copy of their
// terrain, with their origins; cancellation; refusals; Algorithm 2's several matches of a step
// and its modified steps, their joint angles and origins.
#include "server/dog/transfer/library_transfer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/recording.h"
#include "drivers/dog/segmentation.h"
#include "drivers/dog/step_record.h"
#include "tests/support/dog_placed_steps.h"
#include "tests/support/dog_recordings.h"
#include "tests/support/dog_terrains.h"

namespace trajlib::dog::transfer {
namespace {

using testing::Append;
using testing::kAllDown;
using testing::Lifted;

// Two demonstrated steps (FL, then HR lifted and put down) of a dog standing at x ≈ 0.7 on the
// rocks, as one trajectory with id 5.
records::Trajectory Behaviours() {
  std::vector<std::array<bool, kNumLegs>> c;
  Append(&c, 20, kAllDown);
  Append(&c, 20, Lifted(kFL));
  Append(&c, 20, kAllDown);
  Append(&c, 20, Lifted(kHR));
  Append(&c, 20, kAllDown);
  Recording r = testing::StandingRecording(c);
  for (RecordingRow& row : r.rows) row.trunk_position.x() += 0.7;
  const Segmentation seg = Segment(r, "demo.csv").value();
  EXPECT_EQ(seg.steps.size(), 2u);
  records::Trajectory t = BehaviourTrajectory(seg.steps, "demo", "");
  t.set_id(5);
  return t;
}

// One planner step (FL forward by 6 cm) from a rectangle stance around (0.9, 0.05), id 8.
records::Trajectory PlannerStep(const Heightmap& terrain) {
  Stance s;
  const Eigen::Vector2d offsets[4] = {{0.1, 0.07}, {0.1, -0.07}, {-0.1, 0.07}, {-0.1, -0.07}};
  for (Leg leg : kAllLegs) {
    const Eigen::Vector2d p = Eigen::Vector2d(0.9, 0.05) + offsets[leg];
    s.set_foot(leg, Eigen::Vector3d(p.x(), p.y(), terrain.Height(p) + kFootRadius));
  }
  Step step{kFL, s.foot(kFL), s.foot(kFL) + Eigen::Vector3d(0.06, 0, 0)};
  records::Trajectory t = StepsToTrajectory(s, {step}, records::ORIGIN_PLANNER, "planner");
  t.set_id(8);
  return t;
}

TEST(LibraryTransferTest, StepsMoveOntoTheShiftedTerrainWithTheirOrigins) {
  const Heightmap source = testing::RocksCourse(3);
  const Eigen::Vector2d shift(0.15, 0.05);
  const Heightmap target = testing::MovedTerrain(source, 0, shift);
  const PcaBasis basis = PcaBasis::Fit(FeaturesOnGrid(source, 0.03), 0.95).value();
  const std::vector<records::Trajectory> demo = {Behaviours()};
  const std::vector<records::Trajectory> plan = {PlannerStep(source)};
  const std::vector<TransferSource> sources = {{"demos", "rocks-3", &source, &demo},
                                               {"plans", "rocks-3", &source, &plan}};
  TransferOptions options;
  std::vector<size_t> progress;
  options.progress = [&](size_t done, size_t total) {
    EXPECT_EQ(total, 3u);
    progress.push_back(done);
    return true;
  };
  const StatusOr<TransferResult> r = TransferLibraries(sources, target, "moved", basis, options);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->source_steps, 3u);
  // Once the tables are built, then after the one batch of three.
  EXPECT_EQ(progress, (std::vector<size_t>{0, 3}));
  ASSERT_EQ(r->trajectories.size(), 3u) << "discarded " << r->discarded;
  const Eigen::Vector3d shift3(shift.x(), shift.y(), 0);

  const std::vector<BehaviourStep> original = TrajectoryBehaviours(demo[0]).value();
  for (int i = 0; i < 2; ++i) {
    const records::Trajectory& t = r->trajectories[static_cast<size_t>(i)];
    EXPECT_EQ(t.origin(), records::ORIGIN_TRANSFER);
    ASSERT_EQ(t.transfers_size(), 1);
    EXPECT_EQ(t.transfers(0).library(), "demos");
    EXPECT_EQ(t.transfers(0).trajectory(), 5u);
    EXPECT_EQ(t.transfers(0).step(), static_cast<uint32_t>(i));
    EXPECT_EQ(t.transfers(0).source_terrain(), "rocks-3");
    const StatusOr<std::vector<BehaviourStep>> moved = TrajectoryBehaviours(t);
    ASSERT_TRUE(moved.ok()) << moved.status().ToString();
    ASSERT_EQ(moved->size(), 1u);
    const BehaviourStep& m = moved->front();
    const BehaviourStep& o = original[static_cast<size_t>(i)];
    EXPECT_EQ(m.terrain, "moved");
    EXPECT_LT(
        (m.start.feet - MoveStance(o.start, Eigen::Isometry3d(Eigen::Translation3d(shift3))).feet)
            .norm(),
        0.02);
    ASSERT_EQ(m.rows.size(), o.rows.size());
    EXPECT_LT((m.rows.back().trunk_position - o.rows.back().trunk_position - shift3).norm(), 0.01);
    EXPECT_EQ(m.rows.back().q, o.rows.back().q);  // the motion itself is kept
  }
  const records::Trajectory& p = r->trajectories[2];
  EXPECT_EQ(p.transfers(0).library(), "plans");
  EXPECT_EQ(p.transfers(0).trajectory(), 8u);
  const StatusOr<StoredSteps> steps = TrajectorySteps(p);
  ASSERT_TRUE(steps.ok()) << steps.status().ToString();
  const StoredSteps before = TrajectorySteps(plan[0]).value();
  EXPECT_LT((steps->steps[0].to - before.steps[0].to - shift3).norm(), 0.01);
  EXPECT_NEAR(p.transfers(0).x(), 0.9 + shift.x(), 0.01);
  EXPECT_NEAR(p.transfers(0).y(), 0.05 + shift.y(), 0.01);
}

TEST(LibraryTransferTest, TheResultDoesNotDependOnTheThreads) {
  const Heightmap source = testing::RocksCourse(3);
  const Heightmap target = testing::MovedTerrain(source, 0.2, Eigen::Vector2d(0.1, 0));
  const PcaBasis basis = PcaBasis::Fit(FeaturesOnGrid(source, 0.05), 0.95).value();
  const std::vector<records::Trajectory> demo = {Behaviours()};
  const std::vector<records::Trajectory> plan = {PlannerStep(source)};
  const std::vector<TransferSource> sources = {{"demos", "rocks-3", &source, &demo},
                                               {"plans", "rocks-3", &source, &plan}};
  TransferOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const TransferResult a = TransferLibraries(sources, target, "t", basis, one).value();
  const TransferResult b = TransferLibraries(sources, target, "t", basis, two).value();
  ASSERT_EQ(a.trajectories.size(), b.trajectories.size());
  for (size_t i = 0; i < a.trajectories.size(); ++i) {
    EXPECT_EQ(a.trajectories[i].SerializeAsString(), b.trajectories[i].SerializeAsString()) << i;
  }
  EXPECT_EQ(a.best_errors, b.best_errors);
}

TEST(LibraryTransferTest, ACancelledTransferReturnsNothing) {
  const Heightmap source = testing::RocksCourse(3);
  const PcaBasis basis = PcaBasis::Fit(FeaturesOnGrid(source, 0.05), 0.95).value();
  const std::vector<records::Trajectory> demo = {Behaviours()};
  TransferOptions options;
  options.progress = [](size_t done, size_t) { return done < 1; };  // cancels after matching
  const StatusOr<TransferResult> r =
      TransferLibraries({{"demos", "rocks-3", &source, &demo}}, source, "same", basis, options);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->cancelled);
  EXPECT_TRUE(r->trajectories.empty());
}

TEST(LibraryTransferTest, RefusesAMalformedTrajectoryNamingIt) {
  const Heightmap source = testing::RocksCourse(3);
  const PcaBasis basis = PcaBasis::Fit(FeaturesOnGrid(source, 0.05), 0.95).value();
  records::Trajectory bad = Behaviours();
  bad.set_state_dim(4);
  const std::vector<records::Trajectory> demo = {bad};
  const StatusOr<TransferResult> r =
      TransferLibraries({{"demos", "rocks-3", &source, &demo}}, source, "same", basis, {});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("library 'demos' trajectory 5"), std::string::npos)
      << r.status().ToString();
  EXPECT_FALSE(
      TransferLibraries({{"demos", "rocks-3", nullptr, &demo}}, source, "x", basis, {}).ok());
}

// Flat ground `length` m along x from 0 and 0.4 m across, at 5 mm.
Heightmap Board(double length) {
  return Heightmap(0, -0.2, 0.005, static_cast<int>(std::lround(length / 0.005)) + 1, 81);
}

// A 0.2 m deep trench across the board, from x0 to x0 + 0.08.
void AddTrench(Heightmap* terrain, double x0) {
  testing::AddBlock(terrain, x0, -1, x0 + 0.08, 1, -0.2);
}

TEST(LibraryTransferTest, Algorithm2MatchesAGapStepAtBothGaps) {
  // A step standing before a trench; the target has that trench and a second one 0.8 m on.
  Heightmap source = Board(1.2);
  AddTrench(&source, 0.66);
  const BehaviourStep step = testing::StandingStep(source, 0.5, 0, 0, kFL);
  records::Trajectory demo = BehaviourTrajectory({step}, "gap", "");
  demo.set_id(3);
  const std::vector<records::Trajectory> demos = {demo};
  Heightmap target = Board(2.0);
  AddTrench(&target, 0.66);
  AddTrench(&target, 1.46);
  const PcaBasis basis = PcaBasis::Fit(FeaturesOnGrid(source, 0.02), 0.99).value();
  const std::vector<TransferSource> sources = {{"gaps", "one-gap", &source, &demos}};
  TransferOptions one;
  one.match.yaw_range = 0.1;
  const TransferResult a = TransferLibraries(sources, target, "two-gaps", basis, one).value();
  ASSERT_EQ(a.trajectories.size(), 1u);
  EXPECT_EQ(a.trajectories[0].transfers(0).algorithm(), 0u);  // Algorithm 1's record as before

  TransferOptions two = one;
  two.algorithm = 2;
  two.algorithm2.sampling = one.match;
  two.algorithm2.components = std::min(8, basis.components());
  const TransferResult b = TransferLibraries(sources, target, "two-gaps", basis, two).value();
  ASSERT_GE(b.trajectories.size(), 2u);
  EXPECT_EQ(b.source_steps, 1u);
  EXPECT_EQ(b.discarded, 0u);
  EXPECT_EQ(b.modified, 0u);
  const double x = a.trajectories[0].transfers(0).x();
  int at_first = 0, at_second = 0;
  for (std::size_t k = 0; k < b.trajectories.size(); ++k) {
    const records::TransferOrigin& o = b.trajectories[k].transfers(0);
    EXPECT_EQ(o.algorithm(), 2u);
    EXPECT_EQ(o.match(), k);
    EXPECT_EQ(o.library(), "gaps");
    EXPECT_EQ(o.trajectory(), 3u);
    EXPECT_EQ(o.step(), 0u);
    EXPECT_LT(o.foot_error(), 0.01);
    EXPECT_GE(o.clearance_margin(), -0.01);
    EXPECT_FALSE(o.modified());
    EXPECT_EQ(o.deltas_size(), 0);
    at_first += std::abs(o.x() - x) < 0.02 ? 1 : 0;
    at_second += std::abs(o.x() - x - 0.8) < 0.02 ? 1 : 0;
    // The step's own motion is kept: a rigid move.
    const BehaviourStep moved = TrajectoryBehaviours(b.trajectories[k]).value().front();
    EXPECT_EQ(moved.rows.back().q, step.rows.back().q);
  }
  EXPECT_GE(at_first, 1);
  EXPECT_GE(at_second, 1);
  EXPECT_EQ(at_first + at_second, static_cast<int>(b.trajectories.size()));

  two.algorithm = 3;
  const StatusOr<TransferResult> bad = TransferLibraries(sources, target, "x", basis, two);
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument) << bad.status().ToString();
}

TEST(LibraryTransferTest, Algorithm2ChainsOnlyWhereNoMatchFollowsOn) {
  // Two demonstrated steps recorded one after the other (the second starts where the first
  // ends) onto their rocks turned by 15° and shifted. (Algorithm2MatchTest has the chained
  // pose's check; exp-transfer --cases gap-rotated the chains a turned trench needs.)
  const Heightmap source = testing::RocksCourse(3);
  const Heightmap target =
      testing::MovedTerrain(source, 15 * std::numbers::pi / 180, Eigen::Vector2d(0.1, 0.05));
  const PcaBasis basis = PcaBasis::Fit(FeaturesOnGrid(source, 0.03), 0.95).value();
  const std::vector<records::Trajectory> demo = {Behaviours()};
  const std::vector<TransferSource> sources = {{"demos", "rocks-3", &source, &demo}};
  TransferOptions options;
  options.algorithm = 2;
  options.algorithm2.sampling = options.match;
  options.algorithm2.sampling.yaw_range = 0.3;  // the turn and a little: a shorter test
  options.algorithm2.max_matches = 2;
  const TransferResult chained = TransferLibraries(sources, target, "t", basis, options).value();
  options.algorithm2.chain = false;
  const TransferResult alone = TransferLibraries(sources, target, "t", basis, options).value();
  EXPECT_EQ(alone.chained, 0u);
  for (const records::Trajectory& t : alone.trajectories) EXPECT_FALSE(t.transfers(0).chained());
  EXPECT_EQ(chained.trajectories.size(), alone.trajectories.size() + chained.chained);
  // Here each step's first match lies at its true place, so the first matches already follow
  // on and nothing is chained: a chained copy of a match that is there is not added.
  EXPECT_EQ(chained.chained, 0u);

  // The first match of each step, and every chained match, has a match of its neighbour that
  // follows on from it: the second step's start at the first's end (the same motion moved both).
  struct Placed {
    BehaviourStep step;
    bool seed = false;  // a first match or a chained one
  };
  std::vector<Placed> first, second;
  std::size_t marked = 0;
  for (const records::Trajectory& t : chained.trajectories) {
    const records::TransferOrigin& o = t.transfers(0);
    const Placed p{TrajectoryBehaviours(t).value().front(), o.match() == 0 || o.chained()};
    (o.step() == 0 ? first : second).push_back(p);
    marked += o.chained() ? 1 : 0;
  }
  EXPECT_EQ(marked, chained.chained);
  ASSERT_FALSE(first.empty());
  ASSERT_FALSE(second.empty());
  auto follows = [](const Stance& at, const std::vector<Placed>& steps, bool starts) {
    for (const Placed& s : steps) {
      double apart = 0;
      for (Leg leg : kAllLegs) {
        apart += ((starts ? s.step.start : s.step.end).foot_xy(leg) - at.foot_xy(leg)).norm();
      }
      // Within what chain_follow and chain_follow_yaw leave (about 1.7 cm a foot).
      if (apart < 0.07) return true;
    }
    return false;
  };
  for (const Placed& a : first) {
    if (a.seed) {
      EXPECT_TRUE(follows(a.step.end, second, true));
    }
  }
  for (const Placed& b : second) {
    if (b.seed) {
      EXPECT_TRUE(follows(b.step.start, first, false));
    }
  }
}

TEST(LibraryTransferTest, Algorithm2StoresAModifiedStepWithItsFeetAtTheShiftedHeights) {
  // HR stood on a 2 cm pad; the target is flat: only a modified step matches, HR 2 cm lower.
  Heightmap source = Board(1.0);
  const BehaviourStep probe = testing::StandingStep(source, 0.5, 0, 0, kFL);
  const Eigen::Vector2d hr = probe.start.foot_xy(kHR);
  testing::AddSquare(&source, hr.x(), hr.y(), 0.04, 0.02);
  const BehaviourStep step = testing::StandingStep(source, 0.5, 0, 0, kFL);
  const std::vector<records::Trajectory> demos = {BehaviourTrajectory({step}, "pad", "")};
  const Heightmap target = Board(1.0);
  const PcaBasis basis = PcaBasis::Fit(FeaturesOnGrid(source, 0.02), 0.99).value();
  const std::vector<TransferSource> sources = {{"pads", "pad", &source, &demos}};
  TransferOptions options;
  options.algorithm = 2;
  options.algorithm2.sampling.yaw_range = 0.1;
  options.algorithm2.components = std::min(8, basis.components());
  options.algorithm2.max_matches = 2;
  const TransferResult plain = TransferLibraries(sources, target, "flat", basis, options).value();
  EXPECT_TRUE(plain.trajectories.empty());
  EXPECT_EQ(plain.discarded, 1u);

  options.algorithm2.modify = true;
  const TransferResult r = TransferLibraries(sources, target, "flat", basis, options).value();
  ASSERT_EQ(r.trajectories.size(), 2u);
  EXPECT_EQ(r.modified, 2u);
  const std::vector<StanceSpan> stances = StepStances(step);
  for (const records::Trajectory& t : r.trajectories) {
    const records::TransferOrigin& o = t.transfers(0);
    EXPECT_TRUE(o.modified());
    ASSERT_EQ(o.deltas_size(), static_cast<int>(stances.size()));
    for (std::size_t k = 0; k < stances.size(); ++k) {
      EXPECT_NEAR(o.deltas(static_cast<int>(k)), stances[k].leg == kHR ? -0.02 : 0.0, 1e-12);
    }
    const BehaviourStep moved = TrajectoryBehaviours(t).value().front();
    ASSERT_EQ(moved.rows.size(), step.rows.size());
    for (std::size_t i = 0; i < moved.rows.size(); ++i) {
      // HR's angles are new, and by forward kinematics its foot rests on the flat target.
      EXPECT_GT((moved.rows[i].q.segment<3>(3 * kHR) - step.rows[i].q.segment<3>(3 * kHR)).norm(),
                1e-3)
          << i;
      const Eigen::Vector3d foot = FootCentres(moved.rows[i]).segment<3>(3 * kHR);
      EXPECT_NEAR(foot.z() - target.Height(foot.x(), foot.y()), kFootRadius, 1.5e-3) << i;
      EXPECT_EQ(moved.rows[i].q.segment<3>(3 * kFL), step.rows[i].q.segment<3>(3 * kFL)) << i;
    }
    EXPECT_NEAR(moved.start.foot(kHR).z(), kFootRadius, 1.5e-3);
    EXPECT_NEAR(moved.end.foot(kHR).z(), kFootRadius, 1.5e-3);
  }
}

}  // namespace
}  // namespace trajlib::dog::transfer
