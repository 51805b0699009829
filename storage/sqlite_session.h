// SqlSession on a SQLite connection: the store's (sqlite_store.cc) and the read-only one its
// verification reads on (sqlite_check.cc). Internal to trajlib_storage.
#pragma once

#include <sqlite3.h>

#include <string>
#include <string_view>
#include <unordered_map>

#include "storage/sql_session.h"
#include "storage/sqlite_handles.h"

namespace trajlib::storage {

/// The store's error for SQLite's `rc` on `db`, naming `describe` and `what`: a full disk is
/// kResourceExhausted saying so, a held lock kUnavailable, damage kDataLoss, the rest kIo or
/// kInternal.
Status SqliteError(sqlite3* db, int rc, const std::string& describe, std::string_view what);

/// The connection, opened with SQLITE_OPEN_NOMUTEX: SqlStore serialises the calls, which also
/// keeps sqlite3_errmsg meaningful (it is per connection). Other connections (other Store
/// objects, other processes) coordinate through SQLite's file locks and the WAL.
class SqliteSession final : public SqlSession {
 public:
  SqliteSession(const std::string& path, DbPtr db);

  StatusOr<Query> Prepare(const char* sql) override;
  /// A write transaction is BEGIN IMMEDIATE: it takes the write lock before the first read, so
  /// two writers never both read a version and then fail to upgrade their snapshot.
  Status Begin(bool write) override;
  Status Commit() override;
  void RollbackQuietly() override;
  bool TransactionOpen() const override;
  std::string Describe() const override { return describe_; }

  sqlite3* db() const { return db_.get(); }
  Status Error(int rc, std::string_view what) const;
  /// Runs `sql` (several statements, no parameters): schema steps and transaction control.
  Status Run(const char* sql);

 private:
  const std::string describe_;
  DbPtr db_;
  // Declared after db_ so the statements are finalised before the connection closes.
  std::unordered_map<const char*, StmtPtr> statements_;
};

}  // namespace trajlib::storage
