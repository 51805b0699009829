// Seeded LittleDog terrain boards and courses (see terrain_generators.h).
#include "drivers/dog/terrain_generators.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

namespace trajlib::dog {

namespace {

// splitmix64: a small, well-mixed generator whose output is the same on every platform (std
// distributions are not).
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t Next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform in [lo, hi).
  double Uniform(double lo, double hi) {
    const double u = static_cast<double>(Next() >> 11) * 0x1.0p-53;
    return lo + (hi - lo) * u;
  }

 private:
  uint64_t state_;
};

// Each board draws from its own stream, so that boards do not shift when another changes.
Rng BoardRng(uint64_t seed, int board) {
  Rng mix(seed ^ (0xD1B54A32D192ED03ull * static_cast<uint64_t>(board + 1)));
  return Rng(mix.Next());
}

constexpr std::array<std::string_view, 6> kKindNames = {
    "flat", "modular-rocks", "truncated-rocks", "slopes", "gap", "barrier"};

// Rounded rocks: ellipsoidal caps h = H sqrt(1 − (u/a)² − (v/b)²) in a frame rotated by a
// random heading, the terrain the highest cap at each node (rocks resting on the board).
// Truncated rocks cut each cap flat at a random 55–80 % of its height.
void AddRocks(Rng& rng, bool truncated, double bx0, double bx1, double y0, double y1,
              double start_length, Heightmap* map) {
  constexpr int kRocksPerSquareMetre = 125;  // ~45 on a 0.6 m board: packed, some overlap
  const int rocks =
      std::max(1, static_cast<int>(std::lround(kRocksPerSquareMetre * (bx1 - bx0) * (y1 - y0))));
  const double res = map->resolution();
  for (int i = 0; i < rocks; ++i) {
    const double a = rng.Uniform(0.03, 0.07);
    const double b = rng.Uniform(0.03, 0.07);
    const double height = rng.Uniform(0.015, 0.06);
    const double heading = rng.Uniform(0.0, std::numbers::pi);
    const double cut = truncated ? rng.Uniform(0.55, 0.80) * height : height;
    const double reach = std::max(a, b);
    // Rocks lie wholly on their board (no slivers cut off at a board joint) and off the start
    // area; across the course (y) they may run over its side edges.
    const double cx = rng.Uniform(bx0 + reach, bx1 - reach);
    const double cy = rng.Uniform(y0, y1);
    if (cx - reach < start_length) continue;
    const double c = std::cos(heading), s = std::sin(heading);
    const int ix0 =
        std::max(0, static_cast<int>(std::floor((std::max(cx - reach, bx0) - map->x0()) / res)));
    const int ix1 = std::min(
        map->nx() - 1, static_cast<int>(std::ceil((std::min(cx + reach, bx1) - map->x0()) / res)));
    const int iy0 = std::max(0, static_cast<int>(std::floor((cy - reach - map->y0()) / res)));
    const int iy1 =
        std::min(map->ny() - 1, static_cast<int>(std::ceil((cy + reach - map->y0()) / res)));
    for (int iy = iy0; iy <= iy1; ++iy) {
      for (int ix = ix0; ix <= ix1; ++ix) {
        const Eigen::Vector2d p = map->NodePosition(ix, iy);
        if (p.x() < bx0 || p.x() > bx1) continue;
        const double dx = p.x() - cx, dy = p.y() - cy;
        const double u = (c * dx + s * dy) / a;
        const double v = (-s * dx + c * dy) / b;
        const double r2 = u * u + v * v;
        if (r2 >= 1) continue;
        const double h = std::min(cut, height * std::sqrt(1 - r2));
        map->at(ix, iy) = std::max(map->at(ix, iy), h);
      }
    }
  }
}

// Slopes: the board (or what the start area leaves of it) is cut into sections of about
// 0.2 m along x; at each inner section boundary the surface is a line across the board
// h = a_k + b_k y (a_k 3–7 cm, cross slope b_k within ±0.08, both scaled down for sections
// shorter than 0.2 m), zero at the board's two ends; between boundaries it is interpolated
// linearly in x, so the board is a continuous piecewise-bilinear surface of ramps no steeper
// than ~0.47 (25°).
void AddSlopes(Rng& rng, double bx0, double bx1, Heightmap* map) {
  constexpr double kSection = 0.2;
  // At least two sections: one alone has only its two zero ends (a flat board). The 1e-9
  // keeps 0.3 / 0.2 = 1.4999... of the first board's sloped part rounding to 2.
  const int sections = std::max(2, static_cast<int>(std::lround((bx1 - bx0) / kSection + 1e-9)));
  const double len = (bx1 - bx0) / sections;
  const double scale = std::min(1.0, len / kSection);
  std::vector<double> a(sections + 1, 0.0), b(sections + 1, 0.0);
  for (int k = 1; k < sections; ++k) {
    a[k] = scale * rng.Uniform(0.03, 0.07);
    b[k] = scale * rng.Uniform(-0.08, 0.08);
  }
  for (int iy = 0; iy < map->ny(); ++iy) {
    for (int ix = 0; ix < map->nx(); ++ix) {
      const Eigen::Vector2d p = map->NodePosition(ix, iy);
      if (p.x() < bx0 || p.x() > bx1) continue;
      const double t = (p.x() - bx0) / len;
      const int k = std::clamp(static_cast<int>(std::floor(t)), 0, sections - 1);
      const double f = t - k;
      const double h0 = a[k] + b[k] * p.y(), h1 = a[k + 1] + b[k + 1] * p.y();
      map->at(ix, iy) = std::max(0.0, (1 - f) * h0 + f * h1);
    }
  }
}

// The board-local x of a gap or barrier: two thirds of the way across the board, give or take
// 2 cm, so that on board 0 it lies beyond the start area.
double FeatureCentre(Rng& rng, double bx0, double board) {
  return bx0 + board * (2.0 / 3.0) + rng.Uniform(-0.02, 0.02);
}

// Large gap: a trench across the board, 12–16 cm wide (wider than a step can reach without the
// robot falling forward onto a leg, as in the thesis), 0.2 m deep.
void AddGap(Rng& rng, double bx0, double board, Heightmap* map) {
  const double xc = FeatureCentre(rng, bx0, board);
  const double half = 0.5 * rng.Uniform(0.12, 0.16);
  constexpr double kDepth = 0.2;
  for (int iy = 0; iy < map->ny(); ++iy) {
    for (int ix = 0; ix < map->nx(); ++ix) {
      if (std::abs(map->NodePosition(ix, iy).x() - xc) <= half) map->at(ix, iy) = -kDepth;
    }
  }
}

// Jersey barrier: the profile of a concrete highway barrier (32" tall, 24" base, 6" top, a 3"
// vertical lip, a 55° lower face to 13", then a near-vertical upper face) scaled to a height of
// 8–11 cm, across the board.
void AddBarrier(Rng& rng, double bx0, double board, Heightmap* map) {
  const double xc = FeatureCentre(rng, bx0, board);
  const double height = rng.Uniform(0.08, 0.11);
  // (half-width, height) of the profile in units of the barrier height, base to top.
  constexpr std::array<std::array<double, 2>, 4> kProfile = {
      {{0.375, 0.0}, {0.375, 3.0 / 32}, {5.0 / 32, 13.0 / 32}, {3.0 / 32, 1.0}}};
  auto profile = [&](double dx) {
    const double w = std::abs(dx) / height;
    if (w > kProfile[0][0]) return 0.0;
    if (w <= kProfile[3][0]) return height;
    for (int k = 1; k < 4; ++k) {
      if (w >= kProfile[k][0]) {
        // Between point k (inner) and point k − 1 (outer).
        const double t = (kProfile[k - 1][0] - w) / (kProfile[k - 1][0] - kProfile[k][0]);
        const double z = kProfile[k - 1][1] + t * (kProfile[k][1] - kProfile[k - 1][1]);
        return height * z;
      }
    }
    return height;
  };
  for (int iy = 0; iy < map->ny(); ++iy) {
    for (int ix = 0; ix < map->nx(); ++ix) {
      const double h = profile(map->NodePosition(ix, iy).x() - xc);
      map->at(ix, iy) = std::max(map->at(ix, iy), h);
    }
  }
}

Status Bad(const std::string& what) {
  std::string m("terrain options: ");
  m.append(what);
  return Status::InvalidArgument(std::move(m));
}

}  // namespace

std::string_view TerrainKindName(TerrainKind kind) {
  return kKindNames[static_cast<std::size_t>(kind)];
}

StatusOr<TerrainKind> ParseTerrainKind(std::string_view name) {
  for (std::size_t i = 0; i < kKindNames.size(); ++i) {
    if (kKindNames[i] == name) return static_cast<TerrainKind>(i);
  }
  std::string m("unknown terrain kind '");
  m.append(name).append("' (one of");
  for (std::string_view k : kKindNames) m.append(" ").append(k);
  m.append(")");
  return Status::InvalidArgument(std::move(m));
}

Eigen::Vector2d CourseStart(const TerrainOptions& options) {
  return {0.5 * options.start_length, 0.0};
}

StatusOr<Heightmap> GenerateTerrain(TerrainKind kind, uint64_t seed,
                                    const TerrainOptions& options) {
  if (options.boards < 1 || options.boards > kMaxBoards) {
    return Bad("boards " + std::to_string(options.boards) + " is not in 1.." +
               std::to_string(kMaxBoards));
  }
  if (!std::isfinite(options.board_size) || options.board_size < 0.2 || options.board_size > 2.0) {
    return Bad("board_size must be within 0.2..2 m");
  }
  if (!std::isfinite(options.resolution) || options.resolution < 0.001 ||
      options.resolution > 0.05) {
    return Bad("resolution must be within 0.001..0.05 m");
  }
  const double length = options.boards * options.board_size;
  if (!std::isfinite(options.start_length) || options.start_length < 0 ||
      options.start_length > length) {
    return Bad("start_length must be within 0 and the course length");
  }
  const double res = options.resolution;
  const int nx = static_cast<int>(std::lround(length / res)) + 1;
  const int ny = static_cast<int>(std::lround(options.board_size / res)) + 1;
  const double half_width = 0.5 * (ny - 1) * res;
  Heightmap map(0.0, -half_width, res, nx, ny, 0.0);
  for (int board = 0; board < options.boards; ++board) {
    Rng rng = BoardRng(seed, board);
    const double bx0 = board * options.board_size;
    const double bx1 = bx0 + options.board_size;
    switch (kind) {
      case TerrainKind::kFlat:
        break;
      case TerrainKind::kModularRocks:
      case TerrainKind::kTruncatedRocks:
        AddRocks(rng, kind == TerrainKind::kTruncatedRocks, bx0, bx1, -half_width, half_width,
                 options.start_length, &map);
        break;
      case TerrainKind::kSlopes: {
        // On the first board the ramps start after the start area, so that they rise from
        // the ground instead of being cut off by it.
        const double sx0 = std::max(bx0, options.start_length);
        if (bx1 - sx0 >= 0.1) AddSlopes(rng, sx0, bx1, &map);
        break;
      }
      case TerrainKind::kGap:
        AddGap(rng, bx0, options.board_size, &map);
        break;
      case TerrainKind::kBarrier:
        AddBarrier(rng, bx0, options.board_size, &map);
        break;
    }
  }
  // The start area stays flat whatever the boards hold.
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx && map.NodePosition(ix, iy).x() <= options.start_length; ++ix) {
      map.at(ix, iy) = 0.0;
    }
  }
  return map;
}

StatusOr<Heightmap> AppendRunout(const Heightmap& course, double length) {
  if (!(length >= 0) || !(length <= kMaxRunout)) {
    return Status::InvalidArgument("runout must be finite and within 0.." +
                                   std::to_string(static_cast<int>(kMaxRunout)) + " m");
  }
  const int extra = static_cast<int>(std::lround(length / course.resolution()));
  Heightmap out(course.x0(), course.y0(), course.resolution(), course.nx() + extra, course.ny(),
                0.0);
  for (int iy = 0; iy < course.ny(); ++iy) {
    for (int ix = 0; ix < course.nx(); ++ix) out.at(ix, iy) = course.at(ix, iy);
  }
  return out;
}

}  // namespace trajlib::dog
