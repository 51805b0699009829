// The pools of random mazes the ch. 2 experiments draw from: one seed, the training pool first,
// then the test pool, so that every experiment sees the same maze i for the same seed.
#pragma once

#include <cstdint>
#include <vector>

#include "drivers/maze/layout.h"
#include "drivers/maze/maze_generator.h"
#include "idl/status.h"

namespace trajlib::maze::dp {

struct MazePools {
  std::vector<Layout> train;
  std::vector<Layout> test;
};

/// `train` then `test` layouts from GenerateMaze with seeds drawn in order from one
/// std::mt19937_64(seed); a seed the generator rejects is replaced by the next draw, at most 20
/// draws per maze. A test pool depends on the training pool's size (its draws come first), not
/// on its own: the first k test mazes are the same for every test count ≥ k.
/// kInvalidArgument for a negative count; the generator's error when 20 draws fail.
StatusOr<MazePools> MakeMazePools(uint64_t seed, int train, int test,
                                  const GeneratorOptions& options);

}  // namespace trajlib::maze::dp
