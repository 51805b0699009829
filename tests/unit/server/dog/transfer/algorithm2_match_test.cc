// Tests of algorithm 2's matcher: the proposals, the local search with its foot and clearance
// checks and the variance fallback, the exclusion of neighbourhoods, a step finding its shifted
// terrain.
#include "server/dog/transfer/algorithm2_match.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <tuple>

#include "tests/support/dog_placed_steps.h"
#include "tests/support/dog_terrains.h"

namespace trajlib::dog::transfer {
namespace {

using testing::AddBlock;
using testing::AddSquare;
using testing::StandingStep;

Heightmap Flat(double length = 1.5) {
  return Heightmap(0, -0.4, 0.005, static_cast<int>(std::lround(length / 0.005)) + 1, 161);
}

// A post 3 cm square and 40 cm tall whose edge reaches 1 cm into the trunk's left side
// (trunk box y <= 0.05) in the middle of a step standing at (x, 0) heading +x.
void AddPost(Heightmap* terrain, double x) {
  AddBlock(terrain, x - 0.015, 0.04, x + 0.015, 0.07, 0.4);
}

// A wide local search, so that a pose clear of the post lies within it.
Algorithm2Params WideSearch() {
  Algorithm2Params p;
  p.search_radius = 0.04;
  p.search_step = 0.01;
  return p;
}

TEST(Algorithm2MatchTest, WhenTheFeetTellNothingTheSearchGoesByClearance) {
  // Flat source, flat target with a post: every pose supports the feet equally, the pose
  // nearest to the proposal hits the post, and one 3 cm or more to the right clears it.
  const Heightmap source = Flat();
  const PreparedStep step = PrepareBehaviourStep(source, StandingStep(source, 0.6, 0, 0)).value();
  Heightmap target = source;
  AddPost(&target, 0.6);
  // The foot-error ties broken by the recorded pose alone (the default): the whole feature's
  // tie-break would step aside from the post by itself (below), before any clearance check.
  const Algorithm2Params params = WideSearch();
  const LocalSearch s = SearchAround(step, target, 0.6, 0.0, 0.0, 0.0, params, {});
  EXPECT_LT(s.foot_spread, 1e-6);
  ASSERT_EQ(s.outcome, LocalSearch::Outcome::kMatched);
  EXPECT_TRUE(s.fallback);
  ASSERT_TRUE(s.match.has_value());
  EXPECT_TRUE(s.match->by_clearance);
  EXPECT_TRUE(ClearancePasses(s.match->clearance_margin, params.clearance_tolerance));
  EXPECT_LE(s.match->match.frame.origin.y(), -0.01 + 1e-9);  // away from the post
  // The same without the fallback: the failure is final.
  Algorithm2Params no_fallback = params;
  no_fallback.informative_spread = 0;
  const LocalSearch f = SearchAround(step, target, 0.6, 0.0, 0.0, 0.0, no_fallback, {});
  EXPECT_EQ(f.outcome, LocalSearch::Outcome::kClearanceFailed);
  EXPECT_FALSE(f.fallback);
  EXPECT_FALSE(f.match.has_value());
  // With it, the pose of least foot error is already one whose terrain (mostly) leaves the
  // post out, and clear of it.
  Algorithm2Params by_feature = params;
  by_feature.tie_by_feature = true;
  const LocalSearch d = SearchAround(step, target, 0.6, 0.0, 0.0, 0.0, by_feature, {});
  ASSERT_EQ(d.outcome, LocalSearch::Outcome::kMatched);
  EXPECT_FALSE(d.fallback);
  EXPECT_TRUE(ClearancePasses(d.match->clearance_margin, params.clearance_tolerance));
  EXPECT_LE(d.match->match.frame.origin.y(), -0.01 + 1e-9);
}

TEST(Algorithm2MatchTest, WhenTheFeetAreInformedAFailedClearanceIsFinal) {
  // Pads of different heights under the feet, on source and target: the foot error is least
  // where the step was and grows around it, so the failed clearance check there is final.
  Heightmap source = Flat();
  const double pads[4] = {0.05, 0.0, 0.04, 0.01};
  for (Leg leg : kAllLegs) {
    const Eigen::Vector2d p = Eigen::Vector2d(0.6, 0) + testing::HomeFootXy(leg);
    AddSquare(&source, p.x(), p.y(), 0.03, pads[leg]);
  }
  const PreparedStep step = PrepareBehaviourStep(source, StandingStep(source, 0.6, 0, 0)).value();
  const Algorithm2Params params = WideSearch();
  // Without the post it matches where it was.
  const LocalSearch clear = SearchAround(step, source, 0.6, 0.0, 0.0, 0.0, params, {});
  ASSERT_EQ(clear.outcome, LocalSearch::Outcome::kMatched);
  EXPECT_FALSE(clear.match->by_clearance);
  EXPECT_LT((clear.match->match.frame.origin - step.source.frame.origin).norm(), 1e-6);
  EXPECT_NEAR(clear.match->feet.error, 0, 1e-9);
  Heightmap target = source;
  AddPost(&target, 0.6);
  const LocalSearch s = SearchAround(step, target, 0.6, 0.0, 0.0, 0.0, params, {});
  EXPECT_GT(s.foot_spread, params.informative_spread);
  EXPECT_EQ(s.outcome, LocalSearch::Outcome::kClearanceFailed);
  EXPECT_FALSE(s.fallback);
}

TEST(Algorithm2MatchTest, AnUnsupportedFootEndsTheSearch) {
  const Heightmap source = Flat();
  const PreparedStep step = PrepareBehaviourStep(source, StandingStep(source, 0.6, 0, 0)).value();
  Heightmap target = source;
  const Eigen::Vector2d fl = step.source.start.foot_xy(kFL);
  AddSquare(&target, fl.x(), fl.y(), 0.12, 0.04);  // wider than the search
  const LocalSearch s = SearchAround(step, target, 0.6, 0.0, 0.0, 0.0, Algorithm2Params{}, {});
  EXPECT_EQ(s.outcome, LocalSearch::Outcome::kFootFailed);
  // Every pose excluded: nothing searched.
  const LocalSearch none =
      SearchAround(step, source, 0.6, 0.0, 0.0, 0.0, Algorithm2Params{}, {{0.6, 0.0}});
  EXPECT_EQ(none.outcome, LocalSearch::Outcome::kNoPose);
  EXPECT_EQ(none.poses, 0u);
}

// The step standing with FL on a 3 cm block at x ≈ 0.5; the terrain with the block also at
// FL's place for steps standing at each of `places` (x, heading +x).
Heightmap BlockTerrain(const std::vector<double>& places, double length) {
  Heightmap t = Flat(length);
  for (double x : places) {
    const Eigen::Vector2d p = Eigen::Vector2d(x, 0) + testing::HomeFootXy(kFL);
    AddSquare(&t, p.x(), p.y(), 0.04, 0.03);
  }
  return t;
}

TEST(Algorithm2MatchTest, EveryMatchExcludesItsNeighbourhood) {
  const Heightmap source = BlockTerrain({0.5}, 1.0);
  const PreparedStep step =
      PrepareBehaviourStep(source, StandingStep(source, 0.5, 0, 0, kHR)).value();
  // Two copies far apart (0.5 and 1.3) and a near duplicate of the first, 8 cm on.
  const Heightmap target = BlockTerrain({0.5, 0.58, 1.3}, 1.8);
  const PcaBasis basis = PcaBasis::Fit(FeaturesOnGrid(target, 0.02), 0.99).value();
  Algorithm2Params params;
  params.sampling.yaw_range = 0.1;  // headings −5°, 0, 5°: the matches differ by place only
  params.components = std::min(8, basis.components());
  Algorithm2Matcher matcher = Algorithm2Matcher::Create(target, basis, params).value();
  const StepMatches m = matcher.Match(step);
  EXPECT_GT(m.proposals, m.searched);
  EXPECT_GT(m.foot_failures, 0u);  // flat ground: FL finds no block
  ASSERT_EQ(m.matches.size(), 2u);
  // One at the pair of near copies, one at the far copy.
  std::vector<double> xs;
  for (const CheckedMatch& c : m.matches) xs.push_back(c.match.frame.origin.x());
  std::sort(xs.begin(), xs.end());
  EXPECT_LT(std::abs(xs[0] - 0.54), 0.06) << xs[0];
  EXPECT_NEAR(xs[1], 1.3, 0.021);
  for (const CheckedMatch& c : m.matches) {
    EXPECT_TRUE(FootCheckPasses(c.feet, params.max_foot_change));
    EXPECT_NEAR(c.match.frame.origin.z(), step.source.frame.origin.z(), 0.011);
  }
  // A small neighbourhood lets the near duplicate match too.
  params.exclusion_radius = 0.05;
  Algorithm2Matcher loose = Algorithm2Matcher::Create(target, basis, params).value();
  const StepMatches more = loose.Match(step);
  // (The foot check asks only for FL on a block: turned poses around each block match too.)
  int near_pair = 0;
  bool at_far = false;
  std::string where;
  for (const CheckedMatch& c : more.matches) {
    const double x = c.match.frame.origin.x();
    near_pair += x > 0.4 && x < 0.7;
    at_far |= std::abs(x - 1.3) < 0.021;
    where += " (" + std::to_string(x) + ", " + std::to_string(c.match.frame.origin.y()) + ", " +
             std::to_string(c.match.frame.yaw) + ")";
  }
  EXPECT_GE(near_pair, 2) << where;
  EXPECT_TRUE(at_far) << where;
  // At most one match when asked.
  params.max_matches = 1;
  EXPECT_EQ(Algorithm2Matcher::Create(target, basis, params).value().Match(step).matches.size(),
            1u);
}

TEST(Algorithm2MatchTest, OnItsOwnCourseAStepsFirstMatchIsWhereItWasRecorded) {
  // A course uniform across (a 2 cm step up at x = 0.75 from side to side), and a step off the
  // sampling grid (3 mm, 7 mm, 1.7°) whose window reaches the edge: many poses fit it about
  // equally (across the course, and turned: the feet all stand on the flat part), the grid's
  // nearest one worse than some turned ones. Its first match is its own place, so that steps
  // recorded one after another, matched back each on its own, still follow on.
  Heightmap course = Flat();
  AddBlock(&course, 0.75, -0.4, 1.5, 0.4, 0.02);
  const PcaBasis basis = PcaBasis::Fit(FeaturesOnGrid(course, 0.02), 0.99).value();
  Algorithm2Params params;
  params.components = std::min(8, basis.components());
  Algorithm2Matcher matcher = Algorithm2Matcher::Create(course, basis, params).value();
  for (const auto& [x, y, yaw] : {std::tuple{0.613, 0.007, 0.03}, std::tuple{0.2, 0.0, 0.0}}) {
    const PreparedStep step = PrepareBehaviourStep(course, StandingStep(course, x, y, yaw)).value();
    const StepMatches m = matcher.Match(step);
    ASSERT_FALSE(m.matches.empty()) << x;
    EXPECT_GT(m.matches.size(), 1u) << x;  // and elsewhere across the course
    const LocalFrame& first = m.matches.front().match.frame;
    EXPECT_LT((first.origin.head<2>() - step.source.frame.origin.head<2>()).norm(), 1e-6)
        << x << ": " << first.origin.x() << ", " << first.origin.y() << ", " << first.yaw;
    EXPECT_NEAR(first.yaw, step.source.frame.yaw, 1e-6) << x;
  }
}

TEST(Algorithm2MatchTest, WhereTheFeetTieTheTerrainTurnsTheStepWithWhatItCrosses) {
  // A trench 4 cm wide and 10 cm deep across the course between the fore and hind feet; the
  // target is the same course turned 5° about the step's place. Every pose of the local search
  // finds the feet on flat ground; only the turned heading lines the trench up as recorded.
  Heightmap source = Flat();
  const double x = 0.6;
  AddBlock(&source, x - 0.02, -0.5, x + 0.02, 0.5, -0.10);
  const PreparedStep step = PrepareBehaviourStep(source, StandingStep(source, x, 0, 0)).value();
  const Eigen::Vector2d o = step.source.frame.origin.head<2>();
  const double turn = 5 * std::numbers::pi / 180;
  const Heightmap target = testing::MovedTerrain(source, turn, o - Eigen::Rotation2Dd(turn) * o);
  Algorithm2Params params;
  params.tie_by_feature = true;
  const LocalSearch s = SearchAround(step, target, o.x(), o.y(), 0.0, 0.0, params, {});
  ASSERT_EQ(s.outcome, LocalSearch::Outcome::kMatched);
  EXPECT_LT(s.foot_spread, 1e-6);  // the feet told nothing
  EXPECT_NEAR(s.match->match.frame.yaw, turn, 1e-9);
  EXPECT_LT((s.match->match.frame.origin.head<2>() - o).norm(), 1e-9);
  // Without the feature's tie-break (the default) the recorded heading wins.
  const LocalSearch t = SearchAround(step, target, o.x(), o.y(), 0.0, 0.0, Algorithm2Params{}, {});
  ASSERT_EQ(t.outcome, LocalSearch::Outcome::kMatched);
  EXPECT_NEAR(t.match->match.frame.yaw, 0.0, 1e-9);
}

TEST(Algorithm2MatchTest, AStepLandsOnTheShiftOfItsTerrain) {
  const Heightmap source = testing::RocksCourse(3);
  const Eigen::Vector2d shift(0.15, 0.05);
  const Heightmap target = testing::MovedTerrain(source, 0, shift);
  const PcaBasis basis = PcaBasis::Fit(FeaturesOnGrid(source, 0.03), 0.95).value();
  Algorithm2Params params;
  params.max_matches = 3;
  Algorithm2Matcher matcher = Algorithm2Matcher::Create(target, basis, params).value();
  for (const auto& [x, y, yaw] : {std::tuple{0.6, 0.0, 0.0}, std::tuple{0.85, 0.05, 0.2}}) {
    const PreparedStep step = PrepareBehaviourStep(source, StandingStep(source, x, y, yaw)).value();
    const StepMatches m = matcher.Match(step);
    ASSERT_FALSE(m.matches.empty()) << x;
    const CheckedMatch& best = m.matches.front();
    const Eigen::Vector2d expected = step.source.frame.origin.head<2>() + shift;
    EXPECT_LT((best.match.frame.origin.head<2>() - expected).norm(), 0.006) << x;
    EXPECT_LT(std::abs(std::remainder(best.match.frame.yaw - step.source.frame.yaw,
                                      2 * std::numbers::pi)),
              0.05)
        << x;
    EXPECT_NEAR(best.match.frame.origin.z(), step.source.frame.origin.z(), 0.005);
    EXPECT_LT(best.feet.error, 0.003);
    EXPECT_FALSE(best.by_clearance);
    // The motion moves the start feet onto the same ground.
    const Stance moved = MoveStance(step.source.start, best.match.motion);
    for (Leg leg : kAllLegs) {
      EXPECT_NEAR(moved.foot(leg).z() - target.Height(moved.foot_xy(leg)), kFootRadius, 0.01);
    }
  }
}

TEST(Algorithm2MatchTest, AChainedPoseIsCheckedWhereTheMotionPutsIt) {
  // On a copy of its rocks turned by 15° and shifted, the terrain's own motion puts a step
  // exactly on its ground: matched there, at that frame, with the neighbour's error.
  const Heightmap source = testing::RocksCourse(3);
  const double yaw = 15 * std::numbers::pi / 180;
  const Eigen::Vector2d shift(0.1, 0.05);
  const Heightmap target = testing::MovedTerrain(source, yaw, shift);
  const PcaBasis basis = PcaBasis::Fit(FeaturesOnGrid(source, 0.03), 0.95).value();
  const Algorithm2Matcher matcher = Algorithm2Matcher::Create(target, basis, {}).value();
  const PreparedStep step = PrepareBehaviourStep(source, StandingStep(source, 0.6, 0, 0)).value();
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  motion.translation() = Eigen::Vector3d(shift.x(), shift.y(), 0);
  const LocalFrame at = ChainedFrame(step, motion);
  EXPECT_LT((at.origin - motion * step.source.frame.origin).norm(), 1e-12);
  EXPECT_NEAR(at.yaw, step.source.frame.yaw + yaw, 1e-12);
  const LocalSearch s = matcher.Chain(step, at, 1e-6);
  EXPECT_EQ(s.poses, 1u);
  ASSERT_EQ(s.outcome, LocalSearch::Outcome::kMatched);
  ASSERT_TRUE(s.match.has_value());
  EXPECT_TRUE(s.match->chained);
  EXPECT_EQ(s.match->match.error, 1e-6);
  EXPECT_LT((s.match->match.frame.origin.head<2>() - at.origin.head<2>()).norm(), 1e-12);
  EXPECT_NEAR(s.match->match.frame.yaw, at.yaw, 1e-12);
  EXPECT_LT(s.match->feet.error, 0.003);

  // On flat ground with a post, the one pose is all that is checked (the default): a step moved
  // onto the post fails, where a local search would have stepped aside (the test above); moved
  // beside it, it passes. With the chain's local search (1 cm, 2.5°) the step moved onto the
  // post is matched within 1 cm of there, clear of it.
  const Heightmap flat = Flat();
  const PreparedStep standing = PrepareBehaviourStep(flat, StandingStep(flat, 0.5, 0, 0)).value();
  Heightmap posted = flat;
  AddPost(&posted, 0.9);
  const Algorithm2Matcher exact = Algorithm2Matcher::Create(posted, basis, {}).value();
  const Eigen::Isometry3d onto(Eigen::Translation3d(0.4, 0, 0));
  const LocalSearch hit = exact.Chain(standing, ChainedFrame(standing, onto), 0);
  EXPECT_EQ(hit.poses, 1u);
  EXPECT_NE(hit.outcome, LocalSearch::Outcome::kMatched);
  EXPECT_FALSE(hit.match.has_value());
  const Eigen::Isometry3d beside(Eigen::Translation3d(0.2, 0, 0));
  const LocalSearch clear = exact.Chain(standing, ChainedFrame(standing, beside), 0);
  ASSERT_EQ(clear.outcome, LocalSearch::Outcome::kMatched);
  EXPECT_NEAR(clear.match->match.frame.origin.x(), standing.source.frame.origin.x() + 0.2, 1e-12);

  Algorithm2Params wider;
  wider.chain_search_radius = 0.01;
  wider.chain_search_yaw = 2.5 * std::numbers::pi / 180;
  const Algorithm2Matcher around = Algorithm2Matcher::Create(posted, basis, wider).value();
  const LocalSearch aside = around.Chain(standing, ChainedFrame(standing, onto), 0);
  EXPECT_GT(aside.poses, 1u);
  ASSERT_EQ(aside.outcome, LocalSearch::Outcome::kMatched);
  EXPECT_TRUE(aside.match->chained);
  const LocalFrame there = ChainedFrame(standing, onto);
  const double moved = (aside.match->match.frame.origin.head<2>() - there.origin.head<2>()).norm();
  EXPECT_GT(moved, 0.001);
  EXPECT_LE(moved, std::sqrt(2.0) * 0.01 + 1e-9);
  EXPECT_TRUE(
      ClearancePasses(aside.match->clearance_margin, Algorithm2Params{}.clearance_tolerance));
}

TEST(Algorithm2MatchTest, CandidatesAreTheSampledPosesInAscendingError) {
  const Heightmap source = testing::RocksCourse(3);
  const Heightmap target = testing::MovedTerrain(source, 0, Eigen::Vector2d(0.1, 0));
  const PcaBasis basis = PcaBasis::Fit(FeaturesOnGrid(source, 0.03), 0.95).value();
  MatchParams mp;
  mp.components = 8;
  TargetFeatures features = TargetFeatures::Create(target, basis, mp).value();
  const SourceStep step = MakeSourceStep(source, StandingStep(source, 0.7, 0, 0).start).value();
  const double cutoff = 464 * 0.008 * 0.008;
  const std::vector<TargetFeatures::Candidate> c = features.Candidates(step, cutoff);
  ASSERT_FALSE(c.empty());
  // Ascending by tiers of tie_error; within a tier, nearest to the step's own pose first.
  auto tier = [&](const TargetFeatures::Candidate& x) {
    return std::floor(x.error / mp.tie_error);
  };
  auto away = [&](const TargetFeatures::Candidate& x) {
    return (Eigen::Vector2d(x.x, x.y) - step.frame.origin.head<2>()).norm() +
           1e-3 * std::abs(x.yaw - step.frame.yaw);
  };
  double least = c[0].error;
  for (size_t i = 0; i < c.size(); ++i) {
    EXPECT_LE(c[i].error, cutoff);
    least = std::min(least, c[i].error);
    if (i > 0) {
      EXPECT_LE(tier(c[i - 1]), tier(c[i]));
      if (tier(c[i - 1]) == tier(c[i])) {
        EXPECT_LE(away(c[i - 1]), away(c[i]) + 1e-12);
      }
    }
    EXPECT_LE(std::abs(c[i].yaw), mp.yaw_range + 1e-9);
  }
  EXPECT_LT(c[0].error, least + mp.tie_error);
  EXPECT_LT(
      (Eigen::Vector2d(c[0].x, c[0].y) - step.frame.origin.head<2>() - Eigen::Vector2d(0.1, 0))
          .norm(),
      0.03);
  EXPECT_TRUE(features.Candidates(step, least / 2).empty());
}

TEST(Algorithm2MatchTest, RefusesBadParameters) {
  const Heightmap ground = Flat();
  const PcaBasis basis = PcaBasis::Fit(FeaturesOnGrid(BlockTerrain({0.5}, 1.0), 0.02)).value();
  for (auto spoil : std::vector<void (*)(Algorithm2Params*)>{
           [](Algorithm2Params* p) { p->components = 0; },
           [](Algorithm2Params* p) { p->search_step = 0; },
           [](Algorithm2Params* p) { p->search_yaw_step = -1; },
           [](Algorithm2Params* p) { p->max_foot_change = -0.01; },
           [](Algorithm2Params* p) { p->exclusion_radius = -1; },
           [](Algorithm2Params* p) { p->chain_search_radius = -0.01; },
           [](Algorithm2Params* p) { p->chain_follow = 0; },
           [](Algorithm2Params* p) { p->chain_follow_yaw = std::nan(""); },
           [](Algorithm2Params* p) { p->feature_tie = -1e-6; },
           [](Algorithm2Params* p) { p->sampling.position_step = 0; }}) {
    Algorithm2Params p;
    spoil(&p);
    EXPECT_FALSE(Algorithm2Matcher::Create(ground, basis, p).ok());
  }
}

}  // namespace
}  // namespace trajlib::dog::transfer
