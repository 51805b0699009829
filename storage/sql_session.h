// The two things the store's SQL needs from a database (SQLite, PostgreSQL): one execution of a
// prepared statement, and a connection's transactions. SqlStore (sql_store.h) is written against
// these alone. Internal to trajlib_storage.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>

#include "idl/status.h"
#include "storage/store.h"

namespace trajlib::storage {

/// One execution of a prepared statement. Parameters are bound by position, 1-based, written
/// `?N` in the statement's text (each backend's Prepare reads them so). Integers are 64-bit,
/// texts UTF-8, blobs bytes. A bind that fails is kept and returned by the next Step, so call
/// sites bind without checks. Columns are read, 0-based, while the last Step returned a row;
/// what Text and Blob return stays valid until the next Step or the end of the cursor.
class SqlCursor {
 public:
  SqlCursor() = default;
  SqlCursor(const SqlCursor&) = delete;
  SqlCursor& operator=(const SqlCursor&) = delete;
  virtual ~SqlCursor() = default;

  virtual void Bind(int index, int64_t value) = 0;
  virtual void BindDouble(int index, double value) = 0;
  virtual void BindText(int index, std::string_view text) = 0;
  /// Not copied: `blob` must stay alive until the last Step.
  virtual void BindBlob(int index, std::string_view blob) = 0;

  /// Runs the statement at the first call; true while there is a row to read. An error names
  /// the store and `what`.
  virtual StatusOr<bool> Step(std::string_view what) = 0;

  virtual int64_t Int(int column) const = 0;
  virtual double Double(int column) const = 0;
  virtual std::string_view Text(int column) const = 0;
  virtual std::string_view Blob(int column) const = 0;
};

/// A cursor as the store's code uses it: a movable value whose binds chain.
class Query {
 public:
  explicit Query(std::unique_ptr<SqlCursor> cursor) : cursor_(std::move(cursor)) {}

  Query& Bind(int index, int64_t value) {
    cursor_->Bind(index, value);
    return *this;
  }
  Query& BindDouble(int index, double value) {
    cursor_->BindDouble(index, value);
    return *this;
  }
  Query& BindText(int index, std::string_view text) {
    cursor_->BindText(index, text);
    return *this;
  }
  Query& BindBlob(int index, std::string_view blob) {
    cursor_->BindBlob(index, blob);
    return *this;
  }
  StatusOr<bool> Step(std::string_view what) { return cursor_->Step(what); }
  int64_t Int(int column) const { return cursor_->Int(column); }
  double Double(int column) const { return cursor_->Double(column); }
  std::string_view Text(int column) const { return cursor_->Text(column); }
  std::string_view Blob(int column) const { return cursor_->Blob(column); }

 private:
  std::unique_ptr<SqlCursor> cursor_;
};

/// One schema migration of a backend: `sql` takes the schema from version i (its index in the
/// backend's list) to i + 1. Steps are only ever appended: stores in the field were made by the
/// released ones.
struct Migration {
  const char* description;
  const char* sql;
};

/// One connection to a store's database. Not thread-safe: SqlStore serialises its calls.
class SqlSession {
 public:
  SqlSession() = default;
  SqlSession(const SqlSession&) = delete;
  SqlSession& operator=(const SqlSession&) = delete;
  virtual ~SqlSession() = default;

  /// A use of `sql`, prepared once per connection and kept (keyed by the pointer: pass the
  /// same constant each time). Only one use of a statement may be live at a time.
  virtual StatusOr<Query> Prepare(const char* sql) = 0;

  /// Begins a transaction. A read transaction sees one committed version of the store
  /// throughout; a write transaction holds the store's one write lock from its start, so
  /// writers on any connection never interleave (what it reads is the newest version).
  /// kUnavailable when the lock is not had within the backend's timeout.
  virtual Status Begin(bool write) = 0;
  /// Begins a write transaction that does not take the store's write lock: it locks the rows
  /// it updates alone, and its statements read the newest committed rows each (a work claim,
  /// Store::ClaimWork). The default is Begin(true), the write lock (SQLite: one writer anyway).
  virtual Status BeginRowLocking() { return Begin(true); }
  /// Whether a SELECT may end with FOR UPDATE SKIP LOCKED (PostgreSQL): a row another
  /// transaction has locked is then passed over instead of waited for.
  virtual bool SkipsLockedRows() const { return false; }
  virtual Status Commit() = 0;
  /// Rolls back the open transaction, if one is open. Errors are dropped: the caller already
  /// has the first one to report.
  virtual void RollbackQuietly() = 0;
  /// Whether a transaction is open. SQLite rolls one back by itself after some errors (a full
  /// disk); then its later calls must not run on their own.
  virtual bool TransactionOpen() const = 0;

  /// Tells watchers of the store (Store::Watch) that `change` is part of the open write
  /// transaction: they hear of it when, and only if, it commits. The default does nothing (a
  /// backend nobody watches).
  virtual Status Notify(const StoreChange& change) {
    (void)change;
    return Status::Ok();
  }

  /// What the store is, for messages: "sqlite:PATH", "postgresql://HOST/DB" (no password).
  virtual std::string Describe() const = 0;
};

}  // namespace trajlib::storage
