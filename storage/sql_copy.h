// Copying every row of a store from one database to another, in SQL over two SqlSessions: how a
// PostgreSQL store is backed up as a SQLite file. Internal to trajlib_storage.
#pragma once

#include "storage/sql_session.h"

namespace trajlib::storage {

/// Copies every row of the tables SqlStore keeps (sql_store.h) from `from` to `to`, as they
/// are: names, ids, versions, checksums and record bytes (a damaged record stays damaged, and
/// is still found by Verify on the copy). Runs inside the callers' transactions: a read
/// transaction on `from` (one committed version), a write transaction on `to`, whose schema
/// holds the same tables, empty. Errors name the table.
Status CopyRecords(SqlSession& from, SqlSession& to);

}  // namespace trajlib::storage
