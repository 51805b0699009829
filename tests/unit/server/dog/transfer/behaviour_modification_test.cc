// Tests of algorithm 2's behaviour modification: the stances and their segments, the spline of
// the deltas at the stance boundaries, inverse kinematics of the shifted feet, the choice of
// deltas and the bound, and the matcher modifying a step whose terrain was raised or lowered.
#include "server/dog/transfer/behaviour_modification.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "drivers/dog/kinematics.h"
#include "server/dog/transfer/algorithm2_match.h"
#include "server/dog/transfer/feature_match.h"
#include "server/dog/transfer/pca_basis.h"
#include "tests/support/dog_placed_steps.h"

namespace trajlib::dog::transfer {
namespace {

using testing::AddSquare;
using testing::StandingStep;

Heightmap Flat(double length = 1.2) {
  return Heightmap(0, -0.4, 0.005, static_cast<int>(std::lround(length / 0.005)) + 1, 161);
}

// The index of `leg`'s `nth` stance in `stances`.
std::size_t StanceOf(const std::vector<StanceSpan>& stances, Leg leg, int nth = 0) {
  for (std::size_t k = 0; k < stances.size(); ++k) {
    if (stances[k].leg == leg && nth-- == 0) return k;
  }
  ADD_FAILURE() << "no stance " << nth << " of leg " << LegName(leg);
  return 0;
}

TEST(BehaviourModificationTest, StancesAreTheFootPointsPairs) {
  const Heightmap ground = Flat();
  const BehaviourStep step = StandingStep(ground, 0.6, 0, 0, kFL);
  const std::vector<StanceSpan> stances = StepStances(step);
  // FL stands, lifts and stands again; the others stand throughout.
  ASSERT_EQ(stances.size(), 5u);
  const std::vector<FootPoint> points =
      BehaviourFootPoints(step, StepFrame(step.start).value(), ground).value();
  ASSERT_EQ(points.size(), 2 * stances.size());
  for (std::size_t k = 0; k < stances.size(); ++k) {
    EXPECT_EQ(points[2 * k].leg, stances[k].leg);
    EXPECT_EQ(points[2 * k].event, FootEvent::kTouchDown);
    EXPECT_EQ(points[2 * k + 1].event, FootEvent::kLiftOff);
    EXPECT_LE(stances[k].first_row, stances[k].last_row);
  }
  const StanceSpan& a = stances[StanceOf(stances, kFL, 0)];
  const StanceSpan& b = stances[StanceOf(stances, kFL, 1)];
  EXPECT_EQ(a.first_row, 0u);
  EXPECT_LT(a.last_row + 10, b.first_row);
  EXPECT_EQ(b.last_row, step.rows.size() - 1);
  // Each leg's segments cover its rows once, in order.
  for (Leg leg : kAllLegs) {
    std::size_t next = 0;
    for (const LegSegment& s : LegSegments(stances, step.rows.size())) {
      if (s.leg != leg) continue;
      EXPECT_EQ(s.begin, next);
      next = s.end;
    }
    EXPECT_EQ(next, step.rows.size());
  }
}

TEST(BehaviourModificationTest, DeltasAreSplinedFromLiftOffToTouchDown) {
  const Heightmap ground = Flat();
  const BehaviourStep step = StandingStep(ground, 0.6, 0, 0, kFL);
  const std::vector<StanceSpan> stances = StepStances(step);
  std::vector<double> deltas(stances.size(), 0.0);
  const std::size_t fl0 = StanceOf(stances, kFL, 0), fl1 = StanceOf(stances, kFL, 1);
  const std::size_t hr = StanceOf(stances, kHR);
  deltas[fl0] = 0.01;
  deltas[fl1] = 0.025;
  deltas[hr] = -0.015;
  const std::vector<Eigen::Vector4d> d = RowDeltas(stances, step.rows, deltas).value();
  ASSERT_EQ(d.size(), step.rows.size());
  const StanceSpan& a = stances[fl0];
  const StanceSpan& b = stances[fl1];
  for (std::size_t r = 0; r < d.size(); ++r) {
    // Constant while a foot stands, zero for the stances not moved.
    if (r <= a.last_row) {
      EXPECT_EQ(d[r][kFL], 0.01) << r;
    }
    if (r >= b.first_row) {
      EXPECT_EQ(d[r][kFL], 0.025) << r;
    }
    EXPECT_EQ(d[r][kHR], -0.015) << r;
    EXPECT_EQ(d[r][kFR], 0.0) << r;
    EXPECT_EQ(d[r][kHL], 0.0) << r;
    // The swing goes from one stance's delta to the next, monotonically and continuously: no
    // row moves by more than the cubic's steepest slope (1.5 · change / swing) allows.
    if (r > 0) {
      const double swing = static_cast<double>(b.first_row - a.last_row);
      EXPECT_GE(d[r][kFL], d[r - 1][kFL] - 1e-15) << r;
      EXPECT_LE(d[r][kFL] - d[r - 1][kFL], 1.5 * 0.015 / swing + 1e-12) << r;
    }
  }
  // Half way through the swing (in time), half way between the deltas.
  const LegSegment* swing = nullptr;
  const std::vector<LegSegment> segments = LegSegments(stances, step.rows.size());
  for (const LegSegment& s : segments) {
    if (s.leg == kFL && s.before == static_cast<int>(fl0)) swing = &s;
  }
  ASSERT_NE(swing, nullptr);
  EXPECT_EQ(swing->lift, a.last_row);
  EXPECT_EQ(swing->touch, b.first_row);
  EXPECT_EQ(swing->after, static_cast<int>(fl1));
  std::vector<RecordingRow> rows = step.rows;
  const double mid_t = 0.5 * (rows[swing->lift].t + rows[swing->touch].t);
  rows[swing->lift + 1].t = mid_t;  // times need only increase up to there
  for (std::size_t r = swing->lift + 2; r < swing->touch; ++r) rows[r].t = mid_t + 1e-6 * r;
  EXPECT_NEAR(SegmentDelta(*swing, rows, swing->lift + 1, 0.01, 0.025), 0.0175, 1e-12);
  // The slope is zero at both ends: the first and last swing rows are near their stances.
  const double ramp = 0.015 / static_cast<double>(b.first_row - a.last_row);  // a line's first
  EXPECT_LT(d[a.last_row + 1][kFL] - 0.01, 0.5 * ramp);
  EXPECT_LT(0.025 - d[b.first_row - 1][kFL], 0.5 * ramp);
  // A wrong count is refused.
  EXPECT_FALSE(RowDeltas(stances, step.rows, {0.01}).ok());
}

TEST(BehaviourModificationTest, SwingsAtTheStepsEndsGoToAndFromZero) {
  // A leg in the air at the start (down at row 4) and lifting for good at row 7 of 12: it
  // leaves the unmodified stance it came from and lands in an unmodified one after the step.
  std::vector<RecordingRow> rows(12);
  for (std::size_t r = 0; r < rows.size(); ++r) rows[r].t = 0.01 * static_cast<double>(r);
  const std::vector<StanceSpan> stances = {{kFR, 4, 7}};
  const std::vector<Eigen::Vector4d> d = RowDeltas(stances, rows, {0.02}).value();
  EXPECT_EQ(d[0][kFR], 0.0);
  EXPECT_GT(d[2][kFR], 0.0);
  EXPECT_LT(d[2][kFR], 0.02);
  for (std::size_t r = 4; r <= 7; ++r) EXPECT_EQ(d[r][kFR], 0.02);
  EXPECT_GT(d[9][kFR], 0.0);
  EXPECT_LT(d[9][kFR], 0.02);
  EXPECT_EQ(d[11][kFR], 0.0);
  for (const Eigen::Vector4d& v : d) EXPECT_EQ(v[kFL], 0.0);  // no stance: no delta
}

TEST(BehaviourModificationTest, InverseKinematicsReachesTheShiftedFoot) {
  const Heightmap ground = Flat();
  const BehaviourStep step = StandingStep(ground, 0.6, 0, 0.3, kFL);
  const ModificationParams params;
  for (std::size_t r : {std::size_t{0}, std::size_t{30}, step.rows.size() - 1}) {
    const RecordingRow& row = step.rows[r];
    for (Leg leg : kAllLegs) {
      const Eigen::Vector3d q = row.q.segment<3>(JointIndex(leg, kHipRoll));
      const Eigen::Vector3d foot = FootPosition(TrunkPose(row), leg, q);
      // Within the bound both ways, from the home pose.
      for (double delta : {-params.max_delta, -0.012, 0.007, params.max_delta}) {
        const Eigen::Vector3d shifted = ShiftedLegAngles(row, r, leg, delta).value();
        const Eigen::Vector3d reached = FootPosition(TrunkPose(row), leg, shifted);
        EXPECT_LT((reached - (foot + Eigen::Vector3d(0, 0, delta))).norm(), 1e-3)
            << LegName(leg) << " " << delta;
        EXPECT_EQ(BranchOf(leg, shifted.z()), BranchOf(leg, q.z()));
      }
      EXPECT_EQ(ShiftedLegAngles(row, r, leg, 0.0).value(), q);
    }
  }
  // ModifyRows moves the stance feet by their deltas at their touch-downs and lift-offs.
  const std::vector<StanceSpan> stances = StepStances(step);
  std::vector<double> deltas(stances.size(), 0.0);
  deltas[StanceOf(stances, kHL)] = 0.02;
  const std::vector<RecordingRow> rows = ModifyRows(step, stances, deltas, params).value();
  for (std::size_t r : {std::size_t{0}, rows.size() - 1}) {
    const Vector12d before = FootCentres(step.rows[r]), after = FootCentres(rows[r]);
    EXPECT_NEAR(after[3 * kHL + 2] - before[3 * kHL + 2], 0.02, 1e-3);
    EXPECT_LT((after.segment<3>(3 * kFR) - before.segment<3>(3 * kFR)).norm(), 1e-12);
    EXPECT_EQ(rows[r].trunk_position, step.rows[r].trunk_position);
  }
}

TEST(BehaviourModificationTest, ADeltaBeyondTheBoundOrOutOfReachIsRefused) {
  const Heightmap ground = Flat();
  const BehaviourStep step = StandingStep(ground, 0.6, 0, 0, kFL);
  const std::vector<StanceSpan> stances = StepStances(step);
  ModificationParams params;
  std::vector<double> deltas(stances.size(), 0.0);
  deltas[StanceOf(stances, kFR)] = params.max_delta + 0.005;
  const auto beyond = ModifyRows(step, stances, deltas, params);
  ASSERT_FALSE(beyond.ok());
  EXPECT_EQ(beyond.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(beyond.status().message().find("beyond the bound"), std::string::npos);
  // Within a wide bound, but out of the leg's reach: the row and the leg are named.
  params.max_delta = 0.2;
  deltas[StanceOf(stances, kFR)] = -0.15;
  const auto unreachable = ModifyRows(step, stances, deltas, params);
  ASSERT_FALSE(unreachable.ok());
  EXPECT_EQ(unreachable.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(unreachable.status().message().find("row 0, leg FR"), std::string::npos)
      << unreachable.status().message();
  EXPECT_FALSE(CheckModificationParams({0.01, 0.02}).ok());
  EXPECT_FALSE(CheckModificationParams({0.01, 0}).ok());
}

TEST(BehaviourModificationTest, TheDeltasExplainARaisedBlockWithinTheBound) {
  const Heightmap source = Flat();
  const BehaviourStep step = StandingStep(source, 0.6, 0, 0, kFL);
  const LocalFrame frame = StepFrame(step.start).value();
  const std::vector<FootPoint> points = BehaviourFootPoints(step, frame, source).value();
  const std::vector<StanceSpan> stances = StepStances(step);
  const Eigen::Vector2d hr = step.start.foot_xy(kHR);
  const ModificationParams params;
  Heightmap raised = source;
  AddSquare(&raised, hr.x(), hr.y(), 0.12, 0.021);
  const DeltaChoice c = ChooseDeltas(points, stances.size(), raised, frame, params).value();
  ASSERT_EQ(c.steps.size(), stances.size());
  for (std::size_t k = 0; k < stances.size(); ++k) {
    EXPECT_EQ(c.steps[k], stances[k].leg == kHR ? 4 : 0) << k;  // 2.1 cm: 4 steps of 5 mm
    EXPECT_DOUBLE_EQ(c.deltas[k], c.steps[k] * params.delta_step);
  }
  EXPECT_FALSE(c.clamped);
  EXPECT_LT(c.expected.max_change, 0.0025);
  EXPECT_GT(EvaluateFeet(points, raised, frame).max_change, 0.01);  // unmodified: fails
  // A block up to twice the bound is: the step rises by the excess, the other stances come
  // down as much.
  Heightmap high = source;
  AddSquare(&high, hr.x(), hr.y(), 0.12, 0.05);
  const DeltaChoice h = ChooseDeltas(points, stances.size(), high, frame, params).value();
  EXPECT_FALSE(h.clamped);
  EXPECT_LT(h.expected.max_change, 1e-9);
  for (std::size_t k = 0; k < stances.size(); ++k) {
    EXPECT_LE(std::abs(h.deltas[k]), params.max_delta + 1e-12);
    EXPECT_NEAR(h.deltas[k], stances[k].leg == kHR ? 0.03 : -0.02, 1e-12) << k;
  }
  // Taller, it cannot be explained.
  Heightmap tall = source;
  AddSquare(&tall, hr.x(), hr.y(), 0.12, 2 * params.max_delta + 0.02);
  const DeltaChoice t = ChooseDeltas(points, stances.size(), tall, frame, params).value();
  EXPECT_TRUE(t.clamped);
  EXPECT_GT(t.expected.max_change, 0.01);
  for (int s : t.steps) EXPECT_LE(std::abs(s), MaxDeltaSteps(params));
  EXPECT_FALSE(ChooseDeltas(points, stances.size() + 1, raised, frame, params).ok());
}

// The matcher: a block under HR, wider than the local search.
TEST(BehaviourModificationTest, ARaisedStanceFailsUnmodifiedAndPassesModified) {
  const Heightmap source = Flat();
  const BehaviourStep recorded = StandingStep(source, 0.6, 0, 0, kFL);
  const PreparedStep step =
      PrepareBehaviourStep(source, recorded, {}, ModificationParams{}).value();
  ASSERT_NE(step.modifications, nullptr);
  const Eigen::Vector2d hr = step.source.start.foot_xy(kHR);
  Heightmap target = source;
  AddSquare(&target, hr.x(), hr.y(), 0.12, 0.02);
  Algorithm2Params params;
  const LocalSearch plain = SearchAround(step, target, 0.6, 0.0, 0.0, 0.0, params, {});
  EXPECT_EQ(plain.outcome, LocalSearch::Outcome::kFootFailed);
  EXPECT_FALSE(plain.modification_tried);
  params.modify = true;
  const LocalSearch s = SearchAround(step, target, 0.6, 0.0, 0.0, 0.0, params, {});
  ASSERT_EQ(s.outcome, LocalSearch::Outcome::kMatched) << s.refusal.ToString();
  EXPECT_TRUE(s.modification_tried);
  ASSERT_TRUE(s.match.has_value());
  EXPECT_TRUE(s.match->modified);
  const std::vector<StanceSpan>& stances = step.modifications->stances();
  ASSERT_EQ(s.match->deltas.size(), stances.size());
  for (std::size_t k = 0; k < stances.size(); ++k) {
    EXPECT_NEAR(s.match->deltas[k], stances[k].leg == kHR ? 0.02 : 0.0, 1e-12) << k;
  }
  EXPECT_TRUE(FootCheckPasses(s.match->feet, params.max_foot_change));
  EXPECT_LT(s.match->feet.max_change, 1e-3);
  EXPECT_TRUE(ClearancePasses(s.match->clearance_margin, params.clearance_tolerance));
  // The modified step stands on the block: HR's foot centre one radius above it.
  const std::vector<RecordingRow> rows =
      ModifyRows(recorded, stances, s.match->deltas, step.modifications->params()).value();
  BehaviourStep modified = recorded;
  modified.rows = rows;
  const Eigen::Vector3d foot =
      s.match->match.motion * FootCentres(rows.front()).segment<3>(3 * kHR);
  EXPECT_NEAR(foot.z() - target.Height(foot.x(), foot.y()), kFootRadius, 1.5e-3);
  // Taller than twice the bound (the other stances may come down by the bound): no
  // modification explains it, the failure stays.
  Heightmap tall = source;
  AddSquare(&tall, hr.x(), hr.y(), 0.12, 0.08);
  const LocalSearch t = SearchAround(step, tall, 0.6, 0.0, 0.0, 0.0, params, {});
  EXPECT_EQ(t.outcome, LocalSearch::Outcome::kFootFailed);
  EXPECT_FALSE(t.modification_tried);
  // A step prepared without modification parameters is not modified.
  const PreparedStep fixed = PrepareBehaviourStep(source, recorded).value();
  EXPECT_EQ(fixed.modifications, nullptr);
  EXPECT_EQ(SearchAround(fixed, target, 0.6, 0.0, 0.0, 0.0, params, {}).outcome,
            LocalSearch::Outcome::kFootFailed);
}

TEST(BehaviourModificationTest, AModifiedStepIsCheckedForClearance) {
  // HR raised onto a block, and a post in the trunk's way: the modified step fails the
  // clearance check like any other.
  const Heightmap source = Flat();
  const PreparedStep step =
      PrepareBehaviourStep(source, StandingStep(source, 0.6, 0, 0, kFL), {}, ModificationParams{})
          .value();
  const Eigen::Vector2d hr = step.source.start.foot_xy(kHR);
  Heightmap target = source;
  AddSquare(&target, hr.x(), hr.y(), 0.12, 0.02);
  testing::AddBlock(&target, 0.55, -0.03, 0.65, 0.03, 0.3);
  Algorithm2Params params;
  params.modify = true;
  params.informative_spread = 0;  // no fallback: the failure is final
  const LocalSearch s = SearchAround(step, target, 0.6, 0.0, 0.0, 0.0, params, {});
  EXPECT_TRUE(s.modification_tried);
  EXPECT_EQ(s.outcome, LocalSearch::Outcome::kClearanceFailed);
  // The foot errors barely vary (the block is wider than the search): the fallback searches
  // the modified poses by clearance, and none clears the post.
  params.informative_spread = Algorithm2Params{}.informative_spread;
  const LocalSearch f = SearchAround(step, target, 0.6, 0.0, 0.0, 0.0, params, {});
  EXPECT_TRUE(f.fallback);
  EXPECT_EQ(f.outcome, LocalSearch::Outcome::kFallbackFailed);
}

TEST(BehaviourModificationTest, TheFallbackSearchesTheModifiedPosesByClearance) {
  // HR raised onto a block wider than the search, and a post reaching 1 cm into the trunk's
  // left side: the pose nearest to the proposal hits it, a modified one 3 cm or more to the
  // right clears it.
  const Heightmap source = Flat();
  const PreparedStep step =
      PrepareBehaviourStep(source, StandingStep(source, 0.6, 0, 0, kFL), {}, ModificationParams{})
          .value();
  const Eigen::Vector2d hr = step.source.start.foot_xy(kHR);
  Heightmap target = source;
  AddSquare(&target, hr.x(), hr.y(), 0.2, 0.02);
  testing::AddBlock(&target, 0.585, 0.04, 0.615, 0.07, 0.4);
  Algorithm2Params params;
  params.modify = true;
  params.search_radius = 0.04;
  params.search_step = 0.01;
  const LocalSearch s = SearchAround(step, target, 0.6, 0.0, 0.0, 0.0, params, {});
  EXPECT_TRUE(s.modification_tried);
  EXPECT_TRUE(s.fallback);
  ASSERT_EQ(s.outcome, LocalSearch::Outcome::kMatched);
  EXPECT_TRUE(s.match->by_clearance);
  EXPECT_TRUE(s.match->modified);
  EXPECT_LE(s.match->match.frame.origin.y(), -0.01 + 1e-9);
  EXPECT_NEAR(s.match->deltas[StanceOf(step.modifications->stances(), kHR)], 0.02, 1e-12);
  EXPECT_GT(step.modifications->counts().volume_hits, 0u);  // the poses share configurations
}

TEST(BehaviourModificationTest, TheMatcherModifiesWhereTheTerrainWasLowered) {
  // HR stood on a 2 cm pad; the target is flat: unmodified, no place supports HR; modified,
  // HR comes down by 2 cm.
  Heightmap source = Flat(1.0);
  const BehaviourStep probe = StandingStep(source, 0.5, 0, 0, kFL);
  const Eigen::Vector2d hr = probe.start.foot_xy(kHR);
  AddSquare(&source, hr.x(), hr.y(), 0.04, 0.02);
  const PreparedStep step =
      PrepareBehaviourStep(source, StandingStep(source, 0.5, 0, 0, kFL), {}, ModificationParams{})
          .value();
  const Heightmap target = Flat(1.0);
  const PcaBasis basis = PcaBasis::Fit(FeaturesOnGrid(source, 0.02), 0.99).value();
  Algorithm2Params params;
  params.sampling.yaw_range = 0.1;
  params.components = std::min(8, basis.components());
  params.max_matches = 2;
  const StepMatches plain = Algorithm2Matcher::Create(target, basis, params).value().Match(step);
  EXPECT_TRUE(plain.matches.empty());
  EXPECT_GT(plain.foot_failures, 0u);
  params.modify = true;
  const StepMatches m = Algorithm2Matcher::Create(target, basis, params).value().Match(step);
  ASSERT_EQ(m.matches.size(), 2u);
  EXPECT_EQ(m.modified_matches, 2u);
  EXPECT_EQ(m.modification_refusals, 0u);
  const std::size_t k = StanceOf(step.modifications->stances(), kHR);
  for (const CheckedMatch& c : m.matches) {
    EXPECT_TRUE(c.modified);
    EXPECT_NEAR(c.deltas[k], -0.02, 1e-12);
  }
}

}  // namespace
}  // namespace trajlib::dog::transfer
