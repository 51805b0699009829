// The PostgreSQL implementation of Store: the same rows, checksums and journal as SQLite's, in a
// database several servers can share.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "storage/store.h"

namespace trajlib::storage {

struct PostgresOptions {
  /// Open read-only (the CLI inspecting a store): mutations then fail with kFailedPrecondition
  /// and the connection refuses writes (default_transaction_read_only).
  bool read_only = false;
  /// How long a mutation waits for another connection's write lock before failing with
  /// kUnavailable (lock_timeout).
  int lock_timeout_ms = 5000;
};

/// True for a libpq connection URI ("postgresql://..." or "postgres://..."): what
/// `trajlib-server --store` takes for this backend.
bool IsPostgresUrl(std::string_view spec);

/// Opens the store in the PostgreSQL database `url` (a libpq connection URI: for example
/// postgresql:///trajlib?host=/run/postgresql, or postgresql://user@db.lab/trajlib), creating
/// its tables in the connection's current schema, or migrating them, first.
///
/// The schema version is the one row of table `trajlib_schema`; an older schema is migrated in
/// one transaction, a newer one is refused (kFailedPrecondition), and so is a schema that
/// holds other tables but no trajlib_schema (another application's). Mutations hold one
/// transaction-scoped advisory lock of the store (keyed by the schema) for their whole
/// transaction (the SQLite store's one writer), so ids and versions are assigned the same way
/// by any number of connections; reads are REPEATABLE READ snapshots (one committed version). Names
/// sort bytewise (COLLATE "C"), as in SQLite.
///
/// Errors: kInvalidArgument for a spec that is not such a URL, kUnavailable when the server
/// cannot be reached or the URL not parsed (the message is libpq's; messages never show the
/// password), kFailedPrecondition for the schema cases above.
StatusOr<std::unique_ptr<Store>> OpenPostgresStore(const std::string& url,
                                                   const PostgresOptions& options = {});

/// Held by a server for as long as it serves a store alone; released when destroyed.
class ExclusiveHold {
 public:
  virtual ~ExclusiveHold() = default;
};

/// Holds the PostgreSQL store at `url` for one server: a session-level advisory lock (keyed by
/// the schema) on a connection of its own, which PostgreSQL also releases when the process dies
/// (its connection closes). kFailedPrecondition when another process holds it (one server per store
/// until servers reload each other's mutations), kUnavailable when the server cannot be reached.
StatusOr<std::unique_ptr<ExclusiveHold>> HoldPostgresStore(const std::string& url);

/// The schema version this build writes; the same numbering as kSqliteSchemaVersion.
inline constexpr int kPostgresSchemaVersion = 6;

}  // namespace trajlib::storage
