// Tests of the MuJoCo LittleDog world: standing at home, terrain height, determinism and the
// seeded disturbances.
#include "drivers/dog/sim/dog_world.h"

#include <gtest/gtest.h>

#include <cmath>

namespace trajlib::dog::sim {
namespace {

Heightmap Flat(double z = 0.0) { return Heightmap(-0.5, -0.5, 0.02, 51, 51, z); }

DogWorld MakeWorld(const Heightmap& terrain, const WorldOptions& options = {}) {
  StatusOr<DogWorld> w = DogWorld::Create(terrain, options);
  EXPECT_TRUE(w.ok()) << w.status().ToString();
  return std::move(w).value();
}

// Standing at home on flat ground for 2 s: the trunk settles at the published height, does not
// drift, and no foot slides.
TEST(DogWorldTest, StandsAtHomeOnFlatGround) {
  DogWorld w = MakeWorld(Flat());
  const Eigen::Vector3d start = w.TrueTrunk().pose.translation();
  EXPECT_NEAR(start.z(), kHomeTrunkHeight, 1e-3);
  for (int i = 0; i < 20; ++i) w.Step();  // settle (0.2 s)
  const Vector12d feet0 = w.FootPositions();
  for (int i = 0; i < 180; ++i) w.Step();
  EXPECT_NEAR(w.time(), 2.0, 1e-9);
  const TrunkState t = w.TrueTrunk();
  EXPECT_NEAR(t.pose.translation().z(), kHomeTrunkHeight, 0.01);
  EXPECT_LT((t.pose.translation().head<2>() - start.head<2>()).norm(), 0.01);
  EXPECT_GT(t.pose.linear()(2, 2), std::cos(0.02));
  const Vector12d feet = w.FootPositions();
  for (Leg leg : kAllLegs) {
    EXPECT_LT((feet.segment<2>(3 * leg) - feet0.segment<2>(3 * leg)).norm(), 1e-3) << LegName(leg);
    EXPECT_NEAR(feet[3 * leg + 2], kFootRadius, 1e-3) << LegName(leg);
    EXPECT_TRUE(w.FootContacts()[leg]) << LegName(leg);
  }
  EXPECT_FALSE(w.fallen());
  EXPECT_LT((w.JointAngles() - HomeJointAngles()).cwiseAbs().maxCoeff(), 0.05);
}

TEST(DogWorldTest, TrunkHeightFollowsTheTerrainUnderIt) {
  DogWorld w = MakeWorld(Flat(0.3));
  w.Reset(0.1, -0.05, 0.5);
  EXPECT_NEAR(w.TrueTrunk().pose.translation().z(), 0.3 + kHomeTrunkHeight, 1e-3);
  for (int i = 0; i < 100; ++i) w.Step();
  const TrunkState t = w.TrueTrunk();
  EXPECT_NEAR(t.pose.translation().z(), 0.3 + kHomeTrunkHeight, 0.01);
  EXPECT_NEAR(t.pose.translation().x(), 0.1, 0.01);
  const Eigen::Vector3d heading = t.pose.linear().col(0);
  EXPECT_NEAR(std::atan2(heading.y(), heading.x()), 0.5, 0.02);
}

// MuJoCo collides with the terrain at MjcfOptions::hfield_resolution; the world's terrain() is
// the map it was given.
TEST(DogWorldTest, PhysicsHeightfieldIsCoarserThanAFineMap) {
  const Heightmap fine(-0.5, -0.3, 0.005, 201, 121, 0.0);
  StatusOr<DogWorld> w = DogWorld::Create(fine);
  ASSERT_TRUE(w.ok()) << w.status().ToString();
  EXPECT_NE(w->mjcf().find("nrow=\"61\" ncol=\"101\""), std::string::npos);
  EXPECT_EQ(w->terrain().nx(), 201);
  WorldOptions o;
  o.model.hfield_resolution = 0;
  StatusOr<DogWorld> exact = DogWorld::Create(fine, o);
  ASSERT_TRUE(exact.ok());
  EXPECT_NE(exact->mjcf().find("nrow=\"121\" ncol=\"201\""), std::string::npos);
  o.model.hfield_resolution = -1;
  EXPECT_TRUE(DogWorld::Create(fine, o).status().IsInvalidArgument());
}

TEST(DogWorldTest, RejectsBadTerrain) {
  EXPECT_TRUE(DogWorld::Create(Heightmap(0, 0, 0.01, 1, 1)).status().IsInvalidArgument());
  WorldOptions o;
  o.physics_steps_per_command = 0;
  EXPECT_TRUE(DogWorld::Create(Flat(), o).status().IsInvalidArgument());
}

TEST(DogWorldTest, DesiredAnglesAreClampedAndNaNKeepsThePrevious) {
  DogWorld w = MakeWorld(Flat());
  Vector12d q = HomeJointAngles();
  q[JointIndex(kFL, kHipRoll)] = 5.0;
  q[JointIndex(kHR, kKnee)] = std::nan("");
  w.SetDesiredJoints(q);
  EXPECT_DOUBLE_EQ(w.desired_joints()[JointIndex(kFL, kHipRoll)], Limit(kFL, kHipRoll).upper);
  EXPECT_DOUBLE_EQ(w.desired_joints()[JointIndex(kHR, kKnee)], HomeAngles(kHR)[kKnee]);
}

// Lifts and lowers the front-left foot while swaying: a motion with contact changes.
Vector12d Wiggle(double t) {
  Vector12d q = HomeJointAngles();
  q[JointIndex(kFL, kHipPitch)] += 0.3 * std::sin(6 * t);
  q[JointIndex(kFL, kKnee)] -= 0.4 * std::max(0.0, std::sin(6 * t));
  for (Leg leg : kAllLegs) q[JointIndex(leg, kHipRoll)] += 0.1 * std::sin(3 * t);
  return q;
}

WorldOptions Disturbed(std::uint64_t seed) {
  WorldOptions o;
  o.seed = seed;
  o.disturbances.foot_slip = true;
  o.disturbances.slip_rate = 5.0;
  o.disturbances.servo_noise = true;
  o.disturbances.mocap_noise = true;
  return o;
}

std::vector<double> Trace(DogWorld& w, int steps) {
  std::vector<double> trace;
  for (int i = 0; i < steps; ++i) {
    w.SetDesiredJoints(Wiggle(w.time()));
    w.Step();
    const Eigen::Vector3d p = w.Trunk().pose.translation();
    trace.insert(trace.end(), {p.x(), p.y(), p.z()});
    const Vector12d q = w.JointAngles();
    trace.insert(trace.end(), q.data(), q.data() + q.size());
  }
  return trace;
}

TEST(DogWorldTest, SameSeedSameRunDifferentSeedsDiffer) {
  DogWorld a = MakeWorld(Flat(), Disturbed(11));
  DogWorld b = MakeWorld(Flat(), Disturbed(11));
  DogWorld c = MakeWorld(Flat(), Disturbed(12));
  const std::vector<double> ta = Trace(a, 150), tb = Trace(b, 150), tc = Trace(c, 150);
  EXPECT_EQ(ta, tb);
  EXPECT_NE(ta, tc);
  EXPECT_GT(a.slip_events(), 0);
  EXPECT_EQ(a.slip_events(), b.slip_events());
  // Reset restarts the random stream: a second run of the same world repeats the first.
  a.Reset(0, 0);
  EXPECT_EQ(Trace(a, 150), ta);
}

TEST(DogWorldTest, WithoutDisturbancesRunsAreIdenticalAcrossSeeds) {
  WorldOptions o1, o2;
  o1.seed = 1;
  o2.seed = 2;
  DogWorld a = MakeWorld(Flat(), o1);
  DogWorld b = MakeWorld(Flat(), o2);
  EXPECT_EQ(Trace(a, 50), Trace(b, 50));
}

TEST(DogWorldTest, MocapNoiseIsAboutAMillimetreAndVelocitiesAreDifferenced) {
  WorldOptions o;
  o.disturbances.mocap_noise = true;
  DogWorld w = MakeWorld(Flat(), o);
  double max_err = 0;
  for (int i = 0; i < 50; ++i) {
    w.Step();
    max_err =
        std::max(max_err, (w.Trunk().pose.translation() - w.TrueTrunk().pose.translation()).norm());
  }
  EXPECT_GT(max_err, 1e-5);
  EXPECT_LT(max_err, 5e-3);
  // Differencing millimetre noise at 100 Hz gives velocities of order 0.1 m/s.
  EXPECT_GT(w.Trunk().linear_velocity.norm(), 1e-3);
}

// A strong sideways push on a stance foot with friction reduced makes it slide.
TEST(DogWorldTest, FootSlipMovesStanceFeet) {
  WorldOptions o;
  o.disturbances.foot_slip = true;
  o.disturbances.slip_rate = 20.0;
  o.disturbances.slip_push_probability = 1.0;
  o.disturbances.slip_push_force = 10.0;
  DogWorld w = MakeWorld(Flat(), o);
  const Vector12d feet0 = w.FootPositions();
  for (int i = 0; i < 100; ++i) w.Step();
  EXPECT_GT(w.slip_events(), 3);
  double moved = 0;
  for (Leg leg : kAllLegs) {
    moved =
        std::max(moved, (w.FootPositions().segment<2>(3 * leg) - feet0.segment<2>(3 * leg)).norm());
  }
  EXPECT_GT(moved, 0.003);
}

}  // namespace
}  // namespace trajlib::dog::sim
