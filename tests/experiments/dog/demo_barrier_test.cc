// Tests of tests/experiments/dog/demo_barrier.h: finding the barrier on a generated course, and
// the clearance of the trunk and legs above the terrain (commanded and recorded).
#include "tests/experiments/dog/demo_barrier.h"

#include <gtest/gtest.h>

#include "drivers/dog/kinematics.h"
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

}  // namespace
}  // namespace trajlib::dog
