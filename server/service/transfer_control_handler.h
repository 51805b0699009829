// The transfer control service (trajlib/transfer/control): the progress of a transfer request
// in flight, and its cancel.
#pragma once

#include "idl/dds/services.h"
#include "server/service/dispatch.h"
#include "server/service/transfer_jobs.h"

namespace trajlib::service {

/// Answers TransferControlProgress and TransferControlCancel (idl/trajlib.idl) from `jobs`:
/// the request (client_id, transfer_request_id); while it runs the reply's payload is a
/// records.TransferJobList of its one entry (a batch's terrains done and steps matched). A
/// cancel of a request not in flight is remembered (TransferJobs::Cancel) and answered with
/// running false. TransferControlList: payload = TransferJobs::List (every client's jobs). On a
/// worker of its own, so that it answers while every planner thread works.
///
/// Thread-safety: Handle may run concurrently with every other handler.
class TransferControlHandler {
 public:
  using Service = dds::TransferControlService;
  static constexpr Dispatch kDispatch = Dispatch::kWorker;

  /// `jobs` must outlive this handler.
  explicit TransferControlHandler(TransferJobs* jobs) : jobs_(jobs) {}

  void Handle(const trajlib_TransferControlRequest& req, trajlib_TransferControlReply* rep);

 private:
  TransferJobs* jobs_;
};

}  // namespace trajlib::service
