// Random marble mazes, seeded and solvable by construction (pools of mazes for thesis ch. 2).
#pragma once

#include <cstdint>

#include "drivers/maze/layout.h"
#include "idl/status.h"

namespace trajlib::maze {

struct GeneratorOptions {
  /// The board; the thesis's ch. 2 mazes are 289 x 184 mm.
  double width = 0.289;
  double height = 0.184;
  double ball_radius = 0.00635;
  double wall_radius = 0.0025;
  double hole_radius = 0.0075;
  int walls = 10;  ///< inner wall segments
  int holes = 8;
  /// Wall segment lengths are drawn from [min, max] (m).
  double min_wall_length = 0.03;
  double max_wall_length = 0.10;
};

/// A random layout: start and goal near opposite ends of the board, walls axis-aligned, holes
/// anywhere. Solvable by construction: a corridor from start to goal (a random polyline, at
/// least the marble's width plus a margin wide) is kept clear of walls and holes, and the result
/// passes the same checks as ParseLayout (goal reachable in configuration space). The same seed
/// and options give the same layout. kInvalidArgument for options that cannot be met (a board
/// too small for the marble, negative counts), naming the option.
StatusOr<Layout> GenerateMaze(uint64_t seed, const GeneratorOptions& options = {});

}  // namespace trajlib::maze
