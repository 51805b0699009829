// Test support: small hand-made maze layouts shared by several tests.
#pragma once

#include "drivers/maze/layout.h"

namespace trajlib::testing {

/// A 0.3 x 0.2 m board with one vertical wall at x = 0.15 from y = 0.05 to 0.15, a hole at
/// (0.05, 0.15), the start at (0.05, 0.05) and the goal at (0.25, 0.15).
inline maze::Layout OneWallBoard() {
  maze::Layout l;
  l.name = "test";
  l.width = 0.3;
  l.height = 0.2;
  l.ball_radius = 0.00635;
  l.wall_radius = 0.0025;
  l.walls.push_back({Eigen::Vector2d(0.15, 0.05), Eigen::Vector2d(0.15, 0.15)});
  l.holes.push_back({Eigen::Vector2d(0.05, 0.15), 0.0075});
  l.start = Eigen::Vector2d(0.05, 0.05);
  l.goal_center = Eigen::Vector2d(0.25, 0.15);
  l.goal_radius = 0.008;
  return l;
}

}  // namespace trajlib::testing
