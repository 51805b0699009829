// The trajectories service (trajlib/trajectories): trajectories added to a library.
#pragma once

#include "idl/dds/services.h"
#include "idl/status.h"
#include "server/service/dispatch.h"
#include "server/service/libraries.h"

namespace trajlib::service {

/// Adds the trajectories of a request (a records.TrajectoryList, at most
/// Service::kMaxTrajectories) to a library in the store and in memory (LibraryState::Append);
/// the reply carries their ids in request order. A trajectory the library would refuse (its
/// dimensions, numbers that are not finite) fails the whole request and adds nothing.
///
/// Thread-safety: Handle may run concurrently with every other handler.
class TrajectoriesHandler {
 public:
  using Service = dds::TrajectoriesService;
  static constexpr Dispatch kDispatch = Dispatch::kWorker;

  explicit TrajectoriesHandler(LibraryState* libraries) : libraries_(libraries) {}
  TrajectoriesHandler(const TrajectoriesHandler&) = delete;
  TrajectoriesHandler& operator=(const TrajectoriesHandler&) = delete;

  void Handle(const trajlib_AddTrajectoriesRequest& req, trajlib_AddTrajectoriesReply* rep);

 private:
  Status Add(const trajlib_AddTrajectoriesRequest& req, trajlib_AddTrajectoriesReply* rep);

  LibraryState* libraries_;
};

}  // namespace trajlib::service
