// The Store in SQL over any SqlSession (see sql_store.h): one transaction per call, checksummed
// rows.
#include "storage/sql_store.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <unordered_set>
#include <utility>
#include <vector>

#include "idl/segment_id.h"
#include "storage/checksum.h"
#include "storage/clock.h"

namespace trajlib::storage {
namespace {

// Not OR REPLACE: a request recorded already fails the primary key and rolls its transaction
// back.
constexpr char kInsertAnswer[] =
    "INSERT INTO answers (client, request, applied_unix_ms, checksum, record)"
    " VALUES (?1, ?2, ?3, ?4, ?5)";
constexpr char kDeleteOldAnswers[] = "DELETE FROM answers WHERE applied_unix_ms < ?1";
constexpr char kSelectAnswer[] =
    "SELECT checksum, record FROM answers WHERE client = ?1 AND request = ?2";
constexpr char kSelectLibrary[] =
    "SELECT version, checksum, record, next_trajectory_id FROM libraries WHERE name = ?1";
constexpr char kSelectLibraryVersion[] = "SELECT version FROM libraries WHERE name = ?1";
constexpr char kSelectAllLibraries[] =
    "SELECT l.name, l.version, l.checksum, l.record,"
    " (SELECT count(*) FROM trajectories t WHERE t.library = l.name),"
    " (SELECT coalesce(sum(t.pairs), 0) FROM trajectories t WHERE t.library = l.name),"
    " (SELECT coalesce(sum(o.count), 0) FROM observations o WHERE o.library = l.name)"
    " FROM libraries l ORDER BY l.name";
constexpr char kCountTrajectories[] =
    "SELECT count(*), coalesce(sum(pairs), 0) FROM trajectories WHERE library = ?1";
constexpr char kCountObservations[] =
    "SELECT coalesce(sum(count), 0), coalesce(max(id), 0) FROM observations WHERE library = ?1";
constexpr char kSelectObservations[] =
    "SELECT id, checksum, record FROM observations WHERE library = ?1 ORDER BY id";
constexpr char kInsertObservations[] =
    "INSERT INTO observations (library, id, count, checksum, record) VALUES (?1, ?2, ?3, ?4, ?5)";
constexpr char kDeleteObservations[] = "DELETE FROM observations WHERE library = ?1";
constexpr char kInsertLibrary[] =
    "INSERT INTO libraries (name, version, checksum, record, next_trajectory_id)"
    " VALUES (?1, ?2, ?3, ?4, ?5)";
constexpr char kUpdateLibrary[] =
    "UPDATE libraries SET version = ?2, checksum = ?3, record = ?4, next_trajectory_id = ?5"
    " WHERE name = ?1";
constexpr char kDeleteLibrary[] = "DELETE FROM libraries WHERE name = ?1";
constexpr char kDeleteTrajectories[] = "DELETE FROM trajectories WHERE library = ?1";
constexpr char kSelectTrajectories[] =
    "SELECT id, checksum, record FROM trajectories WHERE library = ?1 ORDER BY id";
constexpr char kSelectTrajectory[] =
    "SELECT checksum, record FROM trajectories WHERE library = ?1 AND id = ?2";
constexpr char kInsertTrajectory[] =
    "INSERT INTO trajectories (library, id, pairs, checksum, record) VALUES (?1, ?2, ?3, ?4, ?5)";
constexpr char kUpdateTrajectory[] =
    "UPDATE trajectories SET checksum = ?3, record = ?4 WHERE library = ?1 AND id = ?2";
constexpr char kSelectLibraryRecords[] =
    "SELECT name, checksum, record FROM libraries ORDER BY name";
constexpr char kSelectTerrainExists[] = "SELECT 1 FROM terrains WHERE name = ?1";
// length(record) reads the size from the row header, not the blob.
constexpr char kSelectAllTerrains[] =
    "SELECT name, nx, ny, min_height, max_height, summary_checksum, summary, record_bytes,"
    " length(record) FROM terrains ORDER BY name";
constexpr char kSelectTerrain[] = "SELECT checksum, record FROM terrains WHERE name = ?1";
constexpr char kInsertTerrain[] =
    "INSERT INTO terrains (name, checksum, nx, ny, min_height, max_height, summary_checksum,"
    " summary, record_bytes, record) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)";
constexpr char kUpdateTerrain[] =
    "UPDATE terrains SET checksum = ?2, nx = ?3, ny = ?4, min_height = ?5, max_height = ?6,"
    " summary_checksum = ?7, summary = ?8, record_bytes = ?9, record = ?10 WHERE name = ?1";
constexpr char kDeleteTerrain[] = "DELETE FROM terrains WHERE name = ?1";
constexpr char kSelectBasisVersion[] = "SELECT version FROM transfer_bases WHERE name = ?1";
constexpr char kSelectBasis[] = "SELECT checksum, record FROM transfer_bases WHERE name = ?1";
constexpr char kUpsertBasis[] =
    "INSERT INTO transfer_bases (name, version, checksum, record) VALUES (?1, ?2, ?3, ?4)"
    " ON CONFLICT (name) DO UPDATE SET version = ?2, checksum = ?3, record = ?4";

uint64_t SegmentCount(const records::Trajectory& t) {
  return t.state_dim() == 0 ? 0 : static_cast<uint64_t>(t.states_size()) / t.state_dim();
}

std::string LibraryContext(std::string_view library) {
  return "library '" + std::string(library) + "'";
}

std::string TerrainContext(std::string_view terrain) {
  return "terrain '" + std::string(terrain) + "'";
}

Status ValidateSegmentChanges(const std::vector<SegmentChange>& changes) {
  for (size_t i = 0; i < changes.size(); ++i) {
    const SegmentChange& c = changes[i];
    const std::string context = "change " + std::to_string(i) + " (trajectory " +
                                std::to_string(c.trajectory) + " segment " +
                                std::to_string(c.index) + ")";
    if (!std::isfinite(c.discount) || c.discount < 0) {
      return Status::InvalidArgument(context + ": discount is " + FormatDouble(c.discount) +
                                     "; must be finite and >= 0");
    }
    if (!std::isfinite(c.penalty) || c.penalty < 0) {
      return Status::InvalidArgument(context + ": penalty is " + FormatDouble(c.penalty) +
                                     "; must be finite and >= 0");
    }
  }
  return Status::Ok();
}

std::string BasisContext(std::string_view name) {
  return "transfer basis '" + std::string(name) + "'";
}

}  // namespace

records::TerrainSummary SummarizeTerrain(const records::Terrain& t) {
  records::TerrainSummary summary;
  summary.set_name(t.name());
  summary.set_x0(t.x0());
  summary.set_y0(t.y0());
  summary.set_resolution(t.resolution());
  summary.set_nx(t.nx());
  summary.set_ny(t.ny());
  if (!t.heights().empty()) {
    const auto [lo, hi] = std::minmax_element(t.heights().begin(), t.heights().end());
    summary.set_min_height(*lo);
    summary.set_max_height(*hi);
  }
  summary.set_source(t.source());
  summary.set_description(t.description());
  summary.set_created_unix_ms(t.created_unix_ms());
  return summary;
}

// One use of a (cached) prepared statement. Resets it when destroyed, so that a SELECT that was

struct SqlStore::LibraryRow {
  records::Library record;  // version set from the row's version column
  int64_t next_trajectory_id = 1;
};

SqlStore::SqlStore(std::unique_ptr<SqlSession> session, bool read_only)
    : session_(std::move(session)), read_only_(read_only) {}

SqlStore::~SqlStore() = default;

Status SqlStore::CheckWritable() const {
  if (read_only_) return Status::FailedPrecondition("store opened read-only: " + Describe());
  return Status::Ok();
}

Status SqlStore::StepDone(Query& query, std::string_view what) {
  while (true) {
    TRAJLIB_ASSIGN_OR_RETURN(const bool row, query.Step(what));
    if (!row) return Status::Ok();
  }
}

Status SqlStore::Exec(const char* sql, std::string_view what) {
  TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(sql));
  return StepDone(query, what);
}

StatusOr<int64_t> SqlStore::QueryInt(const char* sql, std::string_view what) {
  TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(sql));
  TRAJLIB_ASSIGN_OR_RETURN(const bool row, query.Step(what));
  if (!row) return Status::Internal(Describe() + ": " + std::string(what) + ": no result");
  return query.Int(0);
}

Status SqlStore::CheckTransactionOpen() const {
  if (session_->TransactionOpen()) return Status::Ok();
  return Status::Io(Describe() +
                    ": the database rolled the transaction back after an error; nothing of it is "
                    "stored");
}

StatusOr<SqlStore::LibraryRow> SqlStore::ReadLibrary(std::string_view name) {
  TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(kSelectLibrary));
  query.BindText(1, name);
  TRAJLIB_ASSIGN_OR_RETURN(const bool row, query.Step("reading library"));
  if (!row) return Status::NotFound(LibraryContext(name) + " does not exist");
  const std::string_view blob = query.Blob(2);
  if (Checksum(blob) != query.Int(1)) {
    return Status::DataLoss(LibraryContext(name) + ": library record checksum mismatch");
  }
  LibraryRow result;
  if (!result.record.ParseFromArray(blob.data(), static_cast<int>(blob.size()))) {
    return Status::DataLoss(LibraryContext(name) + ": library record does not parse");
  }
  if (result.record.name() != name) {
    return Status::DataLoss(LibraryContext(name) + ": library record is named '" +
                            result.record.name() + "'");
  }
  result.record.set_version(static_cast<uint64_t>(query.Int(0)));
  result.next_trajectory_id = query.Int(3);
  return result;
}

Status SqlStore::WriteLibrary(const char* sql, const records::Library& record, int64_t next_id) {
  std::string blob;
  if (!record.SerializeToString(&blob)) {
    return Status::ResourceExhausted(LibraryContext(record.name()) + ": record too large");
  }
  TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(sql));
  query.BindText(1, record.name())
      .Bind(2, static_cast<int64_t>(record.version()))
      .Bind(3, Checksum(blob))
      .BindBlob(4, blob)
      .Bind(5, next_id);
  TRAJLIB_RETURN_IF_ERROR(StepDone(query, "writing library '" + record.name() + "'"));
  return session_->Notify({StoreChange::Kind::kLibrary, record.name()});
}

StatusOr<records::Trajectory> SqlStore::ReadTrajectory(std::string_view library, uint64_t id) {
  const std::string context = LibraryContext(library) + " trajectory " + std::to_string(id);
  // Larger ids are never stored, and would not survive the cast to int64 below.
  if (id > kMaxTrajectoryId) return Status::NotFound(context + " does not exist");
  TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(kSelectTrajectory));
  query.BindText(1, library).Bind(2, static_cast<int64_t>(id));
  TRAJLIB_ASSIGN_OR_RETURN(const bool row, query.Step("reading " + context));
  if (!row) return Status::NotFound(context + " does not exist");
  const std::string_view blob = query.Blob(1);
  if (Checksum(blob) != query.Int(0)) return Status::DataLoss(context + ": checksum mismatch");
  records::Trajectory t;
  if (!t.ParseFromArray(blob.data(), static_cast<int>(blob.size())) || t.id() != id) {
    return Status::DataLoss(context + ": does not parse");
  }
  return t;
}

Status SqlStore::InsertTrajectory(std::string_view library, const records::Trajectory& t) {
  std::string blob;
  if (!t.SerializeToString(&blob)) {
    return Status::ResourceExhausted(LibraryContext(library) + " trajectory " +
                                     std::to_string(t.id()) + ": record too large");
  }
  TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(kInsertTrajectory));
  query.BindText(1, library)
      .Bind(2, static_cast<int64_t>(t.id()))
      .Bind(3, static_cast<int64_t>(SegmentCount(t)))
      .Bind(4, Checksum(blob))
      .BindBlob(5, blob);
  return StepDone(query, "writing trajectory " + std::to_string(t.id()));
}

Status SqlStore::UpdateTrajectory(std::string_view library, const records::Trajectory& t) {
  std::string blob;
  if (!t.SerializeToString(&blob)) {
    return Status::ResourceExhausted(LibraryContext(library) + " trajectory " +
                                     std::to_string(t.id()) + ": record too large");
  }
  TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(kUpdateTrajectory));
  query.BindText(1, library)
      .Bind(2, static_cast<int64_t>(t.id()))
      .Bind(3, Checksum(blob))
      .BindBlob(4, blob);
  return StepDone(query, "writing trajectory " + std::to_string(t.id()));
}

StatusOr<records::Library> SqlStore::CreateLibrary(const records::Library& library) {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  TRAJLIB_RETURN_IF_ERROR(ValidateLibrary(library));
  records::Library record = library;
  record.set_version(1);
  if (record.created_unix_ms() == 0) record.set_created_unix_ms(NowUnixMs());
  return InTransaction(true, [&]() -> StatusOr<records::Library> {
    TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(kSelectLibraryVersion));
    query.BindText(1, record.name());
    TRAJLIB_ASSIGN_OR_RETURN(const bool exists, query.Step("reading library"));
    if (exists) return Status::AlreadyExists(LibraryContext(record.name()) + " already exists");
    TRAJLIB_RETURN_IF_ERROR(WriteLibrary(kInsertLibrary, record, 1));
    return record;
  });
}

StatusOr<std::vector<records::LibrarySummary>> SqlStore::ListLibraries() {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  return InTransaction(false, [&]() -> StatusOr<std::vector<records::LibrarySummary>> {
    std::vector<records::LibrarySummary> result;
    TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(kSelectAllLibraries));
    while (true) {
      TRAJLIB_ASSIGN_OR_RETURN(const bool row, query.Step("listing libraries"));
      if (!row) break;
      const std::string name(query.Text(0));
      const std::string_view blob = query.Blob(3);
      records::LibrarySummary& summary = result.emplace_back();
      if (Checksum(blob) != query.Int(2)) {
        summary.set_error(LibraryContext(name) + ": library record checksum mismatch");
      } else if (!summary.mutable_library()->ParseFromArray(blob.data(),
                                                            static_cast<int>(blob.size())) ||
                 summary.library().name() != name) {
        summary.set_error(LibraryContext(name) + ": library record does not parse");
      }
      if (!summary.error().empty()) {
        summary.mutable_library()->Clear();
        summary.mutable_library()->set_name(name);
      }
      summary.mutable_library()->set_version(static_cast<uint64_t>(query.Int(1)));
      summary.set_trajectories(static_cast<uint64_t>(query.Int(4)));
      summary.set_pairs(static_cast<uint64_t>(query.Int(5)));
      summary.set_observations(static_cast<uint64_t>(query.Int(6)));
    }
    return result;
  });
}

StatusOr<records::LibrarySummary> SqlStore::GetLibrary(std::string_view name) {
  TRAJLIB_RETURN_IF_ERROR(ValidateLibraryName(name));
  std::lock_guard<std::recursive_mutex> lock(mu_);
  return InTransaction(false, [&]() -> StatusOr<records::LibrarySummary> {
    TRAJLIB_ASSIGN_OR_RETURN(LibraryRow row, ReadLibrary(name));
    TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(kCountTrajectories));
    query.BindText(1, name);
    TRAJLIB_ASSIGN_OR_RETURN(const bool found, query.Step("counting trajectories"));
    records::LibrarySummary summary;
    *summary.mutable_library() = std::move(row.record);
    if (found) {
      summary.set_trajectories(static_cast<uint64_t>(query.Int(0)));
      summary.set_pairs(static_cast<uint64_t>(query.Int(1)));
    }
    TRAJLIB_ASSIGN_OR_RETURN(Query observations, session_->Prepare(kCountObservations));
    observations.BindText(1, name);
    TRAJLIB_ASSIGN_OR_RETURN(const bool counted, observations.Step("counting observations"));
    if (counted) summary.set_observations(static_cast<uint64_t>(observations.Int(0)));
    return summary;
  });
}

StatusOr<records::LibraryFile> SqlStore::LoadLibrary(std::string_view name) {
  TRAJLIB_RETURN_IF_ERROR(ValidateLibraryName(name));
  std::lock_guard<std::recursive_mutex> lock(mu_);
  return InTransaction(false, [&]() -> StatusOr<records::LibraryFile> {
    records::LibraryFile file;
    TRAJLIB_ASSIGN_OR_RETURN(LibraryRow row, ReadLibrary(name));
    *file.mutable_library() = std::move(row.record);
    TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(kSelectTrajectories));
    query.BindText(1, name);
    while (true) {
      TRAJLIB_ASSIGN_OR_RETURN(const bool more, query.Step("loading trajectories"));
      if (!more) break;
      const int64_t id = query.Int(0);
      const std::string context = LibraryContext(name) + " trajectory " + std::to_string(id);
      const std::string_view blob = query.Blob(2);
      if (Checksum(blob) != query.Int(1)) {
        return Status::DataLoss(context + ": checksum mismatch");
      }
      records::Trajectory* t = file.add_trajectories();
      if (!t->ParseFromArray(blob.data(), static_cast<int>(blob.size())) ||
          t->id() != static_cast<uint64_t>(id)) {
        return Status::DataLoss(context + ": does not parse");
      }
    }
    return file;
  });
}

Status SqlStore::DeleteLibrary(std::string_view name) {
  TRAJLIB_RETURN_IF_ERROR(ValidateLibraryName(name));
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  return InTransaction(true, [&]() -> Status {
    // Only the version column is read, so a library whose record is damaged can be deleted.
    TRAJLIB_ASSIGN_OR_RETURN(Query existing, session_->Prepare(kSelectLibraryVersion));
    existing.BindText(1, name);
    TRAJLIB_ASSIGN_OR_RETURN(const bool exists, existing.Step("reading library"));
    if (!exists) return Status::NotFound(LibraryContext(name) + " does not exist");
    // The foreign key cascades too; deleting explicitly does not depend on it.
    TRAJLIB_ASSIGN_OR_RETURN(Query trajectories, session_->Prepare(kDeleteTrajectories));
    trajectories.BindText(1, name);
    TRAJLIB_RETURN_IF_ERROR(StepDone(trajectories, "deleting trajectories"));
    TRAJLIB_RETURN_IF_ERROR(DeleteObservations(name));
    TRAJLIB_ASSIGN_OR_RETURN(Query library, session_->Prepare(kDeleteLibrary));
    library.BindText(1, name);
    TRAJLIB_RETURN_IF_ERROR(StepDone(library, "deleting library"));
    return session_->Notify({StoreChange::Kind::kLibrary, std::string(name)});
  });
}

StatusOr<uint64_t> SqlStore::AddTrajectories(std::string_view library,
                                             std::vector<records::Trajectory>* trajectories) {
  if (trajectories == nullptr) return Status::InvalidArgument("trajectories is null");
  TRAJLIB_RETURN_IF_ERROR(ValidateLibraryName(library));
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  // The caller's vector is written only after the commit.
  std::vector<records::Trajectory> stored = *trajectories;
  TRAJLIB_ASSIGN_OR_RETURN(
      const uint64_t version, InTransaction(true, [&]() -> StatusOr<uint64_t> {
        TRAJLIB_ASSIGN_OR_RETURN(LibraryRow row, ReadLibrary(library));
        const records::Library& lib = row.record;
        for (size_t i = 0; i < stored.size(); ++i) {
          TRAJLIB_RETURN_IF_ERROR(ValidateTrajectory(stored[i], lib.state_dim(), lib.action_dim())
                                      .WithContext("trajectory " + std::to_string(i)));
        }
        const auto first_id = static_cast<uint64_t>(row.next_trajectory_id);
        if (!stored.empty() && first_id + stored.size() - 1 > kMaxTrajectoryId) {
          return Status::ResourceExhausted(LibraryContext(library) +
                                           " has run out of trajectory ids");
        }
        const int64_t now = NowUnixMs();
        for (size_t i = 0; i < stored.size(); ++i) {
          stored[i].set_id(first_id + i);
          if (stored[i].created_unix_ms() == 0) stored[i].set_created_unix_ms(now);
          TRAJLIB_RETURN_IF_ERROR(InsertTrajectory(library, stored[i]));
        }
        row.record.set_version(row.record.version() + 1);
        TRAJLIB_RETURN_IF_ERROR(WriteLibrary(kUpdateLibrary, row.record,
                                             static_cast<int64_t>(first_id + stored.size())));
        return row.record.version();
      }));
  for (size_t i = 0; i < stored.size(); ++i) {
    (*trajectories)[i].set_id(stored[i].id());
    (*trajectories)[i].set_created_unix_ms(stored[i].created_unix_ms());
  }
  return version;
}

StatusOr<uint64_t> SqlStore::ImportLibrary(const records::LibraryFile& file, bool replace) {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  const records::Library& library = file.library();
  TRAJLIB_RETURN_IF_ERROR(ValidateLibrary(library));
  for (int i = 0; i < file.trajectories_size(); ++i) {
    TRAJLIB_RETURN_IF_ERROR(
        ValidateTrajectory(file.trajectories(i), library.state_dim(), library.action_dim())
            .WithContext("trajectory " + std::to_string(i)));
  }
  // The file's ids are kept only if all of them can be: renumbering some would collide.
  bool keep_ids = true;
  uint64_t max_id = 0;
  std::unordered_set<uint64_t> seen;
  for (const records::Trajectory& t : file.trajectories()) {
    if (t.id() == 0 || t.id() > kMaxTrajectoryId || !seen.insert(t.id()).second) {
      keep_ids = false;
      break;
    }
    max_id = std::max(max_id, t.id());
  }
  if (!keep_ids) max_id = static_cast<uint64_t>(file.trajectories_size());

  return InTransaction(true, [&]() -> StatusOr<uint64_t> {
    // Only the version column of an old library is read, so a library whose record is damaged
    // can still be replaced.
    TRAJLIB_ASSIGN_OR_RETURN(Query existing, session_->Prepare(kSelectLibraryVersion));
    existing.BindText(1, library.name());
    TRAJLIB_ASSIGN_OR_RETURN(const bool exists, existing.Step("reading library"));
    uint64_t version = 1;
    if (exists) {
      if (!replace) {
        return Status::AlreadyExists(LibraryContext(library.name()) + " already exists");
      }
      version = static_cast<uint64_t>(existing.Int(0)) + 1;
      TRAJLIB_ASSIGN_OR_RETURN(Query trajectories, session_->Prepare(kDeleteTrajectories));
      trajectories.BindText(1, library.name());
      TRAJLIB_RETURN_IF_ERROR(StepDone(trajectories, "deleting old trajectories"));
      // The replaced library's observations were made with it; they go with it.
      TRAJLIB_RETURN_IF_ERROR(DeleteObservations(library.name()));
    }
    records::Library record = library;
    record.set_version(version);
    if (record.created_unix_ms() == 0) record.set_created_unix_ms(NowUnixMs());
    TRAJLIB_RETURN_IF_ERROR(WriteLibrary(exists ? kUpdateLibrary : kInsertLibrary, record,
                                         static_cast<int64_t>(max_id + 1)));
    const int64_t now = NowUnixMs();
    for (int i = 0; i < file.trajectories_size(); ++i) {
      records::Trajectory t = file.trajectories(i);
      if (!keep_ids) t.set_id(static_cast<uint64_t>(i) + 1);
      if (t.created_unix_ms() == 0) t.set_created_unix_ms(now);
      TRAJLIB_RETURN_IF_ERROR(InsertTrajectory(library.name(), t));
    }
    return version;
  });
}

StatusOr<uint64_t> SqlStore::UpdateSegments(std::string_view library,
                                            const std::vector<SegmentChange>& changes) {
  TRAJLIB_RETURN_IF_ERROR(ValidateLibraryName(library));
  TRAJLIB_RETURN_IF_ERROR(ValidateSegmentChanges(changes));
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  return InTransaction(true, [&]() -> StatusOr<uint64_t> {
    TRAJLIB_ASSIGN_OR_RETURN(LibraryRow row, ReadLibrary(library));
    TRAJLIB_RETURN_IF_ERROR(ApplySegmentChanges(library, changes));
    row.record.set_version(row.record.version() + 1);
    TRAJLIB_RETURN_IF_ERROR(WriteLibrary(kUpdateLibrary, row.record, row.next_trajectory_id));
    return row.record.version();
  });
}

Status SqlStore::ApplySegmentChanges(std::string_view library,
                                     const std::vector<SegmentChange>& changes) {
  // Ordered, so rows are rewritten in id order whatever the order of the changes.
  std::map<uint64_t, records::Trajectory> touched;
  for (const SegmentChange& c : changes) {
    auto it = touched.find(c.trajectory);
    if (it == touched.end()) {
      TRAJLIB_ASSIGN_OR_RETURN(records::Trajectory t, ReadTrajectory(library, c.trajectory));
      it = touched.emplace(c.trajectory, std::move(t)).first;
    }
    records::Trajectory& t = it->second;
    const uint64_t segments = SegmentCount(t);
    if (c.index >= segments) {
      return Status::NotFound(LibraryContext(library) + " trajectory " +
                              std::to_string(c.trajectory) + " has no segment " +
                              std::to_string(c.index) + " (it has " + std::to_string(segments) +
                              ")");
    }
    if (t.discounts_size() == 0) t.mutable_discounts()->Resize(static_cast<int>(segments), 0.0);
    if (t.penalties_size() == 0) t.mutable_penalties()->Resize(static_cast<int>(segments), 0.0);
    if (static_cast<uint64_t>(t.discounts_size()) != segments ||
        static_cast<uint64_t>(t.penalties_size()) != segments) {
      return Status::DataLoss(LibraryContext(library) + " trajectory " +
                              std::to_string(c.trajectory) +
                              ": stored discounts/penalties do not match its segments");
    }
    t.set_discounts(static_cast<int>(c.index), c.discount);
    t.set_penalties(static_cast<int>(c.index), c.penalty);
  }
  for (const auto& [id, t] : touched) TRAJLIB_RETURN_IF_ERROR(UpdateTrajectory(library, t));
  return Status::Ok();
}

Status SqlStore::InsertObservations(const records::Library& library,
                                    std::span<const double> values) {
  TRAJLIB_ASSIGN_OR_RETURN(Query count, session_->Prepare(kCountObservations));
  count.BindText(1, library.name());
  TRAJLIB_ASSIGN_OR_RETURN(const bool row, count.Step("counting observations"));
  const int64_t id = (row ? count.Int(1) : 0) + 1;
  records::ObservationBatch batch;
  const uint32_t width = ObservationWidth(library);
  batch.set_width(width);
  batch.set_created_unix_ms(NowUnixMs());
  batch.mutable_values()->Add(values.begin(), values.end());
  std::string blob;
  if (!batch.SerializeToString(&blob)) {
    return Status::ResourceExhausted(LibraryContext(library.name()) +
                                     ": observation batch too large");
  }
  TRAJLIB_ASSIGN_OR_RETURN(Query insert, session_->Prepare(kInsertObservations));
  insert.BindText(1, library.name())
      .Bind(2, id)
      .Bind(3, static_cast<int64_t>(values.size() / width))
      .Bind(4, Checksum(blob))
      .BindBlob(5, blob);
  return StepDone(insert, "writing observation batch " + std::to_string(id));
}

Status SqlStore::DeleteObservations(std::string_view library) {
  TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(kDeleteObservations));
  query.BindText(1, library);
  return StepDone(query, "deleting observations");
}

StatusOr<uint64_t> SqlStore::RecordFeedback(std::string_view library,
                                            const std::vector<SegmentChange>& changes,
                                            std::span<const double> observations) {
  TRAJLIB_RETURN_IF_ERROR(ValidateLibraryName(library));
  TRAJLIB_RETURN_IF_ERROR(ValidateSegmentChanges(changes));
  for (size_t i = 0; i < observations.size(); ++i) {
    if (!std::isfinite(observations[i])) {
      return Status::InvalidArgument("observations[" + std::to_string(i) + "] is " +
                                     FormatDouble(observations[i]) + "; must be finite");
    }
  }
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  return InTransaction(true, [&]() -> StatusOr<uint64_t> {
    TRAJLIB_ASSIGN_OR_RETURN(LibraryRow row, ReadLibrary(library));
    const uint32_t width = ObservationWidth(row.record);
    if (width == 0 || observations.size() % width != 0) {
      return Status::InvalidArgument("observations hold " + std::to_string(observations.size()) +
                                     " numbers; " + LibraryContext(library) + " observes " +
                                     std::to_string(width) +
                                     " per transition (state, action, next state)");
    }
    TRAJLIB_RETURN_IF_ERROR(ApplySegmentChanges(library, changes));
    if (!observations.empty())
      TRAJLIB_RETURN_IF_ERROR(InsertObservations(row.record, observations));
    row.record.set_version(row.record.version() + 1);
    TRAJLIB_RETURN_IF_ERROR(WriteLibrary(kUpdateLibrary, row.record, row.next_trajectory_id));
    return row.record.version();
  });
}

StatusOr<std::vector<double>> SqlStore::LoadObservations(std::string_view library) {
  TRAJLIB_RETURN_IF_ERROR(ValidateLibraryName(library));
  std::lock_guard<std::recursive_mutex> lock(mu_);
  return InTransaction(false, [&]() -> StatusOr<std::vector<double>> {
    TRAJLIB_ASSIGN_OR_RETURN(LibraryRow row, ReadLibrary(library));
    const uint32_t width = ObservationWidth(row.record);
    std::vector<double> values;
    TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(kSelectObservations));
    query.BindText(1, library);
    while (true) {
      TRAJLIB_ASSIGN_OR_RETURN(const bool more, query.Step("loading observations"));
      if (!more) break;
      const std::string context =
          LibraryContext(library) + " observation batch " + std::to_string(query.Int(0));
      const std::string_view blob = query.Blob(2);
      if (Checksum(blob) != query.Int(1)) return Status::DataLoss(context + ": checksum mismatch");
      records::ObservationBatch batch;
      if (!batch.ParseFromArray(blob.data(), static_cast<int>(blob.size())) ||
          batch.width() != width || width == 0 || batch.values_size() % width != 0) {
        return Status::DataLoss(context + ": does not parse");
      }
      values.insert(values.end(), batch.values().begin(), batch.values().end());
    }
    return values;
  });
}

Status SqlStore::WriteTerrain(const char* sql, const records::Terrain& record) {
  const std::string context = TerrainContext(record.name());
  std::string blob;
  if (!record.SerializeToString(&blob)) {
    return Status::ResourceExhausted(context + ": record too large");
  }
  const records::TerrainSummary summary = SummarizeTerrain(record);
  std::string summary_blob;
  if (!summary.SerializeToString(&summary_blob)) {
    return Status::ResourceExhausted(context + ": summary too large");
  }
  TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(sql));
  query.BindText(1, record.name())
      .Bind(2, Checksum(blob))
      .Bind(3, static_cast<int64_t>(record.nx()))
      .Bind(4, static_cast<int64_t>(record.ny()))
      .BindDouble(5, summary.min_height())
      .BindDouble(6, summary.max_height())
      .Bind(7, Checksum(summary_blob))
      .BindBlob(8, summary_blob)
      .Bind(9, static_cast<int64_t>(blob.size()))
      .BindBlob(10, blob);
  TRAJLIB_RETURN_IF_ERROR(StepDone(query, "writing " + context));
  return session_->Notify({StoreChange::Kind::kTerrain, record.name()});
}

Status SqlStore::CheckTerrainUnused(std::string_view terrain) {
  TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(kSelectLibraryRecords));
  while (true) {
    TRAJLIB_ASSIGN_OR_RETURN(const bool row, query.Step("reading libraries"));
    if (!row) return Status::Ok();
    const std::string_view name = query.Text(0);
    const std::string_view blob = query.Blob(2);
    records::Library library;
    // A library we cannot read might have been planned on the terrain; deleting it then could
    // lose the ground that library's steps were planned for.
    if (Checksum(blob) != query.Int(1) ||
        !library.ParseFromArray(blob.data(), static_cast<int>(blob.size()))) {
      return Status::DataLoss(LibraryContext(name) + ": library record is damaged, so whether it " +
                              "was planned on " + TerrainContext(terrain) +
                              " is unknown; delete or re-import the library first");
    }
    if (library.robot() == records::ROBOT_DOG && library.environment_id() == terrain) {
      return Status::FailedPrecondition(TerrainContext(terrain) + " is the environment of " +
                                        LibraryContext(name) +
                                        "; delete or re-import the library first");
    }
  }
}

StatusOr<records::TerrainSummary> SqlStore::PutTerrain(const records::Terrain& terrain,
                                                       bool replace) {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  TRAJLIB_RETURN_IF_ERROR(ValidateTerrain(terrain));
  records::Terrain record = terrain;
  if (record.created_unix_ms() == 0) record.set_created_unix_ms(NowUnixMs());
  return InTransaction(true, [&]() -> StatusOr<records::TerrainSummary> {
    // Only the key is read, so a terrain whose record is damaged can still be replaced.
    TRAJLIB_ASSIGN_OR_RETURN(Query existing, session_->Prepare(kSelectTerrainExists));
    existing.BindText(1, record.name());
    TRAJLIB_ASSIGN_OR_RETURN(const bool exists, existing.Step("reading terrain"));
    if (exists && !replace) {
      return Status::AlreadyExists(TerrainContext(record.name()) + " already exists");
    }
    TRAJLIB_RETURN_IF_ERROR(WriteTerrain(exists ? kUpdateTerrain : kInsertTerrain, record));
    return SummarizeTerrain(record);
  });
}

StatusOr<std::vector<records::TerrainSummary>> SqlStore::ListTerrains() {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  return InTransaction(false, [&]() -> StatusOr<std::vector<records::TerrainSummary>> {
    std::vector<records::TerrainSummary> result;
    TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(kSelectAllTerrains));
    while (true) {
      TRAJLIB_ASSIGN_OR_RETURN(const bool row, query.Step("listing terrains"));
      if (!row) break;
      const std::string name(query.Text(0));
      const std::string context = TerrainContext(name);
      const std::string_view blob = query.Blob(6);
      records::TerrainSummary& summary = result.emplace_back();
      std::string error;
      if (Checksum(blob) != query.Int(5)) {
        error = context + ": summary checksum mismatch";
      } else if (!summary.ParseFromArray(blob.data(), static_cast<int>(blob.size())) ||
                 summary.name() != name) {
        error = context + ": summary does not parse";
      }
      if (!error.empty()) {
        // What the plain columns still say.
        summary.Clear();
        summary.set_name(name);
        summary.set_nx(static_cast<uint32_t>(query.Int(1)));
        summary.set_ny(static_cast<uint32_t>(query.Int(2)));
        summary.set_min_height(query.Double(3));
        summary.set_max_height(query.Double(4));
      } else if (query.Int(8) != query.Int(7)) {
        error = context + ": record has " + std::to_string(query.Int(8)) + " bytes, " +
                std::to_string(query.Int(7)) + " were written";
      }
      summary.set_error(error);
    }
    return result;
  });
}

StatusOr<records::Terrain> SqlStore::LoadTerrain(std::string_view name) {
  TRAJLIB_RETURN_IF_ERROR(ValidateTerrainName(name));
  std::lock_guard<std::recursive_mutex> lock(mu_);
  return InTransaction(false, [&]() -> StatusOr<records::Terrain> {
    const std::string context = TerrainContext(name);
    TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(kSelectTerrain));
    query.BindText(1, name);
    TRAJLIB_ASSIGN_OR_RETURN(const bool row, query.Step("reading " + context));
    if (!row) return Status::NotFound(context + " does not exist");
    const std::string_view blob = query.Blob(1);
    if (Checksum(blob) != query.Int(0)) return Status::DataLoss(context + ": checksum mismatch");
    records::Terrain t;
    if (!t.ParseFromArray(blob.data(), static_cast<int>(blob.size())) || t.name() != name) {
      return Status::DataLoss(context + ": does not parse");
    }
    // Bytes that parse may still not be a terrain anyone can plan on.
    const Status valid = ValidateTerrain(t);
    if (!valid.ok()) {
      return Status::DataLoss(context + ": stored record is invalid: " + valid.message());
    }
    return t;
  });
}

Status SqlStore::DeleteTerrain(std::string_view name) {
  TRAJLIB_RETURN_IF_ERROR(ValidateTerrainName(name));
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  return InTransaction(true, [&]() -> Status {
    TRAJLIB_ASSIGN_OR_RETURN(Query existing, session_->Prepare(kSelectTerrainExists));
    existing.BindText(1, name);
    TRAJLIB_ASSIGN_OR_RETURN(const bool exists, existing.Step("reading terrain"));
    if (!exists) return Status::NotFound(TerrainContext(name) + " does not exist");
    TRAJLIB_RETURN_IF_ERROR(CheckTerrainUnused(name));
    TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(kDeleteTerrain));
    query.BindText(1, name);
    TRAJLIB_RETURN_IF_ERROR(StepDone(query, "deleting " + TerrainContext(name)));
    return session_->Notify({StoreChange::Kind::kTerrain, std::string(name)});
  });
}

StatusOr<uint64_t> SqlStore::PutTransferBasis(const records::TransferBasis& basis) {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  TRAJLIB_RETURN_IF_ERROR(ValidateTransferBasis(basis));
  records::TransferBasis record = basis;
  if (record.created_unix_ms() == 0) record.set_created_unix_ms(NowUnixMs());
  return InTransaction(true, [&]() -> StatusOr<uint64_t> {
    const std::string context = BasisContext(record.name());
    // Only the version column is read, so a damaged record can still be replaced.
    TRAJLIB_ASSIGN_OR_RETURN(Query existing, session_->Prepare(kSelectBasisVersion));
    existing.BindText(1, record.name());
    TRAJLIB_ASSIGN_OR_RETURN(const bool exists, existing.Step("reading " + context));
    const uint64_t version = exists ? static_cast<uint64_t>(existing.Int(0)) + 1 : 1;
    record.set_version(version);
    std::string blob;
    if (!record.SerializeToString(&blob)) {
      return Status::ResourceExhausted(context + ": record too large");
    }
    TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(kUpsertBasis));
    query.BindText(1, record.name())
        .Bind(2, static_cast<int64_t>(version))
        .Bind(3, Checksum(blob))
        .BindBlob(4, blob);
    TRAJLIB_RETURN_IF_ERROR(StepDone(query, "writing " + context));
    TRAJLIB_RETURN_IF_ERROR(session_->Notify({StoreChange::Kind::kTransferBasis, record.name()}));
    return version;
  });
}

StatusOr<records::TransferBasis> SqlStore::LoadTransferBasis(std::string_view name) {
  TRAJLIB_RETURN_IF_ERROR(ValidateTerrainName(name));
  std::lock_guard<std::recursive_mutex> lock(mu_);
  return InTransaction(false, [&]() -> StatusOr<records::TransferBasis> {
    const std::string context = BasisContext(name);
    TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(kSelectBasis));
    query.BindText(1, name);
    TRAJLIB_ASSIGN_OR_RETURN(const bool row, query.Step("reading " + context));
    if (!row) return Status::NotFound(context + " does not exist");
    const std::string_view blob = query.Blob(1);
    if (Checksum(blob) != query.Int(0)) return Status::DataLoss(context + ": checksum mismatch");
    records::TransferBasis b;
    if (!b.ParseFromArray(blob.data(), static_cast<int>(blob.size())) || b.name() != name) {
      return Status::DataLoss(context + ": does not parse");
    }
    const Status valid = ValidateTransferBasis(b);
    if (!valid.ok()) {
      return Status::DataLoss(context + ": stored record is invalid: " + valid.message());
    }
    return b;
  });
}

// ---- the request journal ----------------------------------------------------------------------

Status SqlStore::Journaled(RequestKey key,
                           const std::function<StatusOr<records::MutationAnswer>()>& body) {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  TRAJLIB_RETURN_IF_ERROR(CheckWritable());
  if (depth_ > 0) return Status::FailedPrecondition(Describe() + ": Journaled calls do not nest");
  return InTransaction(true, [&]() -> Status {
    TRAJLIB_ASSIGN_OR_RETURN(const records::MutationAnswer answer, body());
    if (key.client == 0) return Status::Ok();
    TRAJLIB_RETURN_IF_ERROR(CheckTransactionOpen());
    std::string bytes;
    if (!answer.SerializeToString(&bytes)) {
      return Status::Internal(Describe() + ": cannot serialise the answer to request " +
                              std::to_string(key.request));
    }
    const int64_t now = NowUnixMs();
    {
      TRAJLIB_ASSIGN_OR_RETURN(Query prune, session_->Prepare(kDeleteOldAnswers));
      prune.Bind(1, now - kAnswerRetentionMs);
      TRAJLIB_RETURN_IF_ERROR(StepDone(prune, "forgetting old answers"));
    }
    {
      // Writers never interleave (SqlSession::Begin), so an answer another connection (another
      // server on the store) recorded is seen here; the primary key is the backstop.
      TRAJLIB_ASSIGN_OR_RETURN(Query recorded, session_->Prepare(kSelectAnswer));
      recorded.Bind(1, static_cast<int64_t>(key.client)).Bind(2, static_cast<int64_t>(key.request));
      TRAJLIB_ASSIGN_OR_RETURN(const bool found, recorded.Step("reading the answer to a request"));
      if (found) {
        return Status::AlreadyExists(Describe() + ": request " + std::to_string(key.request) +
                                     " of client " + std::to_string(key.client) +
                                     " was applied already");
      }
    }
    TRAJLIB_ASSIGN_OR_RETURN(Query insert, session_->Prepare(kInsertAnswer));
    insert.Bind(1, static_cast<int64_t>(key.client))
        .Bind(2, static_cast<int64_t>(key.request))
        .Bind(3, now)
        .Bind(4, Checksum(bytes))
        .BindBlob(5, bytes);
    return StepDone(insert, "recording the answer to a request");
  });
}

StatusOr<std::optional<records::MutationAnswer>> SqlStore::FindAnswer(RequestKey key) {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  if (key.client == 0) return std::optional<records::MutationAnswer>();
  return InTransaction(false, [&]() -> StatusOr<std::optional<records::MutationAnswer>> {
    TRAJLIB_ASSIGN_OR_RETURN(Query query, session_->Prepare(kSelectAnswer));
    query.Bind(1, static_cast<int64_t>(key.client)).Bind(2, static_cast<int64_t>(key.request));
    TRAJLIB_ASSIGN_OR_RETURN(const bool row, query.Step("reading the answer to a request"));
    if (!row) return std::optional<records::MutationAnswer>();
    const std::string_view bytes = query.Blob(1);
    records::MutationAnswer answer;
    if (query.Int(0) != Checksum(bytes) ||
        !answer.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
      return Status::DataLoss(Describe() + ": the recorded answer to request " +
                              std::to_string(key.request) + " of client " +
                              std::to_string(key.client) + " is damaged");
    }
    return std::optional<records::MutationAnswer>(std::move(answer));
  });
}

}  // namespace trajlib::storage
