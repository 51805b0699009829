// The transfer control service (see transfer_control_handler.h).
#include "server/service/transfer_control_handler.h"

#include <algorithm>
#include <cstdint>
#include <string>

#include "idl/dds/entity.h"
#include "idl/dds/payload.h"
#include "idl/dds/rpc_server.h"

namespace trajlib::service {

void TransferControlHandler::Handle(const trajlib_TransferControlRequest& req,
                                    trajlib_TransferControlReply* rep) {
  rep->running = false;
  rep->cancelled = false;
  rep->done = 0;
  rep->total = 0;
  rep->stage[0] = '\0';
  rep->payload._length = 0;
  const TransferJobs::Key key{req.client_id, req.transfer_request_id};
  std::shared_ptr<TransferJob> job;
  switch (req.op) {
    case trajlib_TransferControlProgress:
      job = jobs_->Find(key);
      break;
    case trajlib_TransferControlCancel:
      job = jobs_->Cancel(key);
      rep->cancelled = true;
      break;
    case trajlib_TransferControlList:
      dds::SetReplyStatus(rep, dds::SetPayload(jobs_->List(), &rep->payload));
      return;
    default:
      dds::SetReplyStatus(
          rep, Status::InvalidArgument("unknown transfer control op " + std::to_string(req.op)));
      return;
  }
  if (job != nullptr) {
    const TransferJob::Snapshot s = job->snapshot();
    rep->running = true;
    rep->cancelled = rep->cancelled || s.cancelled;
    rep->done = static_cast<uint32_t>(std::min<std::size_t>(s.done, UINT32_MAX));
    rep->total = static_cast<uint32_t>(std::min<std::size_t>(s.total, UINT32_MAX));
    dds::CopyString(rep->stage, s.stage);
    // The job's whole entry (a batch's terrains and steps matched) beside the fixed fields.
    records::TransferJobList one;
    *one.add_jobs() = TransferJobs::Entry(key, *job);
    const Status st = dds::SetPayload(one, &rep->payload);
    if (!st.ok()) {
      dds::SetReplyStatus(rep, st);
      return;
    }
  }
  dds::SetReplyStatus(rep, Status::Ok());
}

}  // namespace trajlib::service
