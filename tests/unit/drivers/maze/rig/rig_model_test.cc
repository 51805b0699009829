// Tests of drivers/maze/rig/rig_model.h.
#include "drivers/maze/rig/rig_model.h"

#include <gtest/gtest.h>

namespace trajlib::maze::rig {
namespace {

Layout OneWall() {
  Layout l;
  l.name = "one-wall";
  l.width = 0.2;
  l.height = 0.1;
  l.ball_radius = 0.00635;
  l.wall_radius = 0.0025;
  l.walls.push_back(Wall{{0.1, 0.0}, {0.1, 0.05}});
  l.start = {0.05, 0.05};
  l.goal_center = {0.18, 0.08};
  l.goal_radius = 0.01;
  return l;
}

TEST(RigMjcfTest, NamesEveryPartAndPairsTheBallWithEveryWall) {
  auto xml = RigMjcf(OneWall(), RigPhysics{}, 0.001);
  ASSERT_TRUE(xml.ok()) << xml.status().ToString();
  for (const char* part :
       {"name=\"tilt_x\"", "name=\"tilt_y\"", "name=\"servo_x\"", "name=\"servo_y\"",
        "name=\"surface\"", "name=\"wall0\"", "name=\"edge3\"", "<freejoint name=\"ball\"",
        "geom2=\"wall0\"", "geom2=\"edge0\"", "condim=\"6\"", "mass=\"0.0084\""}) {
    EXPECT_NE(xml->find(part), std::string::npos) << part;
  }
}

TEST(RigMjcfTest, RejectsBadPhysicsAndLayouts) {
  RigPhysics p;
  p.ball_mass = 0;
  EXPECT_EQ(RigMjcf(OneWall(), p, 0.001).status().code(), StatusCode::kInvalidArgument);
  p = RigPhysics{};
  p.steps_per_frame = 0;
  EXPECT_FALSE(ValidateRigPhysics(p).ok());
  Layout l = OneWall();
  l.ball_radius = 0;
  EXPECT_EQ(RigMjcf(l, RigPhysics{}, 0.001).status().code(), StatusCode::kInvalidArgument);
  EXPECT_FALSE(RigMjcf(OneWall(), RigPhysics{}, 0).ok());
}

}  // namespace
}  // namespace trajlib::maze::rig
