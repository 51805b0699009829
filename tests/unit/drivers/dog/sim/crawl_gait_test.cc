// Tests of the crawl footstep generator.
#include "drivers/dog/sim/crawl_gait.h"

#include <gtest/gtest.h>

#include "drivers/dog/kinematics.h"
#include "drivers/dog/terrain_generators.h"

namespace trajlib::dog::sim {
namespace {

TEST(DogCrawlGaitTest, StepsCycleThroughTheLegsAndEndDistanceAhead) {
  StatusOr<Heightmap> slopes = GenerateTerrain(TerrainKind::kSlopes, 2);
  ASSERT_TRUE(slopes.ok());
  const Vector12d feet = FootPositions(
      Eigen::Isometry3d(Eigen::Translation3d(0.15, 0, kHomeTrunkHeight)), HomeJointAngles());
  CrawlParams p;
  p.stride = 0.1;
  const std::vector<Footstep> steps = CrawlSteps(*slopes, feet, 0.45, p);
  ASSERT_EQ(steps.size(), 20u);  // 5 cycles
  for (std::size_t i = 0; i < steps.size(); ++i) {
    EXPECT_EQ(steps[i].leg, p.order[i % 4]);
    const Eigen::Vector3d& t = steps[i].target;
    EXPECT_NEAR(t.z(), slopes->Height(t.x(), t.y()) + kFootRadius, 1e-12);
    EXPECT_NEAR(t.y(), feet[3 * steps[i].leg + 1], 1e-12);
  }
  for (std::size_t i = 16; i < 20; ++i) {
    EXPECT_NEAR(steps[i].target.x(), feet[3 * steps[i].leg] + 0.45, 1e-12);
  }
  EXPECT_NEAR(steps[0].target.x(), feet[3 * kFL] + 0.1, 1e-12);
  EXPECT_TRUE(CrawlSteps(*slopes, feet, 0.0).empty());
}

}  // namespace
}  // namespace trajlib::dog::sim
