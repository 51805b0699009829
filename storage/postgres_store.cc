// The PostgreSQL Store: its session over libpqxx, its schema and opening (the SQL is SqlStore's).
#include "storage/postgres_store.h"

#include <sqlite3.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <functional>
#include <iterator>
#include <memory>
#include <mutex>
#include <optional>
#include <pqxx/pqxx>
#include <random>
#include <regex>
#include <string>
#include <string_view>
#include <thread>
#include <unordered_map>
#include <utility>
#include <vector>

#include "storage/clock.h"
#include "storage/sql_copy.h"
#include "storage/sql_session.h"
#include "storage/sql_store.h"
#include "storage/sql_verify.h"
#include "storage/sqlite_check.h"
#include "storage/sqlite_handles.h"
#include "storage/sqlite_session.h"
#include "storage/sqlite_store.h"

namespace trajlib::storage {
namespace {

// The schema's migrations (Migration), version for version SQLite's: kMigrations[i] takes
// trajlib_schema.version from i to i + 1. Integers are BIGINT (the store's are 64-bit), blobs
// BYTEA, names sort bytewise.
constexpr Migration kMigrations[] = {
    {"create libraries and trajectories", R"sql(
CREATE TABLE libraries (
  name TEXT COLLATE "C" PRIMARY KEY NOT NULL,
  version BIGINT NOT NULL,
  checksum BIGINT NOT NULL,   -- FNV-1a 64 of record, as a signed integer
  record BYTEA NOT NULL,      -- records::Library; its version field is this row's version
  next_trajectory_id BIGINT NOT NULL
);
CREATE TABLE trajectories (
  library TEXT COLLATE "C" NOT NULL REFERENCES libraries(name) ON DELETE CASCADE,
  id BIGINT NOT NULL,
  pairs BIGINT NOT NULL,
  checksum BIGINT NOT NULL,
  record BYTEA NOT NULL,      -- records::Trajectory
  PRIMARY KEY (library, id)
);
)sql"},
    {"create observations", R"sql(
CREATE TABLE observations (
  library TEXT COLLATE "C" NOT NULL REFERENCES libraries(name) ON DELETE CASCADE,
  id BIGINT NOT NULL,         -- 1, 2, ... per library, in the order recorded
  count BIGINT NOT NULL,      -- observations in the batch
  checksum BIGINT NOT NULL,
  record BYTEA NOT NULL,      -- records::ObservationBatch
  PRIMARY KEY (library, id)
);
)sql"},
    {"create terrains", R"sql(
-- Listing reads every column but record; PostgreSQL keeps large values out of line (TOAST), so
-- it never reads the heights.
CREATE TABLE terrains (
  name TEXT COLLATE "C" PRIMARY KEY NOT NULL,
  checksum BIGINT NOT NULL,
  nx BIGINT NOT NULL,
  ny BIGINT NOT NULL,
  min_height DOUBLE PRECISION NOT NULL,
  max_height DOUBLE PRECISION NOT NULL,
  summary_checksum BIGINT NOT NULL,
  summary BYTEA NOT NULL,             -- records::TerrainSummary, error empty
  record_bytes BIGINT NOT NULL,       -- size of record as written, checked by listings
  record BYTEA NOT NULL               -- records::Terrain
);
)sql"},
    {"create the request journal", R"sql(
CREATE TABLE answers (
  client BIGINT NOT NULL,             -- the wire's client_id, as a signed integer
  request BIGINT NOT NULL,            -- its request_id, likewise
  applied_unix_ms BIGINT NOT NULL,
  checksum BIGINT NOT NULL,
  record BYTEA NOT NULL,              -- records::MutationAnswer
  PRIMARY KEY (client, request)
);
CREATE INDEX answers_by_age ON answers (applied_unix_ms);
)sql"},
    {"create transfer bases", R"sql(
CREATE TABLE transfer_bases (
  name TEXT COLLATE "C" PRIMARY KEY NOT NULL,
  version BIGINT NOT NULL,
  checksum BIGINT NOT NULL,
  record BYTEA NOT NULL               -- records::TransferBasis
);
)sql"},
    {"create shared batch work", R"sql(
CREATE TABLE work_batches (
  client BIGINT NOT NULL,             -- the opening request's client_id, as a signed integer
  request BIGINT NOT NULL,            -- its request_id, likewise
  kind TEXT NOT NULL,
  owner TEXT NOT NULL,                -- the server that opened it
  items BIGINT NOT NULL,
  created_unix_ms BIGINT NOT NULL,
  cancelled BIGINT NOT NULL,          -- 0 or 1
  checksum BIGINT NOT NULL,
  spec BYTEA NOT NULL,                -- e.g. records::TransferBatchSpec
  PRIMARY KEY (client, request)
);
CREATE TABLE work_items (
  client BIGINT NOT NULL,
  request BIGINT NOT NULL,
  idx BIGINT NOT NULL,
  state BIGINT NOT NULL,              -- WorkItem::State
  owner TEXT NOT NULL,
  lease_until_unix_ms BIGINT NOT NULL,
  attempts BIGINT NOT NULL,
  started_unix_ms BIGINT NOT NULL,
  finished_unix_ms BIGINT NOT NULL,
  checksum BIGINT NOT NULL,
  result BYTEA NOT NULL,              -- e.g. records::TransferBatchRow
  PRIMARY KEY (client, request, idx),
  FOREIGN KEY (client, request) REFERENCES work_batches (client, request) ON DELETE CASCADE
);
CREATE INDEX work_items_by_state ON work_items (state);
)sql"},
};
static_assert(std::size(kMigrations) == kPostgresSchemaVersion, "one migration per schema version");

// Advisory locks are the database's, and a store is a schema of it (its search_path): each lock
// is the pair (kind, hashtext(current_schema())), so that stores in other schemas of the same
// database neither wait for nor refuse each other (two schemas whose names hash alike share
// their locks: harmless for writers, who only wait; a server would be refused wrongly, about
// once in 2^32 pairs of schemas).
// The lock every write transaction holds ("trjw" in ASCII): one writer at a time on a store,
// whichever connection, server or host it comes from.
constexpr int32_t kWriteLock = 0x74726a77;
// The lock a server holds on its store for its life ("trjs").
constexpr int32_t kServerLock = 0x74726a73;

// The SQL of an advisory lock function on lock `kind` of the current schema's store.
std::string LockCall(const char* function, int32_t kind) {
  return std::string("SELECT ") + function + "(" + std::to_string(kind) +
         ", hashtext(current_schema()))";
}

// The URL without its password, for messages and logs.
std::string Redact(const std::string& url) {
  static const std::regex kUserPassword(R"(^(postgres(ql)?://[^:/@?]*):[^@/?]*@)");
  static const std::regex kPasswordParameter(R"(([?&]password=)[^&]*)");
  std::string out = std::regex_replace(url, kUserPassword, "$1:***@");
  return std::regex_replace(out, kPasswordParameter, "$1***");
}

// PostgreSQL's SQLSTATE as the store's codes (Store's contract: a full disk is
// kResourceExhausted, a held lock or a lost server kUnavailable).
Status ErrorOf(const std::exception& e, const std::string& describe, std::string_view what) {
  std::string message = e.what();
  while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
  for (char& c : message) c = c == '\n' ? ' ' : c;  // one log line
  const std::string context = describe + ": " + std::string(what) + ": ";
  if (const auto* sql = dynamic_cast<const pqxx::sql_error*>(&e)) {
    const std::string& state = sql->sqlstate();
    if (state == "53100") {
      return Status::ResourceExhausted(context + "the store's disk is full (" + message + ")");
    }
    if (state.rfind("53", 0) == 0 || state == "54000") {
      return Status::ResourceExhausted(context + message);
    }
    // Lock timeout, statement timeout, serialization failure, deadlock, shutdown.
    if (state == "55P03" || state == "57014" || state.rfind("40", 0) == 0 ||
        state.rfind("57P", 0) == 0 || state.rfind("08", 0) == 0) {
      return Status::Unavailable(context + message);
    }
    if (state == "25006") return Status::FailedPrecondition(context + message);
    return Status::Internal(context + message + " (SQLSTATE " + state + ")");
  }
  if (dynamic_cast<const pqxx::broken_connection*>(&e) != nullptr) {
    return Status::Unavailable(context + "the connection to PostgreSQL is lost: " + message);
  }
  if (dynamic_cast<const std::bad_alloc*>(&e) != nullptr) {
    return Status::ResourceExhausted(context + "out of memory");
  }
  return Status::Internal(context + message);
}

// `sql` with SQLite's ?N parameters written as PostgreSQL's $N (the store's statements have no
// '?' elsewhere).
std::string Dialect(const char* sql) {
  std::string out;
  for (const char* p = sql; *p != '\0'; ++p) out += *p == '?' ? '$' : *p;
  return out;
}

void PutBigEndian(uint64_t v, std::string* out) {
  out->resize(8);
  for (int i = 7; i >= 0; --i) {
    (*out)[static_cast<size_t>(i)] = static_cast<char>(v & 0xff);
    v >>= 8;
  }
}

// Store::Watch's channel. A notification's payload is "SCHEMA\tORIGIN\tKIND\tNAME": the store
// (a schema of the database), the Store object that made the change (its random id), the kind
// (StoreChange::Kind as a number) and the name. NOTIFY inside a transaction is delivered at
// its commit, and not at all when it (or the savepoint it is in) rolls back.
constexpr char kChannel[] = "trajlib_changes";
constexpr char kNotify[] = "SELECT pg_notify('trajlib_changes', current_schema() || chr(9) || ?1)";

std::string ChangePayload(uint64_t origin, const StoreChange& change) {
  return std::to_string(origin) + "\t" + std::to_string(static_cast<int>(change.kind)) + "\t" +
         change.name;
}

// The change a payload names, when it is of `schema` and not of `origin`.
std::optional<StoreChange> ParsePayload(const std::string& payload, const std::string& schema,
                                        uint64_t origin) {
  const size_t a = payload.find('\t');
  const size_t b = a == std::string::npos ? a : payload.find('\t', a + 1);
  const size_t c = b == std::string::npos ? b : payload.find('\t', b + 1);
  if (c == std::string::npos || payload.compare(0, a, schema) != 0 || a != schema.size()) {
    return std::nullopt;
  }
  uint64_t from = 0;
  int kind = -1;
  std::from_chars(payload.data() + a + 1, payload.data() + b, from);
  std::from_chars(payload.data() + b + 1, payload.data() + c, kind);
  if (from == origin || kind < 0 || kind > static_cast<int>(StoreChange::Kind::kWork)) {
    return std::nullopt;
  }
  return StoreChange{static_cast<StoreChange::Kind>(kind), payload.substr(c + 1)};
}

class PostgresSession;

// One execution of a prepared statement. Parameters travel in binary (int8 and float8 in
// network order, text and bytea as bytes); the statement's context gives their types. Results
// come as text: integers and doubles parsed, bytea decoded once per row and column read.
class PostgresCursor final : public SqlCursor {
 public:
  PostgresCursor(PostgresSession* session, const std::string* name)
      : session_(session), name_(name) {}

  void Bind(int index, int64_t value) override {
    PutBigEndian(static_cast<uint64_t>(value), Slot(index));
  }
  void BindDouble(int index, double value) override {
    uint64_t bits = 0;
    std::memcpy(&bits, &value, sizeof bits);
    PutBigEndian(bits, Slot(index));
  }
  void BindText(int index, std::string_view text) override { Slot(index)->assign(text); }
  void BindBlob(int index, std::string_view blob) override { Slot(index)->assign(blob); }

  StatusOr<bool> Step(std::string_view what) override;

  int64_t Int(int column) const override {
    const pqxx::field f = Field(column);
    int64_t v = 0;
    const char* begin = f.c_str();
    std::from_chars(begin, begin + f.size(), v);
    return v;
  }
  double Double(int column) const override { return std::strtod(Field(column).c_str(), nullptr); }
  std::string_view Text(int column) const override {
    const pqxx::field f = Field(column);
    return std::string_view(f.c_str(), f.size());
  }
  std::string_view Blob(int column) const override {
    auto& decoded = decoded_[static_cast<size_t>(column)];
    if (!decoded) decoded.emplace(Field(column));
    return std::string_view(decoded->get(), decoded->size());
  }

 private:
  std::string* Slot(int index) {
    if (index > static_cast<int>(params_.size())) params_.resize(static_cast<size_t>(index));
    return &params_[static_cast<size_t>(index - 1)];
  }
  pqxx::field Field(int column) const {
    return result_[static_cast<pqxx::result::size_type>(row_)][column];
  }

  PostgresSession* session_;
  const std::string* name_;
  std::vector<std::string> params_;
  bool ran_ = false;
  pqxx::result result_;
  long row_ = -1;
  mutable std::vector<std::optional<pqxx::binarystring>> decoded_;
};

// The connection. SqlStore serialises its calls; the transactions are the store's own (BEGIN,
// COMMIT, SAVEPOINT as statements), run through one long-lived nontransaction, which is
// libpqxx's way of sending statements as they are.
// Makes a connection set up for a session (throws pqxx's errors).
using Connector = std::function<std::unique_ptr<pqxx::connection>()>;

class PostgresSession final : public SqlSession {
 public:
  /// `connect` makes the connection, and a new one after it is lost (PostgreSQL restarted,
  /// the backend terminated): the next transaction begins on a new connection, its statements
  /// prepared again. `origin`: the Store object's id, which its notifications carry (0: this
  /// session writes none).
  PostgresSession(Connector connect, std::string describe, uint64_t origin = 0)
      : describe_(std::move(describe)),
        origin_(origin),
        connect_(std::move(connect)),
        conn_(connect_()),
        work_(std::make_unique<pqxx::nontransaction>(*conn_)) {}
  ~PostgresSession() override {
    work_.reset();  // before the connection it runs on
  }

  StatusOr<Query> Prepare(const char* sql) override {
    auto it = names_.find(sql);
    if (it == names_.end()) {
      std::string name = "trajlib_" + std::to_string(names_.size());
      try {
        conn_->prepare(name, Dialect(sql));
      } catch (const std::exception& e) {
        NoteLost(e);
        return ErrorOf(e, describe_, std::string("preparing \"") + sql + "\"");
      }
      it = names_.emplace(sql, std::move(name)).first;
    }
    return Query(std::make_unique<PostgresCursor>(this, &it->second));
  }

  Status Begin(bool write) override {
    if (lost_) TRAJLIB_RETURN_IF_ERROR(Reconnect());
    if (!write) return Run("BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY", "BEGIN");
    // READ COMMITTED whatever the database's default: each statement after the write lock sees
    // what the writer before committed (under REPEATABLE READ the snapshot would be taken by the
    // lock's own statement, before the wait ends).
    TRAJLIB_RETURN_IF_ERROR(Run("BEGIN ISOLATION LEVEL READ COMMITTED", "BEGIN"));
    const Status locked =
        Run(LockCall("pg_advisory_xact_lock", kWriteLock), "waiting for the store's write lock");
    if (!locked.ok()) RollbackQuietly();
    return locked;
  }
  Status BeginRowLocking() override {
    if (lost_) TRAJLIB_RETURN_IF_ERROR(Reconnect());
    return Run("BEGIN ISOLATION LEVEL READ COMMITTED", "BEGIN");
  }
  bool SkipsLockedRows() const override { return true; }
  Status Commit() override {
    const Status s = Run("COMMIT", "COMMIT");
    in_transaction_ = false;  // committed, or (on an error) rolled back by the server
    return s;
  }
  void RollbackQuietly() override {
    if (in_transaction_) (void)Run("ROLLBACK", "ROLLBACK");
    in_transaction_ = false;
  }
  bool TransactionOpen() const override { return in_transaction_; }
  std::string Describe() const override { return describe_; }

  Status Notify(const StoreChange& change) override {
    TRAJLIB_ASSIGN_OR_RETURN(Query notify, Prepare(kNotify));
    notify.BindText(1, ChangePayload(origin_, change));
    TRAJLIB_ASSIGN_OR_RETURN(const bool row, notify.Step("notifying the store's watchers"));
    (void)row;
    return Status::Ok();
  }

  // Runs `sql` (no parameters; several statements allowed) for its effect.
  Status Run(const std::string& sql, std::string_view what) {
    try {
      work_->exec(sql);
    } catch (const std::exception& e) {
      NoteLost(e);
      return ErrorOf(e, describe_, what);
    }
    if (sql.rfind("BEGIN", 0) == 0) in_transaction_ = true;
    if (sql == "ROLLBACK") in_transaction_ = false;
    return Status::Ok();
  }

  StatusOr<pqxx::result> Execute(const std::string& name, const std::vector<std::string>& params,
                                 std::string_view what) {
    try {
      std::vector<pqxx::binarystring> binary;
      binary.reserve(params.size());
      for (const std::string& p : params) binary.emplace_back(p);
      return work_->exec_prepared(name, pqxx::prepare::make_dynamic_params(binary));
    } catch (const std::exception& e) {
      NoteLost(e);
      return ErrorOf(e, describe_, what);
    }
  }

 private:
  // After an error: anything but an error of a statement (pqxx::sql_error) means the connection
  // may be gone (libpqxx reports a lost one in more than one way), and with it any transaction
  // on it: the next Begin connects again.
  void NoteLost(const std::exception& e) {
    if (dynamic_cast<const pqxx::sql_error*>(&e) == nullptr || !conn_->is_open()) {
      lost_ = true;
      in_transaction_ = false;
    }
  }
  Status Reconnect() {
    try {
      work_.reset();
      conn_.reset();
      names_.clear();  // prepared statements were the old connection's
      conn_ = connect_();
      work_ = std::make_unique<pqxx::nontransaction>(*conn_);
      lost_ = false;
      return Status::Ok();
    } catch (const std::exception& e) {
      return ErrorOf(e, describe_, "connecting again");
    }
  }

  const std::string describe_;
  const uint64_t origin_;
  const Connector connect_;
  std::unique_ptr<pqxx::connection> conn_;  // null only while Reconnect fails
  std::unique_ptr<pqxx::nontransaction> work_;
  std::unordered_map<const char*, std::string> names_;
  bool in_transaction_ = false;
  bool lost_ = false;
};

StatusOr<bool> PostgresCursor::Step(std::string_view what) {
  if (!ran_) {
    ran_ = true;
    TRAJLIB_ASSIGN_OR_RETURN(result_, session_->Execute(*name_, params_, what));
    decoded_.assign(static_cast<size_t>(result_.columns()), std::nullopt);
  }
  ++row_;
  for (auto& d : decoded_) d.reset();
  return row_ < static_cast<long>(result_.size());
}

// LISTENs on a connection of its own, on a thread of its own; reconnects after a lost
// connection (then reports kAll: notices may have been missed meanwhile).
class PostgresWatch final : public StoreWatch {
 public:
  PostgresWatch(std::string url, std::string describe, uint64_t origin,
                std::function<void(const StoreChange&)> on_change)
      : url_(std::move(url)),
        describe_(std::move(describe)),
        origin_(origin),
        on_change_(std::move(on_change)) {}
  ~PostgresWatch() override {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }

  // Connects and listens; then the thread waits for notices.
  Status Start() {
    TRAJLIB_RETURN_IF_ERROR(Connect());
    thread_ = std::thread([this] { Run(); });
    return Status::Ok();
  }

 private:
  class Receiver final : public pqxx::notification_receiver {
   public:
    Receiver(pqxx::connection_base& c, PostgresWatch* watch)
        : pqxx::notification_receiver(c, kChannel), watch_(watch) {}
    void operator()(const std::string& payload, int) override {
      if (auto change = ParsePayload(payload, watch_->schema_, watch_->origin_)) {
        watch_->on_change_(*change);
      }
    }

   private:
    PostgresWatch* watch_;
  };

  Status Connect() {
    try {
      receiver_.reset();
      conn_ = std::make_unique<pqxx::connection>(url_);
      schema_ = pqxx::nontransaction(*conn_).exec1("SELECT current_schema()")[0].c_str();
      receiver_ = std::make_unique<Receiver>(*conn_, this);  // LISTENs
      return Status::Ok();
    } catch (const std::exception& e) {
      return ErrorOf(e, describe_, "watching the store");
    }
  }

  void Run() {
    while (!stop_.load()) {
      try {
        conn_->await_notification(0, 200'000);  // wakes at least every 0.2 s to see stop_
      } catch (const std::exception&) {
        // Lost: listen again, then say that anything may have changed meanwhile.
        while (!stop_.load()) {
          if (Connect().ok()) {
            on_change_(StoreChange{StoreChange::Kind::kAll, {}});
            break;
          }
          std::this_thread::sleep_for(std::chrono::seconds(1));
        }
      }
    }
  }

  const std::string url_;
  const std::string describe_;
  const uint64_t origin_;
  const std::function<void(const StoreChange&)> on_change_;
  std::string schema_;
  std::unique_ptr<pqxx::connection> conn_;
  std::unique_ptr<Receiver> receiver_;  // after conn_: destroyed before it
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

class PostgresStore final : public SqlStore {
 public:
  PostgresStore(Connector connect, std::string url, bool read_only, uint64_t origin)
      : SqlStore(std::make_unique<PostgresSession>(std::move(connect), Redact(url), origin),
                 read_only),
        url_(std::move(url)),
        origin_(origin) {}

  // Creates or migrates the schema to kPostgresSchemaVersion.
  Status Initialize();

  StatusOr<records::BackupReport> Backup(const std::string& path, bool replace) override;
  StatusOr<records::VerifyReport> Verify() override;
  StatusOr<uint64_t> SizeBytes() const override;
  StatusOr<std::unique_ptr<StoreWatch>> Watch(
      std::function<void(const StoreChange&)> on_change) override {
    auto watch = std::make_unique<PostgresWatch>(url_, Describe(), origin_, std::move(on_change));
    TRAJLIB_RETURN_IF_ERROR(watch->Start());
    return std::unique_ptr<StoreWatch>(std::move(watch));
  }

 private:
  PostgresSession& pg() { return static_cast<PostgresSession&>(session()); }
  // A read-only session on a connection of its own, in a read transaction (one snapshot).
  StatusOr<std::unique_ptr<PostgresSession>> ReaderSession() const;
  StatusOr<int64_t> SchemaVersion();

  const std::string url_;
  const uint64_t origin_;  // this object's changes carry it; its watch leaves them out
  // SizeBytes is const and waits for no call of the store's: it asks on a connection of its own.
  mutable std::mutex size_mu_;
  mutable std::unique_ptr<pqxx::connection> size_conn_;
};

constexpr char kSchemaTableExists[] =
    "SELECT count(*) FROM pg_tables WHERE schemaname = current_schema()"
    " AND tablename = 'trajlib_schema'";
constexpr char kCountTables[] =
    "SELECT count(*) FROM pg_tables WHERE schemaname = current_schema()";
constexpr char kSelectSchemaVersion[] = "SELECT version FROM trajlib_schema";

StatusOr<int64_t> PostgresStore::SchemaVersion() {
  TRAJLIB_ASSIGN_OR_RETURN(const int64_t has_schema,
                           QueryInt(kSchemaTableExists, "reading the schema"));
  if (has_schema == 0) {
    TRAJLIB_ASSIGN_OR_RETURN(const int64_t tables, QueryInt(kCountTables, "listing tables"));
    if (tables > 0) {
      return Status::FailedPrecondition(
          Describe() + ": a schema with " + std::to_string(tables) +
          " tables but no trajlib_schema (another application's?); give the store a database or "
          "schema of its own");
    }
    return int64_t{0};
  }
  return QueryInt(kSelectSchemaVersion, "reading the schema version");
}

Status PostgresStore::Initialize() {
  std::lock_guard<std::recursive_mutex> lock(mu_);
  // Read first (a read-only store must not write), then, when a migration is needed, again
  // under the write lock: another server may have migrated in between.
  TRAJLIB_ASSIGN_OR_RETURN(const int64_t seen,
                           InTransaction(false, [&] { return SchemaVersion(); }));
  if (seen > kPostgresSchemaVersion) {
    return Status::FailedPrecondition(
        Describe() + ": schema version " + std::to_string(seen) + " is newer than version " +
        std::to_string(kPostgresSchemaVersion) + " of this trajlib; open it with a newer trajlib");
  }
  if (seen < 0) {
    // As the SQLite store: a damaged or hand-edited version would skip every migration and be
    // marked current over no tables.
    return Status::FailedPrecondition(Describe() + ": unknown schema version " +
                                      std::to_string(seen));
  }
  if (seen == kPostgresSchemaVersion) return Status::Ok();
  if (read_only()) {
    return Status::FailedPrecondition(
        Describe() + ": schema version " + std::to_string(seen) + " needs migrating to " +
        std::to_string(kPostgresSchemaVersion) + ", which a read-only store cannot do");
  }
  return InTransaction(true, [&]() -> Status {
    TRAJLIB_ASSIGN_OR_RETURN(const int64_t version, SchemaVersion());
    if (version > kPostgresSchemaVersion) {
      return Status::FailedPrecondition(Describe() + ": schema version changed from " +
                                        std::to_string(seen) + " to " + std::to_string(version) +
                                        " while opening");
    }
    if (version == 0) {
      TRAJLIB_RETURN_IF_ERROR(
          pg().Run("CREATE TABLE trajlib_schema (version BIGINT NOT NULL); "
                   "INSERT INTO trajlib_schema VALUES (0)",
                   "creating the schema"));
    }
    for (auto v = static_cast<size_t>(version); v < std::size(kMigrations); ++v) {
      TRAJLIB_RETURN_IF_ERROR(pg().Run(
          kMigrations[v].sql, "migrating schema version " + std::to_string(v) + " to " +
                                  std::to_string(v + 1) + " (" + kMigrations[v].description + ")"));
    }
    return pg().Run("UPDATE trajlib_schema SET version = " + std::to_string(kPostgresSchemaVersion),
                    "setting the schema version");
  });
}

StatusOr<std::unique_ptr<PostgresSession>> PostgresStore::ReaderSession() const {
  try {
    auto session = std::make_unique<PostgresSession>(
        [url = url_] {
          auto conn = std::make_unique<pqxx::connection>(url);
          pqxx::nontransaction(*conn).exec("SET default_transaction_read_only = on");
          return conn;
        },
        Describe());
    TRAJLIB_RETURN_IF_ERROR(session->Begin(false));
    return session;
  } catch (const std::exception& e) {
    return ErrorOf(e, Describe(), "cannot connect");
  }
}

StatusOr<records::BackupReport> PostgresStore::Backup(const std::string& path, bool replace) {
  // A SQLite store file that `trajlib-server --store FILE` serves as it is: written from one
  // snapshot of a connection of its own, so the store's other calls and every server's writes
  // go on meanwhile.
  return WriteSqliteBackup(
      path, replace, /*sqlite_store_path=*/"",
      [&](const std::string& partial, records::BackupReport* report) -> Status {
        TRAJLIB_ASSIGN_OR_RETURN(std::unique_ptr<PostgresSession> from, ReaderSession());
        report->set_taken_unix_ms(NowUnixMs());
        {
          // The schema, made as any new SQLite store's is; then the rows, in one transaction.
          TRAJLIB_ASSIGN_OR_RETURN(std::unique_ptr<Store> created, OpenSqliteStore(partial));
        }
        sqlite3* raw = nullptr;
        const int rc = sqlite3_open_v2(partial.c_str(), &raw,
                                       SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX, nullptr);
        SqliteSession to(partial, DbPtr(raw));
        if (rc != SQLITE_OK) return to.Error(rc, "cannot open the backup's copy");
        TRAJLIB_RETURN_IF_ERROR(to.Begin(true));
        TRAJLIB_RETURN_IF_ERROR(CopyRecords(*from, to));
        TRAJLIB_RETURN_IF_ERROR(to.Commit());
        // One file, like a SQLite backup (VACUUM INTO): no write-ahead log beside it.
        return to.Run("PRAGMA journal_mode=DELETE");
      });
}

StatusOr<records::VerifyReport> PostgresStore::Verify() {
  TRAJLIB_ASSIGN_OR_RETURN(std::unique_ptr<PostgresSession> session, ReaderSession());
  records::VerifyReport report;
  report.set_store(Describe());
  VerifyRecords(*session, &report);
  return report;
}

StatusOr<uint64_t> PostgresStore::SizeBytes() const {
  std::lock_guard<std::mutex> lock(size_mu_);
  try {
    if (!size_conn_) size_conn_ = std::make_unique<pqxx::connection>(url_);
    pqxx::nontransaction w(*size_conn_);
    const pqxx::row r = w.exec1(
        "SELECT coalesce(sum(pg_total_relation_size(c.oid)), 0) FROM pg_class c"
        " JOIN pg_namespace n ON n.oid = c.relnamespace"
        " WHERE n.nspname = current_schema() AND c.relkind = 'r'");
    return static_cast<uint64_t>(r[0].as<int64_t>());
  } catch (const std::exception& e) {
    size_conn_.reset();
    return ErrorOf(e, Describe(), "telling its size");
  }
}

// A connection holding the session-level advisory lock kServerLock.
class PostgresHold final : public ExclusiveHold {
 public:
  explicit PostgresHold(std::unique_ptr<pqxx::connection> conn) : conn_(std::move(conn)) {}

 private:
  std::unique_ptr<pqxx::connection> conn_;
};

}  // namespace

StatusOr<std::unique_ptr<ExclusiveHold>> HoldPostgresStore(const std::string& url) {
  try {
    auto conn = std::make_unique<pqxx::connection>(url);
    pqxx::nontransaction w(*conn);
    const pqxx::row r = w.exec1(LockCall("pg_try_advisory_lock", kServerLock));
    if (!r[0].as<bool>()) {
      return Status::FailedPrecondition("the store '" + Redact(url) +
                                        "' is in use by another trajlib-server (one server per "
                                        "store)");
    }
    return std::unique_ptr<ExclusiveHold>(std::make_unique<PostgresHold>(std::move(conn)));
  } catch (const std::exception& e) {
    return ErrorOf(e, Redact(url), "cannot hold the store");
  }
}

bool IsPostgresUrl(std::string_view spec) {
  return spec.rfind("postgresql://", 0) == 0 || spec.rfind("postgres://", 0) == 0;
}

StatusOr<std::unique_ptr<Store>> OpenPostgresStore(const std::string& url,
                                                   const PostgresOptions& options) {
  if (!IsPostgresUrl(url)) {
    return Status::InvalidArgument("'" + Redact(url) +
                                   "' is not a PostgreSQL URL (postgresql://...)");
  }
  const int lock_timeout_ms = std::max(0, options.lock_timeout_ms);
  const bool read_only = options.read_only;
  Connector connect = [url, lock_timeout_ms, read_only] {
    auto conn = std::make_unique<pqxx::connection>(url);
    pqxx::nontransaction setup(*conn);
    setup.exec("SET lock_timeout = " + std::to_string(lock_timeout_ms));
    if (read_only) setup.exec("SET default_transaction_read_only = on");
    return conn;
  };
  // Random per Store object, never 0 (0 is a session that notifies no one).
  std::random_device entropy;
  const uint64_t origin = ((static_cast<uint64_t>(entropy()) << 32) ^ entropy()) | 1;
  std::unique_ptr<PostgresStore> store;
  try {
    store = std::make_unique<PostgresStore>(std::move(connect), url, options.read_only, origin);
  } catch (const std::exception& e) {
    return ErrorOf(e, Redact(url), "cannot connect");
  }
  TRAJLIB_RETURN_IF_ERROR(store->Initialize());
  return std::unique_ptr<Store>(std::move(store));
}

}  // namespace trajlib::storage
