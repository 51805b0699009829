// Heightmaps as records::Terrain, the form in which terrains are stored and sent (thesis 3.4).
#pragma once

#include <string>

#include "drivers/dog/heightmap.h"
#include "idl/status.h"
#include "records.pb.h"

namespace trajlib::dog {

/// The record of `map` named `name` (the store's rules for a library name apply; see
/// storage/store.h) from `source` (a file name, or "generated modular-rocks seed 3"). Grid and
/// origin are copied exactly; heights are rounded to float, which moves a height by at most a
/// relative 6e-8 (about 1e-8 m on LittleDog terrain). description and created_unix_ms are left
/// empty for the caller (the store sets the time). Nothing is checked here: a map that fails
/// Heightmap::Validate gives a record the store rejects, and so does a height beyond float range.
records::Terrain TerrainToRecord(const Heightmap& map, std::string name, std::string source);

/// The heightmap of a terrain record (heights widened back to double). kInvalidArgument, naming
/// the terrain, unless nx and ny are at least 1 and heights holds nx * ny values, and the
/// resolution (> 0), x0, y0 and every height are finite; the same rules as Heightmap::Validate.
/// Checks only what a Heightmap needs: the store's stricter bounds (nx, ny >= 2, resolution <=
/// 1 m, a node limit) are the store's.
StatusOr<Heightmap> TerrainFromRecord(const records::Terrain& t);

}  // namespace trajlib::dog
