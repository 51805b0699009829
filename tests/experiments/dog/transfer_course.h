// exp-transfer's course mode: a library transferred onto a given terrain, the topological-graph
// search over it with every gap plan accounted for (from/to distance, the planner's status), the
// footstep planner's work beside it.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "idl/status.h"
#include "server/dog/transfer/algorithm2_match.h"
#include "server/dog/transfer/library_transfer.h"
#include "server/dog/transfer/pca_basis.h"
#include "server/dog/transfer/topological_search.h"

namespace trajlib::experiments {

struct CourseSearchOptions {
  double start_x = 0.15, start_y = 0, start_yaw = 0;  ///< m, m, rad
  double goal_x = 2.3, goal_y = 0;                    ///< m
  dog::transfer::MatchParams match;  ///< Algorithm 1's, and the sampling of Algorithm 2
  /// 1 or 2 (TransferOptions::algorithm); Algorithm 2 with `algorithm2` (modifying behaviours
  /// where needed, as the server does, unless algorithm2.modify is cleared).
  int algorithm = 1;
  dog::transfer::Algorithm2Params algorithm2 = [] {
    dog::transfer::Algorithm2Params p;
    p.modify = true;
    return p;
  }();
  dog::transfer::SearchParams search;
  double gap_time_s = 0.03;    ///< time limit of one gap plan (s; the server's default)
  double gap_improve_s = 0.0;  ///< how long a gap plan improves its first plan (s)
  int threads = 0;             ///< gap-planning threads (0: the machine's cores)
  bool verbose = false;  ///< on stderr: the source steps, graph nodes, every gap plan, the path
  bool filter = true;    ///< leave out steps whose start or end the planner refuses
};

/// Transfers `sources` onto `terrain` in process (TransferLibraries), searches from a standing
/// stance at the start to the goal with the server's gap filler (the footstep planner of the
/// terrain at the server's default slope limit), then searches again on the filled cache.
/// Returns {"matches": [{"source","step","x","y","yaw","error"; Algorithm 2 also "match",
/// "foot_error","modified","fallback"}], "match_count", "steps_matched" (source steps with a
/// match), "most_matches" (of one step), "modified", "fallbacks", "transfer_seconds",
/// "search": {"found","steps","demonstrated","planned","cost","gap_plans","expansions",
/// "seconds","cached_seconds","threads"}, "gaps": {"STATUS": count, ...}, "gap_distances":
/// {"found": [m...], ...} summarised as min/median/max}. `path` (may be null) gets the found
/// path's trajectories (service::PathTrajectories; none when no path). Errors: the transfer's
/// and the start stance's (off the terrain).
StatusOr<nlohmann::json> SearchOnCourse(const std::vector<dog::transfer::TransferSource>& sources,
                                        const dog::Heightmap& terrain,
                                        const dog::transfer::PcaBasis& basis,
                                        const CourseSearchOptions& options,
                                        std::vector<records::Trajectory>* path = nullptr);

}  // namespace trajlib::experiments
