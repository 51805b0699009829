// The transfer control service (trajlib/transfer/control): the progress of a transfer request
// in flight, and its cancel.
#pragma once

#include "idl/dds/services.h"
#include "server/service/dispatch.h"
#include "server/service/transfer_jobs.h"
#include "storage/store.h"

namespace trajlib::service {

/// Answers TransferControlProgress and TransferControlCancel (idl/trajlib.idl) from `jobs`:
/// the request (client_id, transfer_request_id); while it runs the reply's payload is a
/// records.TransferJobList of its one entry (a batch's terrains done and steps matched). A
/// cancel of a request not in flight is remembered (TransferJobs::Cancel) and answered with
/// running false; a cancel of a batch also cancels its work in the store (Store::CancelWorkBatch),
/// so that it reaches the batch whichever server of a shared store runs it.
/// TransferControlList: payload = TransferJobs::List (every client's jobs on this server) and
/// the store's shared work (Store::ListWorkBatches: every server's batches, each terrain's state
/// and server, and growth requests; WithStoreWork). On a worker of its own, so that it answers
/// while every planner thread works.
///
/// Thread-safety: Handle may run concurrently with every other handler.
class TransferControlHandler {
 public:
  using Service = dds::TransferControlService;
  static constexpr Dispatch kDispatch = Dispatch::kWorker;

  /// `jobs` and `store` must outlive this handler.
  TransferControlHandler(TransferJobs* jobs, storage::Store* store) : jobs_(jobs), store_(store) {}

  void Handle(const trajlib_TransferControlRequest& req, trajlib_TransferControlReply* rep);

 private:
  TransferJobs* jobs_;
  storage::Store* store_;
};

/// `list` with the store's batch transfers and growth requests: a job of the list that is a
/// batch gets its batch's server and items; a batch no job of the list names (another server's,
/// or one that outlived its server) is added as a job of its own, "running" while an item is
/// pending or running, else "finished"; a growth request is added as a job of kind "growth"
/// (op 0, its library, its one item). kDataLoss, kIo as the store's listing.
Status WithStoreWork(storage::Store& store, records::TransferJobList* list);

}  // namespace trajlib::service
