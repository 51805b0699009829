// Tests of tests/experiments/dog/rocks_crossing.h: the course with its run-out, one planned
// sequence on a seeded 1-board modular-rocks course executed in the MuJoCo world without falling,
// a crossing from a given start pose to a given goal (the reverse one); of demo_crawl.h: a crawl
// script does not depend on the heading it is made in; and of the rocks demonstrations it made
// (clients/dog/demos/modular-rocks-*.json): each reproduces from its file alone.
#include "tests/experiments/dog/rocks_crossing.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include "drivers/dog/sim/demo_player.h"
#include "drivers/dog/sim/demo_script.h"
#include "drivers/dog/sim/dog_world.h"
#include "tests/experiments/dog/demo_crawl.h"

namespace trajlib::dog {
namespace {

CrossingOptions OneBoard() {
  CrossingOptions o;
  o.terrain.boards = 1;
  o.planner.foothold.max_slope = 0.35;  // as exp-dog-rocks on rocks
  return o;
}

TEST(RocksCrossingTest, CourseAppendsAFlatRunOut) {
  const CrossingOptions o = OneBoard();
  StatusOr<Heightmap> course = CrossingCourse(3, o);
  ASSERT_TRUE(course.ok()) << course.status().ToString();
  EXPECT_NEAR(course->x_max(), o.terrain.board_size + o.runout, 1e-9);
  EXPECT_EQ(course->Height(course->x_max(), 0.0), 0.0);
  StatusOr<Heightmap> board = GenerateTerrain(TerrainKind::kModularRocks, 3, o.terrain);
  ASSERT_TRUE(board.ok());
  EXPECT_EQ(course->at(board->nx() / 2, board->ny() / 2),
            board->at(board->nx() / 2, board->ny() / 2));
  CrossingOptions bad = o;
  bad.runout = -0.1;
  EXPECT_FALSE(CrossingCourse(3, bad).ok());
}

TEST(RocksCrossingTest, PlannedSequenceOnOneBoardIsExecutedWithoutFalling) {
  StatusOr<CrossingResult> r = RunCrossing(2, OneBoard());
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->plan.status, PlannerStatus::kExactSolution) << r->plan.message;
  ASSERT_TRUE(r->executed);
  EXPECT_FALSE(r->walk.fell);
  EXPECT_TRUE(r->walk.reached);
  EXPECT_EQ(r->walk.steps, static_cast<int>(r->steps.size()));
  EXPECT_EQ(r->walk.foot_errors_m.size(), r->steps.size());
  EXPECT_LE(r->walk.median_foot_error_m, 0.01);
}

TEST(RocksCrossingTest, StartAndGoalDefaultToTheCourseStartAndBeyondTheLastBoard) {
  CrossingOptions o = OneBoard();
  const CrossingStartPose start = CrossingStart(o);
  EXPECT_DOUBLE_EQ(start.x, CourseStart(o.terrain).x());
  EXPECT_DOUBLE_EQ(start.y, 0.0);
  EXPECT_DOUBLE_EQ(start.yaw, 0.0);
  EXPECT_TRUE(CrossingGoal(o).isApprox(Eigen::Vector2d(0.6 + o.goal_beyond, 0.0)));
  o.start = CrossingStartPose{0.75, 0.05, 3.0};
  o.goal = Eigen::Vector2d(0.15, -0.05);
  EXPECT_DOUBLE_EQ(CrossingStart(o).x, 0.75);
  EXPECT_DOUBLE_EQ(CrossingStart(o).y, 0.05);
  EXPECT_DOUBLE_EQ(CrossingStart(o).yaw, 3.0);
  EXPECT_TRUE(CrossingGoal(o).isApprox(Eigen::Vector2d(0.15, -0.05)));
}

TEST(RocksCrossingTest, StartOrGoalOffTheCourseIsRefused) {
  CrossingOptions o = OneBoard();
  o.start = CrossingStartPose{0.15, 0.5, 0.0};  // the course is 0.6 m wide
  StatusOr<CrossingResult> r = RunCrossing(2, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("start"), std::string::npos) << r.status().ToString();
  o.start = CrossingStartPose{0.15, 0.0, std::nan("")};
  EXPECT_FALSE(RunCrossing(2, o).ok());
  o.start.reset();
  o.goal = Eigen::Vector2d(2.0, 0.0);
  r = RunCrossing(2, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("goal"), std::string::npos) << r.status().ToString();
}

// The reverse crossing: from the run-out, facing -x, back to the course start.
TEST(RocksCrossingTest, ReverseCrossingStartsWhereToldFacingBackAndEndsInTheGoal) {
  CrossingOptions o = OneBoard();
  o.start = CrossingStartPose{0.75, 0.0, std::numbers::pi};
  o.goal = Eigen::Vector2d(0.15, 0.0);
  StatusOr<CrossingResult> r = RunCrossing(2, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->plan.status, PlannerStatus::kExactSolution) << r->plan.message;
  ASSERT_FALSE(r->plan.stances.empty());
  const Vector12d& first = r->plan.stances.front().feet;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (Leg leg : kAllLegs) centroid += 0.25 * first.segment<2>(3 * leg);
  EXPECT_NEAR(centroid.x(), 0.75, 0.02);
  EXPECT_NEAR(centroid.y(), 0.0, 0.02);
  // Facing -x: the front feet stand at smaller x than the hind ones, the left feet at smaller y.
  EXPECT_LT(first[3 * kFL], first[3 * kHL] - 0.1);
  EXPECT_LT(first[3 * kFL + 1], first[3 * kFR + 1] - 0.05);
  const Vector12d& last = r->plan.stances.back().feet;
  Eigen::Vector2d end = Eigen::Vector2d::Zero();
  for (Leg leg : kAllLegs) end += 0.25 * last.segment<2>(3 * leg);
  EXPECT_LE((end - *o.goal).norm(), o.goal_radius + 1e-9);
  ASSERT_TRUE(r->executed);
  EXPECT_FALSE(r->walk.fell);
  EXPECT_TRUE(r->walk.reached);
}

// A crawl made in a turned frame is the same script: its body moves (in the trunk's heading
// frame) equal, its terrain-frame foot points turned with it. Long steps make the generator
// nudge the trunk towards the foot's target, which is where the heading enters.
TEST(DemoCrawlTest, ScriptTurnsWithItsStartHeading) {
  const Heightmap flat(-0.6, -0.6, 0.01, 121, 121, 0.0);
  const auto make = [&flat](double yaw, int* bodies) {
    StatusOr<sim::DogWorld> world = sim::DogWorld::Create(flat, {});
    EXPECT_TRUE(world.ok()) << world.status().ToString();
    const Eigen::Vector2d at = Eigen::Rotation2Dd(yaw) * Eigen::Vector2d(-0.2, 0.0);
    world->Reset(at.x(), at.y(), yaw);
    const Vector12d feet = world->FootPositions();
    Eigen::Isometry3d trunk = Eigen::Isometry3d::Identity();
    trunk.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    for (Leg leg : kAllLegs) trunk.translation() += 0.25 * feet.segment<3>(3 * leg);
    trunk.translation().z() += kHomeTrunkHeight - kFootRadius;
    std::vector<sim::Footstep> steps;
    Vector12d now = feet;
    const Eigen::Vector2d ahead = Eigen::Rotation2Dd(yaw) * Eigen::Vector2d(0.15, 0.0);
    for (int k = 0; k < 8; ++k) {
      const Leg leg = kCrawlOrder[static_cast<size_t>(k % 4)];
      Eigen::Vector3d target = now.segment<3>(3 * leg);
      target.head<2>() += ahead;
      now.segment<3>(3 * leg) = target;
      steps.push_back({leg, target});
    }
    sim::DemoScript script = CrawlScript(flat, trunk, feet, steps);
    *bodies = 0;
    for (const sim::DemoCommand& c : script.commands) {
      if (c.kind == sim::DemoCommandKind::kBody) ++*bodies;
    }
    return script;
  };
  int straight_bodies = 0, turned_bodies = 0;
  const double yaw = std::numbers::pi / 2;
  const sim::DemoScript straight = make(0.0, &straight_bodies);
  const sim::DemoScript turned = make(yaw, &turned_bodies);
  ASSERT_GT(straight_bodies, 0) << "no step needed a body move: the test does not exercise it";
  EXPECT_EQ(turned_bodies, straight_bodies);
  ASSERT_EQ(turned.commands.size(), straight.commands.size());
  for (size_t i = 0; i < straight.commands.size(); ++i) {
    const sim::DemoCommand& a = straight.commands[i];
    const sim::DemoCommand& b = turned.commands[i];
    ASSERT_EQ(a.kind, b.kind) << "commands[" << i << "]";
    if (a.kind == sim::DemoCommandKind::kBody) {
      EXPECT_NEAR(a.translation.x(), b.translation.x(), 2e-3) << "commands[" << i << "]";
      EXPECT_NEAR(a.translation.y(), b.translation.y(), 2e-3) << "commands[" << i << "]";
    }
    if (a.kind == sim::DemoCommandKind::kFoot) {
      const Eigen::Vector2d turned_point = Eigen::Rotation2Dd(yaw) * a.point.head<2>();
      EXPECT_NEAR((turned_point - b.point.head<2>()).norm(), 0.0, 2e-3) << "commands[" << i << "]";
    }
  }
}

// The shipped rocks demonstrations: at least the thesis's 7 over its 2 terrains and 171 steps,
// in more than one direction, each naming its course and start, and each accepted by the player
// (reachability, static stability) on that course from that start, as the generator checked it.
TEST(ShippedRocksDemosTest, EachReproducesFromItsFileAndTogetherTheyCoverTheThesis) {
  const std::filesystem::path dir = std::filesystem::path(TRAJLIB_SOURCE_DIR) / "clients/dog/demos";
  int scripts = 0, steps = 0;
  std::set<uint64_t> seeds;
  std::set<long> headings;  // start yaw in degrees, rounded
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("modular-rocks-", 0) != 0 || entry.path().extension() != ".json") continue;
    SCOPED_TRACE(name);
    StatusOr<sim::DemoScript> script = sim::LoadDemoScript(entry.path().string());
    ASSERT_TRUE(script.ok()) << script.status().ToString();
    ASSERT_TRUE(script->terrain.has_value());
    ASSERT_TRUE(script->start.has_value());
    EXPECT_EQ(script->name + ".json", name);
    EXPECT_EQ(script->terrain->kind, "modular-rocks");
    EXPECT_EQ(script->terrain->boards, 2);
    seeds.insert(script->terrain->seed);
    headings.insert(std::lround(script->start->yaw * 180 / std::numbers::pi));

    CrossingOptions o;
    o.terrain.boards = script->terrain->boards;
    o.terrain.resolution = script->terrain->resolution;
    o.runout = script->terrain->runout;
    StatusOr<Heightmap> course = CrossingCourse(script->terrain->seed, o);
    ASSERT_TRUE(course.ok()) << course.status().ToString();
    StatusOr<sim::DogWorld> world = sim::DogWorld::Create(*course, {});
    ASSERT_TRUE(world.ok()) << world.status().ToString();
    world->Reset(script->start->x, script->start->y, script->start->yaw);
    const Vector12d feet = world->FootPositions();
    Eigen::Isometry3d trunk = Eigen::Isometry3d::Identity();
    trunk.linear() =
        Eigen::AngleAxisd(script->start->yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    for (Leg leg : kAllLegs) trunk.translation() += 0.25 * feet.segment<3>(3 * leg);
    trunk.translation().z() += kHomeTrunkHeight - kFootRadius;
    StatusOr<sim::DemoPlayer> player = sim::DemoPlayer::Create(*script, *course, trunk, feet);
    EXPECT_TRUE(player.ok()) << player.status().ToString();
    ++scripts;
    for (const sim::DemoCommand& c : script->commands)
      steps += c.kind == sim::DemoCommandKind::kDown;
  }
  EXPECT_GE(scripts, 7);
  EXPECT_GE(steps, 171);
  EXPECT_EQ(seeds, (std::set<uint64_t>{1, 2}));
  EXPECT_GE(headings.size(), 3u);  // along +x, against it, and turned
}

}  // namespace
}  // namespace trajlib::dog
