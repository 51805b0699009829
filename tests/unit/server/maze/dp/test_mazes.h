// Small hand-made layouts shared by the maze_dp tests.
#pragma once

#include <Eigen/Core>

#include "drivers/maze/layout.h"

namespace trajlib::maze::dp::testing {

/// A bare corridor of `length` x `width` m: start at the left end, goal (radius 6 mm) at the
/// right end, no inner walls, no holes.
inline Layout Corridor(double length = 0.09, double width = 0.024) {
  Layout l;
  l.name = "corridor";
  l.width = length;
  l.height = width;
  l.ball_radius = 0.00635;
  l.wall_radius = 0.0025;
  l.start = Eigen::Vector2d(0.012, width / 2);
  l.goal_center = Eigen::Vector2d(length - 0.012, width / 2);
  l.goal_radius = 0.006;
  return l;
}

}  // namespace trajlib::maze::dp::testing
