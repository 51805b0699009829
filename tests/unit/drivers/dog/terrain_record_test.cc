// Tests of drivers/dog/terrain_record.cc: heightmaps to records::Terrain and back.
#include "drivers/dog/terrain_record.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <limits>
#include <string>

#include "drivers/dog/terrain_generators.h"

namespace trajlib::dog {
namespace {

testing::AssertionResult IsInvalid(const Status& status, const std::string& text) {
  if (status.code() != StatusCode::kInvalidArgument) {
    return testing::AssertionFailure() << "expected INVALID_ARGUMENT, got " << status.ToString();
  }
  if (status.message().find(text) == std::string::npos) {
    return testing::AssertionFailure()
           << "message '" << status.message() << "' does not contain '" << text << "'";
  }
  return testing::AssertionSuccess();
}

Heightmap Rocks() {
  TerrainOptions options;
  options.boards = 2;
  auto map = GenerateTerrain(TerrainKind::kModularRocks, 3, options);
  EXPECT_TRUE(map.ok()) << map.status().ToString();
  return map.ok() ? *map : Heightmap(0, 0, 0.01, 2, 2);
}

TEST(TerrainRecordTest, RecordHoldsTheGridAndFloatHeights) {
  const Heightmap map = Rocks();
  const records::Terrain t = TerrainToRecord(map, "rocks-3", "generated modular-rocks seed 3");
  EXPECT_EQ(t.name(), "rocks-3");
  EXPECT_EQ(t.source(), "generated modular-rocks seed 3");
  EXPECT_EQ(t.x0(), map.x0());
  EXPECT_EQ(t.y0(), map.y0());
  EXPECT_EQ(t.resolution(), map.resolution());
  EXPECT_EQ(t.nx(), static_cast<uint32_t>(map.nx()));
  EXPECT_EQ(t.ny(), static_cast<uint32_t>(map.ny()));
  ASSERT_EQ(static_cast<size_t>(t.heights_size()), map.heights().size());
  // Row-major with x fastest, as in the heightmap.
  EXPECT_EQ(t.heights(3 * map.nx() + 7), static_cast<float>(map.at(7, 3)));
  EXPECT_EQ(t.created_unix_ms(), 0);
  EXPECT_TRUE(t.description().empty());
}

TEST(TerrainRecordTest, RoundTripWithinFloatPrecision) {
  const Heightmap map = Rocks();
  ASSERT_GT(map.MaxHeight(), 0.01);  // there are rocks to compare
  auto back = TerrainFromRecord(TerrainToRecord(map, "rocks", "test"));
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->x0(), map.x0());
  EXPECT_EQ(back->y0(), map.y0());
  EXPECT_EQ(back->resolution(), map.resolution());
  EXPECT_EQ(back->nx(), map.nx());
  EXPECT_EQ(back->ny(), map.ny());
  ASSERT_EQ(back->heights().size(), map.heights().size());
  for (size_t i = 0; i < map.heights().size(); ++i) {
    const double h = map.heights()[i];
    ASSERT_NEAR(back->heights()[i], h, std::abs(h) * 6e-8) << i;
  }
  // Interpolated lookups agree to well below a millimetre.
  for (double x : {0.1, 0.45, 0.7, 1.13}) {
    for (double y : {-0.2, 0.0, 0.17}) EXPECT_NEAR(back->Height(x, y), map.Height(x, y), 1e-8);
  }
}

TEST(TerrainRecordTest, CorruptRecordsAreRejected) {
  const records::Terrain good = TerrainToRecord(Heightmap(1, 2, 0.01, 4, 3, 0.05), "t", "test");
  ASSERT_TRUE(TerrainFromRecord(good).ok());

  records::Terrain t = good;
  t.mutable_heights()->RemoveLast();
  EXPECT_TRUE(IsInvalid(TerrainFromRecord(t).status(), "terrain 't': 11 heights for a 4 x 3 grid"));
  t = good;
  t.set_nx(5);
  EXPECT_TRUE(IsInvalid(TerrainFromRecord(t).status(), "12 heights for a 5 x 3 grid"));
  t = good;
  t.set_ny(0);
  t.clear_heights();
  EXPECT_TRUE(IsInvalid(TerrainFromRecord(t).status(), "grid is 4 x 0 nodes"));
  t = good;
  t.set_nx(std::numeric_limits<uint32_t>::max());
  EXPECT_TRUE(IsInvalid(TerrainFromRecord(t).status(), "each side must be 1.."));
  t = good;
  t.set_heights(5, std::numeric_limits<float>::quiet_NaN());
  EXPECT_TRUE(IsInvalid(TerrainFromRecord(t).status(), "node (1, 1) is not finite"));
  t = good;
  t.set_heights(0, std::numeric_limits<float>::infinity());
  EXPECT_TRUE(IsInvalid(TerrainFromRecord(t).status(), "node (0, 0) is not finite"));
  t = good;
  t.set_resolution(0);
  EXPECT_TRUE(IsInvalid(TerrainFromRecord(t).status(), "resolution"));
  t = good;
  t.set_resolution(std::numeric_limits<double>::quiet_NaN());
  EXPECT_TRUE(IsInvalid(TerrainFromRecord(t).status(), "resolution"));
  t = good;
  t.set_y0(-std::numeric_limits<double>::infinity());
  EXPECT_TRUE(IsInvalid(TerrainFromRecord(t).status(), "origin is not finite"));
}

}  // namespace
}  // namespace trajlib::dog
