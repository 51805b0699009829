// Tests of the bounded cache of planning contexts.
#include "server/service/lru_cache.h"

#include <gtest/gtest.h>

#include <string>

namespace trajlib::service {
namespace {

std::shared_ptr<const std::string> Value(const std::string& s) {
  return std::make_shared<const std::string>(s);
}

TEST(LruCacheTest, KeepsTheMostRecentlyUsedFew) {
  LruCache<int, std::string> cache(2);
  EXPECT_EQ(cache.Find(1), nullptr);
  cache.Insert(1, Value("one"));
  cache.Insert(2, Value("two"));
  ASSERT_NE(cache.Find(1), nullptr);  // 1 is now the most recent
  cache.Insert(3, Value("three"));    // drops 2, the least recently used
  EXPECT_EQ(cache.size(), 2u);
  EXPECT_EQ(cache.Find(2), nullptr);
  EXPECT_EQ(*cache.Find(1), "one");
  EXPECT_EQ(*cache.Find(3), "three");
}

TEST(LruCacheTest, TheFirstOfTwoInsertsIsKept) {
  LruCache<int, std::string> cache(4);
  const auto first = cache.Insert(1, Value("first"));
  const auto second = cache.Insert(1, Value("second"));
  EXPECT_EQ(first, second);
  EXPECT_EQ(*second, "first");
  EXPECT_EQ(cache.size(), 1u);
}

TEST(LruCacheTest, ADroppedValueLivesOnWhileHeld) {
  LruCache<int, std::string> cache(1);
  const auto held = cache.Insert(1, Value("held"));
  cache.Insert(2, Value("other"));
  EXPECT_EQ(cache.Find(1), nullptr);
  EXPECT_EQ(*held, "held");
}

TEST(LruCacheTest, FindIfGivesTheMostRecentMatchAndKeepsTheOrder) {
  LruCache<std::pair<std::string, double>, std::string> cache(2);
  cache.Insert({"flat", 0.3}, Value("a"));
  cache.Insert({"flat", 0.4}, Value("b"));
  auto is_flat = [](const auto& key) { return key.first == "flat"; };
  ASSERT_NE(cache.FindIf(is_flat), nullptr);
  EXPECT_EQ(*cache.FindIf(is_flat), "b");
  EXPECT_EQ(cache.FindIf([](const auto& key) { return key.first == "rocks"; }), nullptr);
  // Not made the most recently used: the next insert drops ("flat", 0.3), the least recent.
  EXPECT_EQ(*cache.FindIf([](const auto& key) { return key.second == 0.3; }), "a");
  cache.Insert({"rocks", 0.3}, Value("c"));
  EXPECT_EQ(cache.Find({"flat", 0.3}), nullptr);
  EXPECT_NE(cache.Find({"flat", 0.4}), nullptr);
}

TEST(LruCacheTest, EraseIfAndAZeroCapacityHoldingOne) {
  LruCache<std::pair<std::string, double>, std::string> cache(0);
  EXPECT_EQ(cache.capacity(), 1u);
  cache.Insert({"flat", 0.3}, Value("a"));
  cache.EraseIf([](const auto& key) { return key.first == "rocks"; });
  EXPECT_EQ(cache.size(), 1u);
  cache.EraseIf([](const auto& key) { return key.first == "flat"; });
  EXPECT_EQ(cache.size(), 0u);
}

}  // namespace
}  // namespace trajlib::service
