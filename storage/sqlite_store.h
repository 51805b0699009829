// The SQLite implementation of Store: one database file, WAL, durable acknowledged mutations.
#pragma once

#include <memory>
#include <string>

#include "storage/store.h"

namespace trajlib::storage {

struct SqliteOptions {
  /// Create the file (and its parent directory) when it does not exist.
  bool create_if_missing = true;
  /// Open read-only (the CLI inspecting a store a server is writing). Mutations then fail with
  /// kFailedPrecondition.
  bool read_only = false;
  /// How long a call waits for another process's write lock before failing with kUnavailable.
  int busy_timeout_ms = 5000;
};

/// Opens (and creates or migrates) the SQLite store at `path`.
///
/// The database is in WAL mode so that readers in other processes never block the writer nor
/// see half a transaction; `synchronous=FULL`, so a mutation that returned ok survives a power
/// loss. The schema version is kept in `PRAGMA user_version`; opening an older file migrates
/// it in one transaction, opening a newer one fails with kFailedPrecondition. Each trajectory
/// is one row holding its records::Trajectory bytes and a checksum of them; so is each batch of
/// observations (records::ObservationBatch, one per RecordFeedback). Each terrain is one row
/// holding its records::Terrain bytes and, so that listing never reads the heights, its
/// records::TerrainSummary bytes, each with a checksum. Each journaled answer is one row keyed by
/// (client, request) holding its records::MutationAnswer bytes and a checksum.
///
/// Errors: kIo when the file cannot be opened or is not a database, kFailedPrecondition for a
/// schema from a newer trajlib, kDataLoss when `PRAGMA quick_check` finds damage.
StatusOr<std::unique_ptr<Store>> OpenSqliteStore(const std::string& path,
                                                 const SqliteOptions& options = {});

/// The schema version this build writes.
/// 1: libraries and trajectories; 2: observations (model update); 3: terrains; 4: the request
/// journal (Store::Journaled).
inline constexpr int kSqliteSchemaVersion = 6;

}  // namespace trajlib::storage
