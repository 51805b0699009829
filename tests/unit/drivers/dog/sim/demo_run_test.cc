// A short scripted demonstration in MuJoCo on flat ground: the recording's rows at 100 Hz, the
// contact flags as a foot lifts and lands, the trunk where it was commanded, and a fall reported
// with its time and command.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "drivers/dog/sim/demo_player.h"

namespace trajlib::dog::sim {
namespace {

const Heightmap& Flat() {
  static const Heightmap flat(-0.3, -0.3, 0.01, 61, 61, 0.0);
  return flat;
}

StatusOr<DogWorld> World(uint64_t seed) {
  WorldOptions o;
  o.seed = seed;
  o.disturbances.servo_noise = true;
  o.disturbances.mocap_noise = true;
  TRAJLIB_ASSIGN_OR_RETURN(DogWorld world, DogWorld::Create(Flat(), o));
  world.Reset(0, 0);
  return world;
}

DemoScript Script(const std::string& commands) {
  StatusOr<DemoScript> s = ParseDemoScript(R"({"commands": [)" + commands + "]}");
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  return s.ok() ? *s : DemoScript{};
}

TEST(DemoRunTest, RecordsAStepAt100HzWithContactsAndTheBodyAsCommanded) {
  StatusOr<DogWorld> world = World(2);
  ASSERT_TRUE(world.ok()) << world.status().ToString();
  // One step of FL 5 cm forward, then the trunk over all four feet and 3 cm further.
  const DemoScript script = Script(R"(
      {"cmd": "shift", "away": "FL", "margin": 0.03, "duration": 0.8},
      {"cmd": "lift", "leg": "FL", "height": 0.03, "duration": 0.3},
      {"cmd": "foot", "leg": "FL", "frame": "body", "x": 0.12, "y": 0.075, "z": -0.105,
       "duration": 0.4},
      {"cmd": "down", "leg": "FL", "duration": 0.4},
      {"cmd": "shift", "legs": ["FL", "FR", "HL", "HR"], "duration": 0.6},
      {"cmd": "body", "dx": 0.03, "duration": 0.6},
      {"cmd": "wait", "duration": 0.3})");
  StatusOr<DemoRunResult> r = RunDemo(*world, script);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->completed) << r->report;
  EXPECT_FALSE(r->fell);
  EXPECT_EQ(r->steps, 1);
  EXPECT_EQ(r->touchdowns, 1);
  EXPECT_LT(r->max_foot_error_m, 0.01);
  EXPECT_EQ(r->ik_failures, 0);

  // Rows every 10 ms from t = 0 to the script's 3.4 s.
  const std::vector<RecordingRow>& rows = r->recording.rows;
  ASSERT_EQ(rows.size(), 341u);
  for (size_t i = 0; i < rows.size(); ++i) {
    ASSERT_NEAR(rows[i].t, 0.01 * static_cast<double>(i), 1e-9) << i;
    ASSERT_NEAR(rows[i].trunk_orientation.norm(), 1.0, 1e-9);
  }
  // FL: down at the start, in the air while carried (0.8 + 0.3 + 0.4 s), down again at the end.
  const auto row_at = [&](double t) { return rows[static_cast<size_t>(std::lround(t / 0.01))]; };
  EXPECT_TRUE(row_at(0).contact[kFL]);
  EXPECT_FALSE(row_at(1.3).contact[kFL]);
  EXPECT_TRUE(row_at(1.3).contact[kFR] && row_at(1.3).contact[kHL] && row_at(1.3).contact[kHR]);
  for (Leg leg : kAllLegs) EXPECT_TRUE(rows.back().contact[leg]) << LegName(leg);
  int flips = 0;
  for (size_t i = 1; i < rows.size(); ++i)
    flips += rows[i].contact[kFL] != rows[i - 1].contact[kFL];
  std::string fl;
  for (const RecordingRow& row : rows) fl.push_back(row.contact[kFL] ? '1' : '0');
  EXPECT_EQ(flips, 2) << fl;  // one lift-off, one touchdown: no bounce, no flicker

  // The trunk: the foot's 5 cm over four feet, then 3 cm: 4.25 cm forward in all.
  const Eigen::Vector3d moved = rows.back().trunk_position - rows.front().trunk_position;
  EXPECT_NEAR(moved.x(), 0.0125 + 0.03, 0.008);
  EXPECT_NEAR(moved.y(), 0.0, 0.008);
  EXPECT_NEAR(rows.back().trunk_position.z(), rows.front().trunk_position.z(), 0.008);
}

TEST(DemoRunTest, AFallEndsTheRunNamingTheTimeAndTheCommand) {
  StatusOr<DogWorld> world = World(1);
  ASSERT_TRUE(world.ok());
  // The trunk pushed out over FL, then FL lifted high: the dog tips over onto its front-left
  // corner (the static-stability check, which refuses this script, switched off).
  const DemoScript script = Script(R"({"cmd": "wait", "duration": 0.2},
                                      {"cmd": "body", "dx": 0.04, "dy": 0.04, "duration": 0.5},
                                      {"cmd": "lift", "leg": "FL", "height": 0.08, "duration": 0.2},
                                      {"cmd": "wait", "duration": 2})");
  DemoRunOptions options;
  options.player.require_static_stability = false;
  StatusOr<DemoRunResult> r = RunDemo(*world, script, options);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->fell);
  EXPECT_FALSE(r->completed);
  EXPECT_GE(r->fall_command, 1);
  EXPECT_GT(r->fall_time_s, 0.2);
  EXPECT_EQ(r->report.rfind("fell at t = ", 0), 0u) << r->report;
  EXPECT_NE(r->report.find(DescribeCommand(script, r->fall_command)), std::string::npos)
      << r->report;
  EXPECT_EQ(r->recording.rows.size(), static_cast<size_t>(std::lround(r->fall_time_s / 0.01)) + 1);
}

TEST(DemoRunTest, AnUnreachableScriptIsRefusedBeforeTheRobotMoves) {
  StatusOr<DogWorld> world = World(1);
  ASSERT_TRUE(world.ok());
  const double t0 = world->time();
  StatusOr<DemoRunResult> r =
      RunDemo(*world, Script(R"({"cmd": "body", "dz": 0.08, "duration": 0.5})"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("commands[0] (body): foot"), std::string::npos)
      << r.status().ToString();
  EXPECT_LE(world->time() - t0, DemoRunOptions{}.settle_time + 1e-9);  // settled, nothing more
}

}  // namespace
}  // namespace trajlib::dog::sim
