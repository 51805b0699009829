// The transfer service (see transfer_handler.h).
#include "server/service/transfer_handler.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/terrain_record.h"
#include "idl/dds/entity.h"
#include "idl/dds/payload.h"
#include "idl/dds/rpc_server.h"
#include "idl/plural.h"
#include "server/dog/footstep_planner.h"
#include "server/dog/transfer/basis_record.h"
#include "server/dog/transfer/default_basis.h"
#include "server/dog/transfer/library_transfer.h"
#include "server/service/answers.h"
#include "server/service/transfer_ops.h"

namespace trajlib::service {
namespace {

using dds::SetPayload;
using dds::ViewString;
using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// A stored terrain as a heightmap; kNotFound (or, for a library's own terrain, `gone`'s
/// kFailedPrecondition) naming it when it is not in the store.
StatusOr<dog::Heightmap> LoadHeightmap(storage::Store& store, const std::string& name,
                                       const std::string& missing_context = "") {
  StatusOr<records::Terrain> record = store.LoadTerrain(name);
  if (!record.ok()) {
    if (record.status().code() == StatusCode::kNotFound) {
      if (!missing_context.empty()) {
        return Status::FailedPrecondition(missing_context + ": terrain '" + name +
                                          "' is not in the store");
      }
      return Status::NotFound("terrain '" + name +
                              "' is not in the store (trajlib terrain import)");
    }
    return record.status();
  }
  return dog::TerrainFromRecord(*record);
}

/// A library of the store, whole; kNotFound naming it.
StatusOr<records::LibraryFile> LoadLibraryFile(storage::Store& store, const std::string& name) {
  StatusOr<records::LibraryFile> file = store.LoadLibrary(name);
  if (!file.ok() && file.status().code() == StatusCode::kNotFound) {
    return Status::NotFound("no library '" + name + "'");
  }
  return file;
}

Status CheckDogLibrary(const records::Library& lib, bool steps_too, const char* role) {
  const bool kind_ok = lib.kind() == dog::kBehaviourKind || (steps_too && lib.kind() == "step");
  if (lib.robot() != records::ROBOT_DOG || !kind_ok) {
    return Status::FailedPrecondition(std::string(role) + " '" + lib.name() + "' is a " +
                                      (lib.robot() == records::ROBOT_DOG ? "dog" : "maze") + " '" +
                                      lib.kind() + "' library; it must be a dog " +
                                      (steps_too ? "'behaviour' or 'step'" : "'behaviour'") +
                                      " library");
  }
  if (lib.environment_id().empty()) {
    return Status::FailedPrecondition(std::string(role) + " '" + lib.name() + "' names no terrain");
  }
  return Status::Ok();
}

Status CheckFinite(double v, const char* name) {
  if (!std::isfinite(v)) return Status::InvalidArgument(std::string(name) + " is not finite");
  return Status::Ok();
}

}  // namespace

TransferHandler::TransferHandler(LibraryState* libraries, FootstepHandler* footsteps,
                                 TransferJobs* jobs, const TransferServiceOptions& options,
                                 const WorkClaims& claims)
    : libraries_(libraries), footsteps_(footsteps), jobs_(jobs), options_(options) {
  BatchWorkerOptions workers;
  workers.kind = kBatchWorkKind;
  workers.threads = options_.batch_terrains > 0
                        ? options_.batch_terrains
                        : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  workers.claims = claims;
  workers.stopping = libraries_->stop_planning();
  workers_ = std::make_unique<BatchWorkers>(&libraries_->store(), workers,
                                            [this](HeldWork& held) { RunBatchItem(held); });
}

TransferHandler::~TransferHandler() { workers_->Stop(); }

bool TransferHandler::Stopped(const TransferJob& job) const {
  return job.cancelled() || libraries_->stop_planning()->load(std::memory_order_relaxed);
}

void TransferHandler::Handle(const trajlib_TransferRequest& req, trajlib_TransferReply* rep) {
  ClearReply(rep);
  if (ReplayAnswer<Service>(libraries_->store(), req, rep)) return;
  TransferJobScope scope(jobs_, {req.client_id, req.request_id}, req.op);
  spdlog::debug("transfer op {} ('{}') of client {:016x}, request {}: begins", req.op,
                ViewString(req.name), req.client_id, req.request_id);
  Status st;
  if (scope.job().cancelled()) {
    st = Status::Cancelled("the request was cancelled before it began; nothing was stored");
  } else {
    switch (req.op) {
      case trajlib_TransferOpBasis:
        st = FitBasis(req, rep, scope.job());
        break;
      case trajlib_TransferOpLibraries:
        st = Transfer(req, rep, scope.job());
        break;
      case trajlib_TransferOpSearch:
        st = Search(req, rep, scope.job());
        break;
      case trajlib_TransferOpBatch:
        st = Batch(req, rep, scope.job());
        if (st.code() == StatusCode::kCancelled && !scope.job().cancelled() &&
            libraries_->stop_planning()->load(std::memory_order_relaxed)) {
          // The server stops, not the client: no answer, so that the client's next copy
          // (Client::TransferBatch sends one every kBatchResend) reaches another server of the
          // store, or this one restarted, and joins the batch's work there.
          dds::LeaveUnanswered();
        }
        break;
      default:
        st = Status::InvalidArgument("unknown transfer op " + std::to_string(req.op));
        break;
    }
  }
  scope.set_status(st.ok() ? "ok" : std::string(StatusCodeName(st.code())));
  if (!st.ok()) {
    ClearReply(rep);
    spdlog::warn("transfer op {} ('{}') from client {:016x}: {}", req.op, ViewString(req.name),
                 req.client_id, st.ToString());
  }
  dds::SetReplyStatus(rep, st);
}

void TransferHandler::BasisChanged() {
  std::lock_guard<std::mutex> lock(mutex_);
  basis_ = {};
}

StatusOr<TransferHandler::Basis> TransferHandler::CurrentBasis(TransferJob& job,
                                                               records::TransferBasis* fitted) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (basis_.basis != nullptr) return basis_;
  }
  storage::Store& store = libraries_->store();
  StatusOr<records::TransferBasis> stored = store.LoadTransferBasis(kDefaultBasisName);
  if (stored.ok()) {
    TRAJLIB_ASSIGN_OR_RETURN(dog::transfer::PcaBasis b, dog::transfer::BasisFromRecord(*stored));
    std::lock_guard<std::mutex> lock(mutex_);
    basis_ = {std::make_shared<const dog::transfer::PcaBasis>(std::move(b)), stored->version()};
    return basis_;
  }
  if (stored.status().code() != StatusCode::kNotFound) return stored.status();
  job.Report("basis", 0, 1);
  const std::vector<dog::transfer::BasisTerrain> terrains = dog::transfer::DefaultBasisTerrains();
  TRAJLIB_ASSIGN_OR_RETURN(
      dog::transfer::PcaBasis b,
      dog::transfer::FitBasis(terrains, options_.basis_energy, options_.basis_spacing));
  std::vector<std::string> names;
  for (const auto& t : terrains) names.push_back("generated " + t.name);
  *fitted = dog::transfer::BasisToRecord(b, kDefaultBasisName, names, options_.basis_energy);
  job.Report("basis", 1, 1);
  // Not kept in memory until the caller has stored it.
  return Basis{std::make_shared<const dog::transfer::PcaBasis>(std::move(b)), 0};
}

Status TransferHandler::FitBasis(const trajlib_TransferRequest& req, trajlib_TransferReply* rep,
                                 TransferJob& job) {
  const auto t0 = Clock::now();
  TRAJLIB_ASSIGN_OR_RETURN(const std::vector<std::string> names,
                           ParseNameList(ViewString(req.names), "terrain", Service::kMaxNames));
  storage::Store& store = libraries_->store();
  records::TransferBasis record;
  std::shared_ptr<const dog::transfer::PcaBasis> fitted;
  if (names.empty()) {
    // The stored basis, when there is one; else the server's own.
    StatusOr<records::TransferBasis> stored = store.LoadTransferBasis(kDefaultBasisName);
    if (stored.ok()) {
      record = std::move(stored).value();
    } else if (stored.status().code() != StatusCode::kNotFound) {
      return stored.status();
    }
  }
  if (record.components() == 0) {
    std::vector<dog::transfer::BasisTerrain> terrains;
    std::vector<std::string> described;
    const std::size_t units = names.empty() ? 1 : names.size();
    job.Report("basis", 0, units);
    if (names.empty()) {
      terrains = dog::transfer::DefaultBasisTerrains();
      for (const auto& t : terrains) described.push_back("generated " + t.name);
    } else {
      for (const std::string& name : names) {
        TRAJLIB_ASSIGN_OR_RETURN(dog::Heightmap map, LoadHeightmap(store, name));
        terrains.push_back({name, std::move(map)});
        described.push_back(name);
      }
    }
    if (Stopped(job)) return Status::Cancelled("the basis was cancelled; nothing was stored");
    TRAJLIB_ASSIGN_OR_RETURN(
        dog::transfer::PcaBasis basis,
        dog::transfer::FitBasis(terrains, options_.basis_energy, options_.basis_spacing));
    job.Report("basis", units, units);
    if (Stopped(job)) return Status::Cancelled("the basis was cancelled; nothing was stored");
    record =
        dog::transfer::BasisToRecord(basis, kDefaultBasisName, described, options_.basis_energy);
    fitted = std::make_shared<const dog::transfer::PcaBasis>(std::move(basis));
  }
  records::TransferBasisReport report;
  report.set_name(kDefaultBasisName);
  report.set_components(record.components());
  *report.mutable_energy() = record.energy();
  report.set_training_features(record.training_features());
  *report.mutable_terrains() = record.terrains();
  report.set_energy_target(record.energy_target());
  const bool was_stored = fitted == nullptr;
  std::lock_guard<std::mutex> lock(libraries_->mutations());
  TRAJLIB_RETURN_IF_ERROR(
      store.Journaled({req.client_id, req.request_id}, [&]() -> StatusOr<records::MutationAnswer> {
        uint64_t version = record.version();
        if (fitted != nullptr) {
          TRAJLIB_ASSIGN_OR_RETURN(version, store.PutTransferBasis(record));
        }
        report.set_version(version);
        report.set_seconds(SecondsSince(t0));
        rep->version = version;
        TRAJLIB_RETURN_IF_ERROR(SetPayload(report, &rep->payload));
        return ToAnswer(*rep);
      }));
  if (fitted != nullptr) {
    std::lock_guard<std::mutex> basis_lock(mutex_);
    basis_ = {std::move(fitted), rep->version};
  }
  spdlog::info(
      "transfer basis '{}' version {}{}: {} of {} components reach {:.0f} % of the "
      "energy, from {} on {}",
      kDefaultBasisName, rep->version, was_stored ? " (as stored)" : "", report.components(),
      report.energy_size(), 100 * report.energy_target(),
      Plural(report.training_features(), "feature"),
      Plural(static_cast<std::size_t>(report.terrains_size()), "terrain"));
  return Status::Ok();
}

StatusOr<std::unique_ptr<TransferHandler::Sources>> TransferHandler::LoadSources(
    std::string_view list) {
  auto src = std::make_unique<Sources>();
  TRAJLIB_ASSIGN_OR_RETURN(src->names, ParseNameList(list, "source library", Service::kMaxNames));
  if (src->names.empty()) return Status::InvalidArgument("no source library to transfer from");
  storage::Store& store = libraries_->store();
  for (const std::string& name : src->names) {
    TRAJLIB_ASSIGN_OR_RETURN(records::LibraryFile file, LoadLibraryFile(store, name));
    TRAJLIB_RETURN_IF_ERROR(CheckDogLibrary(file.library(), true, "source library"));
    const std::string& terrain = file.library().environment_id();
    if (src->terrains.count(terrain) == 0) {
      TRAJLIB_ASSIGN_OR_RETURN(dog::Heightmap map,
                               LoadHeightmap(store, terrain, "source library '" + name + "'"));
      src->terrains.emplace(terrain, std::move(map));
    }
    src->trajectories.emplace_back(file.trajectories().begin(), file.trajectories().end());
    src->files.push_back(std::move(file));
    src->joined += (src->joined.empty() ? "" : ",") + name;
  }
  for (std::size_t i = 0; i < src->files.size(); ++i) {
    const std::string& terrain = src->files[i].library().environment_id();
    src->refs.push_back(
        {src->names[i], terrain, &src->terrains.at(terrain), &src->trajectories[i]});
  }
  return src;
}

StatusOr<dog::Heightmap> TransferHandler::LoadTarget(const std::string& name) {
  TRAJLIB_RETURN_IF_ERROR(storage::ValidateTerrainName(name));
  return LoadHeightmap(libraries_->store(), name);
}

Status TransferHandler::CheckAbsent(const std::string& name) {
  StatusOr<records::LibrarySummary> existing = libraries_->store().GetLibrary(name);
  if (existing.ok()) {
    return Status::AlreadyExists("library '" + name + "' exists (replace it with --replace)");
  }
  if (existing.status().code() != StatusCode::kNotFound) return existing.status();
  return Status::Ok();
}

Status TransferHandler::CheckAlgorithm(int32_t algorithm) {
  return TransferAlgorithm(algorithm).status();
}

StatusOr<TransferHandler::Matched> TransferHandler::MatchOnto(
    const Sources& src, const dog::Heightmap& target, const std::string& target_name,
    const std::string& out, const Basis& basis, int32_t algorithm, int threads,
    std::function<bool(std::size_t, std::size_t)> progress) {
  TRAJLIB_ASSIGN_OR_RETURN(const int chosen, TransferAlgorithm(algorithm));
  dog::transfer::TransferOptions topts;
  topts.algorithm = chosen;
  topts.match = options_.match;
  topts.algorithm2 = options_.algorithm2;
  topts.algorithm2.sampling = options_.match;
  topts.modification = options_.modification;
  topts.threads = threads;
  topts.progress = std::move(progress);
  TRAJLIB_ASSIGN_OR_RETURN(
      dog::transfer::TransferResult result,
      dog::transfer::TransferLibraries(src.refs, target, target_name, *basis.basis, topts));
  Matched m;
  m.algorithm = chosen;
  m.modified = result.modified;
  m.fallbacks = result.fallbacks;
  m.cancelled = result.cancelled;
  if (m.cancelled) return m;
  m.report.set_library(out);
  m.report.set_source_steps(static_cast<uint32_t>(result.source_steps));
  m.report.set_discarded(static_cast<uint32_t>(result.discarded));
  m.report.set_unplaceable(static_cast<uint32_t>(result.unplaceable));
  for (const records::Trajectory& t : result.trajectories) {
    if (t.transfers_size() > 0) *m.report.add_matches() = t.transfers(0);
  }
  *m.file.mutable_library() = NewDogBehaviourLibrary(
      out, target_name, "transferred from " + src.joined + " onto " + target_name);
  for (records::Trajectory& t : result.trajectories) *m.file.add_trajectories() = std::move(t);
  return m;
}

StatusOr<uint64_t> TransferHandler::ImportBuilt(const records::LibraryFile& file, bool replace,
                                                std::unique_ptr<core::PolicyLibrary>* built) {
  TRAJLIB_ASSIGN_OR_RETURN(const uint64_t version,
                           libraries_->store().ImportLibrary(file, replace));
  auto loaded = libraries_->BuildFromStore(file.library().name());
  if (!loaded.ok()) return loaded.status().WithContext("the library would not load");
  *built = std::move(loaded).value();
  return version;
}

void TransferHandler::KeepBasis(const Basis& basis, uint64_t version) {
  if (basis.version != 0) return;
  std::lock_guard<std::mutex> basis_lock(mutex_);
  if (basis_.basis == nullptr) basis_ = {basis.basis, version};
}

Status TransferHandler::Transfer(const trajlib_TransferRequest& req, trajlib_TransferReply* rep,
                                 TransferJob& job) {
  const auto t0 = Clock::now();
  const std::string out(ViewString(req.name));
  TRAJLIB_RETURN_IF_ERROR(storage::ValidateLibraryName(out));
  const std::string target_name(ViewString(req.terrain));
  TRAJLIB_RETURN_IF_ERROR(storage::ValidateTerrainName(target_name));
  TRAJLIB_RETURN_IF_ERROR(CheckAlgorithm(req.algorithm));
  // The sources, their terrains and the target, as the store holds them now.
  TRAJLIB_ASSIGN_OR_RETURN(const std::unique_ptr<Sources> src, LoadSources(ViewString(req.names)));
  TRAJLIB_ASSIGN_OR_RETURN(const dog::Heightmap target, LoadTarget(target_name));
  if (!req.replace) TRAJLIB_RETURN_IF_ERROR(CheckAbsent(out));
  storage::Store& store = libraries_->store();

  records::TransferBasis fitted;
  TRAJLIB_ASSIGN_OR_RETURN(const Basis basis, CurrentBasis(job, &fitted));
  if (Stopped(job)) return Status::Cancelled("the transfer was cancelled; nothing was stored");

  TRAJLIB_ASSIGN_OR_RETURN(
      Matched matched, MatchOnto(*src, target, target_name, out, basis, req.algorithm,
                                 options_.match_threads, [&](std::size_t done, std::size_t total) {
                                   job.Report("matching", done, total);
                                   return !Stopped(job);
                                 }));
  if (matched.cancelled || Stopped(job)) {
    return Status::Cancelled("the transfer was cancelled; nothing was stored");
  }
  job.Report("storing", 0, 1);
  records::TransferReport& report = matched.report;

  std::lock_guard<std::mutex> lock(libraries_->mutations());
  // The last moment a cancel stops it: after this the library is stored.
  if (Stopped(job)) return Status::Cancelled("the transfer was cancelled; nothing was stored");
  std::unique_ptr<core::PolicyLibrary> built;
  uint64_t basis_version = basis.version;
  TRAJLIB_RETURN_IF_ERROR(
      store.Journaled({req.client_id, req.request_id}, [&]() -> StatusOr<records::MutationAnswer> {
        if (basis_version == 0) {
          TRAJLIB_ASSIGN_OR_RETURN(basis_version, store.PutTransferBasis(fitted));
        }
        TRAJLIB_ASSIGN_OR_RETURN(const uint64_t version,
                                 ImportBuilt(matched.file, req.replace, &built));
        report.set_version(version);
        report.set_basis_version(basis_version);
        report.set_seconds(SecondsSince(t0));
        rep->version = version;
        TRAJLIB_RETURN_IF_ERROR(SetPayload(report, &rep->payload));
        return ToAnswer(*rep);
      }));
  libraries_->Install(std::move(built));
  KeepBasis(basis, basis_version);
  spdlog::info(
      "transferred {} onto '{}' as '{}' (algorithm {}): {} of {} ({} modified, {} by "
      "clearance; {} discarded, {} unplaceable) in {:.2f} s, version {}",
      src->joined, target_name, out, matched.algorithm,
      Plural(report.matches_size(), "match", "matches"), Plural(report.source_steps(), "step"),
      matched.modified, matched.fallbacks, report.discarded(), report.unplaceable(),
      report.seconds(), rep->version);
  return Status::Ok();
}

std::shared_ptr<TransferHandler::TerrainGaps> TransferHandler::GapsOf(const std::string& terrain) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::shared_ptr<TerrainGaps>& gaps = gaps_[terrain];
  if (gaps == nullptr) gaps = std::make_shared<TerrainGaps>();
  return gaps;
}

std::size_t TransferHandler::cached_gaps(const std::string& terrain) const {
  std::shared_ptr<TerrainGaps> gaps;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto found = gaps_.find(terrain);
    if (found == gaps_.end()) return 0;
    gaps = found->second;
  }
  std::lock_guard<std::mutex> lock(gaps->mutex);
  return gaps->cache.size();
}

void TransferHandler::TerrainChanged(const std::string& terrain) {
  std::lock_guard<std::mutex> lock(mutex_);
  gaps_.erase(terrain);
}

Status TransferHandler::CheckSearchNumbers(double start_x, double start_y, double start_yaw,
                                           double goal_x, double goal_y) {
  TRAJLIB_RETURN_IF_ERROR(CheckFinite(start_x, "start x"));
  TRAJLIB_RETURN_IF_ERROR(CheckFinite(start_y, "start y"));
  TRAJLIB_RETURN_IF_ERROR(CheckFinite(start_yaw, "start yaw"));
  TRAJLIB_RETURN_IF_ERROR(CheckFinite(goal_x, "goal x"));
  TRAJLIB_RETURN_IF_ERROR(CheckFinite(goal_y, "goal y"));
  return Status::Ok();
}

StatusOr<TransferHandler::Searched> TransferHandler::SearchOver(
    const records::LibraryFile& file, const std::string& path_name, const dog::Stance& start,
    double goal_x, double goal_y, int gap_threads, TransferJob& job,
    const std::function<void(std::size_t planned, std::size_t limit)>& on_gap) {
  const std::string& out = file.library().name();
  const std::string& terrain_name = file.library().environment_id();
  const std::vector<records::Trajectory> ts(file.trajectories().begin(), file.trajectories().end());
  StatusOr<std::vector<LibraryStep>> listed = LibrarySteps(ts);
  if (!listed.ok()) return listed.status().WithContext("library '" + out + "'");
  const std::vector<LibraryStep> steps = std::move(listed).value();
  std::vector<dog::transfer::GraphStep> nodes;
  nodes.reserve(steps.size());
  for (const LibraryStep& s : steps) nodes.push_back(s.node);
  // The gaps before the planner: a terrain replaced between the two drops the gaps taken (this
  // search then fills an orphaned cache), never the fresh cache with plans on the old terrain.
  const std::shared_ptr<TerrainGaps> gaps = GapsOf(terrain_name);
  TRAJLIB_ASSIGN_OR_RETURN(auto planner, footsteps_->DefaultPlanner(terrain_name));

  std::unique_lock<std::mutex> gaps_lock(gaps->mutex);
  dog::transfer::GapCache cache = gaps->cache;
  std::atomic<int> planned_gaps{0};
  const std::size_t limit = static_cast<std::size_t>(options_.search.max_gap_plans);
  const dog::transfer::GapFiller plan_gap = PlannerGapFiller(
      planner, options_.gap_time_s, options_.gap_improve_s, libraries_->stop_planning());
  const dog::transfer::GapFiller filler = [&](const dog::Stance& from,
                                              const dog::transfer::GapTarget& to) {
    if (Stopped(job)) return dog::transfer::GapPlan{};
    on_gap(static_cast<std::size_t>(++planned_gaps), limit);
    return plan_gap(from, to);
  };
  MarkUnusableSteps(*planner, &nodes);
  on_gap(0, limit);
  dog::transfer::SearchParams params = options_.search;
  params.threads = gap_threads;
  const dog::transfer::SearchResult result = dog::transfer::SearchPath(
      start, Eigen::Vector2d(goal_x, goal_y), nodes, filler, params, &cache);
  Searched s;
  if (Stopped(job)) {
    s.cancelled = true;
    return s;
  }
  // Each search from another start or to another goal adds its own gaps: past kMaxCachedGaps
  // plans the terrain's cache is dropped, and the next search plans afresh.
  if (cache.size() > kMaxCachedGaps) cache = dog::transfer::GapCache();
  gaps->cache = std::move(cache);
  gaps_lock.unlock();

  s.report.set_library(path_name);
  s.report.set_found(result.found);
  s.report.set_demonstrated(static_cast<uint32_t>(result.demonstrated));
  s.report.set_planned(static_cast<uint32_t>(result.planned));
  s.report.set_steps(static_cast<uint32_t>(result.demonstrated + result.planned));
  s.report.set_cost(result.cost);
  s.report.set_gap_plans(static_cast<uint32_t>(result.gap_plans));
  if (result.found) {
    *s.path.mutable_library() = NewDogBehaviourLibrary(
        path_name, terrain_name, "path searched over " + out + " on " + terrain_name);
    for (records::Trajectory& t : PathTrajectories(start, result, steps)) {
      *s.path.add_trajectories() = std::move(t);
    }
  }
  s.report.set_trajectories(static_cast<uint32_t>(s.path.trajectories_size()));
  return s;
}

Status TransferHandler::Search(const trajlib_TransferRequest& req, trajlib_TransferReply* rep,
                               TransferJob& job) {
  const auto t0 = Clock::now();
  const std::string out(ViewString(req.library));
  TRAJLIB_RETURN_IF_ERROR(storage::ValidateLibraryName(out));
  const std::string path_name(ViewString(req.name));
  TRAJLIB_RETURN_IF_ERROR(storage::ValidateLibraryName(path_name));
  if (path_name == out) {
    return Status::InvalidArgument("the path library must not be the library searched ('" + out +
                                   "')");
  }
  TRAJLIB_RETURN_IF_ERROR(
      CheckSearchNumbers(req.start_x, req.start_y, req.start_yaw, req.goal_x, req.goal_y));
  storage::Store& store = libraries_->store();
  TRAJLIB_ASSIGN_OR_RETURN(const records::LibraryFile file, LoadLibraryFile(store, out));
  TRAJLIB_RETURN_IF_ERROR(CheckDogLibrary(file.library(), false, "library"));
  const std::string terrain_name = file.library().environment_id();
  TRAJLIB_ASSIGN_OR_RETURN(const dog::Heightmap terrain,
                           LoadHeightmap(store, terrain_name, "library '" + out + "'"));
  TRAJLIB_ASSIGN_OR_RETURN(const dog::Stance start,
                           StandingStance(terrain, req.start_x, req.start_y, req.start_yaw));
  TRAJLIB_RETURN_IF_ERROR(CheckGoalOn(terrain, terrain_name, req.goal_x, req.goal_y));
  if (!req.replace) TRAJLIB_RETURN_IF_ERROR(CheckAbsent(path_name));
  TRAJLIB_ASSIGN_OR_RETURN(
      Searched searched,
      SearchOver(file, path_name, start, req.goal_x, req.goal_y, options_.gap_threads, job,
                 [&](std::size_t planned, std::size_t limit) {
                   job.Report("searching", planned, limit);
                 }));
  if (searched.cancelled) {
    return Status::Cancelled("the search was cancelled; nothing was stored");
  }
  records::SearchReport& report = searched.report;

  std::lock_guard<std::mutex> lock(libraries_->mutations());
  if (Stopped(job)) return Status::Cancelled("the search was cancelled; nothing was stored");
  std::unique_ptr<core::PolicyLibrary> built;
  TRAJLIB_RETURN_IF_ERROR(
      store.Journaled({req.client_id, req.request_id}, [&]() -> StatusOr<records::MutationAnswer> {
        if (report.found()) {
          TRAJLIB_ASSIGN_OR_RETURN(const uint64_t version,
                                   ImportBuilt(searched.path, req.replace, &built));
          report.set_version(version);
          rep->version = version;
        }
        report.set_seconds(SecondsSince(t0));
        TRAJLIB_RETURN_IF_ERROR(SetPayload(report, &rep->payload));
        return ToAnswer(*rep);
      }));
  if (built != nullptr) libraries_->Install(std::move(built));
  spdlog::info(
      "searched '{}' on '{}' for '{}': {}, {} demonstrated and {} planned steps, cost "
      "{:.1f}, {} in {:.2f} s",
      out, terrain_name, path_name, report.found() ? "found" : "no path", report.demonstrated(),
      report.planned(), report.cost(), Plural(report.gap_plans(), "gap plan"), report.seconds());
  return Status::Ok();
}

}  // namespace trajlib::service
