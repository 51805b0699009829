// Batch transfer (see transfer_batch.h and TransferHandler::Batch in transfer_handler.h).
#include "server/service/transfer_batch.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "idl/dds/entity.h"
#include "idl/dds/payload.h"
#include "idl/plural.h"
#include "server/service/answers.h"
#include "server/service/transfer_handler.h"
#include "server/service/transfer_ops.h"
#include "storage/store.h"

namespace trajlib::service {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

Status CheckName(const std::string& name, const char* what) {
  return storage::ValidateLibraryName(name).WithContext(std::string(what) + " '" + name + "'");
}

}  // namespace

std::string BatchLibraryName(const std::string& prefix, const std::string& terrain) {
  return prefix + "-" + terrain;
}

std::string BatchPathName(const std::string& prefix, const std::string& terrain) {
  return BatchLibraryName(prefix, terrain) + "-path";
}

BatchEnds ResolveBatchEnds(const records::TransferBatchTarget& target,
                           const dog::Heightmap& terrain) {
  BatchEnds e;
  const double mid_y = terrain.y0() + 0.5 * terrain.size_y();
  e.start_x = terrain.x0() + kBatchEndMargin;
  e.start_y = mid_y;
  e.goal_x = terrain.x_max() - kBatchEndMargin;
  e.goal_y = mid_y;
  if (target.has_start()) {
    e.start_x = target.start_x();
    e.start_y = target.start_y();
    e.start_yaw = target.start_yaw();
  }
  if (target.has_goal()) {
    e.goal_x = target.goal_x();
    e.goal_y = target.goal_y();
  }
  return e;
}

Status CheckBatchSpec(const records::TransferBatchSpec& spec) {
  if (spec.sources().empty()) return Status::InvalidArgument("no source library to transfer from");
  if (spec.targets().empty()) return Status::InvalidArgument("no target terrain");
  if (static_cast<std::size_t>(spec.targets_size()) > kMaxBatchTerrains) {
    return Status::InvalidArgument("at most " + std::to_string(kMaxBatchTerrains) +
                                   " target terrains in a batch");
  }
  std::set<std::string> seen;
  for (const std::string& s : spec.sources()) {
    TRAJLIB_RETURN_IF_ERROR(CheckName(s, "source library"));
    if (!seen.insert(s).second) {
      return Status::InvalidArgument("source library '" + s + "' is listed twice");
    }
  }
  seen.clear();
  for (const records::TransferBatchTarget& t : spec.targets()) {
    TRAJLIB_RETURN_IF_ERROR(CheckName(t.terrain(), "terrain"));
    if (!seen.insert(t.terrain()).second) {
      return Status::InvalidArgument("terrain '" + t.terrain() + "' is listed twice");
    }
  }
  TRAJLIB_RETURN_IF_ERROR(CheckName(spec.out_prefix(), "the out prefix"));
  for (const records::TransferBatchTarget& t : spec.targets()) {
    const std::string out = t.search() ? BatchPathName(spec.out_prefix(), t.terrain())
                                       : BatchLibraryName(spec.out_prefix(), t.terrain());
    if (!storage::ValidateLibraryName(out).ok()) {
      return Status::InvalidArgument("library name '" + out + "' of terrain '" + t.terrain() +
                                     "' is longer than a library name may be (64 bytes)");
    }
    for (double v : {t.start_x(), t.start_y(), t.start_yaw(), t.goal_x(), t.goal_y()}) {
      if (!std::isfinite(v)) {
        return Status::InvalidArgument("a start or goal number of terrain '" + t.terrain() +
                                       "' is not finite");
      }
    }
  }
  return Status::Ok();
}

Status TransferHandler::Batch(const trajlib_TransferRequest& req, trajlib_TransferReply* rep,
                              TransferJob& job) {
  const auto t0 = Clock::now();
  records::TransferBatchSpec spec;
  if (!dds::ParsePayload(req.spec, &spec)) {
    return Status::InvalidArgument("the batch spec is not a records.TransferBatchSpec");
  }
  TRAJLIB_RETURN_IF_ERROR(CheckBatchSpec(spec));
  TRAJLIB_RETURN_IF_ERROR(CheckAlgorithm(spec.algorithm()));
  std::string list;
  for (const std::string& s : spec.sources()) list += (list.empty() ? "" : ",") + s;
  TRAJLIB_ASSIGN_OR_RETURN(const std::unique_ptr<Sources> src, LoadSources(list));

  // Every target, its ends and names checked before anything is done.
  struct Target {
    std::string terrain, out, path;
    dog::Heightmap map;
    bool search = false;
    BatchEnds ends;
    dog::Stance start;
  };
  std::vector<Target> targets;
  for (const records::TransferBatchTarget& t : spec.targets()) {
    Target target;
    target.terrain = t.terrain();
    target.out = BatchLibraryName(spec.out_prefix(), t.terrain());
    target.path = BatchPathName(spec.out_prefix(), t.terrain());
    TRAJLIB_ASSIGN_OR_RETURN(target.map, LoadTarget(t.terrain()));
    target.search = t.search();
    target.ends = ResolveBatchEnds(t, target.map);
    if (target.search) {
      StatusOr<dog::Stance> start = StandingStance(target.map, target.ends.start_x,
                                                   target.ends.start_y, target.ends.start_yaw);
      if (!start.ok()) return start.status().WithContext("terrain '" + t.terrain() + "'");
      target.start = *start;
    }
    if (!spec.replace()) {
      TRAJLIB_RETURN_IF_ERROR(CheckAbsent(target.out));
      if (target.search) TRAJLIB_RETURN_IF_ERROR(CheckAbsent(target.path));
    }
    targets.push_back(std::move(target));
  }
  const std::size_t n = targets.size();
  storage::Store& store = libraries_->store();

  // The basis, fitted now when none is stored, stored in a transaction of its own.
  records::TransferBasis fitted;
  TRAJLIB_ASSIGN_OR_RETURN(const Basis basis, CurrentBasis(job, &fitted));
  if (Stopped(job)) return Status::Cancelled("the batch was cancelled; nothing was stored");
  if (basis.version == 0) {
    std::lock_guard<std::mutex> lock(libraries_->mutations());
    uint64_t version = 0;
    TRAJLIB_RETURN_IF_ERROR(store.Journaled({}, [&]() -> StatusOr<records::MutationAnswer> {
      TRAJLIB_ASSIGN_OR_RETURN(version, store.PutTransferBasis(fitted));
      return records::MutationAnswer{};
    }));
    KeepBasis(basis, version);
  }

  const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const std::size_t at_once = std::min<std::size_t>(
      n, static_cast<std::size_t>(options_.batch_terrains > 0 ? options_.batch_terrains : cores));
  const int match_threads = options_.batch_match_threads > 0
                                ? options_.batch_match_threads
                                : std::max(1, cores / static_cast<int>(at_once));

  records::TransferBatchReport report;
  for (const Target& t : targets) {
    records::TransferBatchRow* row = report.add_rows();
    row->set_terrain(t.terrain);
    row->set_library(t.out);
    row->set_searched(t.search);
    row->set_status("cancelled");
  }
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> finished{0};
  std::atomic<uint64_t> matched_steps{0};
  job.Report("batch", 0, n);
  job.ReportBatch(0, n, 0);

  // One terrain: matched, searched, and stored (OUT-TERRAIN and its path in one transaction).
  auto one = [&](std::size_t i, records::TransferBatchRow* row) -> Status {
    const Target& t = targets[i];
    const auto started = Clock::now();
    TRAJLIB_ASSIGN_OR_RETURN(
        Matched m, MatchOnto(*src, t.map, t.terrain, t.out, basis, spec.algorithm(), match_threads,
                             [&](std::size_t, std::size_t) { return !Stopped(job); }));
    if (m.cancelled || Stopped(job)) return Status::Cancelled("cancelled");
    row->set_source_steps(m.report.source_steps());
    row->set_matches(static_cast<uint32_t>(m.report.matches_size()));
    row->set_discarded(m.report.discarded());
    Searched s;
    if (t.search) {
      TRAJLIB_ASSIGN_OR_RETURN(s, SearchOver(m.file, t.path, t.start, t.ends.goal_x, t.ends.goal_y,
                                             match_threads, job, [](std::size_t, std::size_t) {}));
      if (s.cancelled) return Status::Cancelled("cancelled");
      row->set_found(s.report.found());
      row->set_demonstrated(s.report.demonstrated());
      row->set_planned(s.report.planned());
    }
    std::unique_ptr<core::PolicyLibrary> built, built_path;
    {
      std::lock_guard<std::mutex> lock(libraries_->mutations());
      // The last moment a cancel stops this terrain: after this it is stored.
      if (Stopped(job)) return Status::Cancelled("cancelled");
      TRAJLIB_RETURN_IF_ERROR(store.Journaled({}, [&]() -> StatusOr<records::MutationAnswer> {
        TRAJLIB_ASSIGN_OR_RETURN(const uint64_t version,
                                 ImportBuilt(m.file, spec.replace(), &built));
        row->set_version(version);
        if (s.report.found()) {
          TRAJLIB_ASSIGN_OR_RETURN(const uint64_t pv,
                                   ImportBuilt(s.path, spec.replace(), &built_path));
          row->set_path_library(t.path);
          row->set_path_version(pv);
        }
        return records::MutationAnswer{};
      }));
    }
    libraries_->Install(std::move(built));
    if (built_path != nullptr) libraries_->Install(std::move(built_path));
    row->set_seconds(SecondsSince(started));
    return Status::Ok();
  };
  auto work = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= n) return;
      records::TransferBatchRow* row = report.mutable_rows(static_cast<int>(i));
      if (Stopped(job)) continue;  // stays "cancelled"
      const Status st = one(i, row);
      if (st.code() == StatusCode::kCancelled) {
        records::TransferBatchRow fresh;
        fresh.set_terrain(row->terrain());
        fresh.set_library(row->library());
        fresh.set_searched(row->searched());
        fresh.set_status("cancelled");
        *row = std::move(fresh);
        continue;
      }
      if (st.ok()) {
        row->set_status("done");
        matched_steps += row->matches();
      } else {
        row->set_status("failed");
        row->set_error(st.message());
        row->set_version(0);
        row->set_path_version(0);
        row->clear_path_library();
        spdlog::warn("batch transfer onto '{}': {}", row->terrain(), st.ToString());
      }
      const std::size_t done = ++finished;
      job.Report("batch", done, n);
      job.ReportBatch(done, n, matched_steps.load());
    }
  };
  std::vector<std::thread> pool;
  for (std::size_t k = 1; k < at_once; ++k) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();

  uint32_t stored = 0;
  for (const records::TransferBatchRow& row : report.rows()) {
    if (row.status() == "done") ++stored;
  }
  if (libraries_->stop_planning()->load(std::memory_order_relaxed)) {
    // Not journaled: a retry after the restart does the batch again (the terrains stored now
    // exist then: it needs replace).
    return Status::Cancelled("the server stopped during the batch; " +
                             Plural(stored, "finished terrain") + " stored");
  }
  report.set_terrains_done(stored);
  report.set_cancelled(job.cancelled());
  report.set_threads(static_cast<uint32_t>(at_once));
  std::lock_guard<std::mutex> lock(libraries_->mutations());
  report.set_seconds(SecondsSince(t0));
  TRAJLIB_RETURN_IF_ERROR(
      store.Journaled({req.client_id, req.request_id}, [&]() -> StatusOr<records::MutationAnswer> {
        TRAJLIB_RETURN_IF_ERROR(dds::SetPayload(report, &rep->payload));
        return ToAnswer(*rep);
      }));
  spdlog::info("batch transfer of {} onto {}: {} stored{}, {} at once, {:.2f} s", src->joined,
               Plural(n, "terrain"), Plural(stored, "terrain"),
               report.cancelled() ? " (cancelled)" : "", at_once, report.seconds());
  return Status::Ok();
}

}  // namespace trajlib::service
