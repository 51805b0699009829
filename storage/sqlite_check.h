// Backup and verification of a SQLite store file, each on a connection of its own: internal to
// trajlib_storage (SqliteStore::Backup and Verify, store.h, call these).
#pragma once

#include <string>

#include "idl/status.h"
#include "records.pb.h"

namespace trajlib::storage {

/// Store::Backup of the store file `store_path`: `VACUUM INTO` a file beside `dest` on a
/// read-only connection of its own (one read transaction: one committed version, while writers
/// on other connections go on under WAL), synced, opened read-only to describe it, then linked
/// (or with `replace` renamed) onto `dest`. Errors as Store::Backup.
StatusOr<records::BackupReport> BackupSqliteFile(const std::string& store_path,
                                                 const std::string& dest, bool replace);

/// Store::Verify of the store file `store_path`, on a read-only connection of its own inside one
/// read transaction. Errors as Store::Verify.
StatusOr<records::VerifyReport> VerifySqliteFile(const std::string& store_path);

}  // namespace trajlib::storage
