// The Store written once in SQL, over any SqlSession: the rows, checksums, versions, ids,
// journal and transactions every backend shares. A backend (sqlite_store.cc,
// postgres_store.cc) supplies the session, its schema and migrations, and what is not SQL:
// backup, verification and size. Internal to trajlib_storage.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "storage/sql_session.h"
#include "storage/store.h"

namespace trajlib::storage {

/// The tables every backend's schema holds, with these columns (types are the backend's:
/// integers 64-bit, blobs bytes):
///   libraries(name PK, version, checksum, record, next_trajectory_id)
///   trajectories(library FK, id, pairs, checksum, record; PK library, id)
///   observations(library FK, id, count, checksum, record; PK library, id)
///   terrains(name PK, checksum, nx, ny, min_height, max_height, summary_checksum, summary,
///            record_bytes, record)
///   answers(client, request, applied_unix_ms, checksum, record; PK client, request)
///   transfer_bases(name PK, version, checksum, record)
///   work_batches(client, request, kind, owner, items, created_unix_ms, cancelled, checksum,
///                spec; PK client, request)
///   work_items(client, request FK, idx, state, owner, lease_until_unix_ms, attempts,
///              started_unix_ms, finished_unix_ms, checksum, result; PK client, request, idx)
/// Every record is protobuf bytes with its 64-bit FNV-1a checksum (checksum.h) as a signed
/// integer.
///
/// Thread-safety: every public call holds mu_ for its whole duration. mu_ is recursive so that
/// the mutations of a Journaled body, on the thread that holds it, run inside its transaction.
class SqlStore : public Store {
 public:
  SqlStore(std::unique_ptr<SqlSession> session, bool read_only);
  ~SqlStore() override;

  StatusOr<records::Library> CreateLibrary(const records::Library& library) override;
  StatusOr<std::vector<records::LibrarySummary>> ListLibraries() override;
  StatusOr<records::LibrarySummary> GetLibrary(std::string_view name) override;
  StatusOr<records::LibraryFile> LoadLibrary(std::string_view name) override;
  Status DeleteLibrary(std::string_view name) override;
  StatusOr<uint64_t> AddTrajectories(std::string_view library,
                                     std::vector<records::Trajectory>* trajectories) override;
  StatusOr<uint64_t> ImportLibrary(const records::LibraryFile& file, bool replace) override;
  StatusOr<uint64_t> UpdateSegments(std::string_view library,
                                    const std::vector<SegmentChange>& changes) override;
  StatusOr<uint64_t> RecordFeedback(std::string_view library,
                                    const std::vector<SegmentChange>& changes,
                                    std::span<const double> observations) override;
  StatusOr<std::vector<double>> LoadObservations(std::string_view library) override;
  StatusOr<records::TerrainSummary> PutTerrain(const records::Terrain& terrain,
                                               bool replace) override;
  StatusOr<std::vector<records::TerrainSummary>> ListTerrains() override;
  StatusOr<records::Terrain> LoadTerrain(std::string_view name) override;
  Status DeleteTerrain(std::string_view name) override;
  StatusOr<uint64_t> PutTransferBasis(const records::TransferBasis& basis) override;
  StatusOr<records::TransferBasis> LoadTransferBasis(std::string_view name) override;
  Status Journaled(RequestKey key,
                   const std::function<StatusOr<records::MutationAnswer>()>& body) override;
  StatusOr<std::optional<records::MutationAnswer>> FindAnswer(RequestKey key) override;
  StatusOr<bool> OpenWorkBatch(const WorkBatch& batch) override;
  StatusOr<std::optional<WorkItem>> ClaimWork(std::string_view owner, int64_t lease_ms,
                                              RequestKey only, std::string_view kind) override;
  StatusOr<bool> RenewWork(const WorkItem& claim, int64_t lease_ms) override;
  Status FinishWork(const WorkItem& claim, WorkItem::State state, std::string_view result) override;
  Status ExpireWorkLeases() override;
  Status CancelWorkBatch(RequestKey batch) override;
  StatusOr<WorkBatch> LoadWorkBatch(RequestKey batch) override;
  StatusOr<std::vector<WorkBatch>> ListWorkBatches() override;
  StatusOr<std::vector<WorkItem>> ListWork(RequestKey batch) override;
  std::string Describe() const override { return session_->Describe(); }

 protected:
  SqlSession& session() { return *session_; }
  bool read_only() const { return read_only_; }

  /// Runs `body` inside a transaction: committed when it returns ok, rolled back otherwise (and
  /// when it throws, e.g. std::bad_alloc from protobuf). Inside another transaction (a Journaled
  /// body's mutation) it is a savepoint of that one: released when `body` returns ok, rolled
  /// back to otherwise, and committed or rolled back with the outer transaction. The caller
  /// holds mu_.
  /// `kind`: false (0) a read transaction, true (1) a write transaction, kRowLocking one that
  /// locks the rows it updates alone (SqlSession::BeginRowLocking).
  static constexpr int kRowLocking = 2;
  template <typename Body>
  auto InTransaction(int kind, Body&& body) -> decltype(body());

  /// Runs a statement that returns no rows of interest.
  Status Exec(const char* sql, std::string_view what);
  /// Runs a single-row query and returns its first column.
  StatusOr<int64_t> QueryInt(const char* sql, std::string_view what);
  Status StepDone(Query& query, std::string_view what);
  Status CheckWritable() const;

  std::recursive_mutex mu_;

 private:
  struct LibraryRow;

  // Counts of a batch's items by state (work; sql_work.cc).
  Status CountWork(WorkBatch* batch);
  // kIo when the database rolled back the transaction this call runs in.
  Status CheckTransactionOpen() const;

  StatusOr<LibraryRow> ReadLibrary(std::string_view name);
  Status WriteLibrary(const char* sql, const records::Library& record, int64_t next_id);
  StatusOr<records::Trajectory> ReadTrajectory(std::string_view library, uint64_t id);
  Status InsertTrajectory(std::string_view library, const records::Trajectory& t);
  Status UpdateTrajectory(std::string_view library, const records::Trajectory& t);
  // Within a write transaction: the segment changes of UpdateSegments (validated already).
  Status ApplySegmentChanges(std::string_view library, const std::vector<SegmentChange>& changes);
  // Within a write transaction: appends one batch of observations (validated already).
  Status InsertObservations(const records::Library& library, std::span<const double> values);
  Status DeleteObservations(std::string_view library);
  // Within a write transaction: inserts or updates (by `sql`) a terrain's row.
  Status WriteTerrain(const char* sql, const records::Terrain& record);
  // Within a transaction: kFailedPrecondition when a dog library was planned on `terrain`.
  Status CheckTerrainUnused(std::string_view terrain);

  const std::unique_ptr<SqlSession> session_;
  const bool read_only_;
  // Transactions of InTransaction open on this thread (guarded by mu_): 0 outside, 1 in one,
  // more in a Journaled body's calls (savepoints).
  int depth_ = 0;
};

/// What a listing shows of a terrain: everything but the heights.
records::TerrainSummary SummarizeTerrain(const records::Terrain& t);

// ---- implementation ---------------------------------------------------------------------------

template <typename Body>
auto SqlStore::InTransaction(int kind, Body&& body) -> decltype(body()) {
  static constexpr char kSavepoint[] = "SAVEPOINT nested";
  static constexpr char kRelease[] = "RELEASE SAVEPOINT nested";
  static constexpr char kRollbackTo[] = "ROLLBACK TO SAVEPOINT nested";
  if (depth_ > 0) {
    // Within an outer transaction (a Journaled body). The database may have rolled that one
    // back whole (SQLite on a full disk): then this call must not run on its own.
    TRAJLIB_RETURN_IF_ERROR(CheckTransactionOpen());
    TRAJLIB_RETURN_IF_ERROR(Exec(kSavepoint, kSavepoint));
    ++depth_;
    struct RollbackToUnlessReleased {
      SqlStore* store;
      bool released = false;
      ~RollbackToUnlessReleased() {
        --store->depth_;
        // Nothing to undo when the database already rolled the whole transaction back.
        if (released || !store->session_->TransactionOpen()) return;
        // If this call's writes cannot be undone alone, the whole transaction goes.
        if (!store->Exec(kRollbackTo, kRollbackTo).ok() || !store->Exec(kRelease, kRelease).ok()) {
          store->session_->RollbackQuietly();
        }
      }
    } nested_guard{this};
    auto result = body();
    if (!result.ok()) return result;
    TRAJLIB_RETURN_IF_ERROR(CheckTransactionOpen());
    TRAJLIB_RETURN_IF_ERROR(Exec(kRelease, kRelease));
    nested_guard.released = true;
    return result;
  }
  TRAJLIB_RETURN_IF_ERROR(kind == kRowLocking ? session_->BeginRowLocking()
                                              : session_->Begin(kind != 0));
  ++depth_;
  struct RollbackUnlessCommitted {
    SqlStore* store;
    bool committed = false;
    ~RollbackUnlessCommitted() {
      --store->depth_;
      if (!committed) store->session_->RollbackQuietly();
    }
  } guard{this};
  auto result = body();
  if (!result.ok()) return result;
  // A COMMIT with no transaction open would fail with a less helpful message.
  TRAJLIB_RETURN_IF_ERROR(CheckTransactionOpen());
  TRAJLIB_RETURN_IF_ERROR(session_->Commit());
  guard.committed = true;
  return result;
}

}  // namespace trajlib::storage
