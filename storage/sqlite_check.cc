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
#include "storage/clock.h"
#include "storage/sql_verify.h"
#include "storage/sqlite_handles.h"
#include "storage/sqlite_session.h"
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

StatusOr<records::BackupReport> WriteSqliteBackup(const std::string& dest, bool replace,
                                                  const std::string& sqlite_store_path,
                                                  const BackupWriter& write) {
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
  if (!sqlite_store_path.empty()) {
    TRAJLIB_RETURN_IF_ERROR(CheckNotTheStore(sqlite_store_path, target));
  }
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
  TRAJLIB_RETURN_IF_ERROR(write(partial, &report));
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

StatusOr<records::BackupReport> BackupSqliteFile(const std::string& store_path,
                                                 const std::string& dest, bool replace) {
  return WriteSqliteBackup(
      dest, replace, store_path,
      [&](const std::string& partial, records::BackupReport* report) -> Status {
        TRAJLIB_ASSIGN_OR_RETURN(DbPtr db, OpenReader(store_path));
        TRAJLIB_ASSIGN_OR_RETURN(StmtPtr vacuum, Prepare(db.get(), "VACUUM INTO ?1", "backup"));
        sqlite3_bind_text(vacuum.get(), 1, partial.c_str(), -1, SQLITE_TRANSIENT);
        report->set_taken_unix_ms(NowUnixMs());
        const int rc = sqlite3_step(vacuum.get());
        if (rc != SQLITE_DONE) {
          return SqliteError(db.get(), rc, "cannot write backup '" + dest + "'");
        }
        return Status::Ok();
      });
}

StatusOr<records::VerifyReport> VerifySqliteFile(const std::string& store_path) {
  TRAJLIB_ASSIGN_OR_RETURN(DbPtr db, OpenReader(store_path));
  SqliteSession session(store_path, std::move(db));
  records::VerifyReport report;
  report.set_store(session.Describe());
  // One read transaction: every table as of one committed version.
  TRAJLIB_RETURN_IF_ERROR(session.Begin(false));
  // BEGIN is deferred: the snapshot is taken by the first read.
  if (const Status read = session.Run("SELECT count(*) FROM sqlite_master"); !read.ok()) {
    return Status(read.code(),
                  report.store() + ": cannot read the file as a database: " + read.message());
  }
  // The database's own check first; then every record.
  StatusOr<Query> check = session.Prepare("PRAGMA quick_check(100)");
  if (!check.ok()) {
    records::StoreDamage* d = report.add_damage();
    d->set_kind("database");
    d->set_message(check.status().message());
  } else {
    while (true) {
      StatusOr<bool> row = check->Step("PRAGMA quick_check");
      if (!row.ok()) {
        records::StoreDamage* d = report.add_damage();
        d->set_kind("database");
        d->set_message(row.status().message());
        break;
      }
      if (!*row) break;
      if (check->Text(0) != "ok") {
        records::StoreDamage* d = report.add_damage();
        d->set_kind("database");
        d->set_message("PRAGMA quick_check: " + std::string(check->Text(0)));
      }
    }
  }
  VerifyRecords(session, &report);
  session.RollbackQuietly();  // read only: nothing to commit
  return report;
}

}  // namespace trajlib::storage
