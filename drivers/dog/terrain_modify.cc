// Modified terrains (see terrain_modify.h).
#include "drivers/dog/terrain_modify.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace trajlib::dog {

StatusOr<Heightmap> ReplaceRegion(const Heightmap& base, const Heightmap& replacement,
                                  double x_from, double blend) {
  if (base.empty()) return Status::InvalidArgument("replace region: the base terrain is empty");
  if (replacement.empty()) {
    return Status::InvalidArgument("replace region: the replacement terrain is empty");
  }
  TRAJLIB_RETURN_IF_ERROR(base.Validate("base terrain"));
  TRAJLIB_RETURN_IF_ERROR(replacement.Validate("replacement terrain"));
  if (!std::isfinite(x_from) || x_from < base.x0() || x_from > base.x_max()) {
    return Status::InvalidArgument("replace region: x_from " + std::to_string(x_from) +
                                   " m is not within the base terrain's x range [" +
                                   std::to_string(base.x0()) + ", " + std::to_string(base.x_max()) +
                                   "] m");
  }
  if (!(blend >= 0) || !std::isfinite(blend)) {
    return Status::InvalidArgument("replace region: the seam's blend must be finite and >= 0 m");
  }
  const double tol = 0.5 * base.resolution() + 1e-9;
  // The first replaced node's x: the smallest node x >= x_from.
  const int ix_from = static_cast<int>(std::ceil((x_from - base.x0()) / base.resolution() - 1e-9));
  const double first_x = base.x0() + ix_from * base.resolution();
  if (replacement.x0() > first_x + tol || replacement.x_max() < base.x_max() - tol ||
      replacement.y0() > base.y0() + tol || replacement.y_max() < base.y_max() - tol) {
    return Status::InvalidArgument(
        "replace region: the replacement terrain does not cover the replaced part of the base "
        "(x from " +
        std::to_string(first_x) + " to " + std::to_string(base.x_max()) + " m, y " +
        std::to_string(base.y0()) + " to " + std::to_string(base.y_max()) + " m)");
  }
  Heightmap out = base;
  for (int iy = 0; iy < base.ny(); ++iy) {
    for (int ix = ix_from; ix < base.nx(); ++ix) {
      const Eigen::Vector2d p = base.NodePosition(ix, iy);
      const double w = blend > 0 ? std::min(1.0, (p.x() - x_from) / blend) : 1.0;
      const double r = replacement.Height(p.x(), p.y());
      out.at(ix, iy) = w >= 1.0 ? r : (1 - w) * base.at(ix, iy) + w * r;
    }
  }
  return out;
}

StatusOr<Heightmap> ReplaceWithNewTerrain(const Heightmap& base, TerrainKind kind, uint64_t seed,
                                          double x_from, double blend,
                                          const TerrainOptions& options) {
  if (base.empty()) return Status::InvalidArgument("replace region: the base terrain is empty");
  TerrainOptions o;
  o.board_size = options.board_size;
  o.resolution = base.resolution();
  o.start_length = 0;
  if (!std::isfinite(o.board_size) || o.board_size <= 0) {
    return Status::InvalidArgument("terrain options: board_size must be within 0.2..2 m");
  }
  // Boards from x = 0 up to the base's last node (a node on a joint needs no further board), at
  // most kMaxBoards; beyond them the new ground is flat, as a run-out.
  const double boards = std::ceil(base.x_max() / o.board_size - 1e-9);
  o.boards = boards > kMaxBoards ? kMaxBoards : std::max(1, static_cast<int>(boards));
  TRAJLIB_ASSIGN_OR_RETURN(const Heightmap fresh, GenerateTerrain(kind, seed, o));
  if (fresh.x_max() >= base.x_max() - 0.5 * base.resolution()) {
    return ReplaceRegion(base, fresh, x_from, blend);
  }
  const int nx = static_cast<int>(std::ceil((base.x_max() - fresh.x0()) / fresh.resolution())) + 1;
  Heightmap longer(fresh.x0(), fresh.y0(), fresh.resolution(), nx, fresh.ny(), 0.0);
  for (int iy = 0; iy < fresh.ny(); ++iy) {
    for (int ix = 0; ix < fresh.nx(); ++ix) longer.at(ix, iy) = fresh.at(ix, iy);
  }
  return ReplaceRegion(base, longer, x_from, blend);
}

}  // namespace trajlib::dog
