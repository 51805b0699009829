// Modified terrains (thesis fig 4.10): a course whose last part is replaced by other ground, e.g.
// new rocks, so that a library transferred onto it can be checked to match only where the ground
// is unchanged.
#pragma once

#include <cstdint>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/terrain_generators.h"
#include "idl/status.h"

namespace trajlib::dog {

/// `base` with every node at x >= x_from taken from `replacement` (its bilinear Height at the
/// node's position), the others kept. The result has base's grid.
///
/// The seam: with `blend` = 0 (the default) it is sharp: heights jump at x_from wherever the two
/// terrains differ there. A generated course holds each rock wholly on its board, so at a board
/// joint (x_from a multiple of the board size) no rock is cut and the sharp seam is clean; this is
/// the seam of the thesis's modified terrain, where the last board was exchanged. With `blend` > 0
/// (m) the seam is a linear ramp: a node at x_from <= x < x_from + blend takes
/// (1 − w)·base + w·replacement with w = (x − x_from) / blend, so no cliff is made where the seam
/// cuts through rocks; the replaced part then begins at x_from all the same.
///
/// kInvalidArgument when: either map is empty or invalid (Heightmap::Validate), x_from is not
/// finite or lies outside [base.x0(), base.x_max()], blend is negative or not finite, or
/// `replacement` does not cover base's nodes from x_from on (to within half a base cell), so that
/// no replaced height comes from its clamped edge.
StatusOr<Heightmap> ReplaceRegion(const Heightmap& base, const Heightmap& replacement,
                                  double x_from, double blend = 0.0);

/// `base` (a course from x = 0, as GenerateTerrain makes them, a run-out appended or not) with its
/// part from x_from on replaced by new ground of `kind` and `seed`: a course GenerateTerrain(kind,
/// seed) of options.board_size boards, as many as cover base along x (at most kMaxBoards; beyond
/// them flat ground at z = 0), at base's resolution, with no flat start area (the new ground is
/// rough right up to the seam; a run-out after the last board gets new ground too, as the
/// thesis's flat end did), then ReplaceRegion with `blend`. Only options.board_size is read.
/// Errors: GenerateTerrain's and ReplaceRegion's.
StatusOr<Heightmap> ReplaceWithNewTerrain(const Heightmap& base, TerrainKind kind, uint64_t seed,
                                          double x_from, double blend = 0.0,
                                          const TerrainOptions& options = {});

}  // namespace trajlib::dog
