// Owning handles of SQLite connections and statements, and the clock the store stamps records
// with; shared by the store (sqlite_store.cc) and its backup and verification (sqlite_check.cc).
// Internal to trajlib_storage.
#pragma once

#include <sqlite3.h>

#include <chrono>
#include <cstdint>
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

/// Wall-clock time, ms since the Unix epoch.
inline int64_t NowUnixMs() {
  using std::chrono::duration_cast;
  using std::chrono::milliseconds;
  return duration_cast<milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace trajlib::storage
