// Tests of the transfer service's pure parts: the registry of requests in flight with their
// progress and cancels (transfer_jobs.h), name lists, the standing start stance, a basis fitted
// on terrains, a library's graph steps (the nearest of several matches following) and a found
// path's trajectories, the algorithm asked for (transfer_ops.h).
#include "server/service/transfer_ops.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/body_pose.h"
#include "drivers/dog/model.h"
#include "drivers/dog/segmentation.h"
#include "drivers/dog/step_record.h"
#include "server/dog/transfer/local_frame.h"
#include "server/service/transfer_jobs.h"
#include "tests/support/dog_recordings.h"

namespace trajlib::service {
namespace {

using Clock = TransferJobs::Clock;

TEST(TransferJobsTest, ACancelReachesTheJobInFlight) {
  TransferJobs jobs;
  const TransferJobs::Key key{7, 1};
  auto job = jobs.Begin(key);
  ASSERT_NE(job, nullptr);
  EXPECT_FALSE(job->cancelled());
  EXPECT_EQ(jobs.Find(key), job);
  // Polled before its handler reports anything, a job in flight still names a stage.
  EXPECT_EQ(job->snapshot().stage, "loading");
  job->Report("matching", 3, 10);
  const TransferJob::Snapshot s = job->snapshot();
  EXPECT_EQ(s.stage, "matching");
  EXPECT_EQ(s.done, 3u);
  EXPECT_EQ(s.total, 10u);
  EXPECT_EQ(jobs.Cancel(key), job);
  EXPECT_TRUE(job->cancelled());
  EXPECT_TRUE(job->snapshot().cancelled);
  EXPECT_EQ(jobs.Cancel({7, 2}), nullptr);  // another request of the client: not this one
  jobs.End(key);
  EXPECT_EQ(jobs.Find(key), nullptr);
  EXPECT_EQ(jobs.in_flight(), 0u);
}

TEST(TransferJobsTest, ACancelBeforeItsRequestCancelsItWhenItBeginsOnce) {
  TransferJobs jobs;
  const Clock::time_point t0 = Clock::now();
  EXPECT_EQ(jobs.Cancel({1, 5}, t0), nullptr);
  EXPECT_EQ(jobs.pending_cancels(), 1u);
  auto job = jobs.Begin({1, 5}, t0 + std::chrono::seconds(1));
  EXPECT_TRUE(job->cancelled());
  EXPECT_EQ(jobs.pending_cancels(), 0u);  // used up
  jobs.End({1, 5});
  EXPECT_FALSE(jobs.Begin({1, 5}, t0 + std::chrono::seconds(2))->cancelled());
}

TEST(TransferJobsTest, PendingCancelsAreForgottenAfterAWhileAndBounded) {
  TransferJobs jobs;
  const Clock::time_point t0 = Clock::now();
  jobs.Cancel({1, 1}, t0);
  const Clock::time_point later = t0 + TransferJobs::kPendingFor + std::chrono::seconds(1);
  EXPECT_FALSE(jobs.Begin({1, 1}, later)->cancelled());
  EXPECT_EQ(jobs.pending_cancels(), 0u);
  for (uint64_t i = 0; i < TransferJobs::kMaxPending + 10; ++i) jobs.Cancel({2, i}, later);
  EXPECT_EQ(jobs.pending_cancels(), TransferJobs::kMaxPending);
  EXPECT_FALSE(jobs.Begin({2, 0}, later)->cancelled());  // the oldest went first
  EXPECT_TRUE(jobs.Begin({2, TransferJobs::kMaxPending + 9}, later)->cancelled());
}

TEST(TransferJobsTest, FinishedJobsAreListedForAWhileAndBounded) {
  TransferJobs jobs;
  const Clock::time_point t0 = Clock::now();
  auto job = jobs.Begin({4, 1}, t0, 4);
  job->Report("batch", 1, 3);
  job->ReportBatch(1, 3, 17);
  jobs.Begin({4, 2}, t0, 2);
  records::TransferJobList running = jobs.List(t0);
  ASSERT_EQ(running.jobs_size(), 2);
  EXPECT_EQ(running.jobs(0).request_id(), 1u);
  EXPECT_EQ(running.jobs(0).op(), 4);
  EXPECT_EQ(running.jobs(0).status(), "running");
  EXPECT_EQ(running.jobs(0).terrains_done(), 1u);
  EXPECT_EQ(running.jobs(0).terrains_total(), 3u);
  EXPECT_EQ(running.jobs(0).steps_matched(), 17u);
  EXPECT_EQ(running.jobs(0).finished_unix_ms(), 0);
  EXPECT_GT(running.jobs(0).started_unix_ms(), 0);
  jobs.End({4, 1}, "cancelled", t0);
  const records::TransferJobList after = jobs.List(t0);
  ASSERT_EQ(after.jobs_size(), 2);
  EXPECT_EQ(after.jobs(0).request_id(), 2u);  // running first
  EXPECT_EQ(after.jobs(1).request_id(), 1u);
  EXPECT_EQ(after.jobs(1).status(), "cancelled");
  EXPECT_EQ(after.jobs(1).terrains_done(), 1u);
  EXPECT_GE(after.jobs(1).finished_unix_ms(), after.jobs(1).started_unix_ms());
  EXPECT_EQ(jobs.in_flight(), 1u);
  // Kept kFinishedFor, and at most kMaxFinished of them, the newest.
  EXPECT_EQ(jobs.List(t0 + TransferJobs::kFinishedFor + std::chrono::seconds(1)).jobs_size(), 1);
  for (uint64_t i = 0; i < TransferJobs::kMaxFinished + 5; ++i) {
    jobs.Begin({5, i}, t0);
    jobs.End({5, i}, "ok", t0);
  }
  const records::TransferJobList many = jobs.List(t0);
  ASSERT_EQ(many.jobs_size(), static_cast<int>(1 + TransferJobs::kMaxFinished));
  EXPECT_EQ(many.jobs(1).request_id(), TransferJobs::kMaxFinished + 4);  // newest first
}

TEST(TransferJobsTest, AScopeEndsItsJob) {
  TransferJobs jobs;
  {
    TransferJobScope scope(&jobs, {3, 4});
    scope.job().Report("basis", 0, 1);
    EXPECT_EQ(jobs.in_flight(), 1u);
  }
  EXPECT_EQ(jobs.in_flight(), 0u);
}

TEST(TransferOpsTest, NameListsAreCheckedNameByName) {
  EXPECT_EQ(ParseNameList("", "terrain", 4).value(), std::vector<std::string>{});
  EXPECT_EQ(ParseNameList("a,b.c,d-1", "terrain", 4).value(),
            (std::vector<std::string>{"a", "b.c", "d-1"}));
  for (const char* bad : {",", "a,", ",a", "a,,b", "a,a", "a,b c", "a,b,c,d,e"}) {
    const auto r = ParseNameList(bad, "source library", 4);
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << bad;
    EXPECT_NE(r.status().message().find("source library"), std::string::npos)
        << bad << ": " << r.status().ToString();
  }
}

TEST(TransferOpsTest, TheStandingStanceRestsOnTheTerrainAroundTheTrunk) {
  // A plane rising 0.1 m per m along x.
  dog::Heightmap plane(-1, -1, 0.01, 201, 201, 0.0);
  for (int iy = 0; iy < plane.ny(); ++iy) {
    for (int ix = 0; ix < plane.nx(); ++ix) plane.at(ix, iy) = 0.1 * plane.NodePosition(ix, iy).x();
  }
  const double yaw = M_PI / 2;
  const dog::Stance s = StandingStance(plane, 0.2, 0.1, yaw).value();
  for (dog::Leg leg : dog::kAllLegs) {
    const Eigen::Vector2d n = dog::NominalFoot(leg).head<2>();
    const Eigen::Vector2d want = Eigen::Vector2d(0.2, 0.1) + Eigen::Vector2d(-n.y(), n.x());
    EXPECT_NEAR((s.foot_xy(leg) - want).norm(), 0, 1e-12) << leg;
    EXPECT_NEAR(s.foot(leg).z(), 0.1 * want.x() + dog::kFootRadius, 1e-9) << leg;
  }
  EXPECT_EQ(StandingStance(plane, 0.99, 0, 0).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(StandingStance(plane, std::numeric_limits<double>::quiet_NaN(), 0, 0).status().code(),
            StatusCode::kInvalidArgument);
}

// On flat ground: a step standing as the planner would is usable; one with a foot off the
// terrain or in the ground is not; one whose start foot stands on a ramp the planner puts no foot
// on is usable but entered by joins only, as is one whose start the planner refuses for reach,
// and one whose end it refuses so is left by joins only. The gap filler lands the feet on a
// step's start.
TEST(TransferOpsTest, UnusableStepsAreMarkedAndGapsLandOnTheStepStart) {
  dog::Heightmap flat(0, -0.4, 0.005, 321, 161, 0.0);
  const dog::Stance a = StandingStance(flat, 0.4, 0, 0).value();
  const dog::Stance b = StandingStance(flat, 0.45, 0, 0).value();
  std::vector<dog::transfer::GraphStep> steps{{a, b, true}};
  dog::Stance sunk = b;
  sunk.set_foot(dog::kFL, sunk.foot(dog::kFL) - Eigen::Vector3d(0, 0, 0.04));
  steps.push_back({a, sunk, true});
  dog::Stance off = StandingStance(flat, 1.5, 0, 0).value();
  off.set_foot(dog::kHL, Eigen::Vector3d(1.5, 0.45, 0.01));
  steps.push_back({off, off, true});
  // A 45° ramp 8 cm wide under one foot of a stance at x = 0.75: steeper than any foothold the
  // planner allows, yet the foot rests on it.
  const dog::Stance on_ramp = StandingStance(flat, 0.75, 0, 0).value();
  const Eigen::Vector2d fr = on_ramp.foot_xy(dog::kFR);
  for (int iy = 0; iy < flat.ny(); ++iy) {
    for (int ix = 0; ix < flat.nx(); ++ix) {
      const Eigen::Vector2d p = flat.NodePosition(ix, iy);
      if ((p - fr).cwiseAbs().maxCoeff() <= 0.04) flat.at(ix, iy) = p.x() - fr.x();
    }
  }
  steps.push_back({on_ramp, b, true});
  // FL stretched 20 cm forward and 8 cm out, resting on the ground: out of reach of the body pose
  // the planner assumes, as a demonstrated gap crossing ends. Usable; no plan leaves that end (step
  // 4) or lands on that start (step 5).
  dog::Stance stretched = b;
  stretched.set_foot(dog::kFL, stretched.foot(dog::kFL) + Eigen::Vector3d(0.2, 0.08, 0));
  steps.push_back({a, stretched, true});
  steps.push_back({stretched, b, true});
  auto planner = std::shared_ptr<const dog::FootstepPlanner>(
      dog::FootstepPlanner::Create(flat).value().release());
  EXPECT_FALSE(planner->CheckStartFeet(steps[1].end).ok());
  EXPECT_TRUE(planner->CheckStartFeet(stretched).ok());
  EXPECT_EQ(MarkUnusableSteps(*planner, &steps), 4u);
  EXPECT_TRUE(steps[4].usable);
  EXPECT_TRUE(steps[4].plannable_start);
  EXPECT_FALSE(steps[4].plannable_end);
  EXPECT_TRUE(steps[5].usable);
  EXPECT_FALSE(steps[5].plannable_start);
  EXPECT_TRUE(steps[5].plannable_end);
  EXPECT_TRUE(steps[0].plannable_end);
  EXPECT_TRUE(steps[0].usable);
  EXPECT_TRUE(steps[0].plannable_start);
  EXPECT_FALSE(steps[1].usable);  // its end has a foot 4 cm in the ground
  EXPECT_FALSE(steps[2].usable);  // a foot off the terrain
  EXPECT_TRUE(steps[3].usable);
  EXPECT_FALSE(steps[3].plannable_start);

  // From 0.2 m behind, the filler lands on the step's start within the tolerance.
  const dog::Stance from = StandingStance(flat, 0.2, 0.02, 0.1).value();
  dog::transfer::GapTarget to;
  to.centre = dog::Centroid(a).head<2>();
  to.radius = 0.03;
  to.stance = a;
  to.stance_tolerance = 0.08;
  int heard = 0;
  std::vector<dog::PlanImprovement> improvements;
  int searches = 0;
  auto observe = [&](const dog::Stance&, const dog::transfer::GapTarget&,
                     const dog::FootstepPlan& plan) {
    ++heard;
    improvements = plan.improvements;
    searches = plan.searches;
  };
  const dog::transfer::GapFiller fill = PlannerGapFiller(planner, 0.5, 0.0, nullptr, observe);
  const dog::transfer::GapPlan gap = fill(from, to);
  ASSERT_TRUE(gap.found);
  EXPECT_FALSE(gap.steps.empty());
  EXPECT_LE(dog::FootDistance(gap.end, a), 0.08 + 1e-9);
  EXPECT_EQ(heard, 1);
  // No improvement time: the first search's plan is the answer; with some, ARA* improves it.
  ASSERT_FALSE(improvements.empty());
  for (const dog::PlanImprovement& i : improvements) {
    EXPECT_EQ(i.epsilon, improvements.front().epsilon);
  }
  EXPECT_EQ(searches, 1);
  const dog::transfer::GapPlan improved =
      PlannerGapFiller(planner, 0.5, 0.5, nullptr, observe)(from, to);
  ASSERT_TRUE(improved.found);
  EXPECT_GT(searches, 1);
  EXPECT_LE(improved.steps.size(), gap.steps.size());
}

TEST(TransferOpsTest, AGapsTimeLimitGrowsWithItsLength) {
  const dog::Heightmap flat(0, -0.4, 0.005, 321, 161, 0.0);
  const dog::Stance from = StandingStance(flat, 0.2, 0, 0).value();
  dog::transfer::GapTarget to;
  to.centre = dog::Centroid(from).head<2>() + Eigen::Vector2d(0.05, 0);
  EXPECT_DOUBLE_EQ(GapTimeLimit(0.1, from, to), 0.1);  // short gaps: the limit itself
  to.centre = dog::Centroid(from).head<2>() + Eigen::Vector2d(0.7, 0);
  EXPECT_NEAR(GapTimeLimit(0.1, from, to), 0.7, 1e-9);  // 0.1 s per 0.1 m
  // No further than a terrain's longest diagonal.
  to.centre = dog::Centroid(from).head<2>() + Eigen::Vector2d(1e12, 0);
  EXPECT_NEAR(GapTimeLimit(0.1, from, to), 0.1 * kMaxGapTimeDistance / kGapTimeLength, 1e-9);
}

// Two demonstrated steps as one trajectory and one planner step trajectory of two steps: four
// graph steps, each with its single trajectory; a path through them in order.
TEST(TransferOpsTest, LibraryStepsAndTheTrajectoriesOfAPath) {
  std::vector<std::array<bool, dog::kNumLegs>> c;
  testing::Append(&c, 20, testing::kAllDown);
  testing::Append(&c, 20, testing::Lifted(dog::kFL));
  testing::Append(&c, 20, testing::kAllDown);
  testing::Append(&c, 20, testing::Lifted(dog::kHR));
  testing::Append(&c, 20, testing::kAllDown);
  const dog::Segmentation seg = dog::Segment(testing::StandingRecording(c), "d.csv").value();
  records::Trajectory demo = dog::BehaviourTrajectory(seg.steps, "note", "label");
  demo.set_id(3);
  demo.set_origin(records::ORIGIN_TRANSFER);
  for (int i = 0; i < 2; ++i) demo.add_transfers()->set_step(static_cast<uint32_t>(i));
  const dog::Stance s0 = seg.steps[1].end;
  const dog::Step a{dog::kFL, s0.foot(dog::kFL), s0.foot(dog::kFL) + Eigen::Vector3d(0.05, 0, 0)};
  const dog::Stance s1 = dog::Apply(s0, a);
  const dog::Step b{dog::kHR, s1.foot(dog::kHR), s1.foot(dog::kHR) + Eigen::Vector3d(0.05, 0, 0)};
  records::Trajectory plan = dog::StepsToTrajectory(s0, {a, b}, records::ORIGIN_PLANNER, "plan");
  plan.set_id(4);

  const auto steps = LibrarySteps({demo, plan});
  ASSERT_TRUE(steps.ok()) << steps.status().ToString();
  ASSERT_EQ(steps->size(), 4u);
  EXPECT_TRUE((*steps)[0].node.demonstrated);
  EXPECT_EQ((*steps)[1].segment, 1);
  EXPECT_EQ((*steps)[1].node.start, seg.steps[1].start);
  EXPECT_EQ((*steps)[1].node.end, seg.steps[1].end);
  EXPECT_EQ((*steps)[1].single.transfers(0).step(), 1u);
  EXPECT_EQ((*steps)[1].single.origin(), records::ORIGIN_TRANSFER);
  EXPECT_EQ(dog::TrajectoryBehaviours((*steps)[1].single).value().size(), 1u);
  EXPECT_FALSE((*steps)[3].node.demonstrated);
  EXPECT_EQ((*steps)[3].trajectory, 1);
  EXPECT_EQ((*steps)[3].node.start, s1);
  EXPECT_EQ((*steps)[3].node.end, dog::Apply(s1, b));
  // Each step's successor where it was demonstrated: by the transfer origins (source step 0 ->
  // 1), else the next segment of the same trajectory.
  EXPECT_EQ((*steps)[0].node.next, 1);
  EXPECT_EQ((*steps)[1].node.next, -1);
  EXPECT_EQ((*steps)[2].node.next, 3);
  EXPECT_EQ((*steps)[3].node.next, -1);
  // Transferred steps each a trajectory of their own, out of order: linked by their origins
  // (the same source library and trajectory only).
  std::vector<records::Trajectory> singles;
  for (const auto& [library, step] :
       std::vector<std::pair<std::string, uint32_t>>{{"src", 5}, {"other", 4}, {"src", 4}}) {
    records::Trajectory t = (*steps)[0].single;
    t.mutable_transfers(0)->set_library(library);
    t.mutable_transfers(0)->set_trajectory(7);
    t.mutable_transfers(0)->set_step(step);
    singles.push_back(t);
  }
  const auto linked = LibrarySteps(singles);
  ASSERT_TRUE(linked.ok()) << linked.status().ToString();
  ASSERT_EQ(linked->size(), 3u);
  EXPECT_EQ((*linked)[0].node.next, -1);
  EXPECT_EQ((*linked)[1].node.next, -1);
  EXPECT_EQ((*linked)[2].node.next, 0);

  // start -> (a filler step) -> graph step 2 -> graph step 3 -> goal.
  const dog::Stance start = seg.steps[0].start;
  const dog::Step f{dog::kHL, start.foot(dog::kHL), start.foot(dog::kHL)};
  dog::transfer::SearchResult result;
  result.found = true;
  result.path = {{{f}, 2}, {{}, 3}, {{}, -1}};
  const std::vector<records::Trajectory> path = PathTrajectories(start, result, *steps);
  ASSERT_EQ(path.size(), 3u);
  EXPECT_EQ(path[0].origin(), records::ORIGIN_PLANNER);
  EXPECT_EQ(dog::TrajectorySteps(path[0]).value().stances[0], start);
  EXPECT_EQ(path[1].SerializeAsString(), (*steps)[2].single.SerializeAsString());
  EXPECT_EQ(path[2].SerializeAsString(), (*steps)[3].single.SerializeAsString());

  // Two demonstrated steps joined one after the other: one behaviour trajectory of two
  // segments in the path's order, so that the client plays the second as the first's recorded
  // successor; with a filler between them, two.
  result.path = {{{}, 1}, {{}, 0}, {{}, -1}};
  const std::vector<records::Trajectory> joined = PathTrajectories(start, result, *steps);
  ASSERT_EQ(joined.size(), 1u);
  const auto played = dog::TrajectoryBehaviours(joined[0]);
  ASSERT_TRUE(played.ok()) << played.status().ToString();
  ASSERT_EQ(played->size(), 2u);
  EXPECT_EQ((*played)[0].start, seg.steps[1].start);
  EXPECT_EQ((*played)[1].start, seg.steps[0].start);
  ASSERT_EQ(joined[0].transfers_size(), 2);
  EXPECT_EQ(joined[0].transfers(0).step(), 1u);
  EXPECT_EQ(joined[0].transfers(1).step(), 0u);
  EXPECT_EQ(joined[0].origin(), records::ORIGIN_TRANSFER);
  EXPECT_EQ(joined[0].note(), "note");
  result.path = {{{}, 0}, {{f}, 1}, {{}, -1}};
  const std::vector<records::Trajectory> apart = PathTrajectories(start, result, *steps);
  ASSERT_EQ(apart.size(), 3u);
  EXPECT_EQ(apart[0].SerializeAsString(), (*steps)[0].single.SerializeAsString());
  EXPECT_EQ(apart[1].origin(), records::ORIGIN_PLANNER);
  EXPECT_EQ(apart[2].SerializeAsString(), (*steps)[1].single.SerializeAsString());

  // Neither steps nor behaviours: refused, naming the trajectory.
  records::Trajectory bad = plan;
  bad.set_action_dim(3);
  const auto refused = LibrarySteps({bad});
  EXPECT_EQ(refused.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(refused.status().message().find("trajectory 4"), std::string::npos)
      << refused.status().ToString();
}

TEST(TransferOpsTest, TheAlgorithmIsOneOrTwo) {
  EXPECT_EQ(TransferAlgorithm(0).value(), 1);  // unset: Algorithm 1
  EXPECT_EQ(TransferAlgorithm(1).value(), 1);
  EXPECT_EQ(TransferAlgorithm(2).value(), 2);
  for (int32_t bad : {3, -1, 100}) {
    const StatusOr<int> r = TransferAlgorithm(bad);
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << bad;
    EXPECT_NE(r.status().message().find(std::to_string(bad)), std::string::npos)
        << r.status().ToString();
  }
}

TEST(TransferOpsTest, OfSeveralMatchesOfTheNextStepTheNearestFollows) {
  // Algorithm 2 matched source step 1 twice: 1 m ahead, and where step 0 ends.
  std::vector<std::array<bool, dog::kNumLegs>> c;
  testing::Append(&c, 20, testing::kAllDown);
  testing::Append(&c, 20, testing::Lifted(dog::kFL));
  testing::Append(&c, 20, testing::kAllDown);
  testing::Append(&c, 20, testing::Lifted(dog::kHR));
  testing::Append(&c, 20, testing::kAllDown);
  const dog::Segmentation seg = dog::Segment(testing::StandingRecording(c), "d.csv").value();
  dog::BehaviourStep far = seg.steps[1];
  const Eigen::Isometry3d ahead(Eigen::Translation3d(1, 0, 0));
  for (dog::RecordingRow& row : far.rows) row.trunk_position.x() += 1;
  far.start = dog::transfer::MoveStance(far.start, ahead);
  far.end = dog::transfer::MoveStance(far.end, ahead);
  std::vector<records::Trajectory> ts;
  for (const auto& [step, index] : std::vector<std::pair<dog::BehaviourStep, uint32_t>>{
           {seg.steps[0], 0}, {far, 1}, {seg.steps[1], 1}}) {
    records::Trajectory t = dog::BehaviourTrajectory({step}, "", "");
    t.set_origin(records::ORIGIN_TRANSFER);
    records::TransferOrigin* o = t.add_transfers();
    o->set_library("src");
    o->set_trajectory(7);
    o->set_step(index);
    ts.push_back(t);
  }
  const auto steps = LibrarySteps(ts);
  ASSERT_TRUE(steps.ok()) << steps.status().ToString();
  ASSERT_EQ(steps->size(), 3u);
  EXPECT_EQ((*steps)[0].node.next, 2);
  std::swap(ts[1], ts[2]);  // the order does not matter
  EXPECT_EQ(LibrarySteps(ts).value()[0].node.next, 1);
}

}  // namespace
}  // namespace trajlib::service
