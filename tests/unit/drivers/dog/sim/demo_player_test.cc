// The scripted joystick without the simulator: each command's effect on the commanded trunk and
// feet and on the joint targets, the minimum-jerk timing, and the refusals before anything moves.
#include "drivers/dog/sim/demo_player.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "drivers/dog/kinematics.h"
#include "drivers/dog/sim/step_geometry.h"

namespace trajlib::dog::sim {
namespace {

// Flat ground at z = 0.02 around the origin; the dog stands on it in the home pose.
struct Flat {
  Heightmap terrain{-0.5, -0.5, 0.01, 101, 101, 0.02};
  Eigen::Isometry3d trunk = Eigen::Isometry3d::Identity();
  Vector12d feet;
  Flat() {
    trunk.translation() = Eigen::Vector3d(0, 0, 0.02 + kHomeTrunkHeight - 0.0003);
    feet = FootPositions(trunk, HomeJointAngles());
  }
};

DemoScript Script(const std::string& commands) {
  StatusOr<DemoScript> s = ParseDemoScript(R"({"commands": [)" + commands + "]}");
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  return s.ok() ? *s : DemoScript{};
}

// Plays the whole script with the robot following exactly; returns the last joint targets.
Vector12d PlayPerfectly(DemoPlayer& player) {
  Vector12d q = player.joint_targets();
  while (!player.done()) q = player.Update(player.desired().trunk, q, 0.01);
  return q;
}

// The joint targets that put `feet` under `trunk`.
Vector12d Ik(const Eigen::Isometry3d& trunk, const Vector12d& feet) {
  StatusOr<Vector12d> q = InverseKinematics(trunk, feet);
  EXPECT_TRUE(q.ok()) << q.status().ToString();
  return q.ok() ? *q : Vector12d::Zero();
}

double Yaw(const Eigen::Isometry3d& t) { return std::atan2(t.linear()(1, 0), t.linear()(0, 0)); }

TEST(DemoPlayerTest, BodyMovesAndTurnsTheTrunkAlongMinimumJerk) {
  const Flat f;
  StatusOr<DemoPlayer> p = DemoPlayer::Create(
      Script(R"({"cmd": "body", "dx": 0.02, "dz": -0.01, "dyaw": 0.1, "duration": 1})"), f.terrain,
      f.trunk, f.feet);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  const DemoPose& end = p->after(0);
  EXPECT_NEAR(
      (end.trunk.translation() - f.trunk.translation() - Eigen::Vector3d(0.02, 0, -0.01)).norm(),
      0.0, 1e-12);
  EXPECT_NEAR(Yaw(end.trunk), 0.1, 1e-12);
  EXPECT_EQ(end.feet, f.feet);  // the feet stay
  // Minimum jerk: half way at half time, 0.1035 of the way at a quarter.
  EXPECT_NEAR(p->At(0.5).trunk.translation().x(), 0.01, 1e-12);
  EXPECT_NEAR(p->At(0.25).trunk.translation().x(), 0.02 * 0.103515625, 1e-12);
  EXPECT_DOUBLE_EQ(p->duration(), 1.0);
  const Vector12d q = PlayPerfectly(*p);
  EXPECT_NEAR((q - Ik(end.trunk, f.feet)).norm(), 0.0, 1e-9);
  EXPECT_EQ(p->ik_failures(), 0);
}

TEST(DemoPlayerTest, BodyMovesAlongTheHeading) {
  const Flat f;
  StatusOr<DemoPlayer> p = DemoPlayer::Create(Script(R"({"cmd": "body", "dyaw": 0.3, "duration": 1},
                {"cmd": "body", "dx": 0.02, "duration": 1})"),
                                              f.terrain, f.trunk, f.feet);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  const Eigen::Vector3d moved = p->after(1).trunk.translation() - f.trunk.translation();
  EXPECT_NEAR(moved.x(), 0.02 * std::cos(0.3), 1e-12);
  EXPECT_NEAR(moved.y(), 0.02 * std::sin(0.3), 1e-12);
}

TEST(DemoPlayerTest, ShiftLiftFootDownPlaceAFoot) {
  const Flat f;
  StatusOr<DemoPlayer> p = DemoPlayer::Create(
      Script(R"({"cmd": "shift", "away": "FL", "margin": 0.03, "height": 0.14, "duration": 1},
                {"cmd": "lift", "leg": "FL", "height": 0.03, "duration": 0.3},
                {"cmd": "foot", "leg": "FL", "x": 0.11, "y": 0.08, "z": 0.02, "duration": 0.5},
                {"cmd": "down", "leg": "FL", "duration": 0.4},
                {"cmd": "wait", "duration": 0.25})"),
      f.terrain, f.trunk, f.feet);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  // Shift: the trunk `margin` inside the support triangle of FR, HL, HR, 0.14 m above the ground.
  const DemoPose& shifted = p->after(0);
  EXPECT_NEAR(SupportMargin(shifted.trunk.translation().head<2>(), f.feet, kFL), 0.03, 1e-6);
  EXPECT_NEAR(shifted.trunk.translation().z(), 0.02 + 0.14, 1e-9);
  EXPECT_EQ(shifted.feet, f.feet);
  // Lift: only FL rises, straight up.
  const DemoPose& lifted = p->after(1);
  Vector12d want = f.feet;
  want[3 * kFL + 2] += 0.03;
  EXPECT_NEAR((lifted.feet - want).norm(), 0.0, 1e-12);
  EXPECT_FALSE(lifted.down[kFL]);
  EXPECT_TRUE(lifted.down[kFR] && lifted.down[kHL] && lifted.down[kHR]);
  EXPECT_FALSE(p->At(p->command_start(1) + 0.1).down[kFL]);  // lifting
  // Foot (terrain frame): over (0.11, 0.08), its centre 0.02 above the foot resting there.
  EXPECT_NEAR((p->after(2).feet.segment<3>(3 * kFL) -
               Eigen::Vector3d(0.11, 0.08, 0.02 + kFootRadius + 0.02))
                  .norm(),
              0.0, 1e-12);
  // Down: onto the terrain, pressed kDownPress into it, and on the ground again.
  const DemoPose& down = p->after(3);
  EXPECT_NEAR(
      (down.feet.segment<3>(3 * kFL) - Eigen::Vector3d(0.11, 0.08, 0.02 + kFootRadius - kDownPress))
          .norm(),
      0.0, 1e-12);
  EXPECT_TRUE(down.down[kFL]);
  // Wait changes nothing but the clock.
  EXPECT_EQ(p->after(4).feet, down.feet);
  EXPECT_DOUBLE_EQ(p->command_start(4), 2.2);
  EXPECT_DOUBLE_EQ(p->duration(), 2.45);
  // The targets: inverse kinematics of the commanded feet in the commanded trunk.
  const Vector12d q = PlayPerfectly(*p);
  EXPECT_NEAR((q - Ik(down.trunk, down.feet)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(p->time(), 2.45, 1e-9);
  EXPECT_EQ(p->command_index(), 5);
}

TEST(DemoPlayerTest, FootInTheBodyFrame) {
  const Flat f;
  StatusOr<DemoPlayer> p =
      DemoPlayer::Create(Script(R"({"cmd": "shift", "away": "HR", "duration": 1},
                {"cmd": "lift", "leg": "HR", "height": 0.02, "duration": 0.3},
                {"cmd": "foot", "leg": "HR", "frame": "body", "x": -0.05, "y": -0.07, "z": -0.1,
                 "duration": 0.5})"),
                         f.terrain, f.trunk, f.feet);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  const Eigen::Vector3d want = p->after(1).trunk * Eigen::Vector3d(-0.05, -0.07, -0.1);
  EXPECT_NEAR((p->after(2).feet.segment<3>(3 * kHR) - want).norm(), 0.0, 1e-12);
}

TEST(DemoPlayerTest, FootWithAMoveLungesTheTrunk) {
  const Flat f;
  StatusOr<DemoPlayer> p =
      DemoPlayer::Create(Script(R"({"cmd": "shift", "away": "FL", "duration": 1},
                {"cmd": "lift", "leg": "FL", "height": 0.02, "duration": 0.3},
                {"cmd": "foot", "leg": "FL", "x": 0.1, "y": 0.08, "z": 0.02, "dx": 0.01,
                 "dz": -0.01, "duration": 0.5},
                {"cmd": "foot", "leg": "FL", "frame": "body", "x": 0.1, "y": 0.08, "z": -0.11,
                 "dx": -0.01, "duration": 0.5})"),
                         f.terrain, f.trunk, f.feet);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  const Eigen::Isometry3d& before = p->after(1).trunk;
  const DemoPose& lunged = p->after(2);
  EXPECT_NEAR(
      (lunged.trunk.translation() - before.translation() - Eigen::Vector3d(0.01, 0, -0.01)).norm(),
      0.0, 1e-12);
  EXPECT_NEAR(
      (lunged.feet.segment<3>(3 * kFL) - Eigen::Vector3d(0.1, 0.08, 0.02 + kFootRadius + 0.02))
          .norm(),
      0.0, 1e-12);
  // Half way through, the trunk and the foot are both half way (minimum jerk).
  const DemoPose mid = p->At(p->command_start(2) + 0.25);
  EXPECT_NEAR(mid.trunk.translation().x(), before.translation().x() + 0.005, 1e-12);
  // A body-frame point is in the trunk frame at the command's end.
  const DemoPose& back = p->after(3);
  EXPECT_NEAR(back.trunk.translation().x(), before.translation().x(), 1e-12);
  EXPECT_NEAR(
      (back.feet.segment<3>(3 * kFL) - back.trunk * Eigen::Vector3d(0.1, 0.08, -0.11)).norm(), 0.0,
      1e-12);
}

TEST(DemoPlayerTest, DynamicCommandsMayLeaveTheSupportTriangle) {
  const Flat f;
  // FL lifted, then the trunk lunges forward out of the triangle of FR, HL, HR while the foot
  // reaches out (falling forward onto FL), and the foot comes down.
  const auto lunge = [](const char* foot_flag, const char* down_flag) {
    return std::string(R"({"cmd": "shift", "away": "FL", "duration": 1},
                {"cmd": "lift", "leg": "FL", "height": 0.02, "duration": 0.3},
                {"cmd": "foot", "leg": "FL", "x": 0.16, "y": 0.08, "z": 0.02, "dx": 0.07,)") +
           foot_flag + R"( "duration": 0.4},
                {"cmd": "down", "leg": "FL",)" +
           down_flag + R"( "duration": 0.2})";
  };
  const std::string outside = "the trunk is";
  StatusOr<DemoPlayer> plain =
      DemoPlayer::Create(Script(lunge("", "")), f.terrain, f.trunk, f.feet);
  ASSERT_FALSE(plain.ok());
  EXPECT_EQ(plain.status().message().rfind("commands[2] (foot FL): " + outside, 0), 0u)
      << plain.status().ToString();
  // Marking the lunge alone is not enough: the trunk is still outside while the foot comes down.
  StatusOr<DemoPlayer> half =
      DemoPlayer::Create(Script(lunge(R"( "dynamic": true,)", "")), f.terrain, f.trunk, f.feet);
  ASSERT_FALSE(half.ok());
  EXPECT_EQ(half.status().message().rfind("commands[3] (down FL): " + outside, 0), 0u)
      << half.status().ToString();
  StatusOr<DemoPlayer> dynamic = DemoPlayer::Create(
      Script(lunge(R"( "dynamic": true,)", R"( "dynamic": true,)")), f.terrain, f.trunk, f.feet);
  ASSERT_TRUE(dynamic.ok()) << dynamic.status().ToString();
  EXPECT_LT(SupportMargin(dynamic->after(2).trunk.translation().head<2>(), f.feet, kFL), 0.0);
  // Reach and joint limits are still checked along a dynamic command.
  StatusOr<DemoPlayer> far =
      DemoPlayer::Create(Script(R"({"cmd": "shift", "away": "FL", "duration": 1},
                {"cmd": "lift", "leg": "FL", "height": 0.02, "duration": 0.3},
                {"cmd": "foot", "leg": "FL", "x": 0.4, "y": 0.08, "z": 0.02, "dynamic": true,
                 "duration": 0.4})"),
                         f.terrain, f.trunk, f.feet);
  ASSERT_FALSE(far.ok());
  EXPECT_NE(far.status().message().find("unreachable"), std::string::npos)
      << far.status().ToString();
}

TEST(DemoPlayerTest, RefusesAnUnreachablePointNamingTheCommand) {
  const Flat f;
  StatusOr<DemoPlayer> p =
      DemoPlayer::Create(Script(R"({"cmd": "shift", "away": "FL", "duration": 1},
                {"cmd": "lift", "leg": "FL", "duration": 0.3},
                {"cmd": "foot", "leg": "FL", "x": 0.35, "y": 0.08, "z": 0.02, "duration": 0.5})"),
                         f.terrain, f.trunk, f.feet);
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.status().code(), StatusCode::kFailedPrecondition);
  const std::string m = p.status().message();
  EXPECT_EQ(m.rfind("commands[2] (foot FL): foot FL at", 0), 0u) << m;
  EXPECT_NE(m.find("unreachable"), std::string::npos) << m;
  // Beyond a joint limit (hip roll: a left foot far to the right).
  StatusOr<DemoPlayer> roll =
      DemoPlayer::Create(Script(R"({"cmd": "shift", "away": "FL", "duration": 1},
                {"cmd": "lift", "leg": "FL", "duration": 0.3},
                {"cmd": "foot", "leg": "FL", "frame": "body", "x": 0.1, "y": -0.12, "z": -0.05,
                 "duration": 0.5})"),
                         f.terrain, f.trunk, f.feet);
  ASSERT_FALSE(roll.ok());
  EXPECT_NE(roll.status().message().find("commands[2] (foot FL)"), std::string::npos)
      << roll.status().ToString();
}

TEST(DemoPlayerTest, RefusesLiftsAndDownsOutOfOrder) {
  const Flat f;
  const auto refused = [&](const std::string& commands, const std::string& fragment) {
    StatusOr<DemoPlayer> p = DemoPlayer::Create(Script(commands), f.terrain, f.trunk, f.feet);
    ASSERT_FALSE(p.ok()) << commands;
    EXPECT_EQ(p.status().code(), StatusCode::kFailedPrecondition);
    EXPECT_NE(p.status().message().find(fragment), std::string::npos) << p.status().ToString();
  };
  refused(R"({"cmd": "foot", "leg": "FL", "x": 0.1, "y": 0.08, "duration": 0.5})",
          "commands[0] (foot FL): the foot is on the ground: lift it first");
  refused(R"({"cmd": "down", "leg": "HL", "duration": 0.5})",
          "commands[0] (down HL): the foot is on the ground already");
  refused(R"({"cmd": "shift", "away": "FL", "duration": 1},
             {"cmd": "lift", "leg": "FL", "duration": 0.3},
             {"cmd": "lift", "leg": "FR", "duration": 0.3})",
          "commands[2] (lift FR): FL is lifted");
  refused(R"({"cmd": "shift", "away": "FL", "duration": 1},
             {"cmd": "lift", "leg": "FL", "duration": 0.3},
             {"cmd": "shift", "legs": ["FL", "FR", "HR"], "duration": 1})",
          "commands[2] (shift): shifts onto FL, which is lifted");
  // Lifting FL with the trunk pushed towards it tips the dog over: refused before it moves.
  refused(R"({"cmd": "body", "dx": 0.02, "dy": 0.02, "duration": 1},
             {"cmd": "lift", "leg": "FL", "duration": 0.3})",
          "commands[1] (lift FL): the trunk is");
}

TEST(DemoPlayerTest, BodyControllerCorrectsADriftedTrunk) {
  const Flat f;
  StatusOr<DemoPlayer> p =
      DemoPlayer::Create(Script(R"({"cmd": "wait", "duration": 1})"), f.terrain, f.trunk, f.feet);
  ASSERT_TRUE(p.ok());
  // The measured trunk 1 cm behind the commanded one: the stance feet are pushed back so that the
  // legs carry the trunk forwards.
  Eigen::Isometry3d behind = f.trunk;
  behind.translation().x() -= 0.01;
  const Vector12d home = p->joint_targets();
  Vector12d q = home;
  for (int k = 0; k < 10; ++k) q = p->Update(behind, home, 0.01);
  for (Leg leg : kAllLegs) {
    EXPECT_LT(FootPosition(leg, q.segment<3>(3 * leg)).x(),
              FootPosition(leg, home.segment<3>(3 * leg)).x() - 1e-4)
        << LegName(leg);
  }
}

}  // namespace
}  // namespace trajlib::dog::sim
