// Tests of tests/experiments/dog/demo_barrier.h: finding the barrier on a generated course, the
// clearance of the trunk and legs above the terrain (commanded and recorded), the footstep
// sequence of the crossing, and the shipped barrier script crossing in MuJoCo.
#include "tests/experiments/dog/demo_barrier.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "drivers/dog/kinematics.h"
#include "drivers/dog/sim/dog_world.h"
#include "drivers/dog/terrain_generators.h"

namespace trajlib::dog {
namespace {

Heightmap Course(uint64_t seed) {
  TerrainOptions o;
  o.boards = 1;
  StatusOr<Heightmap> course = GenerateTerrain(TerrainKind::kBarrier, seed, o);
  EXPECT_TRUE(course.ok());
  return *course;
}

TEST(DemoBarrierTest, FindsTheBarrierOfAGeneratedCourse) {
  const Heightmap course = Course(7);
  StatusOr<BarrierShape> b = FindBarrier(course);
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  EXPECT_NEAR(b->height, course.MaxHeight(), 1e-12);
  EXPECT_GE(b->height, 0.08);
  EXPECT_LE(b->height, 0.11);
  // At 2/3 of the board, give or take 2 cm; the base is 0.75 heights wide.
  EXPECT_NEAR(b->x, 0.4, 0.025);
  EXPECT_LT(b->x_begin, b->x);
  EXPECT_GT(b->x_end, b->x);
  EXPECT_NEAR(b->x_end - b->x_begin, 0.75 * b->height, 0.012);

  TerrainOptions o;
  o.boards = 1;
  StatusOr<Heightmap> flat = GenerateTerrain(TerrainKind::kFlat, 1, o);
  ASSERT_TRUE(flat.ok());
  EXPECT_EQ(FindBarrier(*flat).status().code(), StatusCode::kFailedPrecondition);
}

Recording OneRow(const Eigen::Vector3d& trunk_position) {
  Recording r;
  RecordingRow row;
  row.trunk_position = trunk_position;
  row.q = HomeJointAngles();
  row.contact = {true, true, true, true};
  r.rows.push_back(row);
  return r;
}

TEST(DemoBarrierTest, RecordedClearanceSeesTheTrunkAndLegsAboveOrInTheWall) {
  const Heightmap course = Course(7);
  StatusOr<BarrierShape> b = FindBarrier(course);
  ASSERT_TRUE(b.ok());
  // Standing on flat ground: the trunk box's bottom is 0.03 m below the trunk frame.
  const Clearance flat = RecordedClearance(OneRow({0.15, 0.0, 0.1456}), course);
  EXPECT_NEAR(flat.trunk, 0.1456 - 0.03, 1e-6);
  EXPECT_GT(flat.legs, 0.02);
  EXPECT_EQ(flat.feet, 1e9);  // every foot on the ground: none checked as a ball
  // The same pose over the wall, its bottom 2 cm lower than the wall's top: the trunk is in it.
  const Clearance in_wall = RecordedClearance(OneRow({b->x, 0.0, b->height + 0.01}), course);
  EXPECT_LT(in_wall.trunk, -0.005);
  EXPECT_LT(in_wall.legs, flat.legs);
  // A home stance with the front knees (6.3 cm behind the front hips, 4 cm below them) over a
  // 10.9 cm wall: the trunk clears it, the knees hang into it — what the barrier script must
  // avoid while a leg stands.
  const Heightmap tall = Course(2);
  StatusOr<BarrierShape> t = FindBarrier(tall);
  ASSERT_TRUE(t.ok());
  ASSERT_GT(t->height, 0.105);
  const Clearance knees = RecordedClearance(OneRow({t->x - 0.038, 0.0, 0.1456}), tall);
  EXPECT_GT(knees.trunk, 0.0);
  EXPECT_LT(knees.legs, 0.0);
  EXPECT_TRUE(knees.legs_leg == "FL" || knees.legs_leg == "FR") << knees.legs_leg;
}

TEST(DemoBarrierTest, CommandedClearanceFollowsTheScript) {
  const Heightmap course = Course(7);
  Eigen::Isometry3d trunk = Eigen::Isometry3d::Identity();
  trunk.translation() = Eigen::Vector3d(0.15, 0.0, 0.1456);
  const Vector12d feet = FootPositions(trunk, HomeJointAngles());
  sim::DemoScript script;
  sim::DemoCommand down;  // the trunk lowered by 5 cm
  down.kind = sim::DemoCommandKind::kBody;
  down.translation = Eigen::Vector3d(0, 0, -0.05);
  down.duration = 1.0;
  script.commands.push_back(down);
  StatusOr<sim::DemoPlayer> player = sim::DemoPlayer::Create(script, course, trunk, feet);
  ASSERT_TRUE(player.ok()) << player.status().ToString();
  const Clearance c = CommandedClearance(*player, course, 0.0, player->duration());
  EXPECT_NEAR(c.trunk, 0.1456 - 0.05 - 0.03, 1e-4);
  EXPECT_NEAR(c.trunk_t, 1.0, 0.021);
  // Only the first half: the trunk is still higher.
  EXPECT_GT(CommandedClearance(*player, course, 0.0, 0.5).trunk, c.trunk + 0.02);
}

// The hind crossing of BarrierFootsteps, from the index of the first hind step beyond the wall.
std::vector<BarrierFootstep> HindCrossing(const std::vector<BarrierFootstep>& steps, double xb) {
  size_t k = 0;
  while (k < steps.size() && (IsFront(steps[k].leg) || steps[k].x < xb - 0.01)) ++k;
  return {steps.begin() + static_cast<long>(k), steps.end()};
}

TEST(DemoBarrierTest, FootstepsPutTheFirstHindFootOnTheWallsTopWhenAsked) {
  BarrierShape b;
  b.x = 0.41;
  b.height = 0.081;
  b.x_begin = 0.38;
  b.x_end = 0.44;
  Eigen::Isometry3d trunk = Eigen::Isometry3d::Identity();
  trunk.translation() = Eigen::Vector3d(0.15, 0.0, kHomeTrunkHeight);
  const Vector12d feet = FootPositions(trunk, HomeJointAngles());
  BarrierScriptParams p;
  p.hind_after = 0.05;

  const std::vector<BarrierFootstep> over = HindCrossing(BarrierFootsteps(b, feet, p), b.x);
  ASSERT_GE(over.size(), 2u);
  EXPECT_EQ(over[0].leg, kHR);
  EXPECT_NEAR(over[0].x, b.x + 0.05, 1e-12);
  EXPECT_EQ(over[1].leg, kHL);
  EXPECT_NEAR(over[1].x, b.x + 0.05, 1e-12);

  p.hind_on_top = true;
  const std::vector<BarrierFootstep> top = HindCrossing(BarrierFootsteps(b, feet, p), b.x);
  ASSERT_GE(top.size(), 3u);
  EXPECT_EQ(top[0].leg, kHR);  // onto the top
  EXPECT_NEAR(top[0].x, b.x, 1e-12);
  EXPECT_EQ(top[1].leg, kHL);  // over it
  EXPECT_NEAR(top[1].x, b.x + 0.05, 1e-12);
  EXPECT_EQ(top[2].leg, kHR);  // down from it
  EXPECT_NEAR(top[2].x, b.x + 0.05, 1e-12);
  // The rest is the same crawl.
  EXPECT_EQ(top.size(), over.size() + 1);
}

TEST(DemoBarrierTest, FootstepsBringTheHindLeftFootAheadForTheFirstFrontCrossing) {
  BarrierShape b;
  b.x = 0.41;
  b.height = 0.081;
  Eigen::Isometry3d trunk = Eigen::Isometry3d::Identity();
  trunk.translation() = Eigen::Vector3d(0.15, 0.0, kHomeTrunkHeight);
  const Vector12d feet = FootPositions(trunk, HomeJointAngles());
  BarrierScriptParams p;
  p.front_before = 0.05;
  p.approach_stance = 0.08;
  for (double ahead : {0.0, 0.035}) {
    p.approach_hl_ahead = ahead;
    const std::vector<BarrierFootstep> steps = BarrierFootsteps(b, feet, p);
    // Where each foot stands when FL first steps over the wall.
    std::array<double, kNumLegs> x{};
    for (Leg leg : kAllLegs) x[leg] = feet(3 * leg);
    size_t k = 0;
    for (; k < steps.size() && !(steps[k].leg == kFL && steps[k].x > b.x); ++k) {
      x[steps[k].leg] = steps[k].x;
    }
    ASSERT_LT(k, steps.size());
    EXPECT_NEAR(x[kFR], b.x - 0.05, 1e-12) << ahead;
    EXPECT_NEAR(x[kHR], b.x - 0.05 - 0.08, 1e-12) << ahead;
    EXPECT_NEAR(x[kHL], b.x - 0.05 - 0.08 + ahead, 1e-12) << ahead;
  }
}

TEST(DemoBarrierTest, EvenStridesLeaveNoStepOfMillimetres) {
  BarrierShape b;
  b.x = 0.41;
  b.height = 0.081;
  Eigen::Isometry3d trunk = Eigen::Isometry3d::Identity();
  trunk.translation() = Eigen::Vector3d(0.15, 0.0, kHomeTrunkHeight);
  const Vector12d feet = FootPositions(trunk, HomeJointAngles());
  BarrierScriptParams p;  // the shipped crossing's approach
  p.front_before = 0.05;
  p.approach_stance = 0.08;
  p.approach_hl_ahead = 0.035;
  p.hind_before = 0.08;
  p.front_beyond = 0.15;
  p.hind_on_top = true;
  auto shortest = [&](bool even) {
    p.even_strides = even;
    const std::vector<BarrierFootstep> steps = BarrierFootsteps(b, feet, p);
    std::array<double, kNumLegs> x{};
    for (Leg leg : kAllLegs) x[leg] = feet(3 * leg);
    double least = 1e9;
    for (const BarrierFootstep& s : steps) {
      least = std::min(least, std::abs(s.x - x[s.leg]));
      x[s.leg] = s.x;
    }
    return least;
  };
  EXPECT_LT(shortest(false), 0.005);  // the remainder of a crawl: 1.7 mm
  EXPECT_GT(shortest(true), 0.01);
}

// A front lunge marks the front legs' last move over the wall and their down dynamic, with the
// trunk moving forward along that move; the hind legs stay static.
TEST(DemoBarrierTest, AFrontLungeMakesTheFrontLandingsDynamic) {
  const Heightmap course = Course(7);
  StatusOr<BarrierShape> b = FindBarrier(course);
  ASSERT_TRUE(b.ok());
  Eigen::Isometry3d trunk = Eigen::Isometry3d::Identity();
  trunk.translation() = Eigen::Vector3d(0.15, 0.0, kHomeTrunkHeight);
  const Vector12d feet = FootPositions(trunk, HomeJointAngles());
  BarrierScriptParams p;
  p.front_lunges = {0.02};
  p.min_clearance = -1.0;  // the first variant the player accepts: a short search
  const sim::DemoScript script = BarrierScript(course, *b, trunk, feet, p);
  int lunges = 0, dynamic_downs = 0;
  for (size_t i = 0; i < script.commands.size(); ++i) {
    const sim::DemoCommand& c = script.commands[i];
    if (!c.dynamic) continue;
    EXPECT_TRUE(IsFront(c.leg)) << sim::DescribeCommand(script, static_cast<int>(i));
    if (c.kind == sim::DemoCommandKind::kFoot) {
      ++lunges;
      EXPECT_NEAR(c.translation.x(), 0.02, 1e-9);
      EXPECT_NEAR(c.duration, p.lunge_time, 1e-9);
      ASSERT_LT(i + 1, script.commands.size());
      EXPECT_EQ(script.commands[i + 1].kind, sim::DemoCommandKind::kDown);
      EXPECT_TRUE(script.commands[i + 1].dynamic);
    } else {
      EXPECT_EQ(c.kind, sim::DemoCommandKind::kDown);
      ++dynamic_downs;
    }
  }
  EXPECT_EQ(lunges, 2);  // FL and FR over the wall
  EXPECT_EQ(dynamic_downs, 2);
}

// The shipped crossing (2.4 s of CPU): every foot beyond the wall at the end, one step per
// touchdown, HR stood on the wall's top on the way.
TEST(DemoBarrierTest, TheShippedScriptCrossesTheWallInTheWorld) {
  StatusOr<sim::DemoScript> script = sim::LoadDemoScript(
      std::string(TRAJLIB_SOURCE_DIR) + "/clients/dog/demos/barrier-1b-s7-cross.json");
  ASSERT_TRUE(script.ok()) << script.status().ToString();
  ASSERT_TRUE(script->terrain.has_value());
  TerrainOptions o;
  o.boards = script->terrain->boards;
  StatusOr<Heightmap> course = GenerateTerrain(TerrainKind::kBarrier, script->terrain->seed, o);
  ASSERT_TRUE(course.ok());
  StatusOr<Heightmap> terrain = AppendRunout(*course, script->terrain->runout);
  ASSERT_TRUE(terrain.ok());
  StatusOr<BarrierShape> b = FindBarrier(*terrain);
  ASSERT_TRUE(b.ok());
  EXPECT_GT(b->height, 0.08);
  int on_top = 0;
  for (const sim::DemoCommand& c : script->commands) {
    if (c.kind == sim::DemoCommandKind::kFoot && c.leg == kHR &&
        std::abs(c.point.x() - b->x) < 1e-3)
      ++on_top;
  }
  EXPECT_EQ(on_top, 1);

  sim::WorldOptions options;
  options.seed = 1;
  options.disturbances.servo_noise = true;
  options.disturbances.mocap_noise = true;
  StatusOr<sim::DogWorld> world = sim::DogWorld::Create(*terrain, options);
  ASSERT_TRUE(world.ok()) << world.status().ToString();
  world->Reset(script->start->x, script->start->y, script->start->yaw);
  StatusOr<sim::DemoRunResult> r = sim::RunDemo(*world, *script);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->completed) << r->report;
  EXPECT_FALSE(r->fell);
  EXPECT_EQ(r->steps, r->touchdowns);
  EXPECT_EQ(r->steps, 35);
  const Vector12d end = world->FootPositions();
  for (Leg leg : kAllLegs) EXPECT_GT(end[3 * leg], b->x_end + kFootRadius) << LegName(leg);
}

}  // namespace
}  // namespace trajlib::dog
