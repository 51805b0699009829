// A short MuJoCo walk for CI: a few crawl steps on flat ground with disturbances on.
#include "drivers/dog/sim/walk_run.h"

#include <gtest/gtest.h>

#include "drivers/dog/sim/crawl_gait.h"

namespace trajlib::dog::sim {
namespace {

TEST(DogWalkTest, CrawlsThirtyCentimetresOnFlatGround) {
  const Heightmap flat(-0.3, -0.3, 0.01, 91, 61, 0.0);
  WorldOptions o;
  o.seed = 3;
  o.disturbances.servo_noise = true;
  o.disturbances.mocap_noise = true;
  StatusOr<DogWorld> world = DogWorld::Create(flat, o);
  ASSERT_TRUE(world.ok()) << world.status().ToString();
  world->Reset(0, 0);
  const std::vector<Footstep> steps = CrawlSteps(flat, world->FootPositions(), 0.3);
  int samples = 0;
  WalkOptions wo;
  wo.on_sample = [&](const WalkSample& s) {
    ++samples;
    EXPECT_GE(s.time, 0.0);
  };
  const WalkResult r = RunWalk(*world, steps, wo);
  EXPECT_TRUE(r.reached);
  EXPECT_FALSE(r.fell);
  EXPECT_EQ(r.steps, 12);
  EXPECT_LT(r.time_s, 12.0);
  EXPECT_LT(r.max_foot_error_m, 0.02);
  EXPECT_NEAR(world->TrueTrunk().pose.translation().x(), 0.3, 0.03);
  EXPECT_NEAR(world->TrueTrunk().pose.translation().z(), kHomeTrunkHeight, 0.01);
  EXPECT_EQ(samples, static_cast<int>(r.time_s / world->command_period() + 0.5) + 1);
}

TEST(DogWalkTest, TimeLimitStopsTheWalk) {
  const Heightmap flat(-0.3, -0.3, 0.01, 91, 61, 0.0);
  StatusOr<DogWorld> world = DogWorld::Create(flat);
  ASSERT_TRUE(world.ok());
  WalkOptions wo;
  wo.time_limit = 1.0;
  const WalkResult r = RunWalk(*world, CrawlSteps(flat, world->FootPositions(), 0.3), wo);
  EXPECT_FALSE(r.reached);
  EXPECT_FALSE(r.fell);
  EXPECT_NEAR(r.time_s, 1.0, 0.011);
  EXPECT_LT(r.steps, 12);
}

}  // namespace
}  // namespace trajlib::dog::sim
