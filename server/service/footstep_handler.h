// The footstep service (trajlib/footstep): footstep plans for the dog on a step library's
// terrain (thesis 3.4.1), added to the library on request (3.4.2).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include "idl/dds/services.h"
#include "idl/status.h"
#include "server/service/dispatch.h"
#include "server/service/libraries.h"
#include "server/service/lru_cache.h"
#include "server/service/terrain_handler.h"

namespace trajlib::dog {
class FootstepPlanner;
}

namespace trajlib::service {

struct FootstepOptions {
  /// Time limit of one footstep plan when the request gives 0 (s): the ARA* footstep planner
  /// returns its best plan when it runs out (thesis 3.4.1).
  double default_footstep_time_s = dds::FootstepService::kDefaultTimeLimitS;
  /// Largest foothold slope the footstep planner accepts when the request gives 0 (rad): 20°,
  /// measured on seeded rocks courses (exp-dog-rocks) where steeper footholds slipped.
  double default_max_slope = 0.35;
  /// Footstep planners kept (one per terrain and slope limit a request named; the planners of
  /// one terrain share its heightmap and foothold features, hundreds of MB for the largest
  /// terrain the store takes, and each holds its own lattice costs). The least recently used is
  /// dropped beyond this.
  size_t max_footstep_planners = 4;
};

/// Plans footsteps from a stance to a goal region on the terrain a dog step library names,
/// outside the mutation lock, and with `add` appends the plan to the library as one trajectory
/// (LibraryState::Append). Plans end at their time limit or LibraryState::StopPlanning with the
/// best plan found. The planner of a terrain is built once per terrain and slope limit and kept
/// until that terrain changes (TerrainObserver).
///
/// Thread-safety: Handle may run concurrently with itself and every other handler;
/// TerrainChanged with Handle.
class FootstepHandler : public TerrainObserver {
 public:
  using Service = dds::FootstepService;
  static constexpr Dispatch kDispatch = Dispatch::kPlanner;

  FootstepHandler(LibraryState* libraries, const FootstepOptions& options);
  FootstepHandler(const FootstepHandler&) = delete;
  FootstepHandler& operator=(const FootstepHandler&) = delete;
  ~FootstepHandler() override;

  void Handle(const trajlib_FootstepRequest& req, trajlib_FootstepReply* rep);

  /// Drops the planners built on that terrain; a plan being built from the terrain as it was
  /// serves its request but is not kept.
  void TerrainChanged(const std::string& terrain) override;

  /// Planners held now (at most max_footstep_planners).
  size_t planners() const;

  /// The footstep planner of a stored terrain with the default slope limit, as requests that
  /// give no max_slope use it (shared with them; thread-safe to plan with). kFailedPrecondition
  /// when the terrain is not in the store or the planner cannot be built on it.
  StatusOr<std::shared_ptr<const dog::FootstepPlanner>> DefaultPlanner(const std::string& terrain) {
    return PlannerFor(terrain, options_.default_max_slope);
  }

 private:
  Status Footstep(const trajlib_FootstepRequest& req, trajlib_FootstepReply* rep);
  /// The footstep planner of a terrain, built once per terrain and maximum slope and kept
  /// (among the max_footstep_planners most recently used) until the terrain changes: from the
  /// store when no planner of the terrain is kept, otherwise from a kept one with another slope
  /// limit (FootstepPlanner::WithParams: its terrain and features shared). Built outside the
  /// cache's lock.
  StatusOr<std::shared_ptr<const dog::FootstepPlanner>> PlannerFor(const std::string& terrain,
                                                                   double max_slope);

  LibraryState* libraries_;
  FootstepOptions options_;
  mutable std::mutex planners_mutex_;
  LruCache<std::pair<std::string, double>, dog::FootstepPlanner> planners_;  // terrain, slope
  uint64_t generation_ = 0;  // counts TerrainChanged calls; under planners_mutex_
};

}  // namespace trajlib::service
