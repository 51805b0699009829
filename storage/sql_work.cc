// Shared batch work in SQL over any SqlSession (Store::OpenWorkBatch and the calls after it;
// see store.h). Claims lock only the row they take (SqlSession::BeginRowLocking; on PostgreSQL
// FOR UPDATE SKIP LOCKED), so servers claiming at once neither wait for each other nor for the
// store's writers.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "storage/checksum.h"
#include "storage/clock.h"
#include "storage/sql_store.h"

namespace trajlib::storage {
namespace {

constexpr char kInsertBatch[] =
    "INSERT INTO work_batches (client, request, kind, owner, items, created_unix_ms, cancelled,"
    " checksum, spec) VALUES (?1, ?2, ?3, ?4, ?5, ?6, 0, ?7, ?8)";
constexpr char kInsertItem[] =
    "INSERT INTO work_items (client, request, idx, state, owner, lease_until_unix_ms, attempts,"
    " started_unix_ms, finished_unix_ms, checksum, result)"
    " VALUES (?1, ?2, ?3, 0, '', 0, 0, 0, 0, ?4, ?5)";
constexpr char kSelectBatchExists[] =
    "SELECT 1 FROM work_batches WHERE client = ?1 AND request = ?2";
// Batches past their retention with nothing left to do. Their items go with them (cascade).
constexpr char kDeleteOldBatches[] =
    "DELETE FROM work_batches WHERE created_unix_ms < ?1 AND NOT EXISTS (SELECT 1 FROM work_items"
    " i WHERE i.client = work_batches.client AND i.request = work_batches.request AND i.state < 2)";
// Running items of cancelled batches whose worker is gone. The second form passes over rows
// another transaction has locked (a worker finishing its item), rather than waiting for them.
#define TRAJLIB_ABANDONED                                                                    \
  "UPDATE work_items SET state = 4, finished_unix_ms = ?1 WHERE (client, request, idx) IN"   \
  " (SELECT i.client, i.request, i.idx FROM work_items i JOIN work_batches b ON b.client ="  \
  " i.client AND b.request = i.request WHERE i.state = 1 AND i.lease_until_unix_ms < ?1 AND" \
  " b.cancelled = 1"
constexpr char kCancelAbandoned[] = TRAJLIB_ABANDONED ")";
constexpr char kCancelAbandonedSkipLocked[] = TRAJLIB_ABANDONED " FOR UPDATE OF i SKIP LOCKED)";
#undef TRAJLIB_ABANDONED
// The item a claim takes: pending, or running with its lease run out, of a batch not cancelled;
// ?2 = 0 for any batch, ?4 = '' for any kind. The second form passes over rows another claim has
// locked.
#define TRAJLIB_CLAIM_CANDIDATE                                                              \
  "SELECT i.client, i.request, i.idx FROM work_items i JOIN work_batches b ON b.client ="    \
  " i.client AND b.request = i.request WHERE b.cancelled = 0 AND (i.state = 0 OR (i.state =" \
  " 1 AND i.lease_until_unix_ms < ?1)) AND (CAST(?2 AS BIGINT) = 0 OR (i.client = ?2 AND"    \
  " i.request = ?3)) AND (CAST(?4 AS TEXT) = '' OR b.kind = ?4) ORDER BY b.created_unix_ms," \
  " i.client, i.request, i.idx LIMIT 1"
constexpr char kSelectCandidate[] = TRAJLIB_CLAIM_CANDIDATE;
constexpr char kSelectCandidateSkipLocked[] =
    TRAJLIB_CLAIM_CANDIDATE " FOR UPDATE OF i SKIP LOCKED";
#undef TRAJLIB_CLAIM_CANDIDATE
constexpr char kClaimItem[] =
    "UPDATE work_items SET state = 1, owner = ?4, lease_until_unix_ms = ?5, attempts = attempts"
    " + 1, started_unix_ms = ?6 WHERE client = ?1 AND request = ?2 AND idx = ?3 RETURNING"
    " attempts";
constexpr char kRenewItem[] =
    "UPDATE work_items SET lease_until_unix_ms = ?5 WHERE client = ?1 AND request = ?2 AND idx ="
    " ?3 AND owner = ?4 AND attempts = ?6 AND state = 1 RETURNING idx";
constexpr char kSelectBatchKind[] =
    "SELECT kind FROM work_batches WHERE client = ?1 AND request = ?2";
constexpr char kSelectCancelled[] =
    "SELECT cancelled FROM work_batches WHERE client = ?1 AND request = ?2";
constexpr char kFinishItem[] =
    "UPDATE work_items SET state = ?5, finished_unix_ms = ?6, checksum = ?7, result = ?8 WHERE"
    " client = ?1 AND request = ?2 AND idx = ?3 AND owner = ?4 AND attempts = ?9 AND state = 1"
    " RETURNING idx";
constexpr char kExpireLeases[] = "UPDATE work_items SET lease_until_unix_ms = 0 WHERE state = 1";
constexpr char kCancelBatch[] =
    "UPDATE work_batches SET cancelled = 1 WHERE client = ?1 AND request = ?2 RETURNING items";
constexpr char kCancelPending[] =
    "UPDATE work_items SET state = 4, finished_unix_ms = ?3 WHERE client = ?1 AND request = ?2"
    " AND state = 0";
constexpr char kSelectBatch[] =
    "SELECT kind, owner, items, created_unix_ms, cancelled, checksum, spec FROM work_batches"
    " WHERE client = ?1 AND request = ?2";
constexpr char kSelectBatches[] =
    "SELECT client, request, kind, owner, items, created_unix_ms, cancelled FROM work_batches"
    " ORDER BY created_unix_ms, client, request";
constexpr char kCountItems[] =
    "SELECT state, count(*) FROM work_items WHERE client = ?1 AND request = ?2 GROUP BY state";
constexpr char kSelectItems[] =
    "SELECT idx, state, owner, lease_until_unix_ms, attempts, started_unix_ms, finished_unix_ms,"
    " checksum, result FROM work_items WHERE client = ?1 AND request = ?2 ORDER BY idx";

std::string BatchContext(RequestKey key) {
  return "work batch " + std::to_string(key.client) + ":" + std::to_string(key.request);
}

// "work batch C:R item I (claim N of OWNER)".
std::string ClaimContext(const WorkItem& claim) {
  return BatchContext(claim.batch) + " item " + std::to_string(claim.index) + " (claim " +
         std::to_string(claim.attempts) + " of " + claim.owner + ")";
}

Query& BindKey(Query& q, RequestKey key) {
  return q.Bind(1, static_cast<int64_t>(key.client)).Bind(2, static_cast<int64_t>(key.request));
}

constexpr int kStates = 5;

}  // namespace

StatusOr<bool> SqlStore::OpenWorkBatch(const WorkBatch& batch) {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  const std::string context = BatchContext(batch.key);
  if (batch.key.client == 0) {
    return Status::InvalidArgument("a work batch needs a request's key (client 0 names none)");
  }
  if (batch.items == 0 || batch.items > kMaxWorkItems) {
    return Status::InvalidArgument(context + ": " + std::to_string(batch.items) +
                                   " items; a batch has 1.." + std::to_string(kMaxWorkItems));
  }
  if (batch.spec.size() > kMaxWorkRecordBytes) {
    return Status::InvalidArgument(context + ": its spec is larger than " +
                                   std::to_string(kMaxWorkRecordBytes) + " bytes");
  }
  return InTransaction(true, [&]() -> StatusOr<bool> {
    const int64_t now = NowUnixMs();
    {
      TRAJLIB_ASSIGN_OR_RETURN(Query prune, session_->Prepare(kDeleteOldBatches));
      prune.Bind(1, now - kAnswerRetentionMs);
      TRAJLIB_RETURN_IF_ERROR(StepDone(prune, "forgetting old work batches"));
    }
    {
      TRAJLIB_ASSIGN_OR_RETURN(Query exists, session_->Prepare(kSelectBatchExists));
      BindKey(exists, batch.key);
      TRAJLIB_ASSIGN_OR_RETURN(const bool found, exists.Step("reading " + context));
      if (found) return false;
    }
    {
      TRAJLIB_ASSIGN_OR_RETURN(Query insert, session_->Prepare(kInsertBatch));
      BindKey(insert, batch.key)
          .BindText(3, batch.kind)
          .BindText(4, batch.owner)
          .Bind(5, batch.items)
          .Bind(6, now)
          .Bind(7, Checksum(batch.spec))
          .BindBlob(8, batch.spec);
      TRAJLIB_RETURN_IF_ERROR(StepDone(insert, "opening " + context));
    }
    const std::string empty;
    for (uint32_t i = 0; i < batch.items; ++i) {
      TRAJLIB_ASSIGN_OR_RETURN(Query insert, session_->Prepare(kInsertItem));
      BindKey(insert, batch.key).Bind(3, i).Bind(4, Checksum(empty)).BindBlob(5, empty);
      TRAJLIB_RETURN_IF_ERROR(StepDone(insert, "opening " + context));
    }
    // The other servers' idle workers hear of it at the commit.
    TRAJLIB_RETURN_IF_ERROR(session_->Notify({StoreChange::Kind::kWork, batch.kind}));
    return true;
  });
}

StatusOr<std::optional<WorkItem>> SqlStore::ClaimWork(std::string_view owner, int64_t lease_ms,
                                                      RequestKey only, std::string_view kind) {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  if (owner.empty()) return Status::InvalidArgument("a work claim needs its server's name");
  return InTransaction(kRowLocking, [&]() -> StatusOr<std::optional<WorkItem>> {
    const int64_t now = NowUnixMs();
    {
      TRAJLIB_ASSIGN_OR_RETURN(Query abandoned, session_->Prepare(session_->SkipsLockedRows()
                                                                      ? kCancelAbandonedSkipLocked
                                                                      : kCancelAbandoned));
      abandoned.Bind(1, now);
      TRAJLIB_RETURN_IF_ERROR(StepDone(abandoned, "cancelling abandoned work"));
    }
    WorkItem item;
    {
      TRAJLIB_ASSIGN_OR_RETURN(Query candidate, session_->Prepare(session_->SkipsLockedRows()
                                                                      ? kSelectCandidateSkipLocked
                                                                      : kSelectCandidate));
      candidate.Bind(1, now)
          .Bind(2, static_cast<int64_t>(only.client))
          .Bind(3, static_cast<int64_t>(only.request))
          .BindText(4, kind);
      TRAJLIB_ASSIGN_OR_RETURN(const bool found, candidate.Step("finding work to claim"));
      if (!found) return std::optional<WorkItem>();
      item.batch = {static_cast<uint64_t>(candidate.Int(0)),
                    static_cast<uint64_t>(candidate.Int(1))};
      item.index = static_cast<uint32_t>(candidate.Int(2));
    }
    TRAJLIB_ASSIGN_OR_RETURN(Query claim, session_->Prepare(kClaimItem));
    BindKey(claim, item.batch)
        .Bind(3, item.index)
        .BindText(4, owner)
        .Bind(5, now + lease_ms)
        .Bind(6, now);
    TRAJLIB_ASSIGN_OR_RETURN(const bool claimed, claim.Step("claiming work"));
    if (!claimed) return std::optional<WorkItem>();
    item.state = WorkItem::State::kRunning;
    item.owner = std::string(owner);
    item.lease_until_unix_ms = now + lease_ms;
    item.attempts = static_cast<uint32_t>(claim.Int(0));
    item.started_unix_ms = now;
    TRAJLIB_RETURN_IF_ERROR(StepDone(claim, "claiming work"));
    return std::optional<WorkItem>(std::move(item));
  });
}

StatusOr<bool> SqlStore::RenewWork(const WorkItem& claim, int64_t lease_ms) {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  return InTransaction(kRowLocking, [&]() -> StatusOr<bool> {
    const std::string context = ClaimContext(claim);
    const int64_t now = NowUnixMs();
    {
      TRAJLIB_ASSIGN_OR_RETURN(Query renew, session_->Prepare(kRenewItem));
      BindKey(renew, claim.batch)
          .Bind(3, claim.index)
          .BindText(4, claim.owner)
          .Bind(5, lease_ms > 0 ? now + lease_ms : 0)
          .Bind(6, claim.attempts);
      TRAJLIB_ASSIGN_OR_RETURN(const bool renewed, renew.Step("renewing " + context));
      if (!renewed) return Status::FailedPrecondition(context + " is no longer running under it");
      TRAJLIB_RETURN_IF_ERROR(StepDone(renew, "renewing " + context));
    }
    if (lease_ms <= 0) {
      // Handed on: the other servers' idle workers hear of it at the commit.
      TRAJLIB_ASSIGN_OR_RETURN(Query kind, session_->Prepare(kSelectBatchKind));
      BindKey(kind, claim.batch);
      TRAJLIB_ASSIGN_OR_RETURN(const bool found, kind.Step("reading " + context));
      if (found) {
        TRAJLIB_RETURN_IF_ERROR(
            session_->Notify({StoreChange::Kind::kWork, std::string(kind.Text(0))}));
      }
    }
    TRAJLIB_ASSIGN_OR_RETURN(Query cancelled, session_->Prepare(kSelectCancelled));
    BindKey(cancelled, claim.batch);
    TRAJLIB_ASSIGN_OR_RETURN(const bool row, cancelled.Step("reading " + context));
    return row && cancelled.Int(0) != 0;
  });
}

Status SqlStore::FinishWork(const WorkItem& claim, WorkItem::State state, std::string_view result) {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  const std::string context = ClaimContext(claim);
  if (state != WorkItem::State::kDone && state != WorkItem::State::kFailed &&
      state != WorkItem::State::kCancelled) {
    return Status::InvalidArgument(context + ": finished as a state that is not final");
  }
  if (result.size() > kMaxWorkRecordBytes) {
    return Status::InvalidArgument(context + ": its result is larger than " +
                                   std::to_string(kMaxWorkRecordBytes) + " bytes");
  }
  return InTransaction(true, [&]() -> Status {
    TRAJLIB_ASSIGN_OR_RETURN(Query finish, session_->Prepare(kFinishItem));
    BindKey(finish, claim.batch)
        .Bind(3, claim.index)
        .BindText(4, claim.owner)
        .Bind(5, static_cast<int>(state))
        .Bind(6, NowUnixMs())
        .Bind(7, Checksum(result))
        .BindBlob(8, result)
        .Bind(9, claim.attempts);
    TRAJLIB_ASSIGN_OR_RETURN(const bool finished, finish.Step("finishing " + context));
    if (!finished) {
      return Status::FailedPrecondition(
          context + " is no longer running under it (its lease ran out and another claim took it)");
    }
    return StepDone(finish, "finishing " + context);
  });
}

Status SqlStore::ExpireWorkLeases() {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  return InTransaction(true, [&]() -> Status {
    TRAJLIB_ASSIGN_OR_RETURN(Query expire, session_->Prepare(kExpireLeases));
    return StepDone(expire, "ending the leases of running work");
  });
}

Status SqlStore::CancelWorkBatch(RequestKey batch) {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  return InTransaction(true, [&]() -> Status {
    const std::string context = BatchContext(batch);
    {
      TRAJLIB_ASSIGN_OR_RETURN(Query cancel, session_->Prepare(kCancelBatch));
      BindKey(cancel, batch);
      TRAJLIB_ASSIGN_OR_RETURN(const bool found, cancel.Step("cancelling " + context));
      if (!found) return Status::NotFound(context + " does not exist");
      TRAJLIB_RETURN_IF_ERROR(StepDone(cancel, "cancelling " + context));
    }
    TRAJLIB_ASSIGN_OR_RETURN(Query pending, session_->Prepare(kCancelPending));
    BindKey(pending, batch).Bind(3, NowUnixMs());
    return StepDone(pending, "cancelling " + context);
  });
}

Status SqlStore::CountWork(WorkBatch* batch) {
  TRAJLIB_ASSIGN_OR_RETURN(Query count, session_->Prepare(kCountItems));
  BindKey(count, batch->key);
  for (;;) {
    TRAJLIB_ASSIGN_OR_RETURN(const bool row, count.Step("counting " + BatchContext(batch->key)));
    if (!row) return Status::Ok();
    const int64_t state = count.Int(0);
    if (state >= 0 && state < kStates) {
      batch->counts[state] = static_cast<uint32_t>(count.Int(1));
    }
  }
}

StatusOr<WorkBatch> SqlStore::LoadWorkBatch(RequestKey key) {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  return InTransaction(false, [&]() -> StatusOr<WorkBatch> {
    const std::string context = BatchContext(key);
    WorkBatch batch;
    batch.key = key;
    {
      TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(kSelectBatch));
      BindKey(query, key);
      TRAJLIB_ASSIGN_OR_RETURN(const bool row, query.Step("reading " + context));
      if (!row) return Status::NotFound(context + " does not exist");
      batch.kind = std::string(query.Text(0));
      batch.owner = std::string(query.Text(1));
      batch.items = static_cast<uint32_t>(query.Int(2));
      batch.created_unix_ms = query.Int(3);
      batch.cancelled = query.Int(4) != 0;
      const std::string_view spec = query.Blob(6);
      if (Checksum(spec) != query.Int(5)) {
        return Status::DataLoss(context + ": its spec fails its checksum");
      }
      batch.spec = std::string(spec);
    }
    TRAJLIB_RETURN_IF_ERROR(CountWork(&batch));
    return batch;
  });
}

StatusOr<std::vector<WorkBatch>> SqlStore::ListWorkBatches() {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  return InTransaction(false, [&]() -> StatusOr<std::vector<WorkBatch>> {
    std::vector<WorkBatch> out;
    {
      TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(kSelectBatches));
      for (;;) {
        TRAJLIB_ASSIGN_OR_RETURN(const bool row, query.Step("listing work batches"));
        if (!row) break;
        WorkBatch b;
        b.key = {static_cast<uint64_t>(query.Int(0)), static_cast<uint64_t>(query.Int(1))};
        b.kind = std::string(query.Text(2));
        b.owner = std::string(query.Text(3));
        b.items = static_cast<uint32_t>(query.Int(4));
        b.created_unix_ms = query.Int(5);
        b.cancelled = query.Int(6) != 0;
        out.push_back(std::move(b));
      }
    }
    for (WorkBatch& b : out) TRAJLIB_RETURN_IF_ERROR(CountWork(&b));
    return out;
  });
}

StatusOr<std::vector<WorkItem>> SqlStore::ListWork(RequestKey key) {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  return InTransaction(false, [&]() -> StatusOr<std::vector<WorkItem>> {
    const std::string context = BatchContext(key);
    {
      TRAJLIB_ASSIGN_OR_RETURN(Query exists, session_->Prepare(kSelectBatchExists));
      BindKey(exists, key);
      TRAJLIB_ASSIGN_OR_RETURN(const bool found, exists.Step("reading " + context));
      if (!found) return Status::NotFound(context + " does not exist");
    }
    std::vector<WorkItem> out;
    TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(kSelectItems));
    BindKey(query, key);
    for (;;) {
      TRAJLIB_ASSIGN_OR_RETURN(const bool row, query.Step("reading " + context));
      if (!row) break;
      WorkItem item;
      item.batch = key;
      item.index = static_cast<uint32_t>(query.Int(0));
      const int64_t state = query.Int(1);
      if (state < 0 || state >= kStates) {
        return Status::DataLoss(context + " item " + std::to_string(item.index) +
                                ": unknown state " + std::to_string(state));
      }
      item.state = static_cast<WorkItem::State>(state);
      item.owner = std::string(query.Text(2));
      item.lease_until_unix_ms = query.Int(3);
      item.attempts = static_cast<uint32_t>(query.Int(4));
      item.started_unix_ms = query.Int(5);
      item.finished_unix_ms = query.Int(6);
      const std::string_view result = query.Blob(8);
      if (Checksum(result) != query.Int(7)) {
        return Status::DataLoss(context + " item " + std::to_string(item.index) +
                                ": its result fails its checksum");
      }
      item.result = std::string(result);
      out.push_back(std::move(item));
    }
    return out;
  });
}

}  // namespace trajlib::storage
