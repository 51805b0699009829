// The SQLite Store: one database file in WAL mode, its session, schema and opening (the SQL is
// SqlStore's).
#include "storage/sqlite_store.h"

#include <sqlite3.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <iterator>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <system_error>
#include <unordered_map>
#include <utility>

#include "storage/sql_store.h"
#include "storage/sqlite_check.h"
#include "storage/sqlite_handles.h"
#include "storage/sqlite_session.h"
#include "storage/sqlite_store.h"

namespace trajlib::storage {
namespace {

// The schema's migrations (Migration): kMigrations[i] takes a file from user_version i to i + 1.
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
    {"create shared batch work", R"sql(
-- Shared batch work (Store::OpenWorkBatch): a request's work split into items any server of the
-- store may claim; one server serves a SQLite file, so here it claims them all.
CREATE TABLE work_batches (
  client INTEGER NOT NULL,           -- the opening request's client_id, as a signed integer
  request INTEGER NOT NULL,          -- its request_id, likewise
  kind TEXT NOT NULL,
  owner TEXT NOT NULL,               -- the server that opened it
  items INTEGER NOT NULL,
  created_unix_ms INTEGER NOT NULL,
  cancelled INTEGER NOT NULL,        -- 0 or 1
  checksum INTEGER NOT NULL,         -- FNV-1a 64 of spec, as a signed integer
  spec BLOB NOT NULL,                -- e.g. records::TransferBatchSpec
  PRIMARY KEY (client, request)
);
CREATE TABLE work_items (
  client INTEGER NOT NULL,
  request INTEGER NOT NULL,
  idx INTEGER NOT NULL,
  state INTEGER NOT NULL,            -- WorkItem::State
  owner TEXT NOT NULL,
  lease_until_unix_ms INTEGER NOT NULL,
  attempts INTEGER NOT NULL,
  started_unix_ms INTEGER NOT NULL,
  finished_unix_ms INTEGER NOT NULL,
  checksum INTEGER NOT NULL,         -- FNV-1a 64 of result
  result BLOB NOT NULL,              -- e.g. records::TransferBatchRow
  PRIMARY KEY (client, request, idx),
  FOREIGN KEY (client, request) REFERENCES work_batches (client, request) ON DELETE CASCADE
);
CREATE INDEX work_items_by_state ON work_items (state);
)sql"},
};
static_assert(std::size(kMigrations) == kSqliteSchemaVersion, "one migration per schema version");

class SqliteStore final : public SqlStore {
 public:
  SqliteStore(std::string path, bool read_only, DbPtr db)
      : SqlStore(std::make_unique<SqliteSession>(path, std::move(db)), read_only),
        path_(std::move(path)) {}

  // Sets the connection up and brings the schema to kSqliteSchemaVersion.
  Status Initialize(const SqliteOptions& options);

  StatusOr<records::BackupReport> Backup(const std::string& path, bool replace) override {
    return BackupSqliteFile(path_, path, replace);
  }
  StatusOr<records::VerifyReport> Verify() override { return VerifySqliteFile(path_); }
  StatusOr<uint64_t> SizeBytes() const override;

 private:
  SqliteSession& sqlite() { return static_cast<SqliteSession&>(session()); }
  Status CheckIntegrity();
  Status Migrate(int from_version);

  const std::string path_;
};

Status SqliteStore::Initialize(const SqliteOptions& options) {
  sqlite3_extended_result_codes(sqlite().db(), 1);
  sqlite3_busy_timeout(sqlite().db(), std::max(0, options.busy_timeout_ms));
  // The first statement that reads the file (sqlite3_open_v2 itself reads nothing), so a file
  // that is not a database fails here, as kIo naming the path. Not cached: it runs once.
  const int probe_rc =
      sqlite3_exec(sqlite().db(), "SELECT count(*) FROM sqlite_master", nullptr, nullptr, nullptr);
  if (probe_rc != SQLITE_OK) return sqlite().Error(probe_rc, "cannot read the file as a database");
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
  if (!read_only()) {
    // Persistent in the file; a read-only connection uses whatever mode the writer set.
    TRAJLIB_ASSIGN_OR_RETURN(Query query, session().Prepare("PRAGMA journal_mode=WAL"));
    TRAJLIB_ASSIGN_OR_RETURN(const bool row, query.Step("PRAGMA journal_mode=WAL"));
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
    if (read_only()) {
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
  TRAJLIB_ASSIGN_OR_RETURN(Query query, session().Prepare("PRAGMA quick_check(10)"));
  std::string problems;
  while (true) {
    TRAJLIB_ASSIGN_OR_RETURN(const bool row, query.Step("PRAGMA quick_check"));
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
      const int rc = sqlite3_exec(sqlite().db(), kMigrations[v].sql, nullptr, nullptr, nullptr);
      if (rc != SQLITE_OK) {
        return sqlite().Error(rc, "migrating schema version " + std::to_string(v) + " to " +
                                      std::to_string(v + 1) + " (" + kMigrations[v].description +
                                      ")");
      }
    }
    const std::string set_version = "PRAGMA user_version = " + std::to_string(kSqliteSchemaVersion);
    const int rc = sqlite3_exec(sqlite().db(), set_version.c_str(), nullptr, nullptr, nullptr);
    if (rc != SQLITE_OK) return sqlite().Error(rc, set_version);
    return Status::Ok();
  });
}

}  // namespace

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
