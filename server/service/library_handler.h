// The library service (trajlib/library): create, list, get, delete, import, export and the
// trajectory catalog of libraries, and demonstrations added to them (demo_handler.h).
#pragma once

#include "idl/dds/services.h"
#include "idl/status.h"
#include "server/service/dispatch.h"
#include "server/service/libraries.h"

namespace trajlib::service {

/// Answers library requests. Every request is validated (known op, names, robot and dimensions,
/// metric, tracking, a maze layout the server can plan in, well-formed payloads, demonstrated
/// steps in an imported file: dog::TrajectoryBehaviours) and answered with a status code and
/// message; a rejected request changes nothing. Create, delete, import and add demonstration are
/// mutations (LibraryState): a retry the journal has answered is answered with it. The
/// trajectory catalog lists each trajectory's demonstrated steps without their rows.
///
/// Thread-safety: Handle may run concurrently with every other handler.
class LibraryHandler {
 public:
  using Service = dds::LibraryService;
  static constexpr Dispatch kDispatch = Dispatch::kWorker;

  explicit LibraryHandler(LibraryState* libraries) : libraries_(libraries) {}
  LibraryHandler(const LibraryHandler&) = delete;
  LibraryHandler& operator=(const LibraryHandler&) = delete;

  void Handle(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep);

 private:
  Status Create(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep);
  Status List(trajlib_LibraryReply* rep);
  Status Get(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep);
  Status Delete(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep);
  Status Import(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep);
  Status Export(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep);
  Status Trajectories(const trajlib_LibraryRequest& req, trajlib_LibraryReply* rep);
  storage::Store& store() const { return libraries_->store(); }

  LibraryState* libraries_;
};

}  // namespace trajlib::service
