// Playing back a demonstrated step: the approach's timing and spline (no simulator), the body
// controller's integrators on stance and flight feet, the row-by-row playback, and a recorded
// step played back in MuJoCo from an offset start.
#include "drivers/dog/sim/behaviour_playback.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "drivers/dog/kinematics.h"
#include "drivers/dog/recording.h"
#include "drivers/dog/sim/body_controller.h"
#include "drivers/dog/sim/demo_player.h"
#include "drivers/dog/sim/step_geometry.h"

namespace trajlib::dog::sim {
namespace {

Eigen::Isometry3d Pose(double x, double y, double z, double yaw) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p.translation() = Eigen::Vector3d(x, y, z);
  return p;
}

TEST(BehaviourPlaybackTest, TheApproachTimeFollowsTheDistanceAtAConservativeSpeed) {
  const BehaviourPlaybackParams p;  // 0.03 m/s, 0.2 rad/s, at least 0.3 s
  const Eigen::Isometry3d at = Pose(0.5, 0.1, 0.15, 0.2);
  EXPECT_DOUBLE_EQ(ApproachTime(at, at, p), 0.3);
  EXPECT_DOUBLE_EQ(ApproachTime(at, Pose(0.5, 0.1, 0.15 + 0.003, 0.2), p), 0.3);  // the minimum
  EXPECT_NEAR(ApproachTime(at, Pose(0.52, 0.1, 0.15, 0.2), p), 0.02 / 0.03, 1e-12);
  EXPECT_NEAR(ApproachTime(at, Pose(0.5, 0.1 - 0.03, 0.15 + 0.04, 0.2), p), 0.05 / 0.03, 1e-12);
  EXPECT_NEAR(ApproachTime(at, Pose(0.5, 0.1, 0.15, 0.2 + 0.3), p), 0.3 / 0.2, 1e-12);
  // Yaw wraps: from +3 to -3 rad is 0.283 rad, not 6.
  EXPECT_NEAR(ApproachTime(Pose(0, 0, 0, 3.0), Pose(0, 0, 0, -3.0), p),
              (2 * std::numbers::pi - 6.0) / 0.2, 1e-9);
  // The longer of the two.
  EXPECT_NEAR(ApproachTime(at, Pose(0.53, 0.1, 0.15, 0.2 + 0.1), p), 1.0, 1e-12);
}

TEST(BehaviourPlaybackTest, TheCubicSplineStartsAndEndsAtRestOnItsEndpoints) {
  Vector12d from = HomeJointAngles();
  Vector12d to = from;
  for (int i = 0; i < 12; ++i) to[i] += 0.02 * (i - 5);
  const double d = 0.8;
  EXPECT_EQ(CubicJoints(from, to, 0, d), from);
  EXPECT_EQ(CubicJoints(from, to, d, d), to);
  EXPECT_EQ(CubicJoints(from, to, 2 * d, d), to);  // clamped
  EXPECT_EQ(CubicJoints(from, to, 0, 0), to);      // no time: the end
  EXPECT_TRUE(CubicJoints(from, to, d / 2, d).isApprox(0.5 * (from + to), 1e-12));
  const double h = 1e-6;
  const Vector12d v0 = (CubicJoints(from, to, h, d) - CubicJoints(from, to, 0, d)) / h;
  const Vector12d v1 = (CubicJoints(from, to, d, d) - CubicJoints(from, to, d - h, d)) / h;
  EXPECT_LT(v0.cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT(v1.cwiseAbs().maxCoeff(), 1e-5);
  // In between it moves: the largest speed, at the middle, is 1.5 × the mean.
  const Vector12d vm = (CubicJoints(from, to, d / 2 + h, d) - CubicJoints(from, to, d / 2, d)) / h;
  EXPECT_NEAR(vm[0], 1.5 * (to[0] - from[0]) / d, 1e-4);
}

TEST(BodyControllerTest, StanceFeetIntegrateTheTrunkErrorAndAFlightFootDecays) {
  const Vector12d q = HomeJointAngles();
  const Eigen::Isometry3d measured = Pose(0, 0, 0.15, 0);
  const Eigen::Isometry3d desired = Pose(0.01, 0, 0.15, 0);  // 1 cm ahead of the measured
  Vector12d integ = Vector12d::Zero();
  integ.segment<3>(3 * kFL) = Eigen::Vector3d(0.01, -0.002, 0.004);
  const Vector12d before = integ;
  BodyControllerParams b{.form = BodyControllerForm::kAppendixB, .gain = 0.1};
  const std::array<bool, kNumLegs> fl_in_flight{false, true, true, true};
  UpdateBodyIntegrators(measured, q, desired, fl_in_flight, b, &integ);
  // The flight foot decays by 0.9; each stance foot moves back by gain × 1 cm in the trunk
  // frame (the trunk goes forward when the feet go back).
  EXPECT_TRUE(integ.segment<3>(3 * kFL).isApprox(0.9 * before.segment<3>(3 * kFL), 1e-12));
  for (Leg leg : {kFR, kHL, kHR}) {
    EXPECT_TRUE(integ.segment<3>(3 * leg).isApprox(Eigen::Vector3d(-0.001, 0, 0), 1e-9))
        << LegName(leg) << " " << integ.segment<3>(3 * leg).transpose();
  }
  // Twenty periods in flight: nearly gone, (0.9)^21 of it.
  for (int i = 0; i < 20; ++i) UpdateBodyIntegrators(measured, q, desired, fl_in_flight, b, &integ);
  EXPECT_NEAR(integ.segment<3>(3 * kFL).norm(),
              std::pow(0.9, 21) * before.segment<3>(3 * kFL).norm(), 1e-12);
  // The bound holds the stance integrators at 3 cm.
  EXPECT_NEAR(integ.segment<3>(3 * kFR).norm(), 0.021, 1e-9);
  for (int i = 0; i < 20; ++i) UpdateBodyIntegrators(measured, q, desired, fl_in_flight, b, &integ);
  EXPECT_NEAR(integ.segment<3>(3 * kFR).norm(), 0.03, 1e-12);

  // At the desired pose nothing is integrated; with gain 0 nothing changes at all.
  Vector12d still = Vector12d::Zero();
  UpdateBodyIntegrators(desired, q, desired, {true, true, true, true}, b, &still);
  EXPECT_LT(still.norm(), 1e-15);
  Vector12d off = before;
  UpdateBodyIntegrators(measured, q, desired, fl_in_flight, {.gain = 0}, &off);
  EXPECT_EQ(off, before);
  // Appendix C at a small gain: nearly B's update for a pure translation.
  Vector12d c = Vector12d::Zero();
  UpdateBodyIntegrators(measured, q, desired, {true, true, true, true}, {.gain = 0.1}, &c);
  EXPECT_TRUE(c.segment<3>(3 * kHR).isApprox(Eigen::Vector3d(-0.001, 0, 0), 1e-9));
}

// A synthetic step: 60 rows; FL in the air for rows 10-39 (30 periods, longer than the lift-off
// hold), its knee bending and back; the trunk still at the origin.
BehaviourStep SyntheticStep() {
  BehaviourStep step;
  step.recording = "synthetic";
  for (int i = 0; i < 60; ++i) {
    RecordingRow row;
    row.t = 0.01 * i;
    row.trunk_position = Eigen::Vector3d(0, 0, 0.15);
    row.q = HomeJointAngles();
    const bool flight = i >= 10 && i < 40;
    if (flight) row.q[3 * kFL + 2] += 0.2 * std::sin(std::numbers::pi * (i - 10) / 30.0);
    row.contact = {!flight, true, true, true};
    step.rows.push_back(row);
  }
  step.first_row = 0;
  step.end_row = 60;
  return step;
}

TEST(BehaviourPlaybackTest, TheRecordedStaticMarginFollowsTheTrunkOverTheSupportFeetInFlight) {
  // SyntheticStep with its stance feet kept where they stand while the trunk shifts 1 cm
  // towards HR (away from the FR-HL diagonal) from row 20 on: the margin grows after the lift.
  BehaviourStep step = SyntheticStep();
  step.moving = {true, false, false, false};
  const Vector12d feet = FootCentres(step.rows.front());
  const Eigen::Vector3d shift(-0.01, -0.01, 0);
  for (std::size_t i = 20; i < step.rows.size(); ++i) {
    RecordingRow& row = step.rows[i];
    row.trunk_position += shift;
    for (Leg leg : {kFR, kHL, kHR}) {
      StatusOr<Eigen::Vector3d> q =
          InverseKinematics(TrunkPose(row), leg, Eigen::Vector3d(feet.segment<3>(3 * leg)));
      ASSERT_TRUE(q.ok()) << q.status().ToString();
      row.q.segment<3>(3 * leg) = *q;
    }
  }
  const auto margin = [&](const Eigen::Vector3d& trunk) {
    return SupportMargin(trunk.head<2>(), feet, kFL);
  };
  const double before = margin(step.rows.front().trunk_position);
  const double after = margin(step.rows.front().trunk_position + shift);
  ASSERT_GT(after, before + 0.005);
  const std::optional<StaticMargin> m = RecordedStaticMargin(step);
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->periods, 30);  // FL's raw flag is false for rows 10-39
  EXPECT_NEAR(m->at_lift, before, 1e-6);
  EXPECT_NEAR(m->least, before, 1e-6);
  // Moved towards FL (the lifted foot's corner) instead, the least is the shifted trunk's.
  BehaviourStep towards = step;
  for (std::size_t i = 20; i < towards.rows.size(); ++i) {
    RecordingRow& row = towards.rows[i];
    row.trunk_position -= 2 * shift;
    for (Leg leg : {kFR, kHL, kHR}) {
      StatusOr<Eigen::Vector3d> q =
          InverseKinematics(TrunkPose(row), leg, Eigen::Vector3d(feet.segment<3>(3 * leg)));
      ASSERT_TRUE(q.ok()) << q.status().ToString();
      row.q.segment<3>(3 * leg) = *q;
    }
  }
  const std::optional<StaticMargin> t = RecordedStaticMargin(towards);
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(t->least, margin(step.rows.front().trunk_position - shift), 1e-6);
  EXPECT_LT(t->least, before - 0.005);
  // Not three support legs, or no moving foot off the ground: none.
  BehaviourStep two = step;
  two.moving = {true, true, false, false};
  EXPECT_FALSE(RecordedStaticMargin(two).has_value());
  BehaviourStep grounded = step;
  for (RecordingRow& row : grounded.rows) row.contact = {true, true, true, true};
  EXPECT_FALSE(RecordedStaticMargin(grounded).has_value());
}

TEST(BehaviourPlaybackTest, PlaysTheApproachThenEveryRowAt100Hz) {
  const BehaviourStep step = SyntheticStep();
  Vector12d from = HomeJointAngles();
  from[3 * kHR + 1] += 0.1;
  BehaviourPlaybackParams p;
  p.body.gain = 0;  // no correction: the recorded angles exactly
  p.lead_rows = 0;  // each row at its own time (the lead: its own test)
  const Eigen::Isometry3d trunk = Pose(-0.015, 0, 0.15, 0);  // 1.5 cm behind: 0.5 s approach
  StatusOr<BehaviourPlayer> player = BehaviourPlayer::Create(step, trunk, from, p);
  ASSERT_TRUE(player.ok()) << player.status().ToString();
  EXPECT_NEAR(player->approach_time(), 0.5, 1e-12);
  EXPECT_NEAR(player->duration(), 0.5 + 0.59, 1e-12);
  int periods = 0;
  Vector12d last = from;
  while (player->approaching() || periods == 0) {
    last = player->Update(trunk, last, 0.01);
    ++periods;
    if (player->approaching()) {
      EXPECT_TRUE(last.isApprox(CubicJoints(from, step.rows[0].q, 0.01 * periods, 0.5), 1e-12))
          << periods;
    }
  }
  EXPECT_EQ(periods, 50);
  EXPECT_EQ(last, step.rows[0].q);
  for (size_t i = 1; i < step.rows.size(); ++i) {
    ASSERT_FALSE(player->done()) << i;
    EXPECT_EQ(player->Update(trunk, last, 0.01), step.rows[i].q) << i;
    EXPECT_EQ(player->row(), i);
  }
  EXPECT_TRUE(player->done());
  EXPECT_EQ(player->Update(trunk, last, 0.01), step.rows.back().q);  // held
  EXPECT_EQ(player->ik_failures(), 0);
  // The stance the controller uses: FL up from row 10 to 39 (debounced raw flags).
  EXPECT_TRUE(player->stance(9)[kFL]);
  EXPECT_FALSE(player->stance(10)[kFL]);
  EXPECT_FALSE(player->stance(39)[kFL]);
  EXPECT_TRUE(player->stance(40)[kFL]);
}

TEST(BehaviourPlaybackTest, TheBodyControllerCorrectsOnStanceFeetAndLetsTheFlightFootGo) {
  const BehaviourStep step = SyntheticStep();
  const Eigen::Isometry3d behind = Pose(-0.01, 0, 0.15, 0);  // 1 cm behind the recorded trunk
  BehaviourPlaybackParams p;
  p.lead_rows = 0;  // the commanded row is the current one
  StatusOr<BehaviourPlayer> player = BehaviourPlayer::Create(step, behind, HomeJointAngles(), p);
  ASSERT_TRUE(player.ok());
  Vector12d q = HomeJointAngles();
  while (player->approaching()) q = player->Update(behind, q, 0.01);
  // During the approach all four feet integrate: each foot moved back in the trunk frame.
  for (Leg leg : kAllLegs) EXPECT_LT(player->integrators()[3 * leg], -0.0005) << LegName(leg);
  // FL's integrator decays by 0.9 in each of its 30 flight periods (rows 10-39); the others
  // keep integrating.
  while (player->row() < 9) q = player->Update(behind, q, 0.01);
  const double fl_before = player->integrators().segment<3>(3 * kFL).norm();
  const double fr_before = player->integrators().segment<3>(3 * kFR).norm();
  EXPECT_GT(fl_before, 0.001);
  while (player->row() < 39) q = player->Update(behind, q, 0.01);
  EXPECT_NEAR(player->integrators().segment<3>(3 * kFL).norm(), std::pow(0.9, 30) * fl_before,
              1e-12);
  EXPECT_GT(player->integrators().segment<3>(3 * kFR).norm(), fr_before);
  // The commanded FL is nearly the recorded one, as its integrator is nearly gone; FR is not.
  const Eigen::Vector3d fl_foot = FootPosition(kFL, q.segment<3>(3 * kFL));
  EXPECT_LT((fl_foot - FootPosition(kFL, step.rows[39].q.segment<3>(3 * kFL))).norm(),
            0.05 * fl_before);
  const Eigen::Vector3d fr_foot = FootPosition(kFR, q.segment<3>(3 * kFR));
  EXPECT_GT((fr_foot - FootPosition(kFR, step.rows[39].q.segment<3>(3 * kFR))).norm(), fr_before);
  // Back on the ground it integrates again.
  while (player->row() < 45) q = player->Update(behind, q, 0.01);
  EXPECT_GT(player->integrators().segment<3>(3 * kFL).norm(),
            std::pow(0.9, 30) * fl_before + 0.0005);
}

TEST(BehaviourPlaybackTest, TheRecordedAnglesAreCommandedLeadRowsEarly) {
  const BehaviourStep step = SyntheticStep();
  const Eigen::Isometry3d trunk = Pose(0, 0, 0.15, 0);
  for (int lead : {1, 3}) {
    BehaviourPlaybackParams p;
    p.body.gain = 0;
    p.lead_rows = lead;
    StatusOr<BehaviourPlayer> player = BehaviourPlayer::Create(step, trunk, HomeJointAngles(), p);
    ASSERT_TRUE(player.ok());
    Vector12d q = HomeJointAngles();
    while (player->approaching()) q = player->Update(trunk, q, 0.01);
    for (size_t i = 1; i < step.rows.size(); ++i) {
      q = player->Update(trunk, q, 0.01);
      ASSERT_EQ(player->row(), i);
      // Row i commands row i + lead's angles, the last row's at the end; its stance is row i's.
      EXPECT_EQ(q, step.rows[std::min(step.rows.size() - 1, i + lead)].q) << lead << " " << i;
    }
  }
}

TEST(BehaviourPlaybackTest, CarriedIntegratorsContinueWithoutAJump) {
  const BehaviourStep step = SyntheticStep();
  const Eigen::Isometry3d trunk = Pose(0, 0, 0.15, 0);
  // The previous step ended with these corrections, so the joints commanded now include them.
  Vector12d carried = Vector12d::Zero();
  for (Leg leg : kAllLegs) carried.segment<3>(3 * leg) = Eigen::Vector3d(-0.004, 0.002, -0.003);
  Vector12d from = HomeJointAngles();
  for (Leg leg : kAllLegs) {
    Eigen::Vector3d q;
    ASSERT_TRUE(SolveInverseKinematics(
        leg, FootPosition(leg, from.segment<3>(3 * leg)) + carried.segment<3>(3 * leg),
        KneeBranch::kHome, &q));
    from.segment<3>(3 * leg) = q;
  }
  BehaviourPlaybackParams p;
  p.body.gain = 1e-9;  // on, but too small to move the integrators measurably
  StatusOr<BehaviourPlayer> player = BehaviourPlayer::Create(step, trunk, from, p, carried);
  ASSERT_TRUE(player.ok());
  EXPECT_TRUE(player->integrators().isApprox(carried, 1e-12));
  // The first target is where the joints are: the approach starts from the uncorrected angles
  // and adds the carried correction.
  const Vector12d first = player->Update(trunk, from, 0.01);
  EXPECT_LT((first - from).cwiseAbs().maxCoeff(), 1e-3);
  // At the approach's end: the first row's angles, corrected by the carried integrators.
  Vector12d q = first;
  while (player->approaching()) q = player->Update(trunk, q, 0.01);
  const Eigen::Vector3d fr_foot = FootPosition(kFR, q.segment<3>(3 * kFR));
  EXPECT_LT((fr_foot - FootPosition(kFR, step.rows[0].q.segment<3>(3 * kFR)) -
             carried.segment<3>(3 * kFR))
                .norm(),
            1e-6);
  // Without them the same approach starts from zero: a jump of the carried 5.4 mm.
  StatusOr<BehaviourPlayer> fresh = BehaviourPlayer::Create(step, trunk, from, p);
  ASSERT_TRUE(fresh.ok());
  EXPECT_TRUE(fresh->integrators().isZero(0));
}

TEST(BehaviourPlaybackTest, AlignFeetRecoversAPlanarMotionOfTheStance) {
  Vector12d feet;
  feet << 0.1, 0.07, 0.01, 0.1, -0.07, 0.0, -0.1, 0.07, 0.02, -0.1, -0.07, 0.0;
  const Stance recorded(feet);
  EXPECT_TRUE(AlignFeet(recorded, recorded).isApprox(Eigen::Isometry3d::Identity(), 1e-12));
  const Eigen::Isometry3d motion = Pose(0.015, -0.01, 0, 5 * std::numbers::pi / 180);
  Vector12d moved = feet;
  for (Leg leg : kAllLegs) moved.segment<3>(3 * leg) = motion * feet.segment<3>(3 * leg);
  moved[3 * kHL + 2] += 0.01;  // heights do not enter
  const Eigen::Isometry3d found = AlignFeet(recorded, Stance(moved));
  EXPECT_TRUE(found.isApprox(motion, 1e-9)) << found.matrix();
}

TEST(BehaviourPlaybackTest, AlignedPlaybackTracksTheMovedTrunkAndLandsOnTheRecordedFoothold) {
  // The dog stands 2 cm to the left of where the step was recorded (its feet and trunk).
  const BehaviourStep recorded_step = [] {
    BehaviourStep s = SyntheticStep();
    s.start = Stance(FootPositions(TrunkPose(s.rows.front()), s.rows.front().q));
    return s;
  }();
  const Eigen::Vector3d left(0, 0.02, 0);
  Eigen::Isometry3d trunk = TrunkPose(recorded_step.rows.front());
  trunk.translation() += left;
  Vector12d feet = recorded_step.start.feet;
  for (Leg leg : kAllLegs) feet.segment<3>(3 * leg) += left;
  BehaviourPlaybackParams p;
  p.lead_rows = 0;
  p.align_to_feet = true;
  StatusOr<BehaviourPlayer> aligned =
      BehaviourPlayer::Create(recorded_step, trunk, HomeJointAngles(), p, Vector12d::Zero(), feet);
  ASSERT_TRUE(aligned.ok());
  // Where it stands is the step's start moved with the feet: the minimum approach.
  EXPECT_NEAR(aligned->approach_time(), p.min_approach_time, 1e-12);
  Vector12d q = HomeJointAngles();
  while (aligned->row() < 39) q = aligned->Update(trunk, q, 0.01);
  // The stance feet do not pull the trunk back to the recorded world pose...
  for (Leg leg : {kFR, kHL, kHR}) {
    EXPECT_LT(aligned->integrators().segment<3>(3 * leg).norm(), 1e-9) << LegName(leg);
  }
  // ... and FL in flight heads for its recorded foothold: 2 cm to the right in the trunk frame.
  EXPECT_LT((aligned->integrators().segment<3>(3 * kFL) + left).norm(), 0.0015)
      << aligned->integrators().segment<3>(3 * kFL).transpose();

  // Unaligned (no feet given, or align_to_feet off) the controller pulls the trunk back right.
  p.align_to_feet = false;
  StatusOr<BehaviourPlayer> world_frame =
      BehaviourPlayer::Create(recorded_step, trunk, HomeJointAngles(), p, Vector12d::Zero(), feet);
  ASSERT_TRUE(world_frame.ok());
  EXPECT_NEAR(world_frame->approach_time(), 0.02 / p.approach_speed, 1e-9);
  q = HomeJointAngles();
  while (world_frame->row() < 39) q = world_frame->Update(trunk, q, 0.01);
  EXPECT_GT(world_frame->integrators()[3 * kFR + 1], 0.005);  // FR moves left: the trunk right
}

TEST(BehaviourPlaybackTest, RefusesAStepWithoutRowsOrOffTheControlPeriod) {
  BehaviourStep empty;
  EXPECT_EQ(BehaviourPlayer::Create(empty, Pose(0, 0, 0, 0), HomeJointAngles()).status().code(),
            StatusCode::kInvalidArgument);
  BehaviourStep gap = SyntheticStep();
  gap.rows[7].t += 0.005;
  const Status s = BehaviourPlayer::Create(gap, Pose(0, 0, 0, 0), HomeJointAngles()).status();
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("rows 6 and 7"), std::string::npos) << s.ToString();
}

// A step recorded in MuJoCo (FL 5 cm forward) and played back in a fresh world whose dog stands
// 1.5 cm to the side and 3 degrees turned: it stands, and its trunk ends near the recorded end.
TEST(BehaviourPlaybackTest, ARecordedStepPlaysBackInMuJoCoFromAnOffsetStart) {
  const Heightmap flat(-0.3, -0.3, 0.01, 61, 61, 0.0);
  WorldOptions o;
  o.seed = 3;
  o.disturbances.servo_noise = true;
  o.disturbances.mocap_noise = true;
  StatusOr<DogWorld> world = DogWorld::Create(flat, o);
  ASSERT_TRUE(world.ok()) << world.status().ToString();
  world->Reset(0, 0);
  StatusOr<DemoScript> script = ParseDemoScript(R"({"commands": [
      {"cmd": "shift", "away": "FL", "margin": 0.03, "duration": 0.8},
      {"cmd": "lift", "leg": "FL", "height": 0.03, "duration": 0.3},
      {"cmd": "foot", "leg": "FL", "frame": "body", "x": 0.12, "y": 0.075, "z": -0.105,
       "duration": 0.4},
      {"cmd": "down", "leg": "FL", "duration": 0.4},
      {"cmd": "shift", "legs": ["FL", "FR", "HL", "HR"], "duration": 0.6},
      {"cmd": "wait", "duration": 0.3}]})");
  ASSERT_TRUE(script.ok()) << script.status().ToString();
  StatusOr<DemoRunResult> demo = RunDemo(*world, *script);
  ASSERT_TRUE(demo.ok() && demo->completed);
  StatusOr<Segmentation> seg = Segment(demo->recording, "one");
  ASSERT_TRUE(seg.ok()) << seg.status().ToString();
  ASSERT_EQ(seg->steps.size(), 1u);
  const BehaviourStep& step = seg->steps[0];

  world->Reset(0.0, 0.015, 3 * std::numbers::pi / 180);
  for (int i = 0; i < 20; ++i) world->Step();
  StatusOr<BehaviourPlayer> player =
      BehaviourPlayer::Create(step, world->Trunk().pose, world->desired_joints());
  ASSERT_TRUE(player.ok()) << player.status().ToString();
  while (!player->done() && !world->fallen()) {
    world->SetDesiredJoints(player->Update(world->Trunk().pose, world->JointAngles(), 0.01));
    world->Step();
  }
  for (int i = 0; i < 30; ++i) world->Step();  // hold the last row
  EXPECT_FALSE(world->fallen());
  EXPECT_EQ(player->ik_failures(), 0);
  const Eigen::Vector3d end = world->TrueTrunk().pose.translation();
  const Eigen::Vector3d recorded = step.rows.back().trunk_position;
  // Without the body controller the 1.5 cm stays; with it the trunk has come most of the way.
  EXPECT_LT((end - recorded).head<2>().norm(), 0.01)
      << end.transpose() << " vs " << recorded.transpose();
  // FL landed about where it landed in the demonstration.
  EXPECT_LT((world->FootPositions().segment<3>(3 * kFL) - step.end.foot(kFL)).head<2>().norm(),
            0.015);
}

}  // namespace
}  // namespace trajlib::dog::sim
