// Tests of tests/experiments/dog/rocks_crossing.h: the course with its run-out, and one planned
// sequence on a seeded 1-board modular-rocks course executed in the MuJoCo world without falling.
#include "tests/experiments/dog/rocks_crossing.h"

#include <gtest/gtest.h>

namespace trajlib::dog {
namespace {

CrossingOptions OneBoard() {
  CrossingOptions o;
  o.terrain.boards = 1;
  o.planner.foothold.max_slope = 0.35;  // as exp-dog-rocks on rocks
  return o;
}

TEST(RocksCrossingTest, CourseAppendsAFlatRunOut) {
  const CrossingOptions o = OneBoard();
  StatusOr<Heightmap> course = CrossingCourse(3, o);
  ASSERT_TRUE(course.ok()) << course.status().ToString();
  EXPECT_NEAR(course->x_max(), o.terrain.board_size + o.runout, 1e-9);
  EXPECT_EQ(course->Height(course->x_max(), 0.0), 0.0);
  StatusOr<Heightmap> board = GenerateTerrain(TerrainKind::kModularRocks, 3, o.terrain);
  ASSERT_TRUE(board.ok());
  EXPECT_EQ(course->at(board->nx() / 2, board->ny() / 2),
            board->at(board->nx() / 2, board->ny() / 2));
  CrossingOptions bad = o;
  bad.runout = -0.1;
  EXPECT_FALSE(CrossingCourse(3, bad).ok());
}

TEST(RocksCrossingTest, PlannedSequenceOnOneBoardIsExecutedWithoutFalling) {
  StatusOr<CrossingResult> r = RunCrossing(2, OneBoard());
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->plan.status, PlannerStatus::kExactSolution) << r->plan.message;
  ASSERT_TRUE(r->executed);
  EXPECT_FALSE(r->walk.fell);
  EXPECT_TRUE(r->walk.reached);
  EXPECT_EQ(r->walk.steps, static_cast<int>(r->steps.size()));
  EXPECT_EQ(r->walk.foot_errors_m.size(), r->steps.size());
  EXPECT_LE(r->walk.median_foot_error_m, 0.01);
}

}  // namespace
}  // namespace trajlib::dog
