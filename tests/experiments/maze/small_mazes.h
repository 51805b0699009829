// Test support for the ch. 2 experiments: the small mazes and short solve protocol that keep a
// reduced experiment to seconds.
#pragma once

#include "tests/experiments/maze/transfer_experiment.h"

namespace trajlib::maze::dp::testing {

/// Seed 3, 12 × 8 cm mazes with 3 walls and 2 holes on a 4 mm grid, first trial after 60
/// sweeps then every 20 up to 300, training mazes swept 150 times.
inline void UseSmallMazes(MazePoolOptions* o) {
  o->seed = 3;
  o->maze.width = 0.12;
  o->maze.height = 0.08;
  o->maze.walls = 3;
  o->maze.holes = 2;
  o->dp.grid.position = 0.004;
  o->protocol.first_trial = 60;
  o->protocol.trial_every = 20;
  o->protocol.max_sweeps = 300;
  o->train_sweeps = 150;
}

}  // namespace trajlib::maze::dp::testing
