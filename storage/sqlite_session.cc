// SqlSession on a SQLite connection (see sqlite_session.h).
#include "storage/sqlite_session.h"

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <string_view>
#include <utility>

namespace trajlib::storage {
namespace {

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

}  // namespace

Status SqliteError(sqlite3* db, int rc, const std::string& describe, std::string_view what) {
  // errmsg describes the connection's last failure, which is rc unless rc came from a bind.
  const char* message =
      sqlite3_extended_errcode(db) == rc ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  // A full disk (or a file-size or quota limit) reaches SQLite as SQLITE_FULL, or as an
  // SQLITE_IOERR of a write that failed with ENOSPC: say what it is, not "disk I/O error".
  const int sys = sqlite3_system_errno(db);
  const bool no_space = sys == ENOSPC || sys == EFBIG || sys == EDQUOT;
  if ((rc & 0xff) == SQLITE_FULL || ((rc & 0xff) == SQLITE_IOERR && no_space)) {
    return Status::ResourceExhausted(describe + ": " + std::string(what) +
                                     ": the store's disk is full (" +
                                     (no_space ? std::strerror(sys) : message) + ")");
  }
  return Status(CodeOf(rc), describe + ": " + std::string(what) + ": " + message);
}

namespace {

// One use of a cached prepared statement. Resets it when destroyed, so that a SELECT that was
// not stepped to its end does not keep a read snapshot open between calls.
class SqliteCursor final : public SqlCursor {
 public:
  SqliteCursor(sqlite3* db, sqlite3_stmt* stmt, const std::string* describe)
      : db_(db), stmt_(stmt), describe_(describe) {}
  ~SqliteCursor() override {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }

  void Bind(int index, int64_t value) override { Keep(sqlite3_bind_int64(stmt_, index, value)); }
  void BindDouble(int index, double value) override {
    Keep(sqlite3_bind_double(stmt_, index, value));
  }
  void BindText(int index, std::string_view text) override {
    // An empty view may have no data: bound as such it would be NULL, not ''.
    Keep(sqlite3_bind_text64(stmt_, index, text.data() != nullptr ? text.data() : "", text.size(),
                             SQLITE_TRANSIENT, SQLITE_UTF8));
  }
  void BindBlob(int index, std::string_view blob) override {
    Keep(sqlite3_bind_blob64(stmt_, index, blob.data(), blob.size(), SQLITE_STATIC));
  }

  StatusOr<bool> Step(std::string_view what) override {
    const int rc = bind_rc_ != SQLITE_OK ? bind_rc_ : sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    return SqliteError(db_, rc, *describe_, what);
  }

  int64_t Int(int column) const override { return sqlite3_column_int64(stmt_, column); }
  double Double(int column) const override { return sqlite3_column_double(stmt_, column); }
  std::string_view Text(int column) const override {
    const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, column));
    const int n = sqlite3_column_bytes(stmt_, column);
    return p == nullptr ? std::string_view() : std::string_view(p, static_cast<size_t>(n));
  }
  std::string_view Blob(int column) const override {
    const auto* p = static_cast<const char*>(sqlite3_column_blob(stmt_, column));
    const int n = sqlite3_column_bytes(stmt_, column);
    return p == nullptr ? std::string_view() : std::string_view(p, static_cast<size_t>(n));
  }

 private:
  void Keep(int rc) {
    if (bind_rc_ == SQLITE_OK) bind_rc_ = rc;
  }

  sqlite3* db_;
  sqlite3_stmt* stmt_;
  const std::string* describe_;
  int bind_rc_ = SQLITE_OK;
};

}  // namespace

SqliteSession::SqliteSession(const std::string& path, DbPtr db)
    : describe_("sqlite:" + path), db_(std::move(db)) {}

StatusOr<Query> SqliteSession::Prepare(const char* sql) {
  auto it = statements_.find(sql);
  if (it == statements_.end()) {
    sqlite3_stmt* raw = nullptr;
    const int rc = sqlite3_prepare_v3(db_.get(), sql, -1, SQLITE_PREPARE_PERSISTENT, &raw, nullptr);
    StmtPtr stmt(raw);
    if (rc != SQLITE_OK) return Error(rc, std::string("preparing \"") + sql + "\"");
    it = statements_.emplace(sql, std::move(stmt)).first;
  }
  // Two live uses of one statement would reset each other.
  if (sqlite3_stmt_busy(it->second.get())) {
    return Status::Internal(describe_ + ": statement in use twice: " + sql);
  }
  return Query(std::make_unique<SqliteCursor>(db_.get(), it->second.get(), &describe_));
}

Status SqliteSession::Begin(bool write) { return Run(write ? "BEGIN IMMEDIATE" : "BEGIN"); }

Status SqliteSession::Commit() { return Run("COMMIT"); }

void SqliteSession::RollbackQuietly() {
  // SQLite already rolled back on some errors (SQLITE_FULL, SQLITE_IOERR); then there is nothing
  // left to do.
  if (TransactionOpen()) (void)Run("ROLLBACK");
}

bool SqliteSession::TransactionOpen() const { return sqlite3_get_autocommit(db_.get()) == 0; }

Status SqliteSession::Error(int rc, std::string_view what) const {
  return SqliteError(db_.get(), rc, describe_, what);
}

Status SqliteSession::Run(const char* sql) {
  const int rc = sqlite3_exec(db_.get(), sql, nullptr, nullptr, nullptr);
  return rc == SQLITE_OK ? Status::Ok() : Error(rc, sql);
}

}  // namespace trajlib::storage
