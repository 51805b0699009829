// The persistent store of trajectory and behaviour libraries and the terrains they are planned on:
// the interface every backend meets.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "idl/status.h"
#include "records.pb.h"

namespace trajlib::storage {

/// A library's name must be 1..64 bytes of [A-Za-z0-9._-], not starting with '.' or '-'.
/// Returns kInvalidArgument naming the offending byte or the length otherwise.
Status ValidateLibraryName(std::string_view name);

/// A terrain's name follows the rules of a library name (ValidateLibraryName); the message says
/// "terrain name". Terrains and libraries have separate names: a library and a terrain may share
/// one (a dog library's environment_id names its terrain).
Status ValidateTerrainName(std::string_view name);

/// Longest texts of a library record and a trajectory, in bytes: the wire's bounds
/// (idl/trajlib.idl) for what also travels in LibraryRequest, and for the rest enough for the
/// largest maze layout by far (the BRIO boards' JSON is 3-9 kB).
inline constexpr size_t kMaxKindBytes = 32;
inline constexpr size_t kMaxEnvironmentIdBytes = 128;
inline constexpr size_t kMaxDescriptionBytes = 256;
inline constexpr size_t kMaxEnvironmentBytes = 1 << 20;
inline constexpr size_t kMaxNoteBytes = 1024;
inline constexpr size_t kMaxLabelBytes = 128;

/// Checks a trajectory against the dimensions of its library: state_dim and action_dim match,
/// states/actions hold whole segments, discounts/penalties are empty or one per segment and
/// non-negative, behaviours (demonstrated steps) empty or one per segment, every number finite, at
/// least one segment, a note of at most kMaxNoteBytes and a label of at most kMaxLabelBytes.
/// kInvalidArgument says what is wrong.
Status ValidateTrajectory(const records::Trajectory& t, uint32_t state_dim, uint32_t action_dim);

/// Checks a library record: valid name, robot known, state_dim/action_dim positive and at most
/// 64, metric weights empty or one finite positive value per state coordinate, group_size
/// dividing state_dim, kind, environment id, description and environment within their
/// kMax...Bytes and UTF-8 (the records' text is protobuf strings).
Status ValidateLibrary(const records::Library& library);

/// Most nodes a terrain may have: 16 million, 64 MB of heights (4000 x 4000 nodes; a 3-board
/// course at 5 mm has 361 x 121).
inline constexpr uint64_t kMaxTerrainNodes = 16'000'000;

/// Farthest a terrain's corner may lie from the origin, in x and in y (m): a course's own frame,
/// not a map's (the planners index their lattices from it in integers).
inline constexpr double kMaxTerrainCoordinate = 1e6;
/// Longest a terrain may be along x or y (m): (nx - 1) * resolution, (ny - 1) * resolution. 4000
/// nodes at 5 mm; an 8-board course is 4.8 m. What the planners hold per terrain grows with its
/// area (the footstep planner's features every 2 cm).
inline constexpr double kMaxTerrainExtent = 20.0;

/// Checks a terrain record (thesis 3.4, drivers/dog/heightmap.h): valid name (ValidateTerrainName),
/// resolution finite and in [1e-4, 1] m, x0 and y0 finite and within kMaxTerrainCoordinate of 0, nx
/// and ny at least 2 with nx * ny at most kMaxTerrainNodes and each side at most
/// kMaxTerrainExtent, heights holding exactly nx * ny values, every one finite.
/// kInvalidArgument says what is wrong, naming the first bad index ("heights[1234] is not
/// finite").
Status ValidateTerrain(const records::Terrain& terrain);

/// Checks a transfer basis record (records.proto TransferBasis): valid name
/// (ValidateTerrainName's rules), feature_size and components >= 1, mean holding feature_size
/// numbers, basis feature_size * components, energy at least components, every number finite.
/// kInvalidArgument naming the field otherwise.
Status ValidateTransferBasis(const records::TransferBasis& basis);

/// Numbers per observed transition of a library (model update, thesis 3.3.2): the state, the
/// action and the next state, 2 * state_dim + action_dim (10 for the maze).
uint32_t ObservationWidth(const records::Library& library);

/// Shortest text that reads back as `v` ("NaN", "inf" for those), for error messages that
/// show exactly the value that was sent.
std::string FormatDouble(double v);

/// A change of one segment's discount and penalty (trial feedback, thesis 3.3.1 / 3.4.2).
struct SegmentChange {
  uint64_t trajectory = 0;
  uint32_t index = 0;  ///< position of the segment within its trajectory
  double discount = 0;
  double penalty = 0;
};

/// A client's mutation request: the wire's (client_id, request_id), unique per request (client
/// ids are random per process, request ids start at a random point; idl/dds/rpc_client.h).
/// A zero client names no request.
struct RequestKey {
  uint64_t client = 0;
  uint64_t request = 0;
};

/// How long the request journal keeps an answer (Store::Journaled): far beyond any client's
/// deadline (the longest, a growth request, waits 300 s), so that a retry never outlives it.
inline constexpr int64_t kAnswerRetentionMs = 3'600'000;

/// A change committed to a store through another Store object (another server, perhaps on
/// another host), as Store::Watch reports it.
struct StoreChange {
  enum class Kind {
    kLibrary,        ///< the library `name` was created, changed, replaced or deleted
    kTerrain,        ///< the terrain `name` was stored or deleted
    kTransferBasis,  ///< the transfer basis `name` was stored
    kAll,            ///< changes may have been missed (the watch lost its connection): reread all
    kWork,           ///< shared work of kind `name` waits to be claimed: a batch was opened, or
                     ///< an item handed on (its lease ended by its holder)
  };
  Kind kind = Kind::kAll;
  std::string name;  ///< empty for kAll
};

/// A running Store::Watch; destroying it stops the watch (its callback is not called after the
/// destructor returns).
class StoreWatch {
 public:
  virtual ~StoreWatch() = default;
};

/// Shared batch work (Store::OpenWorkBatch and the calls after it): a request's work split into
/// items that every server on the store may claim and do, each item held by one server at a
/// time for a lease it renews while it works; an item whose server stops renewing (it died) is
/// claimed again by another once its lease has run out. A batch is named by the request that
/// opened it.
struct WorkItem {
  enum class State : int {
    kPending = 0,    ///< not claimed yet
    kRunning = 1,    ///< claimed by `owner` until lease_until_unix_ms
    kDone = 2,       ///< finished: `result` holds what it made
    kFailed = 3,     ///< finished without its work: `result` says why
    kCancelled = 4,  ///< its batch was cancelled before it finished
  };
  RequestKey batch;
  uint32_t index = 0;  ///< 0 .. WorkBatch::items - 1
  State state = State::kPending;
  std::string owner;  ///< the server holding it (running) or that finished it; empty when pending
  int64_t lease_until_unix_ms = 0;  ///< running: when another server may claim it
  uint32_t attempts = 0;            ///< claims so far (more than 1: taken over)
  int64_t started_unix_ms = 0;      ///< the last claim
  int64_t finished_unix_ms = 0;     ///< 0 until finished
  std::string result;               ///< done or failed: the worker's record
};

/// A batch of shared work and what it is done from.
struct WorkBatch {
  RequestKey key;    ///< the request that opened it
  std::string kind;  ///< what its items are ("transfer-batch")
  std::string spec;  ///< the record its items are done from (a TransferBatchSpec)
  uint32_t items = 0;
  std::string owner;  ///< the server that opened it
  int64_t created_unix_ms = 0;
  bool cancelled = false;
  /// Items by state (ListWorkBatches): pending, running, done, failed, cancelled.
  uint32_t counts[5] = {0, 0, 0, 0, 0};
};

/// Most items of one work batch.
inline constexpr uint32_t kMaxWorkItems = 4096;
/// Most bytes of a batch's spec, and of an item's result.
inline constexpr size_t kMaxWorkRecordBytes = 1 << 20;

/// The persistent store of libraries and terrains.
///
/// Every mutation is one transaction: it is applied whole or not at all, and is durable when it
/// returns ok. A mutation of a library bumps that library's version by one; terrains have no
/// version (a replaced terrain is simply replaced). Readers see one consistent version of a
/// library (never half a mutation). Several Store objects, in this or other processes, may open
/// the same store; one of them may write while the others read (a CLI beside the server).
///
/// A stored record that fails its checksum or does not parse is reported as kDataLoss naming
/// the library and trajectory, or the terrain; it never crashes the caller. A mutation that
/// finds the store's disk full (or a file-size or quota limit) fails with kResourceExhausted
/// saying so, and stores nothing of itself; the store stays readable and later mutations that
/// fit go on.
///
/// Thread-safety: a Store object may be used from several threads; calls are serialised.
class Store {
 public:
  Store() = default;
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;
  virtual ~Store() = default;

  /// Creates an empty library. `library.version` is ignored and set to 1, `created_unix_ms` to
  /// now when 0. Returns the stored record. kAlreadyExists if the name is taken,
  /// kInvalidArgument if ValidateLibrary fails.
  virtual StatusOr<records::Library> CreateLibrary(const records::Library& library) = 0;

  /// All libraries with their trajectory, pair and observation counts, sorted by name. A library
  /// whose record is damaged is listed too, with only its name, version and counts, and `error`
  /// saying what is wrong, so that one damaged record hides nothing else.
  virtual StatusOr<std::vector<records::LibrarySummary>> ListLibraries() = 0;

  /// One library's summary. kNotFound if there is none of that name.
  virtual StatusOr<records::LibrarySummary> GetLibrary(std::string_view name) = 0;

  /// A library and all its trajectories (ordered by id) as of one version. kNotFound,
  /// kDataLoss for a corrupt record.
  virtual StatusOr<records::LibraryFile> LoadLibrary(std::string_view name) = 0;

  /// Deletes a library and its trajectories. kNotFound if there is none of that name.
  virtual Status DeleteLibrary(std::string_view name) = 0;

  /// Appends trajectories; their ids are assigned (next free ids, in order) and written back
  /// into `*trajectories`. Each is checked with ValidateTrajectory first; one bad trajectory
  /// rejects the whole call (kInvalidArgument naming its position). Returns the new version.
  virtual StatusOr<uint64_t> AddTrajectories(std::string_view library,
                                             std::vector<records::Trajectory>* trajectories) = 0;

  /// Stores a whole library file as library `file.library().name()`: a new library, or, with
  /// `replace`, one that replaces an existing library of that name (its version continues from
  /// the old one). Trajectory ids in the file are kept when they are unique and non-zero,
  /// otherwise renumbered 1, 2, .... kAlreadyExists without `replace`. Returns the new version.
  virtual StatusOr<uint64_t> ImportLibrary(const records::LibraryFile& file, bool replace) = 0;

  /// Sets discount and penalty of existing segments. kNotFound naming the first segment that
  /// does not exist (and nothing is changed). Returns the new version.
  virtual StatusOr<uint64_t> UpdateSegments(std::string_view library,
                                            const std::vector<SegmentChange>& changes) = 0;

  /// Trial feedback in one transaction: sets discount and penalty of existing segments as
  /// UpdateSegments does, and appends `observations` (observed transitions for model update,
  /// thesis 3.3.2; ObservationWidth numbers each, every one finite) to the library's. Either
  /// may be empty. kInvalidArgument for observations of the wrong size or a non-finite number,
  /// kNotFound as UpdateSegments; nothing is changed then. Returns the new version.
  virtual StatusOr<uint64_t> RecordFeedback(std::string_view library,
                                            const std::vector<SegmentChange>& changes,
                                            std::span<const double> observations) = 0;

  /// All observations of a library, in the order they were recorded, ObservationWidth numbers
  /// each (empty when there are none). kNotFound, kDataLoss naming a damaged batch. Deleting
  /// or replacing (import) a library deletes its observations; export does not carry them.
  virtual StatusOr<std::vector<double>> LoadObservations(std::string_view library) = 0;

  /// Stores a terrain (thesis 3.4: the server plans on the ground the robot walks on) under
  /// `terrain.name()`: a new one, or, with `replace`, one that replaces the terrain of that name
  /// (also when the old record is damaged). `created_unix_ms` is set to now when 0. Returns the
  /// stored terrain's summary. kInvalidArgument if ValidateTerrain fails, kAlreadyExists if the
  /// name is taken and `replace` is false; nothing is changed then.
  virtual StatusOr<records::TerrainSummary> PutTerrain(const records::Terrain& terrain,
                                                       bool replace) = 0;

  /// Summaries of all terrains, sorted by name, without reading their heights. A terrain whose
  /// stored record is damaged is listed too, with `error` saying what is wrong and whatever of
  /// its summary could still be read, so that one damaged record hides nothing else. Listing
  /// does not read the heights, so it finds a record of the wrong size but not one damaged in
  /// place; LoadTerrain checks the whole record.
  virtual StatusOr<std::vector<records::TerrainSummary>> ListTerrains() = 0;

  /// One terrain with its heights. kInvalidArgument for a bad name, kNotFound if there is none
  /// of that name, kDataLoss naming the terrain when its record fails its checksum or does not
  /// parse.
  virtual StatusOr<records::Terrain> LoadTerrain(std::string_view name) = 0;

  /// Deletes a terrain. kNotFound if there is none of that name. kFailedPrecondition naming the
  /// library when a ROBOT_DOG library's environment_id is `name` (a step library was planned on
  /// it), kDataLoss naming the library when a library record is too damaged to tell; nothing
  /// is deleted then. Delete or re-import the library first.
  virtual Status DeleteTerrain(std::string_view name) = 0;

  /// Stores a transfer basis under `basis.name()`, replacing one of that name (also a damaged
  /// one). Its version is set to 1 more than the replaced one's (1 when new), `created_unix_ms`
  /// to now when 0. Returns the version. kInvalidArgument if ValidateTransferBasis fails;
  /// nothing is changed then.
  virtual StatusOr<uint64_t> PutTransferBasis(const records::TransferBasis& basis) = 0;

  /// The transfer basis of that name. kInvalidArgument for a bad name, kNotFound if there is
  /// none, kDataLoss naming it when its record fails its checksum, does not parse or is invalid.
  virtual StatusOr<records::TransferBasis> LoadTransferBasis(std::string_view name) = 0;

  /// The request journal. Runs `body` in one transaction together with the mutations it makes
  /// through this store and, when `key` names a request, records the answer `body` returns as
  /// that request's (FindAnswer): the mutations and the answer are durable together or not at
  /// all. When `body` fails (or the commit does), every mutation it made is rolled back and its
  /// status returned. Only this store's calls may be made in `body`, from the calling thread;
  /// other threads' calls wait until it is done. A call in `body` that fails is undone alone
  /// (a savepoint), unless SQLite rolled the whole transaction back (a full disk): then every
  /// later call in `body` fails with kIo and so does Journaled, and nothing is stored.
  /// kAlreadyExists when `key`'s answer is recorded already (nothing of `body` is stored then);
  /// kFailedPrecondition on a read-only store or when called within `body`. Answers older than
  /// kAnswerRetentionMs are forgotten as new ones are recorded.
  virtual Status Journaled(RequestKey key,
                           const std::function<StatusOr<records::MutationAnswer>()>& body) = 0;

  /// The answer recorded for request `key` by Journaled, or nullopt when there is none (never
  /// applied, or forgotten). kDataLoss when the recorded answer is damaged.
  virtual StatusOr<std::optional<records::MutationAnswer>> FindAnswer(RequestKey key) = 0;

  /// Writes a consistent copy of the store to `path`: one committed version of it (never half a
  /// mutation), read without holding up this store's other calls or other processes' writes.
  /// `path` must be absolute, its folder must exist, and it must not be the store itself or one
  /// of its companion files. The copy is written beside `path` and renamed onto it when whole,
  /// so a failed backup leaves nothing behind and nothing it replaced lost. Returns what the
  /// copy holds. kInvalidArgument for a relative path or the store's own files, kAlreadyExists
  /// when `path` exists and `replace` is false, kIo when it cannot be written (a missing or
  /// unwritable folder, a full disk).
  virtual StatusOr<records::BackupReport> Backup(const std::string& path, bool replace) = 0;

  /// Checks every stored record (libraries, trajectories, observation batches, terrains, the
  /// request journal's answers, transfer bases) at one committed version: checksum, parse, and
  /// that it matches its row, plus the database's own quick check. Damage is reported in the
  /// result, by library and trajectory (or terrain, basis), not as an error; an error (kIo,
  /// kUnavailable) means the check could not run. Holds up no other call while it reads.
  virtual StatusOr<records::VerifyReport> Verify() = 0;

  /// Opens batch `batch.key` with `batch.items` pending items (1..kMaxWorkItems; kind, spec,
  /// owner as given; created now; not cancelled), unless a batch of that key is open already
  /// (a retry of its request, perhaps on another server): then nothing changes. Returns whether
  /// it was opened now. Batches created more than kAnswerRetentionMs ago with no item pending
  /// or running are deleted. kInvalidArgument for a key of client 0 (it names no request), no items
  /// or too many, a spec of more than kMaxWorkRecordBytes.
  virtual StatusOr<bool> OpenWorkBatch(const WorkBatch& batch) = 0;

  /// Claims one item for `owner` until now + `lease_ms`: a pending item, or a running one whose
  /// lease has run out, of a batch not cancelled (of batch `only` alone when it names one; of
  /// the oldest batch first otherwise, in index order; of batches of `kind` alone when it is not
  /// empty: a server's pool of workers for one kind of work). Other servers' claims at the same
  /// time never take the same item (PostgreSQL: SELECT ... FOR UPDATE SKIP LOCKED, outside the
  /// store's write lock). Running items of cancelled batches whose lease has run out are set
  /// cancelled on the way. Returns the claimed item (its spec: LoadWorkBatch), or nullopt when
  /// there is none to claim.
  virtual StatusOr<std::optional<WorkItem>> ClaimWork(std::string_view owner, int64_t lease_ms,
                                                      RequestKey only = {},
                                                      std::string_view kind = {}) = 0;

  /// Extends the lease of a running item `claim` (ClaimWork's answer: its batch, index, owner
  /// and attempts name the claim) to now + `lease_ms` (0 or less: ends it now, so that the next
  /// claim takes the item: a server that stops hands its items on). Returns whether the item's
  /// batch was cancelled (the worker should stop). kFailedPrecondition when the item is not
  /// running under that claim any more (its lease ran out and another claim took it, perhaps
  /// of the same server).
  virtual StatusOr<bool> RenewWork(const WorkItem& claim, int64_t lease_ms) = 0;

  /// Finishes the running item `claim` as `state` (done, failed or cancelled) with `result` (at
  /// most kMaxWorkRecordBytes). May be called within a Journaled body, so that the item
  /// finishes in the transaction that stores what it made. kFailedPrecondition when the item
  /// is not running under that claim (taken over: what the body stored is rolled back with
  /// it), kInvalidArgument for a state that is not final.
  virtual Status FinishWork(const WorkItem& claim, WorkItem::State state,
                            std::string_view result) = 0;

  /// Ends every running item's lease now, so that the next claim takes it: for a store one
  /// server holds alone, at that server's start, when every claim left running is its dead
  /// predecessor's.
  virtual Status ExpireWorkLeases() = 0;

  /// Marks a batch cancelled and its pending items cancelled; running items finish or are
  /// cancelled by their workers (RenewWork tells them). kNotFound when there is no such batch.
  virtual Status CancelWorkBatch(RequestKey batch) = 0;

  /// A batch with its spec and counts. kNotFound, kDataLoss for a damaged spec.
  virtual StatusOr<WorkBatch> LoadWorkBatch(RequestKey batch) = 0;
  /// Every batch kept, oldest first, with counts but without specs.
  virtual StatusOr<std::vector<WorkBatch>> ListWorkBatches() = 0;
  /// A batch's items in index order, with results. kNotFound, kDataLoss for a damaged result.
  virtual StatusOr<std::vector<WorkItem>> ListWork(RequestKey batch) = 0;

  /// Calls `on_change` for every change committed through any other Store object on this store
  /// (other servers, any host), in commit order, soon after each commit, on a thread of the
  /// watch's own, until the watch is destroyed; changes made through this object are not
  /// reported. kUnimplemented for a backend one server serves alone (SQLite: a file, held by
  /// one server), kUnavailable when the watch cannot start. `on_change` must not call Watch.
  virtual StatusOr<std::unique_ptr<StoreWatch>> Watch(
      std::function<void(const StoreChange&)> on_change) {
    (void)on_change;
    return Status::Unimplemented(Describe() + ": changes are not watched (one server per store)");
  }

  /// Where the store lives (a file path for SQLite), for logs and status replies.
  virtual std::string Describe() const = 0;

  /// The store's size on disk, bytes: for SQLite the database file and its write-ahead log
  /// (page_count * page_size once checkpointed, plus the log's frames). Reads only the files'
  /// sizes: takes no lock and waits for no transaction. kIo when the database file is gone.
  virtual StatusOr<uint64_t> SizeBytes() const = 0;
};

}  // namespace trajlib::storage
