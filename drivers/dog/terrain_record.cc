// Heightmaps to and from records::Terrain: a float copy of the heights, checked on the way back.
#include "drivers/dog/terrain_record.h"

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace trajlib::dog {

records::Terrain TerrainToRecord(const Heightmap& map, std::string name, std::string source) {
  records::Terrain t;
  t.set_name(std::move(name));
  t.set_x0(map.x0());
  t.set_y0(map.y0());
  t.set_resolution(map.resolution());
  t.set_nx(static_cast<uint32_t>(map.nx()));
  t.set_ny(static_cast<uint32_t>(map.ny()));
  t.mutable_heights()->Reserve(static_cast<int>(map.heights().size()));
  for (double h : map.heights()) t.add_heights(static_cast<float>(h));
  t.set_source(std::move(source));
  return t;
}

StatusOr<Heightmap> TerrainFromRecord(const records::Terrain& t) {
  std::string context = "terrain '";
  context.append(t.name()).append("'");
  // The Heightmap constructor aborts on these, so they are checked before it runs; Validate
  // checks the numbers after.
  constexpr auto kMaxSide = static_cast<uint32_t>(std::numeric_limits<int>::max());
  if (t.nx() < 1 || t.ny() < 1 || t.nx() > kMaxSide || t.ny() > kMaxSide) {
    return Status::InvalidArgument(context + ": grid is " + std::to_string(t.nx()) + " x " +
                                   std::to_string(t.ny()) + " nodes; each side must be 1.." +
                                   std::to_string(kMaxSide));
  }
  const uint64_t nodes = static_cast<uint64_t>(t.nx()) * t.ny();
  if (static_cast<uint64_t>(t.heights_size()) != nodes) {
    return Status::InvalidArgument(context + ": " + std::to_string(t.heights_size()) +
                                   " heights for a " + std::to_string(t.nx()) + " x " +
                                   std::to_string(t.ny()) + " grid");
  }
  std::vector<double> heights(t.heights().begin(), t.heights().end());
  Heightmap map(t.x0(), t.y0(), t.resolution(), static_cast<int>(t.nx()), static_cast<int>(t.ny()),
                std::move(heights));
  TRAJLIB_RETURN_IF_ERROR(map.Validate(context));
  return map;
}

}  // namespace trajlib::dog
