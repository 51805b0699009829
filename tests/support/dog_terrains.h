// Test support: terrains for transfer tests (a seeded rocks course, moved copies of a terrain).
#pragma once

#include <Eigen/Geometry>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/terrain_generators.h"

namespace trajlib::testing {

/// Two boards of modular rocks (seed `seed`) at 5 mm: x in [0, 1.2], y in [−0.3, 0.3].
inline dog::Heightmap RocksCourse(uint64_t seed = 3) {
  dog::TerrainOptions o;
  o.boards = 2;
  o.resolution = 0.005;
  return dog::GenerateTerrain(dog::TerrainKind::kModularRocks, seed, o).value();
}

/// `source` turned by `yaw` (rad) about the world origin and then moved by `shift`, resampled at
/// the same spacing on a grid 0.5 m larger on every side (outside `source`, its edge heights).
inline dog::Heightmap MovedTerrain(const dog::Heightmap& source, double yaw,
                                   const Eigen::Vector2d& shift) {
  const Eigen::Rotation2Dd r(yaw);
  const double res = source.resolution();
  const int extra = static_cast<int>(1.0 / res);
  dog::Heightmap target(source.x0() - 0.5 + shift.x(), source.y0() - 0.5 + shift.y(), res,
                        source.nx() + extra, source.ny() + extra);
  for (int iy = 0; iy < target.ny(); ++iy) {
    for (int ix = 0; ix < target.nx(); ++ix) {
      target.at(ix, iy) = source.Height(r.inverse() * (target.NodePosition(ix, iy) - shift));
    }
  }
  return target;
}

}  // namespace trajlib::testing
