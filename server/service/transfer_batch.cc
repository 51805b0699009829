// Batch transfer (see transfer_batch.h and TransferHandler::Batch in transfer_handler.h).
#include "server/service/transfer_batch.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "idl/dds/entity.h"
#include "idl/dds/payload.h"
#include "idl/dds/rpc_server.h"
#include "idl/plural.h"
#include "server/service/answers.h"
#include "server/service/batch_workers.h"
#include "server/service/transfer_handler.h"
#include "server/service/transfer_ops.h"
#include "storage/clock.h"
#include "storage/store.h"

namespace trajlib::service {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

Status CheckName(const std::string& name, const char* what) {
  return storage::ValidateLibraryName(name).WithContext(std::string(what) + " '" + name + "'");
}

/// The spec's sources as LoadSources takes them: "a,b".
std::string JoinedSources(const records::TransferBatchSpec& spec) {
  std::string list;
  for (const std::string& s : spec.sources()) list += (list.empty() ? "" : ",") + s;
  return list;
}

/// The row of a terrain that was not stored because the batch was cancelled.
records::TransferBatchRow CancelledRow(const std::string& terrain, const std::string& library,
                                       bool searched) {
  records::TransferBatchRow row;
  row.set_terrain(terrain);
  row.set_library(library);
  row.set_searched(searched);
  row.set_status("cancelled");
  return row;
}

}  // namespace

std::string BatchLibraryName(const std::string& prefix, const std::string& terrain) {
  return prefix + "-" + terrain;
}

std::string BatchPathName(const std::string& prefix, const std::string& terrain) {
  return BatchLibraryName(prefix, terrain) + "-path";
}

BatchEnds ResolveBatchEnds(const records::TransferBatchTarget& target,
                           const dog::Heightmap& terrain) {
  BatchEnds e;
  const double mid_y = terrain.y0() + 0.5 * terrain.size_y();
  e.start_x = terrain.x0() + kBatchEndMargin;
  e.start_y = mid_y;
  e.goal_x = terrain.x_max() - kBatchEndMargin;
  e.goal_y = mid_y;
  if (target.has_start()) {
    e.start_x = target.start_x();
    e.start_y = target.start_y();
    e.start_yaw = target.start_yaw();
  }
  if (target.has_goal()) {
    e.goal_x = target.goal_x();
    e.goal_y = target.goal_y();
  }
  return e;
}

Status CheckBatchSpec(const records::TransferBatchSpec& spec) {
  if (spec.sources().empty()) return Status::InvalidArgument("no source library to transfer from");
  if (spec.targets().empty()) return Status::InvalidArgument("no target terrain");
  if (static_cast<std::size_t>(spec.targets_size()) > kMaxBatchTerrains) {
    return Status::InvalidArgument("at most " + std::to_string(kMaxBatchTerrains) +
                                   " target terrains in a batch");
  }
  std::set<std::string> seen;
  for (const std::string& s : spec.sources()) {
    TRAJLIB_RETURN_IF_ERROR(CheckName(s, "source library"));
    if (!seen.insert(s).second) {
      return Status::InvalidArgument("source library '" + s + "' is listed twice");
    }
  }
  seen.clear();
  for (const records::TransferBatchTarget& t : spec.targets()) {
    TRAJLIB_RETURN_IF_ERROR(CheckName(t.terrain(), "terrain"));
    if (!seen.insert(t.terrain()).second) {
      return Status::InvalidArgument("terrain '" + t.terrain() + "' is listed twice");
    }
  }
  TRAJLIB_RETURN_IF_ERROR(CheckName(spec.out_prefix(), "the out prefix"));
  for (const records::TransferBatchTarget& t : spec.targets()) {
    const std::string out = t.search() ? BatchPathName(spec.out_prefix(), t.terrain())
                                       : BatchLibraryName(spec.out_prefix(), t.terrain());
    if (!storage::ValidateLibraryName(out).ok()) {
      return Status::InvalidArgument("library name '" + out + "' of terrain '" + t.terrain() +
                                     "' is longer than a library name may be (64 bytes)");
    }
    for (double v : {t.start_x(), t.start_y(), t.start_yaw(), t.goal_x(), t.goal_y()}) {
      if (!std::isfinite(v)) {
        return Status::InvalidArgument("a start or goal number of terrain '" + t.terrain() +
                                       "' is not finite");
      }
    }
  }
  return Status::Ok();
}

Status TransferHandler::Batch(const trajlib_TransferRequest& req, trajlib_TransferReply* rep,
                              TransferJob& job) {
  const auto t0 = Clock::now();
  records::TransferBatchSpec spec;
  if (!dds::ParsePayload(req.spec, &spec)) {
    return Status::InvalidArgument("the batch spec is not a records.TransferBatchSpec");
  }
  TRAJLIB_RETURN_IF_ERROR(CheckBatchSpec(spec));
  TRAJLIB_RETURN_IF_ERROR(CheckAlgorithm(spec.algorithm()));
  storage::Store& store = libraries_->store();
  const storage::RequestKey key{req.client_id, req.request_id};
  // A retry of a batch whose server stopped (or died) joins its work: what it stored already
  // exists then, and is not refused.
  StatusOr<storage::WorkBatch> open = store.LoadWorkBatch(key);
  if (!open.ok() && open.status().code() != StatusCode::kNotFound) return open.status();
  const bool joining = open.ok();
  std::string spec_bytes;
  if (!spec.SerializeToString(&spec_bytes)) return Status::Internal("cannot serialise a spec");
  if (joining) {
    TRAJLIB_RETURN_IF_ERROR(CheckJoinedWork(*open, kBatchWorkKind, spec_bytes,
                                            static_cast<uint32_t>(spec.targets_size()),
                                            "batch transfer"));
  }
  TRAJLIB_ASSIGN_OR_RETURN(const std::unique_ptr<Sources> src, LoadSources(JoinedSources(spec)));

  // Every target, its ends and names checked before anything is done.
  for (const records::TransferBatchTarget& t : spec.targets()) {
    TRAJLIB_ASSIGN_OR_RETURN(const dog::Heightmap map, LoadTarget(t.terrain()));
    if (t.search()) {
      const BatchEnds ends = ResolveBatchEnds(t, map);
      StatusOr<dog::Stance> start = StandingStance(map, ends.start_x, ends.start_y, ends.start_yaw);
      if (!start.ok()) return start.status().WithContext("terrain '" + t.terrain() + "'");
      TRAJLIB_RETURN_IF_ERROR(CheckGoalOn(map, t.terrain(), ends.goal_x, ends.goal_y));
    }
    if (!spec.replace() && !joining) {
      TRAJLIB_RETURN_IF_ERROR(CheckAbsent(BatchLibraryName(spec.out_prefix(), t.terrain())));
      if (t.search()) {
        TRAJLIB_RETURN_IF_ERROR(CheckAbsent(BatchPathName(spec.out_prefix(), t.terrain())));
      }
    }
  }
  const auto n = static_cast<std::size_t>(spec.targets_size());

  // The basis, fitted now when none is stored, stored in a transaction of its own before the
  // work is opened: every server's workers transfer in the stored one.
  records::TransferBasis fitted;
  TRAJLIB_ASSIGN_OR_RETURN(const Basis basis, CurrentBasis(job, &fitted));
  if (Stopped(job)) return Status::Cancelled("the batch was cancelled; nothing was stored");
  if (basis.version == 0) {
    std::lock_guard<std::mutex> lock(libraries_->mutations());
    uint64_t version = 0;
    TRAJLIB_RETURN_IF_ERROR(store.Journaled({}, [&]() -> StatusOr<records::MutationAnswer> {
      TRAJLIB_ASSIGN_OR_RETURN(version, store.PutTransferBasis(fitted));
      return records::MutationAnswer{};
    }));
    KeepBasis(basis, version);
  }

  // The terrains as items of shared work: this server's workers and, on a shared store, every
  // other server's claim them (batch_workers.h); this request waits for them all.
  if (!joining) {
    storage::WorkBatch batch;
    batch.key = key;
    batch.kind = kBatchWorkKind;
    batch.owner = workers_->options().claims.owner;
    batch.items = static_cast<uint32_t>(n);
    batch.spec = spec_bytes;
    TRAJLIB_RETURN_IF_ERROR(store.OpenWorkBatch(batch).status());
  }
  workers_->Wake();
  job.Report("batch", 0, n);
  job.ReportBatch(0, n, 0);
  bool cancel_sent = false;
  std::vector<storage::WorkItem> items;
  for (;;) {
    if (job.cancelled() && !cancel_sent) {
      workers_->StopBatch(key);
      const Status cancelled = store.CancelWorkBatch(key);
      if (cancelled.ok()) {
        cancel_sent = true;
      } else {
        spdlog::warn("batch transfer: cannot cancel its work yet: {}", cancelled.ToString());
      }
    }
    // Read before the look, so that a terrain this server's workers end after it wakes the
    // wait below at once (its progress and, for the last, the answer without a poll's delay).
    const uint64_t seen = workers_->ended();
    StatusOr<std::vector<storage::WorkItem>> listed = store.ListWork(key);
    if (!listed.ok()) {
      // The store away for a moment (a lost connection): the work goes on; so does the wait.
      spdlog::warn("batch transfer: cannot read its work: {}", listed.status().ToString());
      if (libraries_->stop_planning()->load(std::memory_order_relaxed)) return listed.status();
      std::this_thread::sleep_for(kBatchPoll);
      continue;
    }
    items = std::move(*listed);
    std::size_t finished = 0;
    uint64_t matched = 0;
    bool claimable = false;
    const int64_t now = storage::NowUnixMs();
    for (const storage::WorkItem& item : items) {
      if (item.state >= storage::WorkItem::State::kDone) ++finished;
      claimable = claimable || Claimable(item, now);
      records::TransferBatchRow row;
      if (item.state == storage::WorkItem::State::kDone && row.ParseFromString(item.result)) {
        matched += row.matches();
      }
    }
    job.Report("batch", finished, n);
    job.ReportBatch(finished, n, matched);
    if (finished == items.size()) break;
    // Idle workers look again when an item waits: pending, or its lease run out (its server
    // died), also on a store whose workers poll seldom.
    if (claimable) workers_->Wake();
    if (libraries_->stop_planning()->load(std::memory_order_relaxed)) {
      // Left unanswered (Handle): the client's next copy joins the batch's work elsewhere.
      return Status::Cancelled("the server stopped during the batch; " +
                               Plural(finished, "finished terrain") + " stored or failed");
    }
    // Another server's ends are seen at the next look, within kBatchPoll.
    workers_->WaitEnded(seen, kBatchPoll);
  }

  records::TransferBatchReport report;
  uint32_t stored = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const records::TransferBatchTarget& t = spec.targets(static_cast<int>(i));
    records::TransferBatchRow* row = report.add_rows();
    // The batch's items are the spec's targets (CheckJoinedWork); a missing one is not done.
    if (i < items.size() &&
        (items[i].state == storage::WorkItem::State::kDone ||
         items[i].state == storage::WorkItem::State::kFailed) &&
        row->ParseFromString(items[i].result)) {
      if (row->status() == "done") ++stored;
      continue;
    }
    *row = CancelledRow(t.terrain(), BatchLibraryName(spec.out_prefix(), t.terrain()), t.search());
  }
  report.set_terrains_done(stored);
  // Cancelled here, or (a retry that joined it) before.
  StatusOr<storage::WorkBatch> ended = store.LoadWorkBatch(key);
  report.set_cancelled(job.cancelled() || (ended.ok() && ended->cancelled));
  report.set_threads(static_cast<uint32_t>(workers_->options().threads));
  std::lock_guard<std::mutex> lock(libraries_->mutations());
  report.set_seconds(SecondsSince(t0));
  TRAJLIB_RETURN_IF_ERROR(
      store.Journaled({req.client_id, req.request_id}, [&]() -> StatusOr<records::MutationAnswer> {
        TRAJLIB_RETURN_IF_ERROR(dds::SetPayload(report, &rep->payload));
        return ToAnswer(*rep);
      }));
  spdlog::info("batch transfer of {} onto {}: {} stored{}, {:.2f} s", src->joined,
               Plural(n, "terrain"), Plural(stored, "terrain"),
               report.cancelled() ? " (cancelled)" : "", report.seconds());
  return Status::Ok();
}

void TransferHandler::RunBatchItem(HeldWork& held) {
  storage::Store& store = libraries_->store();
  const storage::WorkItem& item = held.item;
  records::TransferBatchRow row;
  TransferJob job;  // this item's alone: cancelled when the item must stop
  const auto stopped = [&] {
    if (held.stop) job.Cancel();
    return Stopped(job);
  };
  const Status st = BatchTerrain(held, stopped, job, &row);
  if (held.lost) return;  // another claim's now
  if (st.ok()) return;    // finished in the transaction that stored it
  storage::WorkItem::State state = storage::WorkItem::State::kFailed;
  if (st.code() == StatusCode::kCancelled) {
    if (!held.cancelled) {
      // Not the batch's cancel: the server or its workers stop. The next claim takes it.
      workers_->HandOn(held);
      return;
    }
    state = storage::WorkItem::State::kCancelled;
    row = CancelledRow(row.terrain(), row.library(), row.searched());
  } else {
    row.set_status("failed");
    row.set_error(st.message());
    row.set_version(0);
    row.set_path_version(0);
    row.clear_path_library();
    spdlog::warn("batch transfer onto '{}': {}", row.terrain(), st.ToString());
  }
  std::string bytes;
  row.SerializeToString(&bytes);
  const Status finished = store.FinishWork(item, state, bytes);
  if (!finished.ok()) spdlog::warn("batch transfer: {}", finished.ToString());
}

Status TransferHandler::BatchTerrain(HeldWork& held, const std::function<bool()>& stopped,
                                     TransferJob& job, records::TransferBatchRow* row) {
  const auto started = Clock::now();
  const storage::WorkItem& item = held.item;
  storage::Store& store = libraries_->store();
  TRAJLIB_ASSIGN_OR_RETURN(const storage::WorkBatch batch, store.LoadWorkBatch(item.batch));
  records::TransferBatchSpec spec;
  if (batch.kind != kBatchWorkKind || !spec.ParseFromString(batch.spec) ||
      item.index >= static_cast<uint32_t>(spec.targets_size())) {
    return Status::DataLoss("work batch " + std::to_string(item.batch.client) + ":" +
                            std::to_string(item.batch.request) + " is not a batch transfer's");
  }
  const records::TransferBatchTarget& t = spec.targets(static_cast<int>(item.index));
  const std::string out = BatchLibraryName(spec.out_prefix(), t.terrain());
  const std::string path = BatchPathName(spec.out_prefix(), t.terrain());
  row->set_terrain(t.terrain());
  row->set_library(out);
  row->set_searched(t.search());
  TRAJLIB_ASSIGN_OR_RETURN(const std::unique_ptr<Sources> src, LoadSources(JoinedSources(spec)));
  TRAJLIB_ASSIGN_OR_RETURN(const dog::Heightmap map, LoadTarget(t.terrain()));
  const BatchEnds ends = ResolveBatchEnds(t, map);
  dog::Stance start;
  if (t.search()) {
    TRAJLIB_ASSIGN_OR_RETURN(start,
                             StandingStance(map, ends.start_x, ends.start_y, ends.start_yaw));
  }
  records::TransferBasis unused;
  TRAJLIB_ASSIGN_OR_RETURN(const Basis basis, CurrentBasis(job, &unused));
  if (basis.version == 0) {
    return Status::FailedPrecondition("the batch's transfer basis is not in the store");
  }
  if (stopped()) return Status::Cancelled("cancelled");

  const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  // The cores shared out among the workers that can be busy with this batch at once.
  const int busy =
      std::max(1, std::min(workers_->options().threads, static_cast<int>(batch.items)));
  const int match_threads =
      options_.batch_match_threads > 0 ? options_.batch_match_threads : std::max(1, cores / busy);
  TRAJLIB_ASSIGN_OR_RETURN(
      Matched m, MatchOnto(*src, map, t.terrain(), out, basis, spec.algorithm(), match_threads,
                           [&](std::size_t, std::size_t) { return !stopped(); }));
  if (m.cancelled || stopped()) return Status::Cancelled("cancelled");
  row->set_source_steps(m.report.source_steps());
  row->set_matches(static_cast<uint32_t>(m.report.matches_size()));
  row->set_discarded(m.report.discarded());
  Searched s;
  if (t.search()) {
    TRAJLIB_ASSIGN_OR_RETURN(
        s, SearchOver(m.file, path, start, ends.goal_x, ends.goal_y, match_threads, job,
                      [&](std::size_t, std::size_t) { (void)stopped(); }));
    if (s.cancelled) return Status::Cancelled("cancelled");
    row->set_found(s.report.found());
    row->set_demonstrated(s.report.demonstrated());
    row->set_planned(s.report.planned());
  }
  // OUT-TERRAIN, its path and the item's end in one transaction: a terrain is stored once, by
  // the server that still holds its item.
  std::unique_ptr<core::PolicyLibrary> built, built_path;
  {
    std::lock_guard<std::mutex> lock(libraries_->mutations());
    // The last moment a cancel stops this terrain: after this it is stored.
    if (stopped()) return Status::Cancelled("cancelled");
    TRAJLIB_RETURN_IF_ERROR(store.Journaled({}, [&]() -> StatusOr<records::MutationAnswer> {
      TRAJLIB_ASSIGN_OR_RETURN(const uint64_t version, ImportBuilt(m.file, spec.replace(), &built));
      row->set_version(version);
      if (s.report.found()) {
        TRAJLIB_ASSIGN_OR_RETURN(const uint64_t pv,
                                 ImportBuilt(s.path, spec.replace(), &built_path));
        row->set_path_library(path);
        row->set_path_version(pv);
      }
      row->set_status("done");
      row->set_seconds(SecondsSince(started));
      std::string bytes;
      row->SerializeToString(&bytes);
      const Status finished = store.FinishWork(item, storage::WorkItem::State::kDone, bytes);
      if (finished.code() == StatusCode::kFailedPrecondition) held.lost = true;
      TRAJLIB_RETURN_IF_ERROR(finished);
      return records::MutationAnswer{};
    }));
    libraries_->Install(std::move(built));
    if (built_path != nullptr) libraries_->Install(std::move(built_path));
  }
  return Status::Ok();
}

}  // namespace trajlib::service
