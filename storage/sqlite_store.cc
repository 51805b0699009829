// The SQLite Store: one database file in WAL mode, one transaction per call, checksummed rows.
#include "storage/sqlite_store.h"

#include <sqlite3.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <iterator>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "idl/segment_id.h"
#include "storage/checksum.h"
#include "storage/sqlite_check.h"
#include "storage/sqlite_handles.h"

namespace trajlib::storage {
namespace {

// One schema migration: `sql` takes a file from user_version i (its index in kMigrations) to
// i + 1. Steps are only ever appended: files in the field were made by the released ones.
struct Migration {
  const char* description;
  const char* sql;
};

constexpr Migration kMigrations[] = {
    {"create libraries and trajectories", R"sql(
CREATE TABLE libraries (
  name TEXT PRIMARY KEY NOT NULL,
  version INTEGER NOT NULL,
  checksum INTEGER NOT NULL,  -- FNV-1a 64 of record, as a signed integer
  record BLOB NOT NULL,       -- records::Library; its version field is this row's version
  next_trajectory_id INTEGER NOT NULL
);
-- pairs and checksum come before record so that counting pairs never reads the blob's
-- overflow pages.
CREATE TABLE trajectories (
  library TEXT NOT NULL REFERENCES libraries(name) ON DELETE CASCADE,
  id INTEGER NOT NULL,
  pairs INTEGER NOT NULL,
  checksum INTEGER NOT NULL,
  record BLOB NOT NULL,       -- records::Trajectory
  PRIMARY KEY (library, id)
);
)sql"},
    {"create observations", R"sql(
-- Observed transitions for model update (thesis 3.3.2): one row per recorded batch.
CREATE TABLE observations (
  library TEXT NOT NULL REFERENCES libraries(name) ON DELETE CASCADE,
  id INTEGER NOT NULL,        -- 1, 2, ... per library, in the order recorded
  count INTEGER NOT NULL,     -- observations in the batch
  checksum INTEGER NOT NULL,
  record BLOB NOT NULL,       -- records::ObservationBatch
  PRIMARY KEY (library, id)
);
)sql"},
    {"create terrains", R"sql(
-- Terrains (thesis 3.4): the heightmaps the dog's step libraries are planned on. Everything a
-- listing reads comes before record, so listing never reads the heights' overflow pages.
CREATE TABLE terrains (
  name TEXT PRIMARY KEY NOT NULL,
  checksum INTEGER NOT NULL,          -- FNV-1a 64 of record, as a signed integer
  nx INTEGER NOT NULL,
  ny INTEGER NOT NULL,
  min_height REAL NOT NULL,
  max_height REAL NOT NULL,
  summary_checksum INTEGER NOT NULL,  -- FNV-1a 64 of summary
  summary BLOB NOT NULL,              -- records::TerrainSummary, error empty
  record_bytes INTEGER NOT NULL,      -- size of record as written, checked by listings
  record BLOB NOT NULL                -- records::Terrain
);
)sql"},
    {"create the request journal", R"sql(
-- The request journal (Store::Journaled): the answer to each applied mutation request, written
-- in the mutation's transaction, so that a retry reaching a restarted server is answered with
-- it instead of being applied again. Rows older than kAnswerRetentionMs are deleted as new
-- ones are written.
CREATE TABLE answers (
  client INTEGER NOT NULL,           -- the wire's client_id, as a signed integer
  request INTEGER NOT NULL,          -- its request_id, likewise
  applied_unix_ms INTEGER NOT NULL,
  checksum INTEGER NOT NULL,         -- FNV-1a 64 of record, as a signed integer
  record BLOB NOT NULL,              -- records::MutationAnswer
  PRIMARY KEY (client, request)
);
CREATE INDEX answers_by_age ON answers (applied_unix_ms);
)sql"},
    {"create transfer bases", R"sql(
-- PCA bases of local heightmap features (thesis 4.4): what transfer compares terrains in.
CREATE TABLE transfer_bases (
  name TEXT PRIMARY KEY NOT NULL,
  version INTEGER NOT NULL,   -- the record's version field
  checksum INTEGER NOT NULL,  -- FNV-1a 64 of record, as a signed integer
  record BLOB NOT NULL        -- records::TransferBasis
);
)sql"},
};
static_assert(std::size(kMigrations) == kSqliteSchemaVersion, "one migration per schema version");

constexpr char kBeginRead[] = "BEGIN";
// IMMEDIATE takes the write lock before the first read, so two writers never both read a
// version and then fail to upgrade their snapshot.
constexpr char kBeginWrite[] = "BEGIN IMMEDIATE";
constexpr char kCommit[] = "COMMIT";
constexpr char kRollback[] = "ROLLBACK";
// A transaction begun inside another one (a mutation within Store::Journaled) is a savepoint.
constexpr char kSavepoint[] = "SAVEPOINT nested";
constexpr char kReleaseSavepoint[] = "RELEASE nested";
constexpr char kRollbackToSavepoint[] = "ROLLBACK TO nested";
// Not OR REPLACE: a request recorded already (a second server on the store applied it too) fails
// the primary key and rolls its transaction back.
constexpr char kInsertAnswer[] =
    "INSERT INTO answers (client, request, applied_unix_ms, checksum, record)"
    " VALUES (?1, ?2, ?3, ?4, ?5)";
constexpr char kDeleteOldAnswers[] = "DELETE FROM answers WHERE applied_unix_ms < ?1";
constexpr char kSelectAnswer[] =
    "SELECT checksum, record FROM answers WHERE client = ?1 AND request = ?2";
constexpr char kSelectLibrary[] =
    "SELECT version, checksum, record, next_trajectory_id FROM libraries WHERE name = ?1";
constexpr char kSelectLibraryVersion[] = "SELECT version FROM libraries WHERE name = ?1";
constexpr char kSelectAllLibraries[] =
    "SELECT l.name, l.version, l.checksum, l.record,"
    " (SELECT count(*) FROM trajectories t WHERE t.library = l.name),"
    " (SELECT coalesce(sum(t.pairs), 0) FROM trajectories t WHERE t.library = l.name),"
    " (SELECT coalesce(sum(o.count), 0) FROM observations o WHERE o.library = l.name)"
    " FROM libraries l ORDER BY l.name";
constexpr char kCountTrajectories[] =
    "SELECT count(*), coalesce(sum(pairs), 0) FROM trajectories WHERE library = ?1";
constexpr char kCountObservations[] =
    "SELECT coalesce(sum(count), 0), coalesce(max(id), 0) FROM observations WHERE library = ?1";
constexpr char kSelectObservations[] =
    "SELECT id, checksum, record FROM observations WHERE library = ?1 ORDER BY id";
constexpr char kInsertObservations[] =
    "INSERT INTO observations (library, id, count, checksum, record) VALUES (?1, ?2, ?3, ?4, ?5)";
constexpr char kDeleteObservations[] = "DELETE FROM observations WHERE library = ?1";
constexpr char kInsertLibrary[] =
    "INSERT INTO libraries (name, version, checksum, record, next_trajectory_id)"
    " VALUES (?1, ?2, ?3, ?4, ?5)";
constexpr char kUpdateLibrary[] =
    "UPDATE libraries SET version = ?2, checksum = ?3, record = ?4, next_trajectory_id = ?5"
    " WHERE name = ?1";
constexpr char kDeleteLibrary[] = "DELETE FROM libraries WHERE name = ?1";
constexpr char kDeleteTrajectories[] = "DELETE FROM trajectories WHERE library = ?1";
constexpr char kSelectTrajectories[] =
    "SELECT id, checksum, record FROM trajectories WHERE library = ?1 ORDER BY id";
constexpr char kSelectTrajectory[] =
    "SELECT checksum, record FROM trajectories WHERE library = ?1 AND id = ?2";
constexpr char kInsertTrajectory[] =
    "INSERT INTO trajectories (library, id, pairs, checksum, record) VALUES (?1, ?2, ?3, ?4, ?5)";
constexpr char kUpdateTrajectory[] =
    "UPDATE trajectories SET checksum = ?3, record = ?4 WHERE library = ?1 AND id = ?2";
constexpr char kSelectLibraryRecords[] =
    "SELECT name, checksum, record FROM libraries ORDER BY name";
constexpr char kSelectTerrainExists[] = "SELECT 1 FROM terrains WHERE name = ?1";
// length(record) reads the size from the row header, not the blob.
constexpr char kSelectAllTerrains[] =
    "SELECT name, nx, ny, min_height, max_height, summary_checksum, summary, record_bytes,"
    " length(record) FROM terrains ORDER BY name";
constexpr char kSelectTerrain[] = "SELECT checksum, record FROM terrains WHERE name = ?1";
constexpr char kInsertTerrain[] =
    "INSERT INTO terrains (name, checksum, nx, ny, min_height, max_height, summary_checksum,"
    " summary, record_bytes, record) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)";
constexpr char kUpdateTerrain[] =
    "UPDATE terrains SET checksum = ?2, nx = ?3, ny = ?4, min_height = ?5, max_height = ?6,"
    " summary_checksum = ?7, summary = ?8, record_bytes = ?9, record = ?10 WHERE name = ?1";
constexpr char kDeleteTerrain[] = "DELETE FROM terrains WHERE name = ?1";
constexpr char kSelectBasisVersion[] = "SELECT version FROM transfer_bases WHERE name = ?1";
constexpr char kSelectBasis[] = "SELECT checksum, record FROM transfer_bases WHERE name = ?1";
constexpr char kUpsertBasis[] =
    "INSERT INTO transfer_bases (name, version, checksum, record) VALUES (?1, ?2, ?3, ?4)"
    " ON CONFLICT (name) DO UPDATE SET version = ?2, checksum = ?3, record = ?4";

StatusCode CodeOf(int rc) {
  switch (rc & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return StatusCode::kUnavailable;
    case SQLITE_CORRUPT:
      return StatusCode::kDataLoss;
    case SQLITE_IOERR:
    case SQLITE_CANTOPEN:
    case SQLITE_PERM:
    case SQLITE_READONLY:
    case SQLITE_NOTADB:
    case SQLITE_NOLFS:
    case SQLITE_PROTOCOL:
      return StatusCode::kIo;
    case SQLITE_FULL:
    case SQLITE_TOOBIG:
    case SQLITE_NOMEM:
      return StatusCode::kResourceExhausted;
    default:
      return StatusCode::kInternal;
  }
}

uint64_t SegmentCount(const records::Trajectory& t) {
  return t.state_dim() == 0 ? 0 : static_cast<uint64_t>(t.states_size()) / t.state_dim();
}

std::string LibraryContext(std::string_view library) {
  return "library '" + std::string(library) + "'";
}

std::string TerrainContext(std::string_view terrain) {
  return "terrain '" + std::string(terrain) + "'";
}

// What a listing shows of a terrain: everything but the heights.
records::TerrainSummary SummarizeTerrain(const records::Terrain& t) {
  records::TerrainSummary summary;
  summary.set_name(t.name());
  summary.set_x0(t.x0());
  summary.set_y0(t.y0());
  summary.set_resolution(t.resolution());
  summary.set_nx(t.nx());
  summary.set_ny(t.ny());
  if (!t.heights().empty()) {
    const auto [lo, hi] = std::minmax_element(t.heights().begin(), t.heights().end());
    summary.set_min_height(*lo);
    summary.set_max_height(*hi);
  }
  summary.set_source(t.source());
  summary.set_description(t.description());
  summary.set_created_unix_ms(t.created_unix_ms());
  return summary;
}

// One use of a (cached) prepared statement. Resets it when destroyed, so that a SELECT that was
// not stepped to its end does not keep a read snapshot open between calls.
class Query {
 public:
  explicit Query(sqlite3_stmt* stmt) : stmt_(stmt) {}
  Query(const Query&) = delete;
  Query& operator=(const Query&) = delete;
  Query(Query&& other) noexcept
      : stmt_(std::exchange(other.stmt_, nullptr)), bind_rc_(other.bind_rc_) {}
  Query& operator=(Query&&) = delete;
  ~Query() {
    if (stmt_ != nullptr) {
      sqlite3_reset(stmt_);
      sqlite3_clear_bindings(stmt_);
    }
  }

  // A failed bind is kept and returned by the next Step, so call sites bind without checks.
  Query& Bind(int index, int64_t value) {
    Keep(sqlite3_bind_int64(stmt_, index, value));
    return *this;
  }
  Query& BindDouble(int index, double value) {
    Keep(sqlite3_bind_double(stmt_, index, value));
    return *this;
  }
  Query& BindText(int index, std::string_view text) {
    Keep(
        sqlite3_bind_text64(stmt_, index, text.data(), text.size(), SQLITE_TRANSIENT, SQLITE_UTF8));
    return *this;
  }
  // Not copied: `blob` must stay alive until the last Step.
  Query& BindBlob(int index, std::string_view blob) {
    Keep(sqlite3_bind_blob64(stmt_, index, blob.data(), blob.size(), SQLITE_STATIC));
    return *this;
  }

  int Step() { return bind_rc_ != SQLITE_OK ? bind_rc_ : sqlite3_step(stmt_); }

  int64_t Int(int column) const { return sqlite3_column_int64(stmt_, column); }
  double Double(int column) const { return sqlite3_column_double(stmt_, column); }
  std::string_view Text(int column) const {
    const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, column));
    const int n = sqlite3_column_bytes(stmt_, column);
    return p == nullptr ? std::string_view() : std::string_view(p, static_cast<size_t>(n));
  }
  std::string_view Blob(int column) const {
    const auto* p = static_cast<const char*>(sqlite3_column_blob(stmt_, column));
    const int n = sqlite3_column_bytes(stmt_, column);
    return p == nullptr ? std::string_view() : std::string_view(p, static_cast<size_t>(n));
  }

 private:
  void Keep(int rc) {
    if (bind_rc_ == SQLITE_OK) bind_rc_ = rc;
  }

  sqlite3_stmt* stmt_;
  int bind_rc_ = SQLITE_OK;
};

Status ValidateSegmentChanges(const std::vector<SegmentChange>& changes) {
  for (size_t i = 0; i < changes.size(); ++i) {
    const SegmentChange& c = changes[i];
    const std::string context = "change " + std::to_string(i) + " (trajectory " +
                                std::to_string(c.trajectory) + " segment " +
                                std::to_string(c.index) + ")";
    if (!std::isfinite(c.discount) || c.discount < 0) {
      return Status::InvalidArgument(context + ": discount is " + FormatDouble(c.discount) +
                                     "; must be finite and >= 0");
    }
    if (!std::isfinite(c.penalty) || c.penalty < 0) {
      return Status::InvalidArgument(context + ": penalty is " + FormatDouble(c.penalty) +
                                     "; must be finite and >= 0");
    }
  }
  return Status::Ok();
}

struct LibraryRow {
  records::Library record;  // version set from the row's version column
  int64_t next_trajectory_id = 1;
};

// Thread-safety: the connection is opened with SQLITE_OPEN_NOMUTEX and every public call holds
// mu_ for its whole duration, which serialises calls and keeps sqlite3_errmsg meaningful (it is
// per connection). mu_ is recursive so that the mutations of a Journaled body, on the thread
// that holds it, run inside its transaction. Other connections (other Store objects, other
// processes) coordinate through SQLite's file locks and the WAL.
class SqliteStore final : public Store {
 public:
  SqliteStore(std::string path, bool read_only, DbPtr db)
      : path_(std::move(path)), read_only_(read_only), db_(std::move(db)) {}
  SqliteStore(const SqliteStore&) = delete;
  SqliteStore& operator=(const SqliteStore&) = delete;
  ~SqliteStore() override = default;

  // Sets the connection up and brings the schema to kSqliteSchemaVersion.
  Status Initialize(const SqliteOptions& options);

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
  StatusOr<records::BackupReport> Backup(const std::string& path, bool replace) override {
    return BackupSqliteFile(path_, path, replace);
  }
  StatusOr<records::VerifyReport> Verify() override { return VerifySqliteFile(path_); }
  std::string Describe() const override { return "sqlite:" + path_; }
  StatusOr<uint64_t> SizeBytes() const override;

 private:
  // Runs `body` inside a transaction: committed when it returns ok, rolled back otherwise (and
  // when it throws, e.g. std::bad_alloc from protobuf). Inside another transaction (a Journaled
  // body's mutation) it is a savepoint of that one: released when `body` returns ok, rolled
  // back to otherwise, and committed or rolled back with the outer transaction.
  template <typename Body>
  auto InTransaction(bool write, Body&& body) -> decltype(body());

  Status Error(int rc, std::string_view what) const;
  Status CheckWritable() const;
  StatusOr<Query> Prepare(const char* sql);
  // Runs a statement that returns no rows of interest.
  Status Exec(const char* sql, std::string_view what);
  // Runs a single-row query (PRAGMAs) and returns its first column.
  StatusOr<int64_t> QueryInt(const char* sql, std::string_view what);
  StatusOr<bool> Step(Query& query, std::string_view what);
  Status StepDone(Query& query, std::string_view what);
  void RollbackQuietly();
  // kIo when SQLite has rolled back the transaction this call runs in.
  Status CheckTransactionOpen() const;

  Status CheckIntegrity();
  Status Migrate(int from_version);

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

  const std::string path_;
  const bool read_only_;
  std::recursive_mutex mu_;
  // Transactions of InTransaction open on this thread (guarded by mu_): 0 outside, 1 in one,
  // more in a Journaled body's calls (savepoints).
  int depth_ = 0;
  DbPtr db_;
  // Declared after db_ so the statements are finalised before the connection closes.
  std::unordered_map<const char*, StmtPtr> statements_;
};

Status SqliteStore::Error(int rc, std::string_view what) const {
  // errmsg describes the connection's last failure, which is rc unless rc came from a bind.
  const char* message =
      sqlite3_extended_errcode(db_.get()) == rc ? sqlite3_errmsg(db_.get()) : sqlite3_errstr(rc);
  // A full disk (or a file-size or quota limit) reaches SQLite as SQLITE_FULL, or as an
  // SQLITE_IOERR of a write that failed with ENOSPC: say what it is, not "disk I/O error".
  const int sys = sqlite3_system_errno(db_.get());
  const bool no_space = sys == ENOSPC || sys == EFBIG || sys == EDQUOT;
  if ((rc & 0xff) == SQLITE_FULL || ((rc & 0xff) == SQLITE_IOERR && no_space)) {
    return Status::ResourceExhausted(Describe() + ": " + std::string(what) +
                                     ": the store's disk is full (" +
                                     (no_space ? std::strerror(sys) : message) + ")");
  }
  return Status(CodeOf(rc), Describe() + ": " + std::string(what) + ": " + message);
}

Status SqliteStore::CheckWritable() const {
  if (read_only_) return Status::FailedPrecondition("store opened read-only: " + Describe());
  return Status::Ok();
}

StatusOr<Query> SqliteStore::Prepare(const char* sql) {
  auto it = statements_.find(sql);
  if (it == statements_.end()) {
    sqlite3_stmt* raw = nullptr;
    const int rc = sqlite3_prepare_v3(db_.get(), sql, -1, SQLITE_PREPARE_PERSISTENT, &raw, nullptr);
    StmtPtr stmt(raw);
    if (rc != SQLITE_OK) return Error(rc, std::string("preparing \"") + sql + "\"");
    it = statements_.emplace(sql, std::move(stmt)).first;
  }
  // Two live Query objects on one statement would reset each other.
  if (sqlite3_stmt_busy(it->second.get())) {
    return Status::Internal(Describe() + ": statement in use twice: " + sql);
  }
  return Query(it->second.get());
}

StatusOr<bool> SqliteStore::Step(Query& query, std::string_view what) {
  const int rc = query.Step();
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  return Error(rc, what);
}

Status SqliteStore::StepDone(Query& query, std::string_view what) {
  while (true) {
    TRAJLIB_ASSIGN_OR_RETURN(const bool row, Step(query, what));
    if (!row) return Status::Ok();
  }
}

Status SqliteStore::Exec(const char* sql, std::string_view what) {
  TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare(sql));
  return StepDone(query, what);
}

StatusOr<int64_t> SqliteStore::QueryInt(const char* sql, std::string_view what) {
  TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare(sql));
  TRAJLIB_ASSIGN_OR_RETURN(const bool row, Step(query, what));
  if (!row) return Status::Internal(Describe() + ": " + std::string(what) + ": no result");
  return query.Int(0);
}

void SqliteStore::RollbackQuietly() {
  // SQLite already rolled back on some errors (SQLITE_FULL, SQLITE_IOERR); then there is
  // nothing left to do. A failing ROLLBACK leaves nothing better to report than the first error.
  if (sqlite3_get_autocommit(db_.get()) == 0) (void)Exec(kRollback, "ROLLBACK");
}

Status SqliteStore::CheckTransactionOpen() const {
  if (sqlite3_get_autocommit(db_.get()) == 0) return Status::Ok();
  return Status::Io(Describe() +
                    ": SQLite rolled the transaction back after an error; nothing of it is stored");
}

template <typename Body>
auto SqliteStore::InTransaction(bool write, Body&& body) -> decltype(body()) {
  if (depth_ > 0) {
    // Within an outer transaction (a Journaled body). SQLite may have rolled that one back
    // whole (SQLITE_FULL, SQLITE_IOERR): then this call must not run on its own.
    TRAJLIB_RETURN_IF_ERROR(CheckTransactionOpen());
    TRAJLIB_RETURN_IF_ERROR(Exec(kSavepoint, kSavepoint));
    ++depth_;
    struct RollbackToUnlessReleased {
      SqliteStore* store;
      bool released = false;
      ~RollbackToUnlessReleased() {
        --store->depth_;
        // Nothing to undo when SQLite already rolled the whole transaction back.
        if (released || sqlite3_get_autocommit(store->db_.get()) != 0) return;
        // If this call's writes cannot be undone alone, the whole transaction goes.
        if (!store->Exec(kRollbackToSavepoint, kRollbackToSavepoint).ok() ||
            !store->Exec(kReleaseSavepoint, kReleaseSavepoint).ok()) {
          store->RollbackQuietly();
        }
      }
    } nested_guard{this};
    auto result = body();
    if (!result.ok()) return result;
    TRAJLIB_RETURN_IF_ERROR(CheckTransactionOpen());
    TRAJLIB_RETURN_IF_ERROR(Exec(kReleaseSavepoint, kReleaseSavepoint));
    nested_guard.released = true;
    return result;
  }
  TRAJLIB_RETURN_IF_ERROR(Exec(write ? kBeginWrite : kBeginRead, write ? kBeginWrite : kBeginRead));
  ++depth_;
  struct RollbackUnlessCommitted {
    SqliteStore* store;
    bool committed = false;
    ~RollbackUnlessCommitted() {
      --store->depth_;
      if (!committed) store->RollbackQuietly();
    }
  } guard{this};
  auto result = body();
  if (!result.ok()) return result;
  // A COMMIT with no transaction open would fail with a less helpful message.
  TRAJLIB_RETURN_IF_ERROR(CheckTransactionOpen());
  TRAJLIB_RETURN_IF_ERROR(Exec(kCommit, "COMMIT"));
  guard.committed = true;
  return result;
}

Status SqliteStore::Initialize(const SqliteOptions& options) {
  sqlite3_extended_result_codes(db_.get(), 1);
  sqlite3_busy_timeout(db_.get(), std::max(0, options.busy_timeout_ms));
  // The first statement that reads the file (sqlite3_open_v2 itself reads nothing), so a file
  // that is not a database fails here, as kIo naming the path. Not cached: it runs once.
  const int probe_rc =
      sqlite3_exec(db_.get(), "SELECT count(*) FROM sqlite_master", nullptr, nullptr, nullptr);
  if (probe_rc != SQLITE_OK) return Error(probe_rc, "cannot read the file as a database");
  // Refused before anything is written to the file (switching it to WAL is a write).
  TRAJLIB_ASSIGN_OR_RETURN(const int64_t version,
                           QueryInt("PRAGMA user_version", "PRAGMA user_version"));
  if (version > kSqliteSchemaVersion) {
    return Status::FailedPrecondition(
        Describe() + ": schema version " + std::to_string(version) + " is newer than version " +
        std::to_string(kSqliteSchemaVersion) + " of this trajlib; open it with a newer trajlib");
  }
  if (version < 0) {
    return Status::FailedPrecondition(Describe() + ": unknown schema version " +
                                      std::to_string(version));
  }
  if (version == 0) {
    // Version 0 is a new, empty file; one with tables is another application's database, which
    // trajlib must not add its tables to.
    TRAJLIB_ASSIGN_OR_RETURN(
        const int64_t tables,
        QueryInt("SELECT count(*) FROM sqlite_master WHERE type = 'table'", "listing tables"));
    if (tables > 0) {
      return Status::FailedPrecondition(
          Describe() + ": a SQLite database with " + std::to_string(tables) +
          " tables but no trajlib schema (another application's?); give the server a file of "
          "its own");
    }
  }
  if (!read_only_) {
    // Persistent in the file; a read-only connection uses whatever mode the writer set.
    TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare("PRAGMA journal_mode=WAL"));
    TRAJLIB_ASSIGN_OR_RETURN(const bool row, Step(query, "PRAGMA journal_mode=WAL"));
    const std::string mode(row ? query.Text(0) : std::string_view());
    if (mode != "wal") {
      return Status::Io(Describe() + ": cannot switch to WAL journal mode (it is '" + mode +
                        "'); is the file on a local file system?");
    }
  }
  TRAJLIB_RETURN_IF_ERROR(Exec("PRAGMA synchronous=FULL", "PRAGMA synchronous=FULL"));
  TRAJLIB_RETURN_IF_ERROR(Exec("PRAGMA foreign_keys=ON", "PRAGMA foreign_keys=ON"));
  TRAJLIB_RETURN_IF_ERROR(CheckIntegrity());

  if (version < kSqliteSchemaVersion) {
    if (read_only_) {
      return Status::FailedPrecondition(
          Describe() + ": schema version " + std::to_string(version) + " needs migrating to " +
          std::to_string(kSqliteSchemaVersion) + ", which a read-only store cannot do");
    }
    TRAJLIB_RETURN_IF_ERROR(Migrate(static_cast<int>(version)));
  }
  return Status::Ok();
}

StatusOr<uint64_t> SqliteStore::SizeBytes() const {
  if (path_ == ":memory:") return uint64_t{0};
  std::error_code ec;
  const uintmax_t db = std::filesystem::file_size(path_, ec);
  if (ec) return Status::Io(Describe() + ": cannot tell its size: " + ec.message());
  const uintmax_t wal = std::filesystem::file_size(path_ + "-wal", ec);
  return static_cast<uint64_t>(db + (ec ? 0 : wal));
}

Status SqliteStore::CheckIntegrity() {
  TRAJLIB_ASSIGN_OR_RETURN(const int64_t pages, QueryInt("PRAGMA page_count", "PRAGMA page_count"));
  if (pages == 0) return Status::Ok();
  TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare("PRAGMA quick_check(10)"));
  std::string problems;
  while (true) {
    TRAJLIB_ASSIGN_OR_RETURN(const bool row, Step(query, "PRAGMA quick_check"));
    if (!row) break;
    const std::string_view line = query.Text(0);
    if (line == "ok") continue;
    if (!problems.empty()) problems += "; ";
    // One message per line keeps the status a single log line.
    for (char c : line) problems += c == '\n' ? ' ' : c;
  }
  if (!problems.empty()) {
    return Status::DataLoss(Describe() + ": PRAGMA quick_check found damage: " + problems);
  }
  return Status::Ok();
}

Status SqliteStore::Migrate(int from_version) {
  return InTransaction(true, [&]() -> Status {
    // Another process may have migrated between our check and BEGIN IMMEDIATE.
    TRAJLIB_ASSIGN_OR_RETURN(const int64_t version,
                             QueryInt("PRAGMA user_version", "PRAGMA user_version"));
    if (version < from_version || version > kSqliteSchemaVersion) {
      return Status::FailedPrecondition(Describe() + ": schema version changed from " +
                                        std::to_string(from_version) + " to " +
                                        std::to_string(version) + " while opening");
    }
    for (auto v = static_cast<size_t>(version); v < std::size(kMigrations); ++v) {
      // sqlite3_exec because a step holds several statements; not cached, it runs once.
      const int rc = sqlite3_exec(db_.get(), kMigrations[v].sql, nullptr, nullptr, nullptr);
      if (rc != SQLITE_OK) {
        return Error(rc, "migrating schema version " + std::to_string(v) + " to " +
                             std::to_string(v + 1) + " (" + kMigrations[v].description + ")");
      }
    }
    const std::string set_version = "PRAGMA user_version = " + std::to_string(kSqliteSchemaVersion);
    const int rc = sqlite3_exec(db_.get(), set_version.c_str(), nullptr, nullptr, nullptr);
    if (rc != SQLITE_OK) return Error(rc, set_version);
    return Status::Ok();
  });
}

StatusOr<LibraryRow> SqliteStore::ReadLibrary(std::string_view name) {
  TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare(kSelectLibrary));
  query.BindText(1, name);
  TRAJLIB_ASSIGN_OR_RETURN(const bool row, Step(query, "reading library"));
  if (!row) return Status::NotFound(LibraryContext(name) + " does not exist");
  const std::string_view blob = query.Blob(2);
  if (Checksum(blob) != query.Int(1)) {
    return Status::DataLoss(LibraryContext(name) + ": library record checksum mismatch");
  }
  LibraryRow result;
  if (!result.record.ParseFromArray(blob.data(), static_cast<int>(blob.size()))) {
    return Status::DataLoss(LibraryContext(name) + ": library record does not parse");
  }
  if (result.record.name() != name) {
    return Status::DataLoss(LibraryContext(name) + ": library record is named '" +
                            result.record.name() + "'");
  }
  result.record.set_version(static_cast<uint64_t>(query.Int(0)));
  result.next_trajectory_id = query.Int(3);
  return result;
}

Status SqliteStore::WriteLibrary(const char* sql, const records::Library& record, int64_t next_id) {
  std::string blob;
  if (!record.SerializeToString(&blob)) {
    return Status::ResourceExhausted(LibraryContext(record.name()) + ": record too large");
  }
  TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare(sql));
  query.BindText(1, record.name())
      .Bind(2, static_cast<int64_t>(record.version()))
      .Bind(3, Checksum(blob))
      .BindBlob(4, blob)
      .Bind(5, next_id);
  return StepDone(query, "writing library '" + record.name() + "'");
}

StatusOr<records::Trajectory> SqliteStore::ReadTrajectory(std::string_view library, uint64_t id) {
  const std::string context = LibraryContext(library) + " trajectory " + std::to_string(id);
  // Larger ids are never stored, and would not survive the cast to int64 below.
  if (id > kMaxTrajectoryId) return Status::NotFound(context + " does not exist");
  TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare(kSelectTrajectory));
  query.BindText(1, library).Bind(2, static_cast<int64_t>(id));
  TRAJLIB_ASSIGN_OR_RETURN(const bool row, Step(query, "reading " + context));
  if (!row) return Status::NotFound(context + " does not exist");
  const std::string_view blob = query.Blob(1);
  if (Checksum(blob) != query.Int(0)) return Status::DataLoss(context + ": checksum mismatch");
  records::Trajectory t;
  if (!t.ParseFromArray(blob.data(), static_cast<int>(blob.size())) || t.id() != id) {
    return Status::DataLoss(context + ": does not parse");
  }
  return t;
}

Status SqliteStore::InsertTrajectory(std::string_view library, const records::Trajectory& t) {
  std::string blob;
  if (!t.SerializeToString(&blob)) {
    return Status::ResourceExhausted(LibraryContext(library) + " trajectory " +
                                     std::to_string(t.id()) + ": record too large");
  }
  TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare(kInsertTrajectory));
  query.BindText(1, library)
      .Bind(2, static_cast<int64_t>(t.id()))
      .Bind(3, static_cast<int64_t>(SegmentCount(t)))
      .Bind(4, Checksum(blob))
      .BindBlob(5, blob);
  return StepDone(query, "writing trajectory " + std::to_string(t.id()));
}

Status SqliteStore::UpdateTrajectory(std::string_view library, const records::Trajectory& t) {
  std::string blob;
  if (!t.SerializeToString(&blob)) {
    return Status::ResourceExhausted(LibraryContext(library) + " trajectory " +
                                     std::to_string(t.id()) + ": record too large");
  }
  TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare(kUpdateTrajectory));
  query.BindText(1, library)
      .Bind(2, static_cast<int64_t>(t.id()))
      .Bind(3, Checksum(blob))
      .BindBlob(4, blob);
  return StepDone(query, "writing trajectory " + std::to_string(t.id()));
}

StatusOr<records::Library> SqliteStore::CreateLibrary(const records::Library& library) {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  TRAJLIB_RETURN_IF_ERROR(ValidateLibrary(library));
  records::Library record = library;
  record.set_version(1);
  if (record.created_unix_ms() == 0) record.set_created_unix_ms(NowUnixMs());
  return InTransaction(true, [&]() -> StatusOr<records::Library> {
    TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare(kSelectLibraryVersion));
    query.BindText(1, record.name());
    TRAJLIB_ASSIGN_OR_RETURN(const bool exists, Step(query, "reading library"));
    if (exists) return Status::AlreadyExists(LibraryContext(record.name()) + " already exists");
    TRAJLIB_RETURN_IF_ERROR(WriteLibrary(kInsertLibrary, record, 1));
    return record;
  });
}

StatusOr<std::vector<records::LibrarySummary>> SqliteStore::ListLibraries() {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  return InTransaction(false, [&]() -> StatusOr<std::vector<records::LibrarySummary>> {
    std::vector<records::LibrarySummary> result;
    TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare(kSelectAllLibraries));
    while (true) {
      TRAJLIB_ASSIGN_OR_RETURN(const bool row, Step(query, "listing libraries"));
      if (!row) break;
      const std::string name(query.Text(0));
      const std::string_view blob = query.Blob(3);
      records::LibrarySummary& summary = result.emplace_back();
      if (Checksum(blob) != query.Int(2)) {
        summary.set_error(LibraryContext(name) + ": library record checksum mismatch");
      } else if (!summary.mutable_library()->ParseFromArray(blob.data(),
                                                            static_cast<int>(blob.size())) ||
                 summary.library().name() != name) {
        summary.set_error(LibraryContext(name) + ": library record does not parse");
      }
      if (!summary.error().empty()) {
        summary.mutable_library()->Clear();
        summary.mutable_library()->set_name(name);
      }
      summary.mutable_library()->set_version(static_cast<uint64_t>(query.Int(1)));
      summary.set_trajectories(static_cast<uint64_t>(query.Int(4)));
      summary.set_pairs(static_cast<uint64_t>(query.Int(5)));
      summary.set_observations(static_cast<uint64_t>(query.Int(6)));
    }
    return result;
  });
}

StatusOr<records::LibrarySummary> SqliteStore::GetLibrary(std::string_view name) {
  TRAJLIB_RETURN_IF_ERROR(ValidateLibraryName(name));
  std::lock_guard<std::recursive_mutex> lock(mu_);
  return InTransaction(false, [&]() -> StatusOr<records::LibrarySummary> {
    TRAJLIB_ASSIGN_OR_RETURN(LibraryRow row, ReadLibrary(name));
    TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare(kCountTrajectories));
    query.BindText(1, name);
    TRAJLIB_ASSIGN_OR_RETURN(const bool found, Step(query, "counting trajectories"));
    records::LibrarySummary summary;
    *summary.mutable_library() = std::move(row.record);
    if (found) {
      summary.set_trajectories(static_cast<uint64_t>(query.Int(0)));
      summary.set_pairs(static_cast<uint64_t>(query.Int(1)));
    }
    TRAJLIB_ASSIGN_OR_RETURN(Query observations, Prepare(kCountObservations));
    observations.BindText(1, name);
    TRAJLIB_ASSIGN_OR_RETURN(const bool counted, Step(observations, "counting observations"));
    if (counted) summary.set_observations(static_cast<uint64_t>(observations.Int(0)));
    return summary;
  });
}

StatusOr<records::LibraryFile> SqliteStore::LoadLibrary(std::string_view name) {
  TRAJLIB_RETURN_IF_ERROR(ValidateLibraryName(name));
  std::lock_guard<std::recursive_mutex> lock(mu_);
  return InTransaction(false, [&]() -> StatusOr<records::LibraryFile> {
    records::LibraryFile file;
    TRAJLIB_ASSIGN_OR_RETURN(LibraryRow row, ReadLibrary(name));
    *file.mutable_library() = std::move(row.record);
    TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare(kSelectTrajectories));
    query.BindText(1, name);
    while (true) {
      TRAJLIB_ASSIGN_OR_RETURN(const bool more, Step(query, "loading trajectories"));
      if (!more) break;
      const int64_t id = query.Int(0);
      const std::string context = LibraryContext(name) + " trajectory " + std::to_string(id);
      const std::string_view blob = query.Blob(2);
      if (Checksum(blob) != query.Int(1)) {
        return Status::DataLoss(context + ": checksum mismatch");
      }
      records::Trajectory* t = file.add_trajectories();
      if (!t->ParseFromArray(blob.data(), static_cast<int>(blob.size())) ||
          t->id() != static_cast<uint64_t>(id)) {
        return Status::DataLoss(context + ": does not parse");
      }
    }
    return file;
  });
}

Status SqliteStore::DeleteLibrary(std::string_view name) {
  TRAJLIB_RETURN_IF_ERROR(ValidateLibraryName(name));
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  return InTransaction(true, [&]() -> Status {
    // The foreign key cascades too; deleting explicitly does not depend on the pragma.
    TRAJLIB_ASSIGN_OR_RETURN(Query trajectories, Prepare(kDeleteTrajectories));
    trajectories.BindText(1, name);
    TRAJLIB_RETURN_IF_ERROR(StepDone(trajectories, "deleting trajectories"));
    TRAJLIB_RETURN_IF_ERROR(DeleteObservations(name));
    TRAJLIB_ASSIGN_OR_RETURN(Query library, Prepare(kDeleteLibrary));
    library.BindText(1, name);
    TRAJLIB_RETURN_IF_ERROR(StepDone(library, "deleting library"));
    if (sqlite3_changes64(db_.get()) == 0) {
      return Status::NotFound(LibraryContext(name) + " does not exist");
    }
    return Status::Ok();
  });
}

StatusOr<uint64_t> SqliteStore::AddTrajectories(std::string_view library,
                                                std::vector<records::Trajectory>* trajectories) {
  if (trajectories == nullptr) return Status::InvalidArgument("trajectories is null");
  TRAJLIB_RETURN_IF_ERROR(ValidateLibraryName(library));
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  // The caller's vector is written only after the commit.
  std::vector<records::Trajectory> stored = *trajectories;
  TRAJLIB_ASSIGN_OR_RETURN(
      const uint64_t version, InTransaction(true, [&]() -> StatusOr<uint64_t> {
        TRAJLIB_ASSIGN_OR_RETURN(LibraryRow row, ReadLibrary(library));
        const records::Library& lib = row.record;
        for (size_t i = 0; i < stored.size(); ++i) {
          TRAJLIB_RETURN_IF_ERROR(ValidateTrajectory(stored[i], lib.state_dim(), lib.action_dim())
                                      .WithContext("trajectory " + std::to_string(i)));
        }
        const auto first_id = static_cast<uint64_t>(row.next_trajectory_id);
        if (!stored.empty() && first_id + stored.size() - 1 > kMaxTrajectoryId) {
          return Status::ResourceExhausted(LibraryContext(library) +
                                           " has run out of trajectory ids");
        }
        const int64_t now = NowUnixMs();
        for (size_t i = 0; i < stored.size(); ++i) {
          stored[i].set_id(first_id + i);
          if (stored[i].created_unix_ms() == 0) stored[i].set_created_unix_ms(now);
          TRAJLIB_RETURN_IF_ERROR(InsertTrajectory(library, stored[i]));
        }
        row.record.set_version(row.record.version() + 1);
        TRAJLIB_RETURN_IF_ERROR(WriteLibrary(kUpdateLibrary, row.record,
                                             static_cast<int64_t>(first_id + stored.size())));
        return row.record.version();
      }));
  for (size_t i = 0; i < stored.size(); ++i) {
    (*trajectories)[i].set_id(stored[i].id());
    (*trajectories)[i].set_created_unix_ms(stored[i].created_unix_ms());
  }
  return version;
}

StatusOr<uint64_t> SqliteStore::ImportLibrary(const records::LibraryFile& file, bool replace) {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  const records::Library& library = file.library();
  TRAJLIB_RETURN_IF_ERROR(ValidateLibrary(library));
  for (int i = 0; i < file.trajectories_size(); ++i) {
    TRAJLIB_RETURN_IF_ERROR(
        ValidateTrajectory(file.trajectories(i), library.state_dim(), library.action_dim())
            .WithContext("trajectory " + std::to_string(i)));
  }
  // The file's ids are kept only if all of them can be: renumbering some would collide.
  bool keep_ids = true;
  uint64_t max_id = 0;
  std::unordered_set<uint64_t> seen;
  for (const records::Trajectory& t : file.trajectories()) {
    if (t.id() == 0 || t.id() > kMaxTrajectoryId || !seen.insert(t.id()).second) {
      keep_ids = false;
      break;
    }
    max_id = std::max(max_id, t.id());
  }
  if (!keep_ids) max_id = static_cast<uint64_t>(file.trajectories_size());

  return InTransaction(true, [&]() -> StatusOr<uint64_t> {
    // Only the version column of an old library is read, so a library whose record is damaged
    // can still be replaced.
    TRAJLIB_ASSIGN_OR_RETURN(Query existing, Prepare(kSelectLibraryVersion));
    existing.BindText(1, library.name());
    TRAJLIB_ASSIGN_OR_RETURN(const bool exists, Step(existing, "reading library"));
    uint64_t version = 1;
    if (exists) {
      if (!replace) {
        return Status::AlreadyExists(LibraryContext(library.name()) + " already exists");
      }
      version = static_cast<uint64_t>(existing.Int(0)) + 1;
      TRAJLIB_ASSIGN_OR_RETURN(Query trajectories, Prepare(kDeleteTrajectories));
      trajectories.BindText(1, library.name());
      TRAJLIB_RETURN_IF_ERROR(StepDone(trajectories, "deleting old trajectories"));
      // The replaced library's observations were made with it; they go with it.
      TRAJLIB_RETURN_IF_ERROR(DeleteObservations(library.name()));
    }
    records::Library record = library;
    record.set_version(version);
    if (record.created_unix_ms() == 0) record.set_created_unix_ms(NowUnixMs());
    TRAJLIB_RETURN_IF_ERROR(WriteLibrary(exists ? kUpdateLibrary : kInsertLibrary, record,
                                         static_cast<int64_t>(max_id + 1)));
    const int64_t now = NowUnixMs();
    for (int i = 0; i < file.trajectories_size(); ++i) {
      records::Trajectory t = file.trajectories(i);
      if (!keep_ids) t.set_id(static_cast<uint64_t>(i) + 1);
      if (t.created_unix_ms() == 0) t.set_created_unix_ms(now);
      TRAJLIB_RETURN_IF_ERROR(InsertTrajectory(library.name(), t));
    }
    return version;
  });
}

StatusOr<uint64_t> SqliteStore::UpdateSegments(std::string_view library,
                                               const std::vector<SegmentChange>& changes) {
  TRAJLIB_RETURN_IF_ERROR(ValidateLibraryName(library));
  TRAJLIB_RETURN_IF_ERROR(ValidateSegmentChanges(changes));
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  return InTransaction(true, [&]() -> StatusOr<uint64_t> {
    TRAJLIB_ASSIGN_OR_RETURN(LibraryRow row, ReadLibrary(library));
    TRAJLIB_RETURN_IF_ERROR(ApplySegmentChanges(library, changes));
    row.record.set_version(row.record.version() + 1);
    TRAJLIB_RETURN_IF_ERROR(WriteLibrary(kUpdateLibrary, row.record, row.next_trajectory_id));
    return row.record.version();
  });
}

Status SqliteStore::ApplySegmentChanges(std::string_view library,
                                        const std::vector<SegmentChange>& changes) {
  // Ordered, so rows are rewritten in id order whatever the order of the changes.
  std::map<uint64_t, records::Trajectory> touched;
  for (const SegmentChange& c : changes) {
    auto it = touched.find(c.trajectory);
    if (it == touched.end()) {
      TRAJLIB_ASSIGN_OR_RETURN(records::Trajectory t, ReadTrajectory(library, c.trajectory));
      it = touched.emplace(c.trajectory, std::move(t)).first;
    }
    records::Trajectory& t = it->second;
    const uint64_t segments = SegmentCount(t);
    if (c.index >= segments) {
      return Status::NotFound(LibraryContext(library) + " trajectory " +
                              std::to_string(c.trajectory) + " has no segment " +
                              std::to_string(c.index) + " (it has " + std::to_string(segments) +
                              ")");
    }
    if (t.discounts_size() == 0) t.mutable_discounts()->Resize(static_cast<int>(segments), 0.0);
    if (t.penalties_size() == 0) t.mutable_penalties()->Resize(static_cast<int>(segments), 0.0);
    if (static_cast<uint64_t>(t.discounts_size()) != segments ||
        static_cast<uint64_t>(t.penalties_size()) != segments) {
      return Status::DataLoss(LibraryContext(library) + " trajectory " +
                              std::to_string(c.trajectory) +
                              ": stored discounts/penalties do not match its segments");
    }
    t.set_discounts(static_cast<int>(c.index), c.discount);
    t.set_penalties(static_cast<int>(c.index), c.penalty);
  }
  for (const auto& [id, t] : touched) TRAJLIB_RETURN_IF_ERROR(UpdateTrajectory(library, t));
  return Status::Ok();
}

Status SqliteStore::InsertObservations(const records::Library& library,
                                       std::span<const double> values) {
  TRAJLIB_ASSIGN_OR_RETURN(Query count, Prepare(kCountObservations));
  count.BindText(1, library.name());
  TRAJLIB_ASSIGN_OR_RETURN(const bool row, Step(count, "counting observations"));
  const int64_t id = (row ? count.Int(1) : 0) + 1;
  records::ObservationBatch batch;
  const uint32_t width = ObservationWidth(library);
  batch.set_width(width);
  batch.set_created_unix_ms(NowUnixMs());
  batch.mutable_values()->Add(values.begin(), values.end());
  std::string blob;
  if (!batch.SerializeToString(&blob)) {
    return Status::ResourceExhausted(LibraryContext(library.name()) +
                                     ": observation batch too large");
  }
  TRAJLIB_ASSIGN_OR_RETURN(Query insert, Prepare(kInsertObservations));
  insert.BindText(1, library.name())
      .Bind(2, id)
      .Bind(3, static_cast<int64_t>(values.size() / width))
      .Bind(4, Checksum(blob))
      .BindBlob(5, blob);
  return StepDone(insert, "writing observation batch " + std::to_string(id));
}

Status SqliteStore::DeleteObservations(std::string_view library) {
  TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare(kDeleteObservations));
  query.BindText(1, library);
  return StepDone(query, "deleting observations");
}

StatusOr<uint64_t> SqliteStore::RecordFeedback(std::string_view library,
                                               const std::vector<SegmentChange>& changes,
                                               std::span<const double> observations) {
  TRAJLIB_RETURN_IF_ERROR(ValidateLibraryName(library));
  TRAJLIB_RETURN_IF_ERROR(ValidateSegmentChanges(changes));
  for (size_t i = 0; i < observations.size(); ++i) {
    if (!std::isfinite(observations[i])) {
      return Status::InvalidArgument("observations[" + std::to_string(i) + "] is " +
                                     FormatDouble(observations[i]) + "; must be finite");
    }
  }
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  return InTransaction(true, [&]() -> StatusOr<uint64_t> {
    TRAJLIB_ASSIGN_OR_RETURN(LibraryRow row, ReadLibrary(library));
    const uint32_t width = ObservationWidth(row.record);
    if (width == 0 || observations.size() % width != 0) {
      return Status::InvalidArgument("observations hold " + std::to_string(observations.size()) +
                                     " numbers; " + LibraryContext(library) + " observes " +
                                     std::to_string(width) +
                                     " per transition (state, action, next state)");
    }
    TRAJLIB_RETURN_IF_ERROR(ApplySegmentChanges(library, changes));
    if (!observations.empty())
      TRAJLIB_RETURN_IF_ERROR(InsertObservations(row.record, observations));
    row.record.set_version(row.record.version() + 1);
    TRAJLIB_RETURN_IF_ERROR(WriteLibrary(kUpdateLibrary, row.record, row.next_trajectory_id));
    return row.record.version();
  });
}

StatusOr<std::vector<double>> SqliteStore::LoadObservations(std::string_view library) {
  TRAJLIB_RETURN_IF_ERROR(ValidateLibraryName(library));
  std::lock_guard<std::recursive_mutex> lock(mu_);
  return InTransaction(false, [&]() -> StatusOr<std::vector<double>> {
    TRAJLIB_ASSIGN_OR_RETURN(LibraryRow row, ReadLibrary(library));
    const uint32_t width = ObservationWidth(row.record);
    std::vector<double> values;
    TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare(kSelectObservations));
    query.BindText(1, library);
    while (true) {
      TRAJLIB_ASSIGN_OR_RETURN(const bool more, Step(query, "loading observations"));
      if (!more) break;
      const std::string context =
          LibraryContext(library) + " observation batch " + std::to_string(query.Int(0));
      const std::string_view blob = query.Blob(2);
      if (Checksum(blob) != query.Int(1)) return Status::DataLoss(context + ": checksum mismatch");
      records::ObservationBatch batch;
      if (!batch.ParseFromArray(blob.data(), static_cast<int>(blob.size())) ||
          batch.width() != width || width == 0 || batch.values_size() % width != 0) {
        return Status::DataLoss(context + ": does not parse");
      }
      values.insert(values.end(), batch.values().begin(), batch.values().end());
    }
    return values;
  });
}

Status SqliteStore::WriteTerrain(const char* sql, const records::Terrain& record) {
  const std::string context = TerrainContext(record.name());
  std::string blob;
  if (!record.SerializeToString(&blob)) {
    return Status::ResourceExhausted(context + ": record too large");
  }
  const records::TerrainSummary summary = SummarizeTerrain(record);
  std::string summary_blob;
  if (!summary.SerializeToString(&summary_blob)) {
    return Status::ResourceExhausted(context + ": summary too large");
  }
  TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare(sql));
  query.BindText(1, record.name())
      .Bind(2, Checksum(blob))
      .Bind(3, static_cast<int64_t>(record.nx()))
      .Bind(4, static_cast<int64_t>(record.ny()))
      .BindDouble(5, summary.min_height())
      .BindDouble(6, summary.max_height())
      .Bind(7, Checksum(summary_blob))
      .BindBlob(8, summary_blob)
      .Bind(9, static_cast<int64_t>(blob.size()))
      .BindBlob(10, blob);
  return StepDone(query, "writing " + context);
}

Status SqliteStore::CheckTerrainUnused(std::string_view terrain) {
  TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare(kSelectLibraryRecords));
  while (true) {
    TRAJLIB_ASSIGN_OR_RETURN(const bool row, Step(query, "reading libraries"));
    if (!row) return Status::Ok();
    const std::string_view name = query.Text(0);
    const std::string_view blob = query.Blob(2);
    records::Library library;
    // A library we cannot read might have been planned on the terrain; deleting it then could
    // lose the ground that library's steps were planned for.
    if (Checksum(blob) != query.Int(1) ||
        !library.ParseFromArray(blob.data(), static_cast<int>(blob.size()))) {
      return Status::DataLoss(LibraryContext(name) + ": library record is damaged, so whether it " +
                              "was planned on " + TerrainContext(terrain) +
                              " is unknown; delete or re-import the library first");
    }
    if (library.robot() == records::ROBOT_DOG && library.environment_id() == terrain) {
      return Status::FailedPrecondition(TerrainContext(terrain) + " is the environment of " +
                                        LibraryContext(name) +
                                        "; delete or re-import the library first");
    }
  }
}

StatusOr<records::TerrainSummary> SqliteStore::PutTerrain(const records::Terrain& terrain,
                                                          bool replace) {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  TRAJLIB_RETURN_IF_ERROR(ValidateTerrain(terrain));
  records::Terrain record = terrain;
  if (record.created_unix_ms() == 0) record.set_created_unix_ms(NowUnixMs());
  return InTransaction(true, [&]() -> StatusOr<records::TerrainSummary> {
    // Only the key is read, so a terrain whose record is damaged can still be replaced.
    TRAJLIB_ASSIGN_OR_RETURN(Query existing, Prepare(kSelectTerrainExists));
    existing.BindText(1, record.name());
    TRAJLIB_ASSIGN_OR_RETURN(const bool exists, Step(existing, "reading terrain"));
    if (exists && !replace) {
      return Status::AlreadyExists(TerrainContext(record.name()) + " already exists");
    }
    TRAJLIB_RETURN_IF_ERROR(WriteTerrain(exists ? kUpdateTerrain : kInsertTerrain, record));
    return SummarizeTerrain(record);
  });
}

StatusOr<std::vector<records::TerrainSummary>> SqliteStore::ListTerrains() {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  return InTransaction(false, [&]() -> StatusOr<std::vector<records::TerrainSummary>> {
    std::vector<records::TerrainSummary> result;
    TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare(kSelectAllTerrains));
    while (true) {
      TRAJLIB_ASSIGN_OR_RETURN(const bool row, Step(query, "listing terrains"));
      if (!row) break;
      const std::string name(query.Text(0));
      const std::string context = TerrainContext(name);
      const std::string_view blob = query.Blob(6);
      records::TerrainSummary& summary = result.emplace_back();
      std::string error;
      if (Checksum(blob) != query.Int(5)) {
        error = context + ": summary checksum mismatch";
      } else if (!summary.ParseFromArray(blob.data(), static_cast<int>(blob.size())) ||
                 summary.name() != name) {
        error = context + ": summary does not parse";
      }
      if (!error.empty()) {
        // What the plain columns still say.
        summary.Clear();
        summary.set_name(name);
        summary.set_nx(static_cast<uint32_t>(query.Int(1)));
        summary.set_ny(static_cast<uint32_t>(query.Int(2)));
        summary.set_min_height(query.Double(3));
        summary.set_max_height(query.Double(4));
      } else if (query.Int(8) != query.Int(7)) {
        error = context + ": record has " + std::to_string(query.Int(8)) + " bytes, " +
                std::to_string(query.Int(7)) + " were written";
      }
      summary.set_error(error);
    }
    return result;
  });
}

StatusOr<records::Terrain> SqliteStore::LoadTerrain(std::string_view name) {
  TRAJLIB_RETURN_IF_ERROR(ValidateTerrainName(name));
  std::lock_guard<std::recursive_mutex> lock(mu_);
  return InTransaction(false, [&]() -> StatusOr<records::Terrain> {
    const std::string context = TerrainContext(name);
    TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare(kSelectTerrain));
    query.BindText(1, name);
    TRAJLIB_ASSIGN_OR_RETURN(const bool row, Step(query, "reading " + context));
    if (!row) return Status::NotFound(context + " does not exist");
    const std::string_view blob = query.Blob(1);
    if (Checksum(blob) != query.Int(0)) return Status::DataLoss(context + ": checksum mismatch");
    records::Terrain t;
    if (!t.ParseFromArray(blob.data(), static_cast<int>(blob.size())) || t.name() != name) {
      return Status::DataLoss(context + ": does not parse");
    }
    // Bytes that parse may still not be a terrain anyone can plan on.
    const Status valid = ValidateTerrain(t);
    if (!valid.ok()) {
      return Status::DataLoss(context + ": stored record is invalid: " + valid.message());
    }
    return t;
  });
}

Status SqliteStore::DeleteTerrain(std::string_view name) {
  TRAJLIB_RETURN_IF_ERROR(ValidateTerrainName(name));
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  return InTransaction(true, [&]() -> Status {
    TRAJLIB_ASSIGN_OR_RETURN(Query existing, Prepare(kSelectTerrainExists));
    existing.BindText(1, name);
    TRAJLIB_ASSIGN_OR_RETURN(const bool exists, Step(existing, "reading terrain"));
    if (!exists) return Status::NotFound(TerrainContext(name) + " does not exist");
    TRAJLIB_RETURN_IF_ERROR(CheckTerrainUnused(name));
    TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare(kDeleteTerrain));
    query.BindText(1, name);
    return StepDone(query, "deleting " + TerrainContext(name));
  });
}

std::string BasisContext(std::string_view name) {
  return "transfer basis '" + std::string(name) + "'";
}

StatusOr<uint64_t> SqliteStore::PutTransferBasis(const records::TransferBasis& basis) {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  TRAJLIB_RETURN_IF_ERROR(ValidateTransferBasis(basis));
  records::TransferBasis record = basis;
  if (record.created_unix_ms() == 0) record.set_created_unix_ms(NowUnixMs());
  return InTransaction(true, [&]() -> StatusOr<uint64_t> {
    const std::string context = BasisContext(record.name());
    // Only the version column is read, so a damaged record can still be replaced.
    TRAJLIB_ASSIGN_OR_RETURN(Query existing, Prepare(kSelectBasisVersion));
    existing.BindText(1, record.name());
    TRAJLIB_ASSIGN_OR_RETURN(const bool exists, Step(existing, "reading " + context));
    const uint64_t version = exists ? static_cast<uint64_t>(existing.Int(0)) + 1 : 1;
    record.set_version(version);
    std::string blob;
    if (!record.SerializeToString(&blob)) {
      return Status::ResourceExhausted(context + ": record too large");
    }
    TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare(kUpsertBasis));
    query.BindText(1, record.name())
        .Bind(2, static_cast<int64_t>(version))
        .Bind(3, Checksum(blob))
        .BindBlob(4, blob);
    TRAJLIB_RETURN_IF_ERROR(StepDone(query, "writing " + context));
    return version;
  });
}

StatusOr<records::TransferBasis> SqliteStore::LoadTransferBasis(std::string_view name) {
  TRAJLIB_RETURN_IF_ERROR(ValidateTerrainName(name));
  std::lock_guard<std::recursive_mutex> lock(mu_);
  return InTransaction(false, [&]() -> StatusOr<records::TransferBasis> {
    const std::string context = BasisContext(name);
    TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare(kSelectBasis));
    query.BindText(1, name);
    TRAJLIB_ASSIGN_OR_RETURN(const bool row, Step(query, "reading " + context));
    if (!row) return Status::NotFound(context + " does not exist");
    const std::string_view blob = query.Blob(1);
    if (Checksum(blob) != query.Int(0)) return Status::DataLoss(context + ": checksum mismatch");
    records::TransferBasis b;
    if (!b.ParseFromArray(blob.data(), static_cast<int>(blob.size())) || b.name() != name) {
      return Status::DataLoss(context + ": does not parse");
    }
    const Status valid = ValidateTransferBasis(b);
    if (!valid.ok()) {
      return Status::DataLoss(context + ": stored record is invalid: " + valid.message());
    }
    return b;
  });
}

}  // namespace

// ---- the request journal ----------------------------------------------------------------------

Status SqliteStore::Journaled(RequestKey key,
                              const std::function<StatusOr<records::MutationAnswer>()>& body) {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  if (depth_ > 0) return Status::FailedPrecondition(Describe() + ": Journaled calls do not nest");
  return InTransaction(true, [&]() -> Status {
    TRAJLIB_ASSIGN_OR_RETURN(const records::MutationAnswer answer, body());
    if (key.client == 0) return Status::Ok();
    TRAJLIB_RETURN_IF_ERROR(CheckTransactionOpen());
    std::string bytes;
    if (!answer.SerializeToString(&bytes)) {
      return Status::Internal(Describe() + ": cannot serialise the answer to request " +
                              std::to_string(key.request));
    }
    const int64_t now = NowUnixMs();
    {
      TRAJLIB_ASSIGN_OR_RETURN(Query prune, Prepare(kDeleteOldAnswers));
      prune.Bind(1, now - kAnswerRetentionMs);
      TRAJLIB_RETURN_IF_ERROR(StepDone(prune, "forgetting old answers"));
    }
    TRAJLIB_ASSIGN_OR_RETURN(Query insert, Prepare(kInsertAnswer));
    insert.Bind(1, static_cast<int64_t>(key.client))
        .Bind(2, static_cast<int64_t>(key.request))
        .Bind(3, now)
        .Bind(4, Checksum(bytes))
        .BindBlob(5, bytes);
    const Status inserted = StepDone(insert, "recording the answer to a request");
    if (!inserted.ok() && sqlite3_extended_errcode(db_.get()) == SQLITE_CONSTRAINT_PRIMARYKEY) {
      return Status::AlreadyExists(Describe() + ": request " + std::to_string(key.request) +
                                   " of client " + std::to_string(key.client) +
                                   " was applied already");
    }
    return inserted;
  });
}

StatusOr<std::optional<records::MutationAnswer>> SqliteStore::FindAnswer(RequestKey key) {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  if (key.client == 0) return std::optional<records::MutationAnswer>();
  return InTransaction(false, [&]() -> StatusOr<std::optional<records::MutationAnswer>> {
    TRAJLIB_ASSIGN_OR_RETURN(Query query, Prepare(kSelectAnswer));
    query.Bind(1, static_cast<int64_t>(key.client)).Bind(2, static_cast<int64_t>(key.request));
    TRAJLIB_ASSIGN_OR_RETURN(const bool row, Step(query, "reading the answer to a request"));
    if (!row) return std::optional<records::MutationAnswer>();
    const std::string_view bytes = query.Blob(1);
    records::MutationAnswer answer;
    if (query.Int(0) != Checksum(bytes) ||
        !answer.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
      return Status::DataLoss(Describe() + ": the recorded answer to request " +
                              std::to_string(key.request) + " of client " +
                              std::to_string(key.client) + " is damaged");
    }
    return std::optional<records::MutationAnswer>(std::move(answer));
  });
}

StatusOr<std::unique_ptr<Store>> OpenSqliteStore(const std::string& path,
                                                 const SqliteOptions& options) {
  if (path.empty()) return Status::InvalidArgument("sqlite store path is empty");
  std::error_code ec;
  const bool exists = std::filesystem::exists(path, ec);
  if (ec) return Status::Io("sqlite:" + path + ": " + ec.message());
  if (!exists) {
    if (!options.create_if_missing || options.read_only) {
      return Status::NotFound("sqlite:" + path + ": store does not exist");
    }
    const std::filesystem::path parent = std::filesystem::path(path).parent_path();
    if (!parent.empty()) {
      std::filesystem::create_directories(parent, ec);
      if (ec) {
        return Status::Io("sqlite:" + path + ": cannot create directory '" + parent.string() +
                          "': " + ec.message());
      }
    }
  }
  int flags = SQLITE_OPEN_NOMUTEX;
  if (options.read_only) {
    flags |= SQLITE_OPEN_READONLY;
  } else {
    flags |= SQLITE_OPEN_READWRITE;
    if (options.create_if_missing) flags |= SQLITE_OPEN_CREATE;
  }
  sqlite3* raw = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &raw, flags, nullptr);
  DbPtr db(raw);  // owned even on failure: sqlite3_open_v2 allocates a handle for the message
  if (rc != SQLITE_OK) {
    return Status::Io("sqlite:" + path + ": cannot open: " +
                      (raw != nullptr ? sqlite3_errmsg(raw) : sqlite3_errstr(rc)));
  }
  auto store = std::make_unique<SqliteStore>(path, options.read_only, std::move(db));
  TRAJLIB_RETURN_IF_ERROR(store->Initialize(options));
  return std::unique_ptr<Store>(std::move(store));
}

}  // namespace trajlib::storage
