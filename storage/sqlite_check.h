// Backup and verification of a SQLite store file, each on a connection of its own: internal to
// trajlib_storage (SqliteStore::Backup and Verify, store.h, call these).
#pragma once

#include <functional>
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

/// Writes the copy of a backup to the file `partial` (which does not exist yet) and sets
/// `taken_unix_ms` of `report`: the one step in which backups of the two backends differ.
using BackupWriter =
    std::function<Status(const std::string& partial, records::BackupReport* report)>;

/// Store::Backup's checks and steps around `write`, for a copy that is a SQLite store file:
/// `dest` absolute, in a folder that exists, not a folder, not existing unless `replace`, and
/// (when `sqlite_store_path` is not empty) not that store's file or one of its companions;
/// the copy written beside it by `write`, synced, opened read-only to describe it, then linked
/// (or with `replace` renamed) onto `dest`, and the folder synced. A failed backup leaves no
/// file and replaces none. Errors as Store::Backup.
StatusOr<records::BackupReport> WriteSqliteBackup(const std::string& dest, bool replace,
                                                  const std::string& sqlite_store_path,
                                                  const BackupWriter& write);

/// Store::Verify of the store file `store_path`, on a read-only connection of its own inside one
/// read transaction. Errors as Store::Verify.
StatusOr<records::VerifyReport> VerifySqliteFile(const std::string& store_path);

}  // namespace trajlib::storage
