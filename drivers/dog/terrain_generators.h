// Seeded LittleDog terrains: flat, modular rocks, truncated rocks, slopes (thesis fig. 3.8), a
// large gap and a jersey barrier (fig. 4.14), as 0.6 m boards composed into a course.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string_view>

#include "drivers/dog/heightmap.h"
#include "idl/status.h"

namespace trajlib::dog {

/// The kinds of terrain board. The thesis shows them only as photographs, so the sizes below
/// are chosen to match what LittleDog boards look like and what the robot can cross (leg reach
/// 0.18 m, trunk 0.146 m above ground); each is documented where its generator is.
enum class TerrainKind {
  kFlat,            ///< z = 0 everywhere
  kModularRocks,    ///< ~45 rounded rocks per board, 1.5–6 cm tall, 3–7 cm half-axes, packed
  kTruncatedRocks,  ///< the same rocks with their tops cut flat at 55–80 % of their height
  kSlopes,          ///< piecewise-bilinear ramps: ~0.2 m sections, 3–7 cm high, ≤ 25°
  kGap,             ///< flat with a 12–16 cm wide, 0.2 m deep trench across the board
  kBarrier,         ///< flat with a jersey-barrier profile, 8–11 cm tall, across the board
};

/// "flat", "modular-rocks", "truncated-rocks", "slopes", "gap", "barrier".
std::string_view TerrainKindName(TerrainKind kind);
/// The inverse of TerrainKindName; kInvalidArgument listing the valid names otherwise.
StatusOr<TerrainKind> ParseTerrainKind(std::string_view name);

/// Most boards a course has.
inline constexpr int kMaxBoards = 8;
/// Longest flat run-out AppendRunout appends (m).
inline constexpr double kMaxRunout = 5.0;

struct TerrainOptions {
  int boards = 3;             ///< boards along +x, 1…kMaxBoards (the thesis's courses are 2–4)
  double board_size = 0.6;    ///< edge of a square board (m)
  double resolution = 0.005;  ///< grid spacing (m), 0.001…0.05
  /// The course begins with a flat area this long (m) at z = 0, where the robot stands. Rocks,
  /// gaps and barriers inside it are cut away; the ramps of kSlopes start after it.
  double start_length = 0.3;
};

/// A course: `boards` boards of `kind` along +x, world frame, x in [0, boards * board_size],
/// y in [−board_size / 2, board_size / 2] (the dog walks along y = 0), ground level z = 0 at
/// the board edges and in the start area. Node counts are round(extent / resolution) + 1, so
/// the nodes land on both ends. Deterministic: the same kind, seed and options give the same
/// heights on every platform (own integer RNG, no std distributions); different seeds give
/// different boards for every kind but kFlat. kInvalidArgument naming the option when an option
/// is out of range or not finite.
StatusOr<Heightmap> GenerateTerrain(TerrainKind kind, uint64_t seed,
                                    const TerrainOptions& options = {});

/// `course` with `length` m of flat ground (z = 0, the level of the boards' edges) appended
/// along +x, so that a goal can lie beyond the last board with every foot on the terrain.
/// kInvalidArgument for a length that is not finite and within 0..kMaxRunout.
StatusOr<Heightmap> AppendRunout(const Heightmap& course, double length);

/// Where the trunk should stand at the start of a course: the middle of the start area,
/// (start_length / 2, 0).
Eigen::Vector2d CourseStart(const TerrainOptions& options = {});

}  // namespace trajlib::dog
