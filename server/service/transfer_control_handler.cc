// The transfer control service (see transfer_control_handler.h).
#include "server/service/transfer_control_handler.h"

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "idl/dds/entity.h"
#include "idl/dds/payload.h"
#include "idl/dds/rpc_server.h"
#include "server/service/grow_handler.h"
#include "server/service/transfer_handler.h"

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
    case trajlib_TransferControlCancel: {
      job = jobs_->Cancel(key);
      rep->cancelled = true;
      const Status st = store_->CancelWorkBatch({key.first, key.second});
      if (!st.ok() && st.code() != StatusCode::kNotFound) {
        dds::SetReplyStatus(rep, st);
        return;
      }
      break;
    }
    case trajlib_TransferControlList: {
      records::TransferJobList list = jobs_->List();
      const Status st = WithStoreWork(*store_, &list);
      dds::SetReplyStatus(rep, st.ok() ? dds::SetPayload(list, &rep->payload) : st);
      return;
    }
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

Status WithStoreWork(storage::Store& store, records::TransferJobList* list) {
  using State = storage::WorkItem::State;
  static constexpr const char* kStateNames[] = {"pending", "running", "done", "failed",
                                                "cancelled"};
  TRAJLIB_ASSIGN_OR_RETURN(const std::vector<storage::WorkBatch> batches, store.ListWorkBatches());
  for (const storage::WorkBatch& b : batches) {
    const bool growth = b.kind == kGrowWorkKind;
    if (b.kind != kBatchWorkKind && !growth) continue;
    records::TransferJobEntry* entry = nullptr;
    for (records::TransferJobEntry& e : *list->mutable_jobs()) {
      if (e.client_id() == b.key.client && e.request_id() == b.key.request) entry = &e;
    }
    const uint32_t open =
        b.counts[static_cast<int>(State::kPending)] + b.counts[static_cast<int>(State::kRunning)];
    if (entry == nullptr) {
      entry = list->add_jobs();
      entry->set_client_id(b.key.client);
      entry->set_request_id(b.key.request);
      entry->set_op(growth ? 0 : trajlib_TransferOpBatch);
      entry->set_stage(growth ? "growth" : "batch");
      if (growth) entry->set_kind("growth");
      entry->set_started_unix_ms(b.created_unix_ms);
      entry->set_status(open > 0 ? "running" : "finished");
      entry->set_cancelled(b.cancelled);
      if (!growth) {
        entry->set_terrains_total(b.items);
        entry->set_terrains_done(b.items - open);
      }
      entry->set_total(b.items);
      entry->set_done(b.items - open);
    }
    entry->set_server(b.owner);
    // A batch deleted since it was listed (past its retention) is left out.
    StatusOr<storage::WorkBatch> full = store.LoadWorkBatch(b.key);
    if (!full.ok() && full.status().code() == StatusCode::kNotFound) continue;
    TRAJLIB_RETURN_IF_ERROR(full.status());
    records::TransferBatchSpec spec;
    if (growth) {
      records::GrowSpec grown;
      if (grown.ParseFromString(full->spec)) entry->set_library(grown.library());
    } else {
      (void)spec.ParseFromString(full->spec);
    }
    StatusOr<std::vector<storage::WorkItem>> items = store.ListWork(b.key);
    if (!items.ok() && items.status().code() == StatusCode::kNotFound) continue;
    TRAJLIB_RETURN_IF_ERROR(items.status());
    for (const storage::WorkItem& item : *items) {
      records::TransferJobItem* out = entry->add_items();
      out->set_index(item.index);
      if (item.index < static_cast<uint32_t>(spec.targets_size())) {
        out->set_terrain(spec.targets(static_cast<int>(item.index)).terrain());
      }
      out->set_state(kStateNames[static_cast<int>(item.state)]);
      out->set_server(item.owner);
      out->set_attempts(item.attempts);
    }
  }
  return Status::Ok();
}

}  // namespace trajlib::service
