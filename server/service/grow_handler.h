// The grow service (trajlib/grow): maze library growth, trajectories planned on the server
// (thesis 3.3.1) and added to the library.
#pragma once

#include <cstddef>
#include <memory>
#include <mutex>
#include <string>

#include "idl/dds/services.h"
#include "idl/status.h"
#include "server/core/policy_library.h"
#include "server/maze/astar_planner.h"
#include "server/maze/planner_presets.h"
#include "server/maze/updated_model.h"
#include "server/service/dispatch.h"
#include "server/service/libraries.h"
#include "server/service/lru_cache.h"

namespace trajlib::maze {
class MazeGrower;
}

namespace trajlib::service {

struct GrowOptions {
  /// Time limit of one plan in a growth request, when the request gives 0 (s): the default
  /// preset's.
  double default_plan_time_s = maze::DefaultPlannerPreset().plan_time_s;
  /// Time limit of a whole growth request (s): a request may ask for 1,001 trajectories of up to
  /// an hour each, which would hold a planner thread for weeks. Past it the plan in progress
  /// ends as at its own limit and what was planned is added.
  double max_growth_request_s = 600.0;
  /// The A* planner's parameters for maze growth: the default preset's (the thesis's are
  /// maze::FindPlannerPreset("thesis")).
  maze::AStarParams astar = maze::DefaultPlannerPreset().astar;
  /// The look-up of model update (thesis 3.3.2 defaults), for growth with model_update.
  maze::ModelUpdateParams model_update;
  /// Maze planning contexts kept (one per layout a growing library has, built at its first
  /// growth request). The least recently used is dropped beyond this.
  size_t max_maze_growers = 8;
};

/// Plans new trajectories for a maze library with a layout (from its start, or from given
/// states) outside the mutation lock, so that other mutations and queries go on while it
/// plans; then adds them like the trajectories service (LibraryState::Append). With
/// model_update it plans on an UpdatedModel over the library's observed transitions (built for
/// the request: a k-d tree over at most max_observations points takes well under the seconds a
/// plan takes). Plans end at their time limit, the request's max_growth_request_s, or
/// LibraryState::StopPlanning, and what was planned is added.
///
/// Thread-safety: Handle may run concurrently with itself and every other handler.
class GrowHandler {
 public:
  using Service = dds::GrowService;
  static constexpr Dispatch kDispatch = Dispatch::kPlanner;

  GrowHandler(LibraryState* libraries, const GrowOptions& options);
  GrowHandler(const GrowHandler&) = delete;
  GrowHandler& operator=(const GrowHandler&) = delete;
  ~GrowHandler();

  void Handle(const trajlib_GrowRequest& req, trajlib_GrowReply* rep);

  /// Planning contexts held now (at most max_maze_growers).
  size_t maze_growers() const;

 private:
  Status Grow(const trajlib_GrowRequest& req, trajlib_GrowReply* rep);
  /// The planning context of a maze library, built from its environment once and kept among
  /// the max_maze_growers most recently used. Built outside the cache's lock.
  StatusOr<std::shared_ptr<const maze::MazeGrower>> Grower(const core::PolicyLibrary& lib);

  LibraryState* libraries_;
  GrowOptions options_;
  mutable std::mutex growers_mutex_;
  LruCache<std::string, maze::MazeGrower> growers_;  // by environment (the layout's JSON)
};

}  // namespace trajlib::service
