// Tests of the swept-volume cache of modified behaviours: the trie's volumes against a union
// recomputed from the modified joint angles, hit counting, the unmodified volume, refusals.
#include "server/dog/transfer/swept_volume_cache.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "tests/support/dog_placed_steps.h"

namespace trajlib::dog::transfer {
namespace {

using testing::StandingStep;

Heightmap Flat() { return Heightmap(0, -0.4, 0.005, 241, 161); }

struct Fixture {
  Heightmap ground = Flat();
  BehaviourStep step = StandingStep(ground, 0.6, 0, 0.2, kFL);
  LocalFrame frame = StepFrame(step.start).value();
  std::vector<FootPoint> feet = BehaviourFootPoints(step, frame, ground).value();
  std::unique_ptr<SweptVolumeCache> Make(bool cache = true,
                                         const ModificationParams& params = {}) const {
    return SweptVolumeCache::Create(step, frame, ground, feet, params, {}, cache).value();
  }
};

// The stance index of `leg`'s first stance.
std::size_t First(const std::vector<StanceSpan>& stances, Leg leg) {
  for (std::size_t k = 0; k < stances.size(); ++k) {
    if (stances[k].leg == leg) return k;
  }
  return 0;
}

TEST(SweptVolumeCacheTest, TheTrieHoldsTheRecomputedUnion) {
  const Fixture f;
  std::unique_ptr<SweptVolumeCache> cache = f.Make();
  const std::vector<StanceSpan>& stances = cache->stances();
  ASSERT_EQ(stances.size(), 5u);
  std::vector<std::vector<int>> configs = {{0, 0, 0, 0, 0}, {2, 4, 0, 0, -3}, {-6, 6, 1, -1, 0}};
  for (const std::vector<int>& c : configs) {
    const std::shared_ptr<const SweptVolumeCache::Entry> e = cache->Get(c);
    ASSERT_TRUE(e->status.ok()) << e->status.ToString();
    ASSERT_TRUE(e->volume.has_value());
    const LowestGrid union_grid = cache->Recompute(c).value();
    const LowestGrid& got = e->volume->grid();
    EXPECT_EQ(got.x0, union_grid.x0);
    EXPECT_EQ(got.y0, union_grid.y0);
    EXPECT_EQ(got.nx, union_grid.nx);
    EXPECT_EQ(got.ny, union_grid.ny);
    EXPECT_EQ(got.lowest, union_grid.lowest);  // identical, cell by cell
    EXPECT_GT(e->volume->occupied(), 200u);
  }
  // A modification shows: HR's foot 1.5 cm lower reaches below the ground.
  const std::shared_ptr<const SweptVolumeCache::Entry> unmodified = cache->Get(configs[0]);
  std::vector<int> lower(stances.size(), 0);
  lower[First(stances, kHR)] = -3;
  const std::shared_ptr<const SweptVolumeCache::Entry> low = cache->Get(lower);
  EXPECT_NEAR(unmodified->volume->MinClearance(), 0, 2e-3);
  EXPECT_NEAR(low->volume->MinClearance(), -0.015, 2e-3);
  // And its foot points moved with it, keeping the heights the behaviour needs.
  const std::size_t k = First(stances, kHR);
  EXPECT_NEAR(low->feet[2 * k].local.z() - f.feet[2 * k].local.z(), -0.015, 1e-6);
  EXPECT_EQ(low->feet[2 * k].height, f.feet[2 * k].height);
  EXPECT_NEAR(low->feet[0].local.z(), f.feet[0].local.z(), 1e-12);
}

TEST(SweptVolumeCacheTest, TheUnmodifiedConfigurationIsTheStepsOwnVolume) {
  const Fixture f;
  std::unique_ptr<SweptVolumeCache> cache = f.Make();
  const SweptVolume own = SweptVolume::OfBehaviour(f.step, f.frame, f.ground).value();
  const std::shared_ptr<const SweptVolumeCache::Entry> e = cache->Get({0, 0, 0, 0, 0});
  EXPECT_NEAR(e->volume->MinClearance(), own.MinClearance(), 1e-9);
  // The same margins on a terrain with a wall across the path (the grids' cells coincide up to
  // rounding).
  Heightmap wall = f.ground;
  testing::AddBlock(&wall, 0.57, -0.4, 0.61, 0.4, 0.1);
  EXPECT_NEAR(e->volume->Margin(wall, f.frame), own.Margin(wall, f.frame), 2e-3);
  EXPECT_NEAR(e->volume->Margin(f.ground, f.frame), 0, 1e-9);
  for (std::size_t i = 0; i < f.feet.size(); ++i) {
    EXPECT_LT((e->feet[i].local - f.feet[i].local).norm(), 1e-12);
  }
}

TEST(SweptVolumeCacheTest, CountsHitsAndMisses) {
  const Fixture f;
  std::unique_ptr<SweptVolumeCache> cache = f.Make();
  // Five non-empty segments: FL's stance-and-swing and its last stance, one for each other leg.
  const std::vector<int> a = {1, 2, 0, 0, 0};
  cache->Get(a);
  SweptVolumeCacheCounts c = cache->counts();
  EXPECT_EQ(c.volume_misses, 1u);
  EXPECT_EQ(c.volume_hits, 0u);
  EXPECT_EQ(c.segment_misses, 5u);
  EXPECT_EQ(c.segment_hits, 0u);
  const std::shared_ptr<const SweptVolumeCache::Entry> first = cache->Get(a);
  const std::shared_ptr<const SweptVolumeCache::Entry> again = cache->Get(a);
  EXPECT_EQ(first.get(), again.get());
  c = cache->counts();
  EXPECT_EQ(c.volume_hits, 2u);
  EXPECT_EQ(c.volume_misses, 1u);
  EXPECT_EQ(c.segment_misses, 5u);
  // Only HR changes: its segment is computed, the other four come from their cache.
  std::vector<int> b = a;
  b[First(cache->stances(), kHR)] = -2;
  cache->Get(b);
  c = cache->counts();
  EXPECT_EQ(c.volume_misses, 2u);
  EXPECT_EQ(c.segment_misses, 6u);
  EXPECT_EQ(c.segment_hits, 4u);
  EXPECT_DOUBLE_EQ(c.HitRate(), 0.5);
  // Without the cache every request is a miss, with the same volume.
  std::unique_ptr<SweptVolumeCache> none = f.Make(false);
  const auto x = none->Get(b);
  const auto y = none->Get(b);
  EXPECT_NE(x.get(), y.get());
  EXPECT_EQ(none->counts().volume_misses, 2u);
  EXPECT_EQ(none->counts().volume_hits, 0u);
  EXPECT_EQ(x->volume->grid().lowest, cache->Get(b)->volume->grid().lowest);
}

TEST(SweptVolumeCacheTest, RefusesConfigurationsBeyondTheBoundAndOutOfReach) {
  const Fixture f;
  std::unique_ptr<SweptVolumeCache> cache = f.Make();
  const int n = MaxDeltaSteps(cache->params());
  EXPECT_EQ(n, 6);
  const auto beyond = cache->Get({n + 1, 0, 0, 0, 0});
  EXPECT_EQ(beyond->status.code(), StatusCode::kInvalidArgument);
  EXPECT_FALSE(beyond->volume.has_value());
  EXPECT_EQ(cache->Get({0, 0, 0})->status.code(), StatusCode::kInvalidArgument);
  EXPECT_FALSE(cache->Recompute({n + 1, 0, 0, 0, 0}).ok());
  // A wide bound lets a foot go out of reach: refused with the row and leg, and remembered.
  ModificationParams wide;
  wide.max_delta = 0.2;
  wide.delta_step = 0.05;
  std::unique_ptr<SweptVolumeCache> deep = f.Make(true, wide);
  std::vector<int> c(5, 0);
  c[First(deep->stances(), kHL)] = -3;
  const auto refused = deep->Get(c);
  EXPECT_EQ(refused->status.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(refused->status.message().find("leg HL"), std::string::npos)
      << refused->status.message();
  EXPECT_NE(refused->status.message().find("row "), std::string::npos);
  EXPECT_EQ(deep->Get(c).get(), refused.get());
  EXPECT_EQ(deep->counts().volume_hits, 1u);
}

}  // namespace
}  // namespace trajlib::dog::transfer
