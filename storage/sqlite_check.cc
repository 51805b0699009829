// Backup (VACUUM INTO on a connection of its own) and verification of every record of a SQLite
// store file.
#include "storage/sqlite_check.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>

#include "storage/checksum.h"
#include "storage/sqlite_handles.h"
#include "storage/sqlite_store.h"
#include "storage/store.h"

namespace trajlib::storage {
namespace {

namespace fs = std::filesystem;

StatusCode CodeOf(int rc) {
  switch (rc & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return StatusCode::kUnavailable;
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
      return StatusCode::kDataLoss;
    case SQLITE_NOMEM:
    case SQLITE_TOOBIG:
      return StatusCode::kResourceExhausted;
    default:
      return StatusCode::kIo;
  }
}

Status SqliteError(sqlite3* db, int rc, const std::string& what) {
  const char* message =
      db != nullptr && sqlite3_extended_errcode(db) == rc ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  return Status(CodeOf(rc), what + ": " + message);
}

// A read-only connection of its own on the store file: it never writes the file, and under WAL
// its read transaction neither waits for nor holds up the server's writes.
StatusOr<DbPtr> OpenReader(const std::string& store_path) {
  sqlite3* raw = nullptr;
  const int rc = sqlite3_open_v2(store_path.c_str(), &raw,
                                 SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX, nullptr);
  DbPtr db(raw);
  if (rc != SQLITE_OK) {
    return SqliteError(db.get(), rc, "sqlite:" + store_path + ": cannot open for reading");
  }
  sqlite3_extended_result_codes(db.get(), 1);
  sqlite3_busy_timeout(db.get(), 5000);
  return db;
}

StatusOr<StmtPtr> Prepare(sqlite3* db, const char* sql, const std::string& context) {
  sqlite3_stmt* raw = nullptr;
  const int rc = sqlite3_prepare_v2(db, sql, -1, &raw, nullptr);
  StmtPtr stmt(raw);
  if (rc != SQLITE_OK) return SqliteError(db, rc, context + ": preparing \"" + sql + "\"");
  return stmt;
}

std::string_view Blob(sqlite3_stmt* stmt, int column) {
  const auto* p = static_cast<const char*>(sqlite3_column_blob(stmt, column));
  const int n = sqlite3_column_bytes(stmt, column);
  return p == nullptr ? std::string_view() : std::string_view(p, static_cast<size_t>(n));
}

std::string Text(sqlite3_stmt* stmt, int column) {
  const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt, column));
  return p == nullptr ? std::string()
                      : std::string(p, static_cast<size_t>(sqlite3_column_bytes(stmt, column)));
}

// Removes a file when destroyed unless released: the half-written copy of a failed backup.
struct RemoveUnlessReleased {
  std::string path;
  bool released = false;
  ~RemoveUnlessReleased() {
    if (released) return;
    std::error_code ec;
    fs::remove(path, ec);
  }
};

Status SyncPath(const std::string& path, bool directory) {
  const int fd = ::open(path.c_str(), (directory ? O_DIRECTORY : 0) | O_RDONLY | O_CLOEXEC);
  if (fd < 0) return Status::Io("cannot open '" + path + "' to sync it: " + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) return Status::Io("cannot sync '" + path + "': " + std::strerror(err));
  return Status::Ok();
}

// The store file and the files SQLite keeps beside it: a backup must replace none of them.
Status CheckNotTheStore(const std::string& store_path, const fs::path& dest) {
  std::error_code ec;
  const fs::path store = fs::weakly_canonical(store_path, ec);
  if (ec) return Status::Io("sqlite:" + store_path + ": " + ec.message());
  const fs::path target = fs::weakly_canonical(dest, ec);
  if (ec) return Status::Io("backup path '" + dest.string() + "': " + ec.message());
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) {
    if (target == fs::path(store.string() + suffix)) {
      return Status::InvalidArgument("backup path '" + dest.string() + "' is the store's own " +
                                     (*suffix == '\0' ? "file" : "companion file"));
    }
  }
  return Status::Ok();
}

// What a backup's copy holds, opened read-only as a store.
Status Describe(const std::string& copy, records::BackupReport* report) {
  SqliteOptions options;
  options.create_if_missing = false;
  options.read_only = true;
  TRAJLIB_ASSIGN_OR_RETURN(std::unique_ptr<Store> store, OpenSqliteStore(copy, options));
  TRAJLIB_ASSIGN_OR_RETURN(std::vector<records::LibrarySummary> libraries, store->ListLibraries());
  for (records::LibrarySummary& summary : libraries) {
    summary.mutable_library()->clear_environment();
    *report->add_libraries() = std::move(summary);
  }
  TRAJLIB_ASSIGN_OR_RETURN(const std::vector<records::TerrainSummary> terrains,
                           store->ListTerrains());
  report->set_terrains(terrains.size());
  // The copy opened read-only without migrating, so its schema is this build's.
  report->set_schema_version(kSqliteSchemaVersion);
  return Status::Ok();
}

}  // namespace

StatusOr<records::BackupReport> BackupSqliteFile(const std::string& store_path,
                                                 const std::string& dest, bool replace) {
  const auto started = std::chrono::steady_clock::now();
  const fs::path target(dest);
  if (dest.empty() || !target.is_absolute()) {
    return Status::InvalidArgument("backup path '" + dest +
                                   "' is not absolute (the copy is written on the server's host)");
  }
  if (!target.has_filename()) {
    return Status::InvalidArgument("backup path '" + dest + "' names a folder, not a file");
  }
  std::error_code ec;
  const fs::path folder = target.parent_path();
  if (!fs::is_directory(folder, ec)) {
    return Status::Io("cannot write backup '" + dest + "': folder '" + folder.string() +
                      "' does not exist");
  }
  TRAJLIB_RETURN_IF_ERROR(CheckNotTheStore(store_path, target));
  const fs::file_status existing = fs::symlink_status(target, ec);
  if (fs::exists(existing)) {
    if (fs::is_directory(existing)) {
      return Status::InvalidArgument("backup path '" + dest + "' is a folder");
    }
    if (!replace) return Status::AlreadyExists("backup file '" + dest + "' exists already");
  }

  // A name of its own per call: two backups to one path at once do not write one file.
  static std::atomic<uint64_t> counter{0};
  const std::string partial =
      dest + ".partial-" + std::to_string(::getpid()) + "-" + std::to_string(counter.fetch_add(1));
  RemoveUnlessReleased cleanup{partial};
  records::BackupReport report;
  {
    TRAJLIB_ASSIGN_OR_RETURN(DbPtr db, OpenReader(store_path));
    TRAJLIB_ASSIGN_OR_RETURN(StmtPtr vacuum, Prepare(db.get(), "VACUUM INTO ?1", "backup"));
    sqlite3_bind_text(vacuum.get(), 1, partial.c_str(), -1, SQLITE_TRANSIENT);
    report.set_taken_unix_ms(NowUnixMs());
    const int rc = sqlite3_step(vacuum.get());
    if (rc != SQLITE_DONE) {
      return SqliteError(db.get(), rc, "cannot write backup '" + dest + "'");
    }
  }
  TRAJLIB_RETURN_IF_ERROR(SyncPath(partial, false));
  TRAJLIB_RETURN_IF_ERROR(Describe(partial, &report));
  if (replace) {
    if (::rename(partial.c_str(), dest.c_str()) != 0) {
      return Status::Io("cannot rename the backup onto '" + dest + "': " + std::strerror(errno));
    }
  } else {
    // link(2) refuses an existing name atomically: a file that appeared meanwhile is kept.
    if (::link(partial.c_str(), dest.c_str()) != 0) {
      if (errno == EEXIST)
        return Status::AlreadyExists("backup file '" + dest + "' exists already");
      return Status::Io("cannot link the backup to '" + dest + "': " + std::strerror(errno));
    }
    ::unlink(partial.c_str());
  }
  cleanup.released = true;
  TRAJLIB_RETURN_IF_ERROR(SyncPath(folder.string(), true));
  report.set_path(dest);
  const uintmax_t bytes = fs::file_size(target, ec);
  if (!ec) report.set_bytes(bytes);
  report.set_seconds(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
  return report;
}

namespace {

// One pass over every record, inside one read transaction of `db`.
class Verifier {
 public:
  Verifier(sqlite3* db, records::VerifyReport* report) : db_(db), report_(report) {}

  void Run() {
    QuickCheck();
    Libraries();
    Trajectories();
    Observations();
    Terrains();
    Answers();
    TransferBases();
  }

 private:
  records::StoreDamage* Damage(const char* kind, std::string message) {
    records::StoreDamage* d = report_->add_damage();
    d->set_kind(kind);
    d->set_message(std::move(message));
    return d;
  }

  // Steps `sql` and calls `row` per row; a table that cannot be read (a damaged page) is damage
  // of the database, and the check goes on with the next table.
  template <typename Row>
  void ForEachRow(const char* sql, const char* table, Row&& row) {
    auto stmt = Prepare(db_, sql, std::string("reading ") + table);
    if (!stmt.ok()) {
      Damage("database", stmt.status().message());
      return;
    }
    while (true) {
      const int rc = sqlite3_step(stmt->get());
      if (rc == SQLITE_DONE) return;
      if (rc != SQLITE_ROW) {
        Damage("database", SqliteError(db_, rc, std::string("reading table ") + table).message());
        return;
      }
      row(stmt->get());
    }
  }

  void QuickCheck() {
    ForEachRow("PRAGMA quick_check(100)", "quick_check", [&](sqlite3_stmt* s) {
      const std::string line = Text(s, 0);
      if (line != "ok") Damage("database", "PRAGMA quick_check: " + line);
    });
  }

  void Libraries() {
    ForEachRow("SELECT name, checksum, record FROM libraries ORDER BY name", "libraries",
               [&](sqlite3_stmt* s) {
                 report_->set_libraries(report_->libraries() + 1);
                 const std::string name = Text(s, 0);
                 const std::string context = "library '" + name + "'";
                 const std::string_view blob = Blob(s, 2);
                 std::string error;
                 records::Library library;
                 if (Checksum(blob) != sqlite3_column_int64(s, 1)) {
                   error = context + ": library record checksum mismatch";
                 } else if (!library.ParseFromArray(blob.data(), static_cast<int>(blob.size())) ||
                            library.name() != name) {
                   error = context + ": library record does not parse";
                 }
                 if (!error.empty()) {
                   Damage("library", std::move(error))->set_library(name);
                   return;
                 }
                 libraries_.emplace(name, std::move(library));
               });
  }

  void Trajectories() {
    ForEachRow(
        "SELECT library, id, pairs, checksum, record FROM trajectories ORDER BY library, id",
        "trajectories", [&](sqlite3_stmt* s) {
          report_->set_trajectories(report_->trajectories() + 1);
          const std::string library = Text(s, 0);
          const auto id = static_cast<uint64_t>(sqlite3_column_int64(s, 1));
          const std::string context = "library '" + library + "' trajectory " + std::to_string(id);
          const std::string_view blob = Blob(s, 4);
          std::string error;
          records::Trajectory t;
          if (Checksum(blob) != sqlite3_column_int64(s, 3)) {
            error = context + ": checksum mismatch";
          } else if (!t.ParseFromArray(blob.data(), static_cast<int>(blob.size())) ||
                     t.id() != id) {
            error = context + ": does not parse";
          } else if (const auto it = libraries_.find(library); it != libraries_.end()) {
            const Status valid =
                ValidateTrajectory(t, it->second.state_dim(), it->second.action_dim());
            const uint64_t segments = t.state_dim() == 0 ? 0 : t.states_size() / t.state_dim();
            if (!valid.ok()) {
              error = context + ": stored record is invalid: " + valid.message();
            } else if (static_cast<int64_t>(segments) != sqlite3_column_int64(s, 2)) {
              error = context + ": holds " + std::to_string(segments) + " pairs, its row says " +
                      std::to_string(sqlite3_column_int64(s, 2));
            }
          }
          if (!error.empty()) {
            records::StoreDamage* d = Damage("trajectory", std::move(error));
            d->set_library(library);
            d->set_trajectory(id);
          }
        });
  }

  void Observations() {
    ForEachRow(
        "SELECT library, id, count, checksum, record FROM observations ORDER BY library, id",
        "observations", [&](sqlite3_stmt* s) {
          report_->set_observation_batches(report_->observation_batches() + 1);
          const std::string library = Text(s, 0);
          const auto id = static_cast<uint64_t>(sqlite3_column_int64(s, 1));
          const std::string context =
              "library '" + library + "' observation batch " + std::to_string(id);
          const std::string_view blob = Blob(s, 4);
          std::string error;
          records::ObservationBatch batch;
          if (Checksum(blob) != sqlite3_column_int64(s, 3)) {
            error = context + ": checksum mismatch";
          } else if (!batch.ParseFromArray(blob.data(), static_cast<int>(blob.size())) ||
                     batch.width() == 0 || batch.values_size() % batch.width() != 0 ||
                     static_cast<int64_t>(batch.values_size() / batch.width()) !=
                         sqlite3_column_int64(s, 2)) {
            error = context + ": does not parse";
          } else if (const auto it = libraries_.find(library);
                     it != libraries_.end() && ObservationWidth(it->second) != batch.width()) {
            error = context + ": observations of " + std::to_string(batch.width()) +
                    " numbers, the library's have " + std::to_string(ObservationWidth(it->second));
          }
          if (!error.empty()) {
            records::StoreDamage* d = Damage("observations", std::move(error));
            d->set_library(library);
            d->set_trajectory(id);
          }
        });
  }

  void Terrains() {
    ForEachRow(
        "SELECT name, checksum, summary_checksum, summary, record FROM terrains ORDER BY name",
        "terrains", [&](sqlite3_stmt* s) {
          report_->set_terrains(report_->terrains() + 1);
          const std::string name = Text(s, 0);
          const std::string context = "terrain '" + name + "'";
          const std::string_view summary = Blob(s, 3);
          const std::string_view blob = Blob(s, 4);
          std::string error;
          records::TerrainSummary parsed_summary;
          records::Terrain terrain;
          if (Checksum(summary) != sqlite3_column_int64(s, 2)) {
            error = context + ": summary checksum mismatch";
          } else if (!parsed_summary.ParseFromArray(summary.data(),
                                                    static_cast<int>(summary.size())) ||
                     parsed_summary.name() != name) {
            error = context + ": summary does not parse";
          } else if (Checksum(blob) != sqlite3_column_int64(s, 1)) {
            error = context + ": checksum mismatch";
          } else if (!terrain.ParseFromArray(blob.data(), static_cast<int>(blob.size())) ||
                     terrain.name() != name) {
            error = context + ": does not parse";
          } else if (const Status valid = ValidateTerrain(terrain); !valid.ok()) {
            error = context + ": stored record is invalid: " + valid.message();
          }
          if (!error.empty()) Damage("terrain", std::move(error))->set_name(name);
        });
  }

  void Answers() {
    ForEachRow(
        "SELECT client, request, checksum, record FROM answers", "answers", [&](sqlite3_stmt* s) {
          report_->set_answers(report_->answers() + 1);
          const std::string_view blob = Blob(s, 3);
          records::MutationAnswer answer;
          if (Checksum(blob) != sqlite3_column_int64(s, 2) ||
              !answer.ParseFromArray(blob.data(), static_cast<int>(blob.size()))) {
            Damage("answer", "the recorded answer to request " +
                                 std::to_string(static_cast<uint64_t>(sqlite3_column_int64(s, 1))) +
                                 " of client " +
                                 std::to_string(static_cast<uint64_t>(sqlite3_column_int64(s, 0))) +
                                 " is damaged");
          }
        });
  }

  void TransferBases() {
    ForEachRow("SELECT name, checksum, record FROM transfer_bases ORDER BY name", "transfer_bases",
               [&](sqlite3_stmt* s) {
                 report_->set_transfer_bases(report_->transfer_bases() + 1);
                 const std::string name = Text(s, 0);
                 const std::string context = "transfer basis '" + name + "'";
                 const std::string_view blob = Blob(s, 2);
                 std::string error;
                 records::TransferBasis basis;
                 if (Checksum(blob) != sqlite3_column_int64(s, 1)) {
                   error = context + ": checksum mismatch";
                 } else if (!basis.ParseFromArray(blob.data(), static_cast<int>(blob.size())) ||
                            basis.name() != name) {
                   error = context + ": does not parse";
                 } else if (const Status valid = ValidateTransferBasis(basis); !valid.ok()) {
                   error = context + ": stored record is invalid: " + valid.message();
                 }
                 if (!error.empty()) Damage("transfer_basis", std::move(error))->set_name(name);
               });
  }

  sqlite3* db_;
  records::VerifyReport* report_;
  std::map<std::string, records::Library> libraries_;  // the readable ones, by name
};

}  // namespace

StatusOr<records::VerifyReport> VerifySqliteFile(const std::string& store_path) {
  TRAJLIB_ASSIGN_OR_RETURN(DbPtr db, OpenReader(store_path));
  records::VerifyReport report;
  report.set_store("sqlite:" + store_path);
  // One read transaction: every table as of one committed version.
  int rc = sqlite3_exec(db.get(), "BEGIN", nullptr, nullptr, nullptr);
  if (rc == SQLITE_OK) {
    // BEGIN is deferred: the snapshot is taken by the first read.
    rc = sqlite3_exec(db.get(), "SELECT count(*) FROM sqlite_master", nullptr, nullptr, nullptr);
  }
  if (rc != SQLITE_OK) {
    return SqliteError(db.get(), rc, report.store() + ": cannot read the file as a database");
  }
  Verifier(db.get(), &report).Run();
  (void)sqlite3_exec(db.get(), "COMMIT", nullptr, nullptr, nullptr);
  return report;
}

}  // namespace trajlib::storage
