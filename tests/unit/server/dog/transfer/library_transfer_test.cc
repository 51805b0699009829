// Tests of library transfer: behaviours and planner steps moved onto a shifted copy of their
// terrain, with their origins; cancellation; refusals.
#include "server/dog/transfer/library_transfer.h"

#include <gtest/gtest.h>

#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/segmentation.h"
#include "drivers/dog/step_record.h"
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

}  // namespace
}  // namespace trajlib::dog::transfer
