// The maze pools of the ch. 2 experiments.
#include "tests/experiments/maze/maze_pools.h"

#include <random>
#include <utility>

namespace trajlib::maze::dp {
namespace {

StatusOr<std::vector<Layout>> MakePool(std::mt19937_64* rng, int count,
                                       const GeneratorOptions& options) {
  std::vector<Layout> pool;
  for (int i = 0; i < count; ++i) {
    StatusOr<Layout> l = Status::Internal("no maze");
    for (int attempt = 0; attempt < 20 && !l.ok(); ++attempt) l = GenerateMaze((*rng)(), options);
    if (!l.ok()) return l.status();
    pool.push_back(std::move(l).value());
  }
  return pool;
}

}  // namespace

StatusOr<MazePools> MakeMazePools(uint64_t seed, int train, int test,
                                  const GeneratorOptions& options) {
  if (train < 0 || test < 0) return Status::InvalidArgument("maze pools: negative count");
  std::mt19937_64 rng(seed);
  MazePools pools;
  TRAJLIB_ASSIGN_OR_RETURN(pools.train, MakePool(&rng, train, options));
  TRAJLIB_ASSIGN_OR_RETURN(pools.test, MakePool(&rng, test, options));
  return pools;
}

}  // namespace trajlib::maze::dp
