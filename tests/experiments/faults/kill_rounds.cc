// Kill -9 rounds (see kill_rounds.h).
#include "tests/experiments/faults/kill_rounds.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <thread>

#include "clients/common/client.h"
#include "records.pb.h"
#include "tests/bench/uniform_maze.h"

namespace trajlib::faults {

using bench::UniformMazeTrajectory;
namespace {

using Clock = std::chrono::steady_clock;

constexpr const char* kAddLibrary = "busy";
constexpr const char* kGrowLibrary = "grown";
constexpr int kAddPairs = 200;
constexpr int kImportTrajectories = 10;
constexpr int kImportPairs = 300;  // per trajectory
/// A growth call plans from the board's start and kGrowExtra more starts near that path: it
/// adds 0 .. 1 + kGrowExtra trajectories.
constexpr uint32_t kGrowExtra = 1;
/// Every call's deadline, retries included: a call in flight at the kill is sent again after
/// half of it (bulk calls), by when the new server serves.
constexpr auto kCallTimeout = std::chrono::seconds(10);

std::string ImportName(int round, uint64_t k) {
  return "imp-" + std::to_string(round) + "-" + std::to_string(k);
}

/// The mutations of one round, made on a thread of their own until stopped; the call in
/// flight when `stop` is set is finished (its retries reach the restarted server).
struct Stream {
  std::atomic<bool> stop{false};
  std::atomic<uint64_t> acknowledged{0};
  std::atomic<uint64_t> unresolved{0};
  std::mutex mutex;
  std::vector<std::string> imports_acked;    // under mutex
  std::vector<std::string> imports_unknown;  // sent, no answer: may or may not be there
  uint64_t grown = 0;                        // trajectories the acknowledged growths added
  std::string first_error;                   // under mutex
};

void RunStream(client::Client& client, MutationKind kind, int round, uint64_t seed, Stream* s) {
  std::mt19937_64 rng(seed);
  for (uint64_t k = 0; !s->stop.load(); ++k) {
    Status status = Status::Ok();
    switch (kind) {
      case MutationKind::kAdd: {
        auto r = client.AddTrajectories(kAddLibrary, {UniformMazeTrajectory(kAddPairs, rng)});
        status = r.status();
        break;
      }
      case MutationKind::kImport: {
        records::LibraryFile file;
        file.mutable_library()->set_name(ImportName(round, k));
        file.mutable_library()->set_robot(records::ROBOT_MAZE);
        for (int i = 0; i < kImportTrajectories; ++i) {
          *file.add_trajectories() = UniformMazeTrajectory(kImportPairs, rng);
        }
        auto r = client.ImportLibrary(file, false);
        status = r.status();
        std::lock_guard<std::mutex> lock(s->mutex);
        (r.ok() ? s->imports_acked : s->imports_unknown).push_back(ImportName(round, k));
        break;
      }
      case MutationKind::kGrow: {
        auto r = client.Grow(kGrowLibrary, client::GrowMode::kInitial, {}, kGrowExtra,
                             seed * 1000 + k, /*time_limit_s=*/0.3);
        status = r.status();
        if (r.ok()) {
          std::lock_guard<std::mutex> lock(s->mutex);
          s->grown += r->added;
        }
        break;
      }
    }
    if (status.ok()) {
      ++s->acknowledged;
    } else {
      ++s->unresolved;
      std::lock_guard<std::mutex> lock(s->mutex);
      if (s->first_error.empty()) s->first_error = status.ToString();
      // A call without an answer: the server is gone and not back within the deadline, or
      // refused it. Either way this round's stream is over.
      return;
    }
  }
}

/// The library's trajectory and pair counts, or an error.
StatusOr<records::LibrarySummary> Summary(client::Client& client, const std::string& name) {
  return client.GetLibrary(name);
}

/// Waits (at most `limit`) until no growth request's work is pending or running in the store:
/// a growth the killed server was planning is planned again by the restarted one whether or not
/// its request is answered, and counts once it is added.
Status WaitForGrowthWork(client::Client& client, std::chrono::seconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  for (;;) {
    TRAJLIB_ASSIGN_OR_RETURN(const records::TransferJobList jobs, client.TransferJobs());
    const bool open = std::any_of(jobs.jobs().begin(), jobs.jobs().end(), [](const auto& j) {
      return j.kind() == "growth" && j.status() == "running";
    });
    if (!open) return Status::Ok();
    if (std::chrono::steady_clock::now() >= deadline) {
      return Status::DeadlineExceeded("a growth request's work is still open after " +
                                      std::to_string(limit.count()) + " s");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

}  // namespace

const char* KindName(MutationKind kind) {
  switch (kind) {
    case MutationKind::kAdd:
      return "add";
    case MutationKind::kImport:
      return "import";
    case MutationKind::kGrow:
      return "grow";
  }
  return "?";
}

StatusOr<MutationKind> ParseKind(const std::string& name) {
  for (MutationKind k : {MutationKind::kAdd, MutationKind::kImport, MutationKind::kGrow}) {
    if (name == KindName(k)) return k;
  }
  return Status::InvalidArgument("unknown mutation kind '" + name + "' (add, import, grow)");
}

StatusOr<std::vector<KillRound>> RunKillRounds(ServerChild& server, const KillOptions& options) {
  std::vector<KillRound> rounds;
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> delay(options.min_delay_s, options.max_delay_s);
  TRAJLIB_ASSIGN_OR_RETURN(std::unique_ptr<client::Client> checker,
                           server.Connect(std::chrono::seconds(20)));
  {
    records::Library busy;
    busy.set_name(kAddLibrary);
    busy.set_robot(records::ROBOT_MAZE);
    TRAJLIB_RETURN_IF_ERROR(checker->CreateLibrary(busy).status());
    records::Library grown;
    grown.set_name(kGrowLibrary);
    grown.set_robot(records::ROBOT_MAZE);
    grown.set_environment(options.board_json);
    TRAJLIB_RETURN_IF_ERROR(checker->CreateLibrary(grown).status());
  }
  // One writer for every round: its participant stays while servers come and go, as a robot's
  // or an operator's would.
  TRAJLIB_ASSIGN_OR_RETURN(std::unique_ptr<client::Client> writer, server.Connect(kCallTimeout));
  uint64_t adds_expected = 0;   // trajectories of kAddLibrary before the round
  uint64_t grown_expected = 0;  // of kGrowLibrary
  for (MutationKind kind : options.kinds) {
    for (int round = 1; round <= options.rounds; ++round) {
      KillRound r;
      r.kind = kind;
      r.round = round;
      Stream stream;
      const auto t0 = Clock::now();
      std::thread worker(RunStream, std::ref(*writer), kind, round, rng(), &stream);
      // The kill comes a random while after the first acknowledgement of the round.
      while (stream.acknowledged.load() == 0 && stream.unresolved.load() == 0 &&
             Clock::now() - t0 < std::chrono::seconds(30)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
      std::this_thread::sleep_for(std::chrono::duration<double>(delay(rng)));
      server.Kill();
      stream.stop = true;
      r.killed_after_s = std::chrono::duration<double>(Clock::now() - t0).count();
      StatusOr<StoreCheck> check = CheckStoreFile(server.store());
      if (check.ok()) {
        r.integrity_ok = check->integrity_ok;
        r.damaged = check->damaged;
        if (!check->integrity_ok) r.note = "integrity_check: " + check->integrity;
      } else {
        r.note = check.status().ToString();
      }
      auto restarted = server.Start();
      if (!restarted.ok()) {
        worker.join();
        return restarted.status().WithContext("restarting the server after round " +
                                              std::to_string(round));
      }
      r.restart_s = restarted->count();
      worker.join();
      r.acknowledged = stream.acknowledged.load();
      r.unresolved = stream.unresolved.load();
      if (!stream.first_error.empty() && r.note.empty()) r.note = stream.first_error;

      // What the restarted server holds against what it acknowledged.
      switch (kind) {
        case MutationKind::kAdd: {
          TRAJLIB_ASSIGN_OR_RETURN(records::LibrarySummary lib, Summary(*checker, kAddLibrary));
          const uint64_t low = adds_expected + r.acknowledged, high = low + r.unresolved;
          if (lib.trajectories() < low) r.lost = low - lib.trajectories();
          if (lib.trajectories() > high) r.duplicated = lib.trajectories() - high;
          if (lib.pairs() != lib.trajectories() * kAddPairs) ++r.half_applied;
          adds_expected = lib.trajectories();
          break;
        }
        case MutationKind::kImport: {
          TRAJLIB_ASSIGN_OR_RETURN(std::vector<records::LibrarySummary> libs,
                                   checker->ListLibraries());
          std::map<std::string, const records::LibrarySummary*> by_name;
          for (const auto& l : libs) by_name[l.library().name()] = &l;
          std::set<std::string> sent(stream.imports_acked.begin(), stream.imports_acked.end());
          sent.insert(stream.imports_unknown.begin(), stream.imports_unknown.end());
          for (const std::string& name : stream.imports_acked) {
            if (by_name.count(name) == 0) ++r.lost;
          }
          const std::string prefix = "imp-" + std::to_string(round) + "-";
          for (const auto& [name, lib] : by_name) {
            if (name.rfind(prefix, 0) != 0) continue;
            if (sent.count(name) == 0) ++r.duplicated;  // a library nobody sent
            if (lib->trajectories() != kImportTrajectories ||
                lib->pairs() != uint64_t{kImportTrajectories} * kImportPairs) {
              ++r.half_applied;
            }
          }
          // The round's libraries go, so that every round's restart loads a store of the same
          // size (a server loads every library at start).
          for (const auto& [name, lib] : by_name) {
            if (name.rfind(prefix, 0) == 0) TRAJLIB_RETURN_IF_ERROR(checker->DeleteLibrary(name));
          }
          break;
        }
        case MutationKind::kGrow: {
          TRAJLIB_RETURN_IF_ERROR(WaitForGrowthWork(*checker, std::chrono::seconds(60)));
          TRAJLIB_ASSIGN_OR_RETURN(records::LibrarySummary lib, Summary(*checker, kGrowLibrary));
          // An unresolved call added 0 .. 1 + kGrowExtra.
          const uint64_t low = grown_expected + stream.grown,
                         high = low + r.unresolved * (1 + kGrowExtra);
          if (lib.trajectories() < low) r.lost = low - lib.trajectories();
          if (lib.trajectories() > high) r.duplicated = lib.trajectories() - high;
          grown_expected = lib.trajectories();
          break;
        }
      }
      if (r.note.empty() && !r.ok()) r.note = "store differs from what was acknowledged";
      if (options.on_round) options.on_round(r);
      rounds.push_back(std::move(r));
    }
  }
  return rounds;
}

}  // namespace trajlib::faults
