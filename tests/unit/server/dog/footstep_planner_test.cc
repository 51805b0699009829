// Tests of server/dog/footstep_planner.h: plans respect the monitor, IK and the terrain; the
// anytime answer; the statuses. Budgets are expansion counts, never wall-clock.
#include "server/dog/footstep_planner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "drivers/dog/flight_path.h"
#include "drivers/dog/terrain_generators.h"

namespace trajlib::dog {
namespace {

// The home stance with the trunk over (x, y), heading +x, feet resting on the terrain.
Stance HomeStance(const Heightmap& terrain, double x, double y) {
  Stance s;
  for (Leg leg : kAllLegs) {
    const Eigen::Vector3d n = NominalFoot(leg);
    s.set_foot(leg, {x + n.x(), y + n.y(), terrain.Height(x + n.x(), y + n.y()) + kFootRadius});
  }
  return s;
}

// The planner on `terrain`; fails the test when Create refuses.
std::unique_ptr<FootstepPlanner> MakePlanner(Heightmap terrain,
                                             const FootstepPlannerParams& params = {}) {
  StatusOr<std::unique_ptr<FootstepPlanner>> planner =
      FootstepPlanner::Create(std::move(terrain), params);
  EXPECT_TRUE(planner.ok()) << planner.status().ToString();
  return planner.ok() ? std::move(planner).value() : nullptr;
}

FootstepPlannerLimits Expansions(uint64_t n) {
  FootstepPlannerLimits limits;
  limits.time = std::chrono::seconds(120);  // never the binding limit in these tests
  limits.max_expansions = n;
  return limits;
}

FootstepRequest Forward(const Heightmap& terrain, double distance) {
  const Eigen::Vector2d start = CourseStart();
  FootstepRequest request;
  request.start = HomeStance(terrain, start.x(), start.y());
  request.goal.center = start + Eigen::Vector2d(distance, 0.0);
  request.goal.radius = 0.05;
  request.first_leg = kFL;
  return request;
}

Heightmap Generate(TerrainKind kind, uint64_t seed, const TerrainOptions& options = {}) {
  StatusOr<Heightmap> t = GenerateTerrain(kind, seed, options);
  EXPECT_TRUE(t.ok()) << t.status().ToString();
  return *t;
}

// Every step follows the crawl, starts where the foot is, lands resting on the terrain, passes
// the safety monitor, and leaves a stance whose implied body reaches all four feet.
void ExpectPlanIsExecutable(const FootstepPlanner& planner, const FootstepPlan& plan) {
  ASSERT_EQ(plan.stances.size(), plan.steps.size() + 1);
  for (std::size_t i = 0; i < plan.steps.size(); ++i) {
    const Step& step = plan.steps[i];
    const Stance& before = plan.stances[i];
    const Stance& after = plan.stances[i + 1];
    SCOPED_TRACE(testing::Message() << "step " << i << " " << LegName(step.leg));
    if (i > 0) {
      EXPECT_EQ(step.leg, NextInCrawl(plan.steps[i - 1].leg));
    }
    EXPECT_TRUE(step.from.isApprox(before.foot(step.leg)));
    EXPECT_EQ(after, Apply(before, step));
    EXPECT_NEAR(step.to.z(), planner.terrain().Height(step.to.x(), step.to.y()) + kFootRadius,
                1e-9);
    EXPECT_LE((step.to - step.from).head<2>().norm(), planner.params().max_step_length + 1e-9);
    const SafetyVerdict verdict = CheckStep(before, step, planner.params().safety);
    EXPECT_TRUE(verdict.safe()) << verdict.ToString();
    // The support the plan creates keeps the margin; only the start's own may not.
    const SafetyLimits& limits = planner.params().safety;
    const double margin = planner.params().safety_margin;
    EXPECT_GE(verdict.next_inradius, limits.min_inradius + margin - 1e-12) << verdict.ToString();
    EXPECT_LE(verdict.diagonal, limits.max_diagonal - margin + 1e-12) << verdict.ToString();
    if (i > 0) {
      EXPECT_GE(verdict.inradius, limits.min_inradius + margin - 1e-12) << verdict.ToString();
    }
    const Eigen::Isometry3d body = ImpliedBodyPose(planner.terrain(), after);
    const Status reach = CheckReachable(body, after, planner.params().body);
    EXPECT_TRUE(reach.ok()) << reach.ToString();
    EXPECT_TRUE(std::isfinite(planner.foothold_cost().Cost(step.to.x(), step.to.y())));
  }
}

TEST(FootstepPlannerTest, FlatPlanReachesTheGoalWithSafeReachableSteps) {
  FootstepPlannerParams params;
  params.support_weight = 1.0;  // off by default; its cost is checked below
  const std::unique_ptr<FootstepPlanner> planner_owned =
      MakePlanner(Generate(TerrainKind::kFlat, 1), params);
  ASSERT_NE(planner_owned, nullptr);
  const FootstepPlanner& planner = *planner_owned;
  const FootstepRequest request = Forward(planner.terrain(), 0.4);
  const FootstepPlan plan = planner.Plan(request, Expansions(2000));
  ASSERT_EQ(plan.status, PlannerStatus::kExactSolution) << plan.message;
  ASSERT_FALSE(plan.steps.empty());
  EXPECT_EQ(plan.steps.front().leg, kFL);
  EXPECT_EQ(plan.goal_distance, 0.0);
  const Eigen::Vector2d end = Centroid(plan.stances.back()).head<2>();
  EXPECT_LE((end - request.goal.center).norm(), request.goal.radius + 1e-9);
  EXPECT_EQ(plan.stances.front(), request.start);
  // 0.4 m at most 5 cm of centroid per step: at least 8 steps; on flat ground the cost is one
  // per step plus the support cost of next in-circles below the preferred radius.
  EXPECT_GE(plan.steps.size(), 8u);
  const FootstepPlannerParams& p = planner.params();
  double cost = 0;
  for (std::size_t i = 0; i < plan.steps.size(); ++i) {
    const SafetyVerdict v = CheckStep(plan.stances[i], plan.steps[i], p.safety);
    cost += p.step_cost +
            p.support_weight * std::max(0.0, p.preferred_inradius - v.next_inradius) / 0.01;
  }
  EXPECT_NEAR(plan.cost, cost, 1e-9);
  EXPECT_GE(plan.epsilon, 1.0);
  EXPECT_LE(plan.expansions, 2000u);
  ExpectPlanIsExecutable(planner, plan);
}

TEST(FootstepPlannerTest, ReachesADiagonalGoal) {
  const std::unique_ptr<FootstepPlanner> planner_owned =
      MakePlanner(Generate(TerrainKind::kFlat, 1));
  ASSERT_NE(planner_owned, nullptr);
  const FootstepPlanner& planner = *planner_owned;
  FootstepRequest request = Forward(planner.terrain(), 0.3);
  request.goal.center.y() += 0.15;
  const FootstepPlan plan = planner.Plan(request, Expansions(2000));
  ASSERT_EQ(plan.status, PlannerStatus::kExactSolution) << plan.message;
  ExpectPlanIsExecutable(planner, plan);
  EXPECT_GT(Centroid(plan.stances.back()).y(), Centroid(request.start).y() + 0.09);
}

TEST(FootstepPlannerTest, HonoursTheFirstLegOrPicksOne) {
  const std::unique_ptr<FootstepPlanner> planner_owned =
      MakePlanner(Generate(TerrainKind::kFlat, 1));
  ASSERT_NE(planner_owned, nullptr);
  const FootstepPlanner& planner = *planner_owned;
  FootstepRequest request = Forward(planner.terrain(), 0.2);
  request.first_leg = kHR;
  const FootstepPlan hr = planner.Plan(request, Expansions(2000));
  ASSERT_EQ(hr.status, PlannerStatus::kExactSolution) << hr.message;
  EXPECT_EQ(hr.steps.front().leg, kHR);
  ExpectPlanIsExecutable(planner, hr);
  request.first_leg.reset();
  const FootstepPlan any = planner.Plan(request, Expansions(2000));
  ASSERT_EQ(any.status, PlannerStatus::kExactSolution) << any.message;
  ExpectPlanIsExecutable(planner, any);
}

TEST(FootstepPlannerTest, NoFootholdLandsInTheGap) {
  // The generated gap (12-16 cm) is meant to be too wide to step across; whatever the planner
  // returns, no foot is put into the trench or on its rim.
  const Heightmap gap = Generate(TerrainKind::kGap, 1);
  const std::unique_ptr<FootstepPlanner> planner_owned = MakePlanner(gap);
  ASSERT_NE(planner_owned, nullptr);
  const FootstepPlanner& planner = *planner_owned;
  const FootstepPlan plan = planner.Plan(Forward(gap, 0.6), Expansions(3000));
  EXPECT_NE(plan.status, PlannerStatus::kInvalidStart);
  EXPECT_FALSE(plan.steps.empty());  // it walks up to the gap at least
  ExpectPlanIsExecutable(planner, plan);
  for (const Step& step : plan.steps) {
    EXPECT_GT(gap.Height(step.to.x(), step.to.y()), -0.01) << step.to.transpose();
    // No node within 2 cm of the foot lies in the trench either.
    for (double dx : {-0.02, 0.0, 0.02}) {
      EXPECT_GT(gap.Height(step.to.x() + dx, step.to.y()), -0.01) << step.to.transpose();
    }
  }
}

TEST(FootstepPlannerTest, StepsAcrossANarrowTrenchWithoutTouchingIt) {
  // A hand-made 6 cm trench, 0.2 m deep, 0.25 m ahead of the start: crossable.
  Heightmap map = Generate(TerrainKind::kFlat, 1);
  const double x_trench = CourseStart().x() + 0.25;
  for (int iy = 0; iy < map.ny(); ++iy) {
    for (int ix = 0; ix < map.nx(); ++ix) {
      if (std::abs(map.NodePosition(ix, iy).x() - x_trench) <= 0.03) map.at(ix, iy) = -0.2;
    }
  }
  const std::unique_ptr<FootstepPlanner> planner_owned = MakePlanner(map);
  ASSERT_NE(planner_owned, nullptr);
  const FootstepPlanner& planner = *planner_owned;
  const FootstepPlan plan = planner.Plan(Forward(map, 0.5), Expansions(5000));
  ASSERT_EQ(plan.status, PlannerStatus::kExactSolution) << plan.message;
  ExpectPlanIsExecutable(planner, plan);
  for (const Step& step : plan.steps) {
    EXPECT_GT(std::abs(step.to.x() - x_trench), 0.03 + 0.02) << step.to.transpose();
  }
  for (Leg leg : kAllLegs) EXPECT_GT(plan.stances.back().foot(leg).x(), x_trench);
}

TEST(FootstepPlannerTest, FootholdsOnRocksAvoidSteepCells) {
  const Heightmap rocks = Generate(TerrainKind::kModularRocks, 1);
  const std::unique_ptr<FootstepPlanner> planner_owned = MakePlanner(rocks);
  ASSERT_NE(planner_owned, nullptr);
  const FootstepPlanner& planner = *planner_owned;
  const FootstepPlan plan = planner.Plan(Forward(rocks, 0.6), Expansions(10000));
  ASSERT_EQ(plan.status, PlannerStatus::kExactSolution) << plan.message;
  ExpectPlanIsExecutable(planner, plan);
  const double max_slope = planner.params().foothold.max_slope;
  int on_rock = 0;
  for (const Step& step : plan.steps) {
    const FootholdFeatures f = planner.foothold_cost().Features(step.to.x(), step.to.y());
    EXPECT_LE(f.slope, max_slope) << step.to.transpose();
    EXPECT_LE(f.edge_height, planner.params().foothold.max_edge_height);
    // The heightmap's own normal (one-cell differences) agrees within a few degrees.
    const double normal_slope = std::acos(rocks.Normal(step.to.x(), step.to.y()).z());
    EXPECT_LE(normal_slope, max_slope + 0.1) << step.to.transpose();
    if (rocks.Height(step.to.x(), step.to.y()) > 0.005) ++on_rock;
  }
  // The board is packed with rocks: some footholds are on them (the test is not vacuous).
  EXPECT_GT(on_rock, 0);
}

// A planner made from another with a new slope limit shares its terrain and plans exactly as one
// built afresh with that limit; so does one whose radii change (its features are computed anew).
TEST(FootstepPlannerTest, APlannerWithOtherParamsPlansAsOneBuiltAfresh) {
  const Heightmap rocks = Generate(TerrainKind::kModularRocks, 1);
  const std::unique_ptr<FootstepPlanner> base = MakePlanner(rocks);
  ASSERT_NE(base, nullptr);
  FootstepPlannerParams steep;
  steep.foothold.max_slope = 0.35;
  FootstepPlannerParams wide = steep;
  wide.foothold.edge_radius = 0.04;
  for (const FootstepPlannerParams& params : {steep, wide}) {
    StatusOr<std::unique_ptr<FootstepPlanner>> derived = base->WithParams(params);
    ASSERT_TRUE(derived.ok()) << derived.status().ToString();
    EXPECT_EQ(&(*derived)->terrain(), &base->terrain());  // shared, not copied
    const std::unique_ptr<FootstepPlanner> fresh = MakePlanner(rocks, params);
    ASSERT_NE(fresh, nullptr);
    for (double x = rocks.x0(); x <= rocks.x_max(); x += 0.05) {
      for (double y = rocks.y0(); y <= rocks.y_max(); y += 0.05) {
        ASSERT_EQ((*derived)->LatticeCost(x, y), fresh->LatticeCost(x, y)) << x << ", " << y;
      }
    }
    const FootstepPlan a = (*derived)->Plan(Forward(rocks, 0.6), Expansions(10000));
    const FootstepPlan b = fresh->Plan(Forward(rocks, 0.6), Expansions(10000));
    EXPECT_EQ(a.status, b.status) << a.message;
    EXPECT_FALSE(a.steps.empty()) << a.message;
    EXPECT_EQ(a.cost, b.cost);
    ASSERT_EQ(a.steps.size(), b.steps.size());
    for (size_t i = 0; i < a.steps.size(); ++i) {
      EXPECT_EQ(a.steps[i].leg, b.steps[i].leg) << i;
      EXPECT_EQ(a.steps[i].to, b.steps[i].to) << i;
    }
  }
  FootstepPlannerParams bad;
  bad.foothold.max_slope = -1;
  EXPECT_EQ(base->WithParams(bad).status().code(), StatusCode::kInvalidArgument);
}

// Without the margin the plans sit on the monitor's limits (which is why it exists: measured
// feet land a millimetre or two off and the monitor then objects); with it none comes closer.
TEST(FootstepPlannerTest, PlansKeepTheSafetyMarginOnTheSupportTheyCreate) {
  const Heightmap rocks = Generate(TerrainKind::kModularRocks, 1);
  auto closest = [&](double margin) {
    FootstepPlannerParams params;
    params.safety_margin = margin;
    const std::unique_ptr<FootstepPlanner> planner_owned = MakePlanner(rocks, params);
    if (planner_owned == nullptr) return -std::numeric_limits<double>::infinity();  // failed
    const FootstepPlanner& planner = *planner_owned;
    const FootstepPlan plan = planner.Plan(Forward(rocks, 0.6), Expansions(10000));
    EXPECT_EQ(plan.status, PlannerStatus::kExactSolution) << margin << ": " << plan.message;
    ExpectPlanIsExecutable(planner, plan);
    double closest = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < plan.steps.size(); ++i) {
      const SafetyVerdict v = CheckStep(plan.stances[i], plan.steps[i], params.safety);
      closest = std::min({closest, v.next_inradius - params.safety.min_inradius,
                          params.safety.max_diagonal - v.diagonal});
    }
    return closest;
  };
  EXPECT_LT(closest(0.0), 0.002);
  EXPECT_GE(closest(0.002), 0.002 - 1e-12);
  EXPECT_GE(closest(0.004), 0.004 - 1e-12);
}

// The flight path the executor flies (FlightPathPoints) is within the leg's reach, with the
// planner's hip-roll reserve, at every control point and segment middle, from the body as the
// planner models it while the foot swings (footstep_planner.h: moving from B1 towards B2' and
// turning from the stance before the step towards the one after it, by the fraction of the path
// flown). Checking only the lift-off, highest and set-down points let through hind-foot paths
// that met the hip-roll limit while rising towards a rock as the body turned.
TEST(FootstepPlannerTest, PlannedFlightPathsStayWithinReach) {
  // The demo's course (deploy/demo): two boards of modular rocks, seed 2, a 0.3 m run-out.
  TerrainOptions two;
  two.boards = 2;
  StatusOr<Heightmap> course = AppendRunout(Generate(TerrainKind::kModularRocks, 2, two), 0.3);
  ASSERT_TRUE(course.ok()) << course.status().ToString();
  const Heightmap& rocks = *course;
  const std::unique_ptr<FootstepPlanner> planner_owned = MakePlanner(rocks);
  ASSERT_NE(planner_owned, nullptr);
  const FootstepPlanner& planner = *planner_owned;
  const FootstepPlannerParams& p = planner.params();
  const FootstepPlan plan = planner.Plan(Forward(rocks, 1.2), Expansions(20000));
  ASSERT_EQ(plan.status, PlannerStatus::kExactSolution) << plan.message;
  BodyPoseParams reach = p.body;
  reach.hip_roll_margin = p.swing_roll_margin;
  auto b1_of = [&](const Stance& s, Leg flight) {
    return WeightedSupportPoint(s, flight, p.single_weight, p.action_weight, p.non_action_weight);
  };
  int interior = 0;
  for (std::size_t i = 0; i < plan.steps.size(); ++i) {
    const Step& step = plan.steps[i];
    const Stance& before = plan.stances[i];
    const Stance& after = plan.stances[i + 1];
    const Eigen::Vector2d b1 = b1_of(before, step.leg);
    const Eigen::Vector2d b2 = b1_of(after, NextInCrawl(step.leg));
    const Triangle2d t = SupportTriangle(before, step.leg);
    const Eigen::Vector2d b2p = StayInTriangle(b1, b2, t, p.body_margin);  // B2'
    const double turn = (b2 - b1).norm() > 1e-9 ? (b2p - b1).norm() / (b2 - b1).norm() : 1.0;
    const std::vector<Eigen::Vector3d> path =
        FlightPathPoints(rocks, step.from, step.to, p.swing_clearance, p.swing_sample);
    std::vector<double> flown(path.size(), 0.0);
    for (std::size_t k = 1; k < path.size(); ++k) {
      flown[k] = flown[k - 1] + (path[k] - path[k - 1]).norm();
    }
    auto reachable = [&](const Eigen::Vector3d& x, double at) {
      const double u = flown.back() > 0 ? at / flown.back() : 0.0;
      const Eigen::Quaterniond q =
          StanceOrientation(before).slerp(u * turn, StanceOrientation(after));
      return Reachable(BodyPoseAt(rocks, q, b1 + u * (b2p - b1), p.body), step.leg, x, reach);
    };
    // path = from, from + lift, (hull points), target + lift, target; the lift-off and the
    // set-down points are checked from the bodies at B1 and B2' instead.
    for (std::size_t k = 2; k + 2 < path.size(); ++k) {
      ++interior;
      EXPECT_TRUE(reachable(path[k], flown[k])) << "step " << i << " point " << k;
    }
    for (std::size_t k = 1; k + 2 < path.size(); ++k) {
      EXPECT_TRUE(reachable(0.5 * (path[k] + path[k + 1]), 0.5 * (flown[k] + flown[k + 1])))
          << "step " << i << " segment " << k;
    }
  }
  EXPECT_GT(interior, 0);  // some paths rise over rocks between their ends
}

TEST(FootstepPlannerTest, ReportedBoundHoldsAgainstTheOptimalPlan) {
  // The optimum from plain A* (initial epsilon 1), then the anytime search cut at several
  // budgets: every plan's cost is within its reported bound of the optimum, and the bound
  // (ARA*'s ε' from the lower bounds on OPEN ∪ INCONS) is tighter than the inflation of the
  // search that found the plan at least once.
  const Heightmap rocks = Generate(TerrainKind::kModularRocks, 2);
  const FootstepRequest request = Forward(rocks, 0.2);
  FootstepPlannerParams exact;
  exact.initial_epsilon = 1;
  const FootstepPlan optimal = MakePlanner(rocks, exact)->Plan(request, Expansions(200000));
  ASSERT_EQ(optimal.status, PlannerStatus::kExactSolution) << optimal.message;
  EXPECT_EQ(optimal.epsilon, 1.0);
  EXPECT_TRUE(optimal.message.empty()) << optimal.message;
  const std::unique_ptr<FootstepPlanner> planner_owned = MakePlanner(rocks);
  ASSERT_NE(planner_owned, nullptr);
  const FootstepPlanner& planner = *planner_owned;
  int tighter = 0;
  for (uint64_t budget : {150u, 250u, 500u, 1000u, 2000u, 4000u, 8000u}) {
    const FootstepPlan plan = planner.Plan(request, Expansions(budget));
    ASSERT_EQ(plan.status, PlannerStatus::kExactSolution) << budget << ": " << plan.message;
    EXPECT_GE(plan.epsilon, 1.0);
    EXPECT_GE(plan.cost, optimal.cost - 1e-9) << budget;
    EXPECT_LE(plan.cost, plan.epsilon * optimal.cost + 1e-9)
        << budget << ": cost " << plan.cost << ", bound " << plan.epsilon << ", optimum "
        << optimal.cost;
    if (plan.epsilon < plan.improvements.back().epsilon) ++tighter;
  }
  EXPECT_GT(tighter, 0);
}

TEST(FootstepPlannerTest, AnytimeAnswerImprovesOrStaysWithMoreBudget) {
  const Heightmap rocks = Generate(TerrainKind::kModularRocks, 2);
  const std::unique_ptr<FootstepPlanner> planner_owned = MakePlanner(rocks);
  ASSERT_NE(planner_owned, nullptr);
  const FootstepPlanner& planner = *planner_owned;
  const FootstepRequest request = Forward(rocks, 0.6);
  double previous_cost = std::numeric_limits<double>::infinity();
  double previous_epsilon = std::numeric_limits<double>::infinity();
  for (uint64_t budget : {1000u, 2000u, 6000u}) {
    const FootstepPlan plan = planner.Plan(request, Expansions(budget));
    ASSERT_EQ(plan.status, PlannerStatus::kExactSolution) << budget << ": " << plan.message;
    EXPECT_LE(plan.cost, previous_cost + 1e-9) << budget;
    EXPECT_LE(plan.epsilon, previous_epsilon) << budget;
    ASSERT_FALSE(plan.improvements.empty());
    for (std::size_t i = 1; i < plan.improvements.size(); ++i) {
      EXPECT_LT(plan.improvements[i].cost, plan.improvements[i - 1].cost);
      EXPECT_LE(plan.improvements[i].epsilon, plan.improvements[i - 1].epsilon);
    }
    EXPECT_NEAR(plan.improvements.back().cost, plan.cost, 1e-9);
    previous_cost = plan.cost;
    previous_epsilon = plan.epsilon;
  }
  // The same budget gives the same plan.
  EXPECT_EQ(planner.Plan(request, Expansions(2000)).cost,
            planner.Plan(request, Expansions(2000)).cost);
}

TEST(FootstepPlannerTest, NoImprovementTimeAnswersWithTheFirstPlan) {
  // With the whole budget the anytime search improves its first plan; with improvement_time 0
  // it answers with that first plan (the most inflated search's), after fewer expansions.
  const Heightmap rocks = Generate(TerrainKind::kModularRocks, 2);
  const std::unique_ptr<FootstepPlanner> planner = MakePlanner(rocks);
  ASSERT_NE(planner, nullptr);
  const FootstepRequest request = Forward(rocks, 0.6);
  const FootstepPlan full = planner->Plan(request, Expansions(6000));
  ASSERT_EQ(full.status, PlannerStatus::kExactSolution) << full.message;
  ASSERT_GT(full.improvements.size(), 1u);
  FootstepPlannerLimits first = Expansions(6000);
  first.improvement_time = std::chrono::duration<double>::zero();
  const FootstepPlan quick = planner->Plan(request, first);
  ASSERT_EQ(quick.status, PlannerStatus::kExactSolution) << quick.message;
  ASSERT_FALSE(quick.improvements.empty());
  for (const PlanImprovement& i : quick.improvements) {
    EXPECT_EQ(i.epsilon, full.improvements.front().epsilon);  // the first search's only
  }
  EXPECT_GT(full.improvements.back().epsilon, 0);
  EXPECT_LT(full.improvements.back().epsilon, full.improvements.front().epsilon);
  EXPECT_GE(quick.cost, full.cost - 1e-9);
  EXPECT_LT(quick.expansions, full.expansions);
  EXPECT_FALSE(quick.steps.empty());
}

TEST(FootstepPlannerTest, ImpossibleStartsAreInvalid) {
  const std::unique_ptr<FootstepPlanner> planner_owned =
      MakePlanner(Generate(TerrainKind::kFlat, 1));
  ASSERT_NE(planner_owned, nullptr);
  const FootstepPlanner& planner = *planner_owned;
  const FootstepRequest good = Forward(planner.terrain(), 0.4);

  FootstepRequest nan = good;
  nan.start.feet[4] = std::nan("");
  FootstepPlan plan = planner.Plan(nan, Expansions(100));
  EXPECT_EQ(plan.status, PlannerStatus::kInvalidStart);
  EXPECT_NE(plan.message.find("FR has a non-finite coordinate"), std::string::npos) << plan.message;
  EXPECT_TRUE(plan.steps.empty());
  EXPECT_EQ(plan.expansions, 0u);

  FootstepRequest air = good;
  air.start.feet[3 * kHL + 2] += 0.08;
  plan = planner.Plan(air, Expansions(100));
  EXPECT_EQ(plan.status, PlannerStatus::kInvalidStart);
  EXPECT_NE(plan.message.find("HL is in the air, 8.0 cm"), std::string::npos) << plan.message;
  // Within the wider tolerance above (a measured foot against a rock's side), but not below.
  air.start.feet[3 * kHL + 2] -= 0.05;
  EXPECT_NE(planner.Plan(air, Expansions(100)).status, PlannerStatus::kInvalidStart);
  FootstepRequest ground = good;
  ground.start.feet[3 * kHL + 2] -= 0.03;
  plan = planner.Plan(ground, Expansions(100));
  EXPECT_EQ(plan.status, PlannerStatus::kInvalidStart);
  EXPECT_NE(plan.message.find("HL is in the ground, 3.0 cm"), std::string::npos) << plan.message;

  FootstepRequest off = good;
  off.start.feet[3 * kFL + 1] = 5.0;
  plan = planner.Plan(off, Expansions(100));
  EXPECT_EQ(plan.status, PlannerStatus::kInvalidStart);
  EXPECT_NE(plan.message.find("FL is off the terrain"), std::string::npos) << plan.message;

  FootstepRequest far = good;
  far.start.feet[3 * kFL] += 0.3;
  plan = planner.Plan(far, Expansions(100));
  EXPECT_EQ(plan.status, PlannerStatus::kInvalidStart);
  EXPECT_NE(plan.message.find("out of reach"), std::string::npos) << plan.message;
}

TEST(FootstepPlannerTest, MalformedGoalIsInvalidAndAGoalAlreadyReachedNeedsNoSteps) {
  const std::unique_ptr<FootstepPlanner> planner_owned =
      MakePlanner(Generate(TerrainKind::kFlat, 1));
  ASSERT_NE(planner_owned, nullptr);
  const FootstepPlanner& planner = *planner_owned;
  FootstepRequest request = Forward(planner.terrain(), 0.4);
  request.goal.radius = 0;
  EXPECT_EQ(planner.Plan(request, Expansions(100)).status, PlannerStatus::kInvalidGoal);
  request.goal.radius = 0.05;
  request.goal.center.x() = std::nan("");
  EXPECT_EQ(planner.Plan(request, Expansions(100)).status, PlannerStatus::kInvalidGoal);

  request.goal.center = Centroid(request.start).head<2>();
  const FootstepPlan here = planner.Plan(request, Expansions(100));
  EXPECT_EQ(here.status, PlannerStatus::kExactSolution);
  EXPECT_TRUE(here.steps.empty());
  ASSERT_EQ(here.stances.size(), 1u);
  EXPECT_EQ(here.stances[0], request.start);
}

TEST(FootstepPlannerTest, AGoalStanceLandsTheFeetOnItWithinTheTolerance) {
  const std::unique_ptr<FootstepPlanner> planner_owned =
      MakePlanner(Generate(TerrainKind::kFlat, 1));
  ASSERT_NE(planner_owned, nullptr);
  const FootstepPlanner& planner = *planner_owned;
  FootstepRequest request = Forward(planner.terrain(), 0.2);
  // The home stance 0.2 m ahead with the front feet 4 cm further out: a centroid goal alone
  // ends with the feet elsewhere.
  const Eigen::Vector2d ahead = CourseStart() + Eigen::Vector2d(0.2, 0.0);
  Stance target = HomeStance(planner.terrain(), ahead.x(), ahead.y());
  for (Leg leg : {kFL, kFR}) target.set_foot(leg, target.foot(leg) + Eigen::Vector3d(0.04, 0, 0));
  request.goal.center = Centroid(target).head<2>();
  request.goal.radius = 0.03;
  const FootstepPlan centroid_only = planner.Plan(request, Expansions(20000));
  ASSERT_EQ(centroid_only.status, PlannerStatus::kExactSolution) << centroid_only.message;
  EXPECT_GT(FootDistance(centroid_only.stances.back(), target), 0.08);

  request.goal.stance = target;
  request.goal.stance_tolerance = 0.08;
  const FootstepPlan plan = planner.Plan(request, Expansions(20000));
  ASSERT_EQ(plan.status, PlannerStatus::kExactSolution) << plan.message;
  EXPECT_LE(FootDistance(plan.stances.back(), target), 0.08 + 1e-9);
  EXPECT_LE((Centroid(plan.stances.back()).head<2>() - request.goal.center).norm(), 0.03 + 1e-9);

  request.goal.stance_tolerance = 0;
  EXPECT_EQ(planner.Plan(request, Expansions(100)).status, PlannerStatus::kInvalidGoal);
  request.goal.stance_tolerance = 0.08;
  request.goal.stance->feet[0] = std::nan("");
  EXPECT_EQ(planner.Plan(request, Expansions(100)).status, PlannerStatus::kInvalidGoal);
}

TEST(FootstepPlannerTest, GoalOffTheTerrainIsInfeasible) {
  const std::unique_ptr<FootstepPlanner> planner_owned =
      MakePlanner(Generate(TerrainKind::kFlat, 1));
  ASSERT_NE(planner_owned, nullptr);
  const FootstepPlanner& planner = *planner_owned;
  FootstepRequest request = Forward(planner.terrain(), 0.4);
  request.goal.center = {0.5, 3.0};
  const FootstepPlan plan = planner.Plan(request, Expansions(1000));
  EXPECT_EQ(plan.status, PlannerStatus::kInfeasible);
  EXPECT_EQ(plan.expansions, 0u);
}

TEST(FootstepPlannerTest, StandingOnIsolatedPadsIsInfeasible) {
  // Each foot on a 4 cm pad over a 0.2 m pit: every foothold is on or near an edge, so no step
  // exists and the search space is exhausted at once.
  Heightmap map(0.0, -0.3, 0.005, 121, 121, -0.2);
  const Eigen::Vector2d centre(0.3, 0.0);
  Stance start;
  for (Leg leg : kAllLegs) {
    const Eigen::Vector2d p = centre + NominalFoot(leg).head<2>();
    for (int iy = 0; iy < map.ny(); ++iy) {
      for (int ix = 0; ix < map.nx(); ++ix) {
        if ((map.NodePosition(ix, iy) - p).cwiseAbs().maxCoeff() <= 0.02) map.at(ix, iy) = 0.0;
      }
    }
    start.set_foot(leg, {p.x(), p.y(), kFootRadius});
  }
  const std::unique_ptr<FootstepPlanner> planner_owned = MakePlanner(map);
  ASSERT_NE(planner_owned, nullptr);
  const FootstepPlanner& planner = *planner_owned;
  FootstepRequest request;
  request.start = start;
  request.goal.center = centre + Eigen::Vector2d(0.2, 0.0);
  const FootstepPlan plan = planner.Plan(request, Expansions(100000));
  EXPECT_EQ(plan.status, PlannerStatus::kInfeasible) << plan.message;
  EXPECT_TRUE(plan.steps.empty());
  EXPECT_LT(plan.expansions, 100000u);
}

// A stance the robot stands in but cannot step from (feet 3 cm apart across: every support
// triangle is a sliver): infeasible, and the message says why per leg.
TEST(FootstepPlannerTest, AnInfeasibleStartSaysWhyEachLegCannotStep) {
  const Heightmap flat = Generate(TerrainKind::kFlat, 1);
  FootstepRequest request = Forward(flat, 0.4);
  for (Leg leg : kAllLegs) {
    Eigen::Vector3d f = request.start.foot(leg);
    f.y() = IsLeft(leg) ? 0.015 : -0.015;
    request.start.set_foot(leg, f);
  }
  request.first_leg = std::nullopt;
  const std::unique_ptr<FootstepPlanner> planner_owned = MakePlanner(flat);
  ASSERT_NE(planner_owned, nullptr);
  const FootstepPlanner& planner = *planner_owned;
  const FootstepPlan plan = planner.Plan(request, Expansions(100000));
  ASSERT_EQ(plan.status, PlannerStatus::kInfeasible) << plan.message;
  EXPECT_NE(plan.message.find("no safe, reachable first step from the start"), std::string::npos)
      << plan.message;
  for (const char* leg : {"FL: ", "FR: ", "HL: ", "HR: "}) {
    EXPECT_NE(plan.message.find(leg), std::string::npos) << plan.message;
  }
  EXPECT_NE(plan.message.find(" unsafe"), std::string::npos) << plan.message;
}

// A start none of whose steps keeps the safety margin (a slip can leave the robot so; here a
// 1.7 cm margin on flat ground, where the home stance's steps reach 1.6 cm at best): without the
// fallback infeasible, with it a plan whose first step holds the plain limits and every later
// step the margin.
TEST(FootstepPlannerTest, AStartThatCannotKeepTheMarginStepsWithinIt) {
  const Heightmap flat = Generate(TerrainKind::kFlat, 1);
  FootstepRequest request = Forward(flat, 0.4);
  request.first_leg = std::nullopt;
  FootstepPlannerParams params;
  params.safety_margin = 0.017;
  params.first_step_fallback = false;
  const FootstepPlan stuck = MakePlanner(flat, params)->Plan(request, Expansions(20000));
  ASSERT_EQ(stuck.status, PlannerStatus::kInfeasible) << stuck.message;
  EXPECT_NE(stuck.message.find("no safe, reachable first step"), std::string::npos);
  EXPECT_NE(stuck.message.find("within the safety margin"), std::string::npos);

  params.first_step_fallback = true;
  const std::unique_ptr<FootstepPlanner> planner_owned = MakePlanner(flat, params);
  ASSERT_NE(planner_owned, nullptr);
  const FootstepPlanner& planner = *planner_owned;
  const FootstepPlan plan = planner.Plan(request, Expansions(20000));
  ASSERT_EQ(plan.status, PlannerStatus::kExactSolution) << plan.message;
  EXPECT_EQ(plan.message.rfind("first step within the safety margin", 0), 0u) << plan.message;
  EXPECT_GT(plan.expansions, stuck.expansions);
  const SafetyLimits& limits = params.safety;
  for (std::size_t i = 0; i < plan.steps.size(); ++i) {
    const SafetyVerdict v = CheckStep(plan.stances[i], plan.steps[i], limits);
    SCOPED_TRACE(testing::Message() << "step " << i << " " << v.ToString());
    EXPECT_TRUE(v.safe());
    if (i == 0) {
      EXPECT_LT(v.next_inradius, limits.min_inradius + params.safety_margin);
    } else {
      EXPECT_GE(v.next_inradius, limits.min_inradius + params.safety_margin - 1e-12);
      EXPECT_LE(v.diagonal, limits.max_diagonal - params.safety_margin + 1e-12);
    }
  }

  // Where even the first step cannot be found with the plain limits, the answer and its reasons
  // are the first search's.
  FootstepRequest sliver = request;
  for (Leg leg : kAllLegs) {
    Eigen::Vector3d f = sliver.start.foot(leg);
    f.y() = IsLeft(leg) ? 0.015 : -0.015;
    sliver.start.set_foot(leg, f);
  }
  const FootstepPlan none = planner.Plan(sliver, Expansions(20000));
  ASSERT_EQ(none.status, PlannerStatus::kInfeasible) << none.message;
  EXPECT_EQ(none.message.rfind("no safe, reachable first step from the start", 0), 0u)
      << none.message;
}

TEST(FootstepPlannerTest, GoalBeyondAWidePitIsNotReached) {
  // A 0.5 m pit across the course: the planner can only walk up to its rim.
  Heightmap map = Generate(TerrainKind::kFlat, 1);
  const double x0 = CourseStart().x() + 0.25;
  for (int iy = 0; iy < map.ny(); ++iy) {
    for (int ix = 0; ix < map.nx(); ++ix) {
      const double x = map.NodePosition(ix, iy).x();
      if (x >= x0 && x <= x0 + 0.5) map.at(ix, iy) = -0.3;
    }
  }
  const std::unique_ptr<FootstepPlanner> planner_owned = MakePlanner(map);
  ASSERT_NE(planner_owned, nullptr);
  const FootstepPlanner& planner = *planner_owned;
  const FootstepPlan plan = planner.Plan(Forward(map, 0.9), Expansions(1500));
  EXPECT_NE(plan.status, PlannerStatus::kExactSolution);
  EXPECT_TRUE(plan.status == PlannerStatus::kApproximateSolution ||
              plan.status == PlannerStatus::kTimeout || plan.status == PlannerStatus::kInfeasible)
      << PlannerStatusName(plan.status);
  EXPECT_FALSE(plan.steps.empty());
  ExpectPlanIsExecutable(planner, plan);
  for (const Step& step : plan.steps) EXPECT_LT(step.to.x(), x0);
  if (plan.status == PlannerStatus::kApproximateSolution) {
    EXPECT_GT(plan.goal_distance, 0.0);
  }
}

TEST(FootstepPlannerTest, BadParametersAreRefused) {
  const Heightmap flat = Generate(TerrainKind::kFlat, 1);
  auto expect_refused = [&](const Heightmap& terrain, const FootstepPlannerParams& params,
                            const std::string& message) {
    const StatusOr<std::unique_ptr<FootstepPlanner>> planner =
        FootstepPlanner::Create(terrain, params);
    EXPECT_EQ(planner.status().code(), StatusCode::kInvalidArgument) << message;
    EXPECT_EQ(planner.status().message(), message);
  };
  FootstepPlannerParams params;
  params.lattice = 0;
  EXPECT_EQ(params.Validate().code(), StatusCode::kInvalidArgument);
  expect_refused(flat, params, "FootstepPlanner: lattice must be positive");
  params = {};
  params.initial_epsilon = 0.5;
  expect_refused(flat, params, "FootstepPlanner: epsilons must be >= 1, > 0");
  params = {};
  params.safety_margin = -0.001;
  expect_refused(flat, params, "FootstepPlanner: safety_margin must not be negative");
  Heightmap bad = flat;
  bad.mutable_heights()[3] = std::nan("");
  expect_refused(bad, {}, "FootstepPlanner terrain: height of node (3, 0) is not finite");
  EXPECT_TRUE(FootstepPlannerParams{}.Validate().ok());
}

TEST(FootstepPlannerTest, StatusNames) {
  EXPECT_STREQ(PlannerStatusName(PlannerStatus::kExactSolution), "EXACT_SOLUTION");
  EXPECT_STREQ(PlannerStatusName(PlannerStatus::kApproximateSolution), "APPROXIMATE_SOLUTION");
  EXPECT_STREQ(PlannerStatusName(PlannerStatus::kTimeout), "TIMEOUT");
  EXPECT_STREQ(PlannerStatusName(PlannerStatus::kInfeasible), "INFEASIBLE");
  EXPECT_STREQ(PlannerStatusName(PlannerStatus::kInvalidStart), "INVALID_START");
  EXPECT_STREQ(PlannerStatusName(PlannerStatus::kInvalidGoal), "INVALID_GOAL");
}

}  // namespace
}  // namespace trajlib::dog
