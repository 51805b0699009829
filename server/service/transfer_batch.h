// The pure parts of a batch transfer (TransferOpBatch, idl/trajlib.idl): its spec checked, the
// names of the libraries it stores, and the default start and goal of a terrain.
#pragma once

#include <cstddef>
#include <string>

#include "drivers/dog/heightmap.h"
#include "idl/status.h"
#include "records.pb.h"

namespace trajlib::service {

/// Target terrains of one batch, at most.
inline constexpr std::size_t kMaxBatchTerrains = 64;
/// How far inside the terrain's low and high x edges the default start and goal lie (m): the
/// middle of a generated course's flat start area (dog::CourseStart, 0.3 m long).
inline constexpr double kBatchEndMargin = 0.15;

/// OUT-TERRAIN: the transferred library a batch stores for `terrain`.
std::string BatchLibraryName(const std::string& prefix, const std::string& terrain);
/// OUT-TERRAIN-path: the path library a batch's search on `terrain` stores.
std::string BatchPathName(const std::string& prefix, const std::string& terrain);

/// Where a batch's search on `terrain` starts and ends.
struct BatchEnds {
  double start_x = 0, start_y = 0, start_yaw = 0;  ///< m, m, rad
  double goal_x = 0, goal_y = 0;                   ///< m
};
/// The target's own start and goal where it gives them (has_start, has_goal), else the
/// default: a stored terrain keeps no start or end of its own (records.Terrain: only its grid
/// and source), so the default runs along x at the terrain's middle y, heading +x, from
/// kBatchEndMargin inside its low x edge to kBatchEndMargin inside its high x edge (on a
/// generated course, x0 = 0: its CourseStart, and just before the end of its run-out).
BatchEnds ResolveBatchEnds(const records::TransferBatchTarget& target,
                           const dog::Heightmap& terrain);

/// Checks a batch's spec as far as it can without the store, in this order; each refusal is
/// kInvalidArgument saying why: no source; no target terrain, or more than kMaxBatchTerrains;
/// a source or terrain name storage::ValidateLibraryName refuses, or one listed twice; an
/// out_prefix it refuses; an OUT-TERRAIN (OUT-TERRAIN-path for a searching target) longer
/// than a library name may be (naming it); a start or goal number that is not finite (naming
/// the terrain). The algorithm is checked by the service (TransferHandler::CheckAlgorithm).
Status CheckBatchSpec(const records::TransferBatchSpec& spec);

}  // namespace trajlib::service
