// Typed calls to a trajlib server over DDS, with deadlines and retries: what the CLI, the robot
// clients and the tests use.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "idl/dds/service_traits.h"
#include "idl/status.h"
#include "records.pb.h"

namespace trajlib::client {

struct ClientOptions {
  uint32_t domain = 0;
  /// How long to wait for a server to appear on the domain, per service, at its first use.
  std::chrono::nanoseconds connect_timeout = std::chrono::seconds(5);
  /// Deadline of each call, retries included.
  std::chrono::nanoseconds call_timeout = std::chrono::seconds(10);
  /// The first attempt of a call waits this long before the request is sent again; library
  /// and trajectory calls (bulk payloads) wait at least half their deadline.
  std::chrono::nanoseconds first_attempt = std::chrono::milliseconds(500);
  /// Deadline of a growth request (planning can take a while); it is sent again only after
  /// half of it. A footstep plan's deadline is its time limit plus call_timeout.
  std::chrono::nanoseconds grow_timeout = std::chrono::seconds(300);
  /// Deadline of a policy query, retries included, and of its first attempt (0: call_timeout
  /// and first_attempt). A robot's control loop wants to know within a few periods that the
  /// server is gone.
  std::chrono::nanoseconds policy_timeout{0};
  std::chrono::nanoseconds policy_first_attempt{0};
  /// Policy queries poll this long for their reply before blocking (dds::CallOptions::spin):
  /// lower latency for a robot whose control loop owns a core; leave 0 when many clients share
  /// few cores.
  std::chrono::nanoseconds policy_spin = std::chrono::microseconds(100);
  /// Told when a call begins to wait for a server to appear on the domain (true; at each
  /// service's first use, for at most connect_timeout) and when that wait ends, whether a
  /// server came or not (false). Called on the calling thread. Empty: nobody is told.
  /// (progress.h's ServerWaitProgress shows the wait on a terminal.)
  std::function<void(bool waiting)> on_server_wait;
};

struct ServerStatus {
  std::string server_version;
  uint32_t libraries = 0;
  double uptime_s = 0;
  uint64_t policy_queries = 0;
  std::string store;
  uint64_t server_id = 0;  ///< the answering server's AnnouncedServer::id (0: none announced)
  /// What an operator watches (requests, errors, policy latency, queues, store, libraries);
  /// has_metrics false for a server that reports none (an older one).
  records::ServerMetrics metrics;
  bool has_metrics = false;
};

/// A server as it announces itself on trajlib/servers (trajlib.idl ServerAnnounce).
struct AnnouncedServer {
  uint64_t id = 0;    ///< random per server process
  std::string store;  ///< absolute path of its store on its host
  std::string host;
  int32_t pid = 0;
  std::string version;
  double uptime_s = 0;        ///< since its announced start, by this host's clock (s)
  bool shared_store = false;  ///< started with --shared-store
  bool listening = false;     ///< still starting: listening for other servers
};

struct PolicyResult {
  std::vector<double> action;
  uint64_t segment = 0;
  double distance = 0;
};

struct AddResult {
  uint64_t version = 0;
  std::vector<uint64_t> ids;
};

/// What the server stored of one demonstration (records.DemonstrationAdded) and the library's
/// version after it.
struct DemonstrationResult {
  uint64_t version = 0;
  records::DemonstrationAdded added;
};

enum class Outcome : int32_t { kSuccess = 0, kFailure = 1, kStall = 2, kRepeated = 3 };

/// How the server grows a library (trajlib.idl GrowRequest).
enum class GrowMode : int32_t {
  kInitial = 1,  ///< from the layout's start, then `extra` more from states near that path
  kFrom = 2,     ///< from the given states in order, until one admits a plan (backing up)
};

struct GrowResult {
  uint64_t version = 0;
  uint32_t added = 0;  ///< trajectories added
  uint32_t tried = 0;  ///< plans attempted
  std::string planner_status;
  uint64_t pairs = 0;  ///< of the library afterwards
  double planning_s = 0;
  uint64_t model_observations = 0;  ///< with model update: observed transitions planned on
  uint64_t model_steps = 0;         ///< with model update: model steps taken from them
};

struct FeedbackResult {
  uint64_t version = 0;
  uint32_t updated = 0;       ///< distinct segments discounted
  uint32_t observed = 0;      ///< transitions stored from this call
  uint64_t observations = 0;  ///< the library's stored transitions afterwards
};

/// A footstep planning request (trajlib.idl FootstepRequest).
struct FootstepQuery {
  std::vector<double> start;  ///< 12 numbers: foot centres FL FR HL HR, x y z each
  double goal_x = 0;
  double goal_y = 0;
  double goal_radius = 0;   ///< m; 0: 0.05
  int first_leg = -1;       ///< 0..3 moves first; -1 any
  double time_limit_s = 0;  ///< 0: the server's default
  double max_slope = 0;     ///< rad; 0: the server's default
  bool add = false;         ///< add the plan to the library
};

struct FootstepResult {
  std::string planner_status;  ///< EXACT_SOLUTION, APPROXIMATE_SOLUTION, TIMEOUT, ...
  std::string message;
  std::vector<double> steps;  ///< 4 per step: leg, target x y z
  uint64_t trajectory = 0;    ///< id of the added trajectory (0 when not added)
  uint64_t version = 0;
  double planning_s = 0;
  double cost = 0;
  double epsilon = 0;
  double goal_distance = 0;
  uint64_t expansions = 0;
};

/// The server's progress on a transfer service call (trajlib/transfer/control).
struct TransferProgress {
  std::string stage;  ///< "loading", "basis", "matching", "storing", "searching", "batch"
  uint32_t done = 0;  ///< of `total` units of the stage
  uint32_t total = 0;
  /// A batch's terrains finished (stored or failed) of terrains_total, and the steps matched on
  /// them; 0 for the other ops (and from a server that does not report them).
  uint32_t terrains_done = 0;
  uint32_t terrains_total = 0;
  uint64_t steps_matched = 0;
};

/// How a transfer service call (FitTransferBasis, TransferLibraries, SearchTransferred) shows
/// progress and stops. While the call waits, a thread of the call's own asks the server every
/// `interval` for the request's progress and hands it to `progress` (called on that thread;
/// best-effort: a progress reply that does not come is skipped), and once `*cancel` is true asks
/// the server to cancel the request; the call then ends with the server's kCancelled (the
/// server stores nothing) unless the request was done already.
struct TransferWatch {
  std::function<void(const TransferProgress&)> progress;
  const std::atomic<bool>* cancel = nullptr;
  std::chrono::milliseconds interval{250};
};

/// Where a search over a transferred library starts and ends (trajlib.idl TransferOpSearch).
struct SearchQuery {
  double start_x = 0;  ///< m: the trunk's centre of the standing stance the search starts from
  double start_y = 0;
  double start_yaw = 0;  ///< rad
  double goal_x = 0;     ///< m: the feet's centroid must reach the goal
  double goal_y = 0;
  bool replace = false;  ///< over an existing path library
};

/// Numbers of observed transitions one feedback request carries at most (trajlib.idl: 65536).
inline constexpr size_t kMaxFeedbackObservationNumbers =
    dds::FeedbackBounds::kMaxObservationNumbers;

/// How often a batch transfer or growth request (Client::TransferBatch, Client::Grow) is sent
/// again while it runs, so that after its server dies another server of a shared store hears it,
/// joins its work and answers (server/service/README.md, "Batch", "Growth").
inline constexpr std::chrono::seconds kBatchResend{5};

/// A connection to the trajlib server on one DDS domain.
///
/// Every call returns the server's verdict as a Status: its code is the reply's status code
/// and its message the reply's error. kDeadlineExceeded when no server answered in time,
/// kInvalidArgument for arguments the wire cannot carry (checked before sending),
/// kFailedPrecondition naming both when a service's replies come from two servers
/// (dds::ServerMatch; servers that all announce a shared store are one).
/// Endpoints of a service are created at its first use. Thread-compatible: one thread at a
/// time (make one Client per thread).
class Client {
 public:
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;
  ~Client();

  /// Creates the DDS participant. Uses CYCLONEDDS_URI for the Cyclone configuration.
  static StatusOr<std::unique_ptr<Client>> Connect(const ClientOptions& options);

  StatusOr<ServerStatus> GetStatus();
  /// Every server announced on the domain, by id: waits up to connect_timeout for the first
  /// announcement, then until none is new for kServersSettleMs and none is still listening
  /// (deciding whether it starts; within connect_timeout). A server killed on this host
  /// is left out at once, one killed elsewhere when its DDS lease runs out.
  /// kDeadlineExceeded when no server announced itself within connect_timeout.
  StatusOr<std::vector<AnnouncedServer>> ListServers();
  /// How long ListServers listens on after the latest new announcement (ms): the servers of
  /// one domain are discovered together, within milliseconds of each other on one host.
  static constexpr int kServersSettleMs = 250;
  StatusOr<std::vector<records::LibrarySummary>> ListLibraries();
  StatusOr<records::LibrarySummary> GetLibrary(std::string_view name);
  /// Creates an empty library; metric weights empty means the robot's default; `environment`
  /// (a maze layout's JSON) is stored with it so that the server can plan for it. Returns the
  /// version.
  StatusOr<uint64_t> CreateLibrary(const records::Library& library);
  Status DeleteLibrary(std::string_view name);
  /// Stores a whole library (its name and robot from file.library()). Returns the version.
  StatusOr<uint64_t> ImportLibrary(const records::LibraryFile& file, bool replace);
  StatusOr<records::LibraryFile> ExportLibrary(std::string_view name);
  /// The library's summary and every trajectory's id, origin, pairs, creation time and note
  /// (not its numbers), all at one version: small where an export of a large library is not.
  StatusOr<records::TrajectoryCatalog> ListTrajectories(std::string_view name);
  StatusOr<AddResult> AddTrajectories(std::string_view library,
                                      const std::vector<records::Trajectory>& trajectories);
  /// Uploads a demonstration recorded on `terrain` (a terrain in the store) into `library`, a
  /// dog behaviour library that the server creates when it does not exist; the server checks
  /// and segments it (LibraryAddDemonstration, idl/trajlib.idl); `whole` keeps it one behaviour.
  /// One mutation, applied once also when retried.
  StatusOr<DemonstrationResult> AddDemonstration(std::string_view library, std::string_view terrain,
                                                 const records::Recording& recording, bool whole);
  /// Reports how a trial that used `segments` ended; discount_step 0 is the server's default.
  /// Returns the number of segments discounted.
  StatusOr<uint32_t> Feedback(std::string_view library, std::span<const uint64_t> segments,
                              Outcome outcome, double discount_step = 0);
  /// As above, and stores `observations` with the library for model update (thesis 3.3.2):
  /// transitions observed in the trial, each state, action and next state (maze: 10 numbers),
  /// at most kMaxFeedbackObservationNumbers numbers per call.
  StatusOr<FeedbackResult> Feedback(std::string_view library, std::span<const uint64_t> segments,
                                    Outcome outcome, std::span<const double> observations,
                                    double discount_step = 0);
  /// Asks the server to plan trajectories and add them (thesis 3.3.1). `states` holds maze
  /// states, 4 numbers each (kFrom); `extra` and `seed` are for kInitial; time_limit_s per plan
  /// (0: the server's default). kFailedPrecondition when the library has no environment.
  /// `model_update`: plan on the simulator corrected by the library's observed transitions.
  StatusOr<GrowResult> Grow(std::string_view library, GrowMode mode, std::span<const double> states,
                            uint32_t extra = 0, uint64_t seed = 0, double time_limit_s = 0,
                            bool model_update = false);
  /// Thesis 3.4.2: `segment` was chosen too often in one trial, the last time from `state`; the
  /// server raises its penalty so that a query from `state` answers the second-best segment.
  /// Returns the segment's new penalty. kFailedPrecondition when there is no other segment.
  StatusOr<double> PenalizeRepeated(std::string_view library, uint64_t segment,
                                    std::span<const double> state);
  /// Plans footsteps on the terrain of a dog step library (thesis 3.4.1), and with query.add adds
  /// the plan to it. kInvalidArgument with the planner's reason for a start it cannot stand in.
  StatusOr<FootstepResult> PlanFootsteps(std::string_view library, const FootstepQuery& query);

  /// Fits the server's PCA basis of local features (thesis 4.4.1, fig 4.5) on `terrains` (stored
  /// terrains; empty: the stored basis, else one generated course of every terrain kind) and
  /// stores it as "default". kNotFound naming a terrain that is not stored.
  StatusOr<records::TransferBasisReport> FitTransferBasis(const std::vector<std::string>& terrains,
                                                          const TransferWatch& watch = {});
  /// Transfers dog libraries (kind "behaviour" or "step", each on a stored terrain) onto the
  /// stored terrain `terrain` (thesis 4.4, `algorithm` 1: one match per step; 4.5, 2: every
  /// match, behaviours modified where needed) and stores the matched steps as library
  /// `out` (kind "behaviour", on `terrain`); `replace` over an existing `out`. kInvalidArgument
  /// (from the server) for an algorithm other than 1 or 2; kNotFound naming
  /// an unknown library or terrain, kFailedPrecondition for a source of another robot or kind,
  /// kAlreadyExists for an existing `out` without `replace`, kCancelled when cancelled (nothing
  /// stored). One mutation, applied once also when retried.
  StatusOr<records::TransferReport> TransferLibraries(const std::vector<std::string>& sources,
                                                      std::string_view terrain,
                                                      std::string_view out, bool replace,
                                                      const TransferWatch& watch = {},
                                                      int algorithm = 1);
  /// Searches the topological graph of a transferred library's steps (thesis 4.4.1) from the
  /// standing stance at the query's start to its goal, the server's footstep planner filling
  /// the gaps, and stores a found path as library `path`. Not found is ok with found false
  /// (nothing stored). Errors as TransferLibraries's; kInvalidArgument for a start off the
  /// terrain.
  StatusOr<records::SearchReport> SearchTransferred(std::string_view library,
                                                    const SearchQuery& query, std::string_view path,
                                                    const TransferWatch& watch = {});

  /// A batch transfer (trajlib.idl TransferOpBatch): `spec`'s sources transferred onto each of
  /// its terrains as OUT-TERRAIN (and with a target's search, the path OUT-TERRAIN-path), several
  /// terrains at once, each stored as soon as it is done. Cancelled through `watch`, the answer
  /// is ok with report.cancelled, the finished terrains stored and the others not begun or
  /// stopped before storing anything. A failed terrain is its row's status "failed" and error.
  /// Refusals, nothing stored: kInvalidArgument for a bad spec (transfer_batch.h
  /// CheckBatchSpec), kNotFound naming a library or terrain, kAlreadyExists naming an
  /// OUT-TERRAIN that exists without replace, kUnimplemented for an algorithm the server lacks.
  /// One mutation, applied once also when retried. Its deadline: grow_timeout per terrain, plus
  /// call_timeout.
  StatusOr<records::TransferBatchReport> TransferBatch(const records::TransferBatchSpec& spec,
                                                       const TransferWatch& watch = {});
  /// Every client's transfer requests running and recently finished (TransferControlList).
  StatusOr<records::TransferJobList> TransferJobs();

  /// Terrains in the store (thesis 3.4).
  /// A consistent copy of the server's store written to `path` on the server's host (absolute;
  /// storage::Store::Backup), replacing a file there only with `replace`. Timed as a planning
  /// call of unknown length (grow_timeout).
  StatusOr<records::BackupReport> Backup(const std::string& path, bool replace);
  /// Every record of the server's store checked (storage::Store::Verify); damage is in the
  /// report, not an error.
  StatusOr<records::VerifyReport> Verify();

  StatusOr<std::vector<records::TerrainSummary>> ListTerrains();
  StatusOr<records::Terrain> GetTerrain(std::string_view name);
  /// Stores `terrain` under terrain.name(); kAlreadyExists without `replace`.
  Status ImportTerrain(const records::Terrain& terrain, bool replace);
  /// kFailedPrecondition while a dog library names the terrain.
  Status DeleteTerrain(std::string_view name);

  /// The policy's action for `state`.
  StatusOr<PolicyResult> Query(std::string_view library, std::span<const double> state);
  /// The same into `*out`, for a robot's control loop: after the first call (and while the
  /// action's length does not grow) trajlib's code allocates nothing per call; the request and
  /// reply samples and out->action's storage are reused (Cyclone still allocates the serialised
  /// request as it writes it). On error *out is unchanged.
  Status Query(std::string_view library, std::span<const double> state, PolicyResult* out);

  uint64_t client_id() const;

  /// What the policy queries' replies have been, for measuring: replies taken, replies to an
  /// earlier request (a second answer to one request, or a late answer to a retried one), and
  /// requests sent again. Zeros before the first query.
  struct PolicyCounters {
    uint64_t replies_taken = 0;
    uint64_t stale_replies = 0;
    uint64_t retries = 0;
  };
  PolicyCounters policy_counters() const;

 private:
  struct Impl;
  explicit Client(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace trajlib::client
