// The gap-crossing script: the trench found where the generator put it, the script for the
// shipped course seeds accepted by the player from the course start (FL's lunge leaves the support
// triangle, so only because it is marked dynamic), and the shipped seed-1 script crossing in
// MuJoCo.
#include "tests/experiments/dog/gap_crossing.h"

#include <gtest/gtest.h>

#include <string>

#include "drivers/dog/kinematics.h"
#include "drivers/dog/sim/demo_player.h"
#include "drivers/dog/sim/dog_world.h"

namespace trajlib::dog {
namespace {

TEST(GapCrossingTest, FindsTheTrenchOfTheCourse) {
  StatusOr<Heightmap> course = GapCourse(1);
  ASSERT_TRUE(course.ok()) << course.status().ToString();
  StatusOr<Trench> t = FindTrench(*course);
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  // Nodes 0.335..0.470 lie 0.2 m deep on seed 1; the edges are half a cell outside them.
  EXPECT_NEAR(t->near, 0.3325, 1e-9);
  EXPECT_NEAR(t->far, 0.4725, 1e-9);
  EXPECT_GE(t->width(), 0.12);
  EXPECT_LE(t->width(), 0.16 + course->resolution());
  const Heightmap flat(0, -0.3, 0.005, 100, 100, 0.0);
  EXPECT_EQ(FindTrench(flat).status().code(), StatusCode::kNotFound);
}

TEST(GapCrossingTest, ThePlayerAcceptsTheScriptOnlyWithItsDynamicCommands) {
  for (uint64_t seed : {1u, 2u}) {
    StatusOr<sim::DemoScript> script = GapCrossingScript(seed);
    ASSERT_TRUE(script.ok()) << script.status().ToString();
    EXPECT_EQ(script->name, "gap-1b-s" + std::to_string(seed) + "-cross");
    StatusOr<Heightmap> course = GapCourse(seed);
    ASSERT_TRUE(course.ok());
    // The player's check from the ideal standing pose at the course start.
    Eigen::Isometry3d trunk = Eigen::Isometry3d::Identity();
    trunk.translation() = Eigen::Vector3d(script->start->x, script->start->y, kHomeTrunkHeight);
    const Vector12d feet = FootPositions(trunk, HomeJointAngles());
    StatusOr<sim::DemoPlayer> p = sim::DemoPlayer::Create(*script, *course, trunk, feet);
    ASSERT_TRUE(p.ok()) << seed << ": " << p.status().ToString();
    int dynamic = 0;
    for (const sim::DemoCommand& c : script->commands) dynamic += c.dynamic ? 1 : 0;
    EXPECT_EQ(dynamic, 2);  // FL's lunge and its down
    sim::DemoScript static_only = *script;
    for (sim::DemoCommand& c : static_only.commands) c.dynamic = false;
    StatusOr<sim::DemoPlayer> refused = sim::DemoPlayer::Create(static_only, *course, trunk, feet);
    ASSERT_FALSE(refused.ok());
    EXPECT_NE(refused.status().message().find("(foot FL): the trunk is"), std::string::npos)
        << refused.status().ToString();
  }
}

TEST(GapCrossingTest, TheShippedSeedOneScriptCrossesInTheWorld) {
  StatusOr<sim::DemoScript> script = sim::LoadDemoScript(std::string(TRAJLIB_SOURCE_DIR) +
                                                         "/clients/dog/demos/gap-1b-s1-cross.json");
  ASSERT_TRUE(script.ok()) << script.status().ToString();
  StatusOr<Heightmap> course = GapCourse(1);
  ASSERT_TRUE(course.ok());
  StatusOr<Trench> trench = FindTrench(*course);
  ASSERT_TRUE(trench.ok());
  sim::WorldOptions options;
  options.seed = 1;
  options.disturbances.servo_noise = true;
  options.disturbances.mocap_noise = true;
  StatusOr<sim::DogWorld> world = sim::DogWorld::Create(*course, options);
  ASSERT_TRUE(world.ok()) << world.status().ToString();
  world->Reset(script->start->x, script->start->y, script->start->yaw);
  StatusOr<sim::DemoRunResult> r = sim::RunDemo(*world, *script);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->completed) << r->report;
  EXPECT_EQ(r->steps, r->touchdowns);
  // Every foot beyond the trench at the end.
  const Vector12d end = world->FootPositions();
  for (Leg leg : kAllLegs) EXPECT_GT(end[3 * leg], trench->far + kFootRadius) << LegName(leg);
}

}  // namespace
}  // namespace trajlib::dog
