// Owning handles of SQLite connections and statements; shared by the store (sqlite_store.cc)
// and its backup and verification (sqlite_check.cc).
// Internal to trajlib_storage.
#pragma once

#include <sqlite3.h>

#include <memory>

namespace trajlib::storage {

/// Closes the connection (sqlite3_close_v2) when it goes out of scope.
struct DbCloser {
  void operator()(sqlite3* db) const { sqlite3_close_v2(db); }
};
using DbPtr = std::unique_ptr<sqlite3, DbCloser>;

/// Finalizes the statement when it goes out of scope.
struct StmtFinalizer {
  void operator()(sqlite3_stmt* stmt) const { sqlite3_finalize(stmt); }
};
using StmtPtr = std::unique_ptr<sqlite3_stmt, StmtFinalizer>;

}  // namespace trajlib::storage
