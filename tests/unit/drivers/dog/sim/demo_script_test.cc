// The demonstration script's JSON form: every command and field read, refusals naming the place
// and the field, and the written form read back.
#include "drivers/dog/sim/demo_script.h"

#include <gtest/gtest.h>

#include <string>

namespace trajlib::dog::sim {
namespace {

StatusOr<DemoScript> Parse(const std::string& commands) {
  return ParseDemoScript(R"({"commands": [)" + commands + "]}");
}

void ExpectRefused(const std::string& commands, const std::string& fragment) {
  const StatusOr<DemoScript> s = Parse(commands);
  ASSERT_FALSE(s.ok()) << commands;
  EXPECT_EQ(s.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.status().message().find(fragment), std::string::npos) << s.status().ToString();
}

TEST(DemoScriptTest, ReadsEveryCommand) {
  const StatusOr<DemoScript> s = ParseDemoScript(R"({
    "name": "n", "note": "who",
    "terrain": {"kind": "modular-rocks", "boards": 2, "seed": 7},
    "start": {"x": 0.15, "y": 0.01, "yaw": 0.1},
    "commands": [
      {"cmd": "body", "dx": 0.01, "dy": -0.02, "dz": 0.005, "droll": 0.01, "dpitch": 0.02,
       "dyaw": 0.1, "duration": 0.5},
      {"cmd": "shift", "away": "FL", "margin": 0.025, "height": 0.14, "orient": true,
       "duration": 1},
      {"cmd": "shift", "legs": ["FL", "FR", "HL", "HR"], "duration": 0.8},
      {"cmd": "lift", "leg": "HR", "height": 0.03, "duration": 0.3},
      {"cmd": "foot", "leg": "HR", "frame": "body", "x": -0.1, "y": -0.07, "z": -0.1,
       "duration": 0.4},
      {"cmd": "foot", "leg": "HR", "x": 0.1, "y": -0.07, "duration": 0.4},
      {"cmd": "down", "leg": "HR", "z": -0.002, "duration": 0.4},
      {"cmd": "down", "leg": "HR", "duration": 0.4},
      {"cmd": "wait", "duration": 0.2},
      {"cmd": "lift", "leg": "FL", "height": 0.03, "duration": 0.3},
      {"cmd": "foot", "leg": "FL", "x": 0.5, "y": 0.07, "z": 0.02, "dx": 0.08, "dz": -0.015,
       "dynamic": true, "duration": 0.4},
      {"cmd": "down", "leg": "FL", "dynamic": false, "duration": 0.2}]})");
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(s->name, "n");
  EXPECT_EQ(s->note, "who");
  ASSERT_TRUE(s->terrain.has_value());
  EXPECT_EQ(s->terrain->kind, "modular-rocks");
  EXPECT_EQ(s->terrain->boards, 2);
  EXPECT_EQ(s->terrain->seed, 7u);
  EXPECT_DOUBLE_EQ(s->terrain->runout, 0.3);
  ASSERT_TRUE(s->start.has_value());
  EXPECT_DOUBLE_EQ(s->start->yaw, 0.1);
  ASSERT_EQ(s->commands.size(), 12u);
  const DemoCommand& body = s->commands[0];
  EXPECT_EQ(body.kind, DemoCommandKind::kBody);
  EXPECT_EQ(body.translation, Eigen::Vector3d(0.01, -0.02, 0.005));
  EXPECT_EQ(body.rotation, Eigen::Vector3d(0.01, 0.02, 0.1));
  EXPECT_DOUBLE_EQ(body.duration, 0.5);
  const DemoCommand& shift = s->commands[1];
  EXPECT_EQ(shift.kind, DemoCommandKind::kShift);
  EXPECT_EQ(shift.support, (std::array<bool, kNumLegs>{false, true, true, true}));
  EXPECT_DOUBLE_EQ(shift.margin, 0.025);
  ASSERT_TRUE(shift.shift_height.has_value());
  EXPECT_DOUBLE_EQ(*shift.shift_height, 0.14);
  EXPECT_TRUE(shift.orient);
  EXPECT_EQ(s->commands[2].support, (std::array<bool, kNumLegs>{true, true, true, true}));
  EXPECT_FALSE(s->commands[2].shift_height.has_value());
  EXPECT_DOUBLE_EQ(s->commands[2].margin, 0.03);
  EXPECT_EQ(s->commands[3].kind, DemoCommandKind::kLift);
  EXPECT_EQ(s->commands[3].leg, kHR);
  EXPECT_DOUBLE_EQ(s->commands[3].lift_height, 0.03);
  EXPECT_EQ(s->commands[4].frame, FootFrame::kBody);
  EXPECT_EQ(s->commands[4].point, Eigen::Vector3d(-0.1, -0.07, -0.1));
  EXPECT_EQ(s->commands[5].frame, FootFrame::kTerrain);  // the default
  EXPECT_EQ(s->commands[5].point, Eigen::Vector3d(0.1, -0.07, 0.0));
  EXPECT_EQ(s->commands[6].kind, DemoCommandKind::kDown);
  EXPECT_DOUBLE_EQ(s->commands[6].point.z(), -0.002);
  EXPECT_DOUBLE_EQ(s->commands[7].point.z(), -kDownPress);  // the default press
  EXPECT_EQ(s->commands[8].kind, DemoCommandKind::kWait);
  // A lunge: the foot command moves the trunk too, and is marked dynamic.
  const DemoCommand& lunge = s->commands[10];
  EXPECT_EQ(lunge.kind, DemoCommandKind::kFoot);
  EXPECT_EQ(lunge.point, Eigen::Vector3d(0.5, 0.07, 0.02));
  EXPECT_EQ(lunge.translation, Eigen::Vector3d(0.08, 0, -0.015));
  EXPECT_TRUE(lunge.dynamic);
  EXPECT_EQ(s->commands[5].translation, Eigen::Vector3d::Zero());  // no lunge unless told
  EXPECT_FALSE(s->commands[11].dynamic);
  for (int i = 0; i < 10; ++i) EXPECT_FALSE(s->commands[static_cast<size_t>(i)].dynamic) << i;

  // Written and read back: the same script.
  const StatusOr<DemoScript> again = ParseDemoScript(DemoScriptToJson(*s));
  ASSERT_TRUE(again.ok()) << again.status().ToString() << "\n" << DemoScriptToJson(*s);
  EXPECT_EQ(DemoScriptToJson(*again), DemoScriptToJson(*s));
  ASSERT_EQ(again->commands.size(), s->commands.size());
  for (size_t i = 0; i < s->commands.size(); ++i) {
    const DemoCommand &a = s->commands[i], &b = again->commands[i];
    EXPECT_EQ(a.kind, b.kind) << i;
    EXPECT_EQ(a.duration, b.duration) << i;
    EXPECT_EQ(a.translation, b.translation) << i;
    EXPECT_EQ(a.rotation, b.rotation) << i;
    EXPECT_EQ(a.support, b.support) << i;
    EXPECT_EQ(a.point, b.point) << i;
    EXPECT_EQ(a.leg, b.leg) << i;
    EXPECT_EQ(a.dynamic, b.dynamic) << i;
  }
}

TEST(DemoScriptTest, RefusesBadJsonNamingThePlace) {
  const StatusOr<DemoScript> s = ParseDemoScript(R"({"commands": [{"cmd": "wait",)");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("not JSON"), std::string::npos);
  EXPECT_NE(s.status().message().find("column"), std::string::npos) << s.status().ToString();
  EXPECT_FALSE(ParseDemoScript("[1, 2]").ok());
  EXPECT_FALSE(ParseDemoScript(R"({"commands": []})").ok());
  EXPECT_FALSE(ParseDemoScript(R"({"name": "x"})").ok());
}

TEST(DemoScriptTest, RefusalsNameTheCommandAndTheField) {
  ExpectRefused(R"({"cmd": "wait", "duration": 1}, {"cmd": "lift", "leg": "FX", "duration": 1})",
                "commands[1].leg: unknown leg 'FX' (FL, FR, HL, HR)");
  ExpectRefused(R"({"cmd": "wait", "duration": -0.5})", "commands[0].duration: must be > 0");
  ExpectRefused(R"({"cmd": "wait", "duration": 0})", "commands[0].duration: must be > 0");
  ExpectRefused(R"({"cmd": "wait"})", "commands[0].duration: missing");
  ExpectRefused(R"({"cmd": "wait", "duration": "1"})", "commands[0].duration: not a number");
  ExpectRefused(R"({"cmd": "jump", "duration": 1})", "commands[0].cmd: unknown command 'jump'");
  ExpectRefused(R"({"duration": 1})", "commands[0].cmd: missing");
  ExpectRefused(R"({"cmd": "body", "dx": 0.1, "dq": 1, "duration": 1})",
                "commands[0].dq: unknown field");
  ExpectRefused(R"({"cmd": "lift", "leg": "FL", "height": -0.01, "duration": 1})",
                "commands[0].height");
  ExpectRefused(R"({"cmd": "foot", "leg": "FL", "x": 0.1, "duration": 1})",
                "commands[0].y: missing");
  ExpectRefused(R"({"cmd": "foot", "leg": "FL", "frame": "body", "x": 0.1, "y": 0, "duration": 1})",
                "commands[0].z: missing");
  ExpectRefused(R"({"cmd": "foot", "leg": "FL", "frame": "hip", "x": 0, "y": 0, "duration": 1})",
                "commands[0].frame");
  ExpectRefused(R"({"cmd": "shift", "legs": ["FL", "FR"], "duration": 1})",
                "commands[0].legs: a support polygon needs 3 or 4 legs");
  ExpectRefused(R"({"cmd": "shift", "legs": ["FL", "FL", "HL"], "duration": 1})",
                "commands[0].legs[1]: named twice");
  ExpectRefused(R"({"cmd": "shift", "duration": 1})", "commands[0]: give one of 'away'");
  ExpectRefused(R"({"cmd": "wait", "dynamic": 1, "duration": 1})",
                "commands[0].dynamic: not true or false");
  ExpectRefused(R"({"cmd": "down", "leg": "FL", "dx": 0.01, "duration": 1})",
                "commands[0].dx: unknown field");
  const StatusOr<DemoScript> t = ParseDemoScript(
      R"({"terrain": {"kind": "gap", "boards": 2.5, "seed": 1}, "commands": [{"cmd": "wait", "duration": 1}]})");
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.status().message().find("terrain.boards"), std::string::npos)
      << t.status().ToString();
  // A run-out of 10,000 km would be a grid of 2e11 heights.
  const StatusOr<DemoScript> r = ParseDemoScript(
      R"({"terrain": {"kind": "gap", "boards": 2, "seed": 1, "runout": 1e7}, "commands": [{"cmd": "wait", "duration": 1}]})");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("terrain.runout"), std::string::npos)
      << r.status().ToString();
  EXPECT_NE(r.status().message().find("not within 0..5 m"), std::string::npos)
      << r.status().ToString();
}

}  // namespace
}  // namespace trajlib::dog::sim
