// bench-store: the two Store backends on the same work, side by side in one run: the latency of a
// durable commit (an add of one trajectory, journaled as the server journals it; trial feedback;
// the same add as a growth request's shared work: the item opened, claimed, read by the waiting
// request, finished in the add's transaction and read again), and the import and load of a large
// maze library (a server's start). SQLite on a file in a
// temporary folder; PostgreSQL in a schema of its own in --postgresql URL's database, or in a
// throw-away cluster (deploy/pg-scratch) when none is given. Rounds alternate the backends
// (A B, B A, ...) so that a change in the machine's load meets both.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "storage/postgres_store.h"
#include "storage/sqlite_store.h"
#include "tests/bench/bench_support.h"
#include "tests/bench/pg_scratch.h"

namespace trajlib::bench {
namespace {

using json = nlohmann::ordered_json;
using storage::RequestKey;
using storage::Store;

struct Options {
  std::string postgresql;
  size_t pairs = 100'000;
  int commits = 200;
  int rounds = 4;
  uint64_t seed = 1;
  bool json = false;
};

// What one backend measured, summed over its rounds.
struct Side {
  std::string name;
  std::string store;
  std::vector<uint32_t> add_ns;       // journaled add of one trajectory
  std::vector<uint32_t> feedback_ns;  // RecordFeedback of 5 segment changes
  std::vector<uint32_t> work_ns;      // the add as a growth's work item (WorkAdd)
  std::vector<double> import_s;       // ImportLibrary (replace) of the large library
  std::vector<double> load_s;         // LoadLibrary of it
};

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Runs `f`, returning the elapsed ns (saturated to 32 bits).
template <typename F>
uint32_t TimeNs(F&& f) {
  const auto t0 = Clock::now();
  f();
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
  return static_cast<uint32_t>(std::min<int64_t>(ns, UINT32_MAX));
}

void Check(const Status& s, const std::string& what) {
  if (!s.ok()) {
    std::fprintf(stderr, "bench-store: %s: %s\n", what.c_str(), s.ToString().c_str());
    std::exit(1);
  }
}

// One trajectory of 10 pairs added to "small" as the server adds it, journaled as `key` with
// its answer; when `claim` is set, its work item finished with the answer in the same
// transaction (a growth request's end).
Status JournaledAdd(Store& store, RequestKey key, std::mt19937_64& rng,
                    const storage::WorkItem* claim) {
  return store.Journaled(key, [&]() -> StatusOr<records::MutationAnswer> {
    std::vector<records::Trajectory> ts = {RandomMazeTrajectory(rng, 0, 10)};
    TRAJLIB_ASSIGN_OR_RETURN(const uint64_t v, store.AddTrajectories("small", &ts));
    records::MutationAnswer a;
    a.set_version(v);
    if (claim != nullptr) {
      TRAJLIB_RETURN_IF_ERROR(
          store.FinishWork(*claim, storage::WorkItem::State::kDone, a.SerializeAsString()));
    }
    return a;
  });
}

void Round(Store& store, const records::LibraryFile& big, const Options& o, uint64_t* request,
           Side* side) {
  // A server's start: the large library imported (replacing the last round's), then loaded.
  const auto t0 = Clock::now();
  Check(store.ImportLibrary(big, /*replace=*/true).status(), "import");
  side->import_s.push_back(SecondsSince(t0));
  const auto t1 = Clock::now();
  StatusOr<records::LibraryFile> loaded = store.LoadLibrary(big.library().name());
  Check(loaded.status(), "load");
  side->load_s.push_back(SecondsSince(t1));
  if (static_cast<size_t>(loaded->trajectories_size()) !=
      static_cast<size_t>(big.trajectories_size())) {
    Check(Status::Internal("loaded library differs"), "load");
  }
  // Commits as the server makes them: each add journaled with its answer.
  std::mt19937_64 rng(o.seed);
  for (int i = 0; i < o.commits; ++i) {
    const RequestKey key{0x5eed, ++*request};
    side->add_ns.push_back(TimeNs([&] { Check(JournaledAdd(store, key, rng, nullptr), "add"); }));
  }
  // The same add as a growth request's shared work (server/service/grow_handler.cc): its item
  // opened, claimed by a grow worker, read by the waiting request, finished in the add's
  // transaction, and read again by the request, which answers from it.
  for (int i = 0; i < o.commits; ++i) {
    const RequestKey key{0x5eed, ++*request};
    side->work_ns.push_back(TimeNs([&] {
      storage::WorkBatch batch;
      batch.key = key;
      batch.kind = "grow";
      batch.owner = "bench";
      batch.items = 1;
      batch.spec = "a growth request's fields";
      Check(store.OpenWorkBatch(batch).status(), "open work");
      StatusOr<std::optional<storage::WorkItem>> claim =
          store.ClaimWork("bench", 10'000, {}, "grow");
      Check(claim.status(), "claim work");
      if (!claim->has_value()) Check(Status::Internal("nothing to claim"), "claim work");
      Check(store.ListWork(key).status(), "list work");
      Check(JournaledAdd(store, key, rng, &**claim), "add as work");
      Check(store.ListWork(key).status(), "list work");
    }));
  }
  for (int i = 0; i < o.commits; ++i) {
    std::vector<storage::SegmentChange> changes;
    for (uint32_t k = 0; k < 5; ++k) changes.push_back({1, k, 0.9, 0.0});
    side->feedback_ns.push_back(
        TimeNs([&] { Check(store.RecordFeedback("small", changes, {}).status(), "feedback"); }));
  }
}

json Summary(const Side& s) {
  std::vector<uint32_t> add = s.add_ns;
  std::vector<uint32_t> feedback = s.feedback_ns;
  std::vector<uint32_t> work = s.work_ns;
  const LatencySummary a = Summarise(&add);
  const LatencySummary f = Summarise(&feedback);
  const LatencySummary w = Summarise(&work);
  return {{"backend", s.name},
          {"store", s.store},
          {"add_ms", {{"p50", a.p50_ns / 1e6}, {"p99", a.p99_ns / 1e6}, {"mean", a.mean_ns / 1e6}}},
          {"feedback_ms",
           {{"p50", f.p50_ns / 1e6}, {"p99", f.p99_ns / 1e6}, {"mean", f.mean_ns / 1e6}}},
          {"add_as_work_ms",
           {{"p50", w.p50_ns / 1e6}, {"p99", w.p99_ns / 1e6}, {"mean", w.mean_ns / 1e6}}},
          {"import_s_median", Median(s.import_s)},
          {"load_s_median", Median(s.load_s)},
          {"commits", a.count},
          {"rounds", s.load_s.size()}};
}

int Main(int argc, char** argv) {
  Options o;
  CLI::App app{
      "bench-store: SQLite against PostgreSQL on the same store work (durable commits, "
      "import and load of a large library), rounds alternating"};
  app.add_option("--postgresql", o.postgresql,
                 "PostgreSQL URL to measure in (a schema of its own is made and dropped); "
                 "default: a throw-away cluster of deploy/pg-scratch");
  app.add_option("--pairs", o.pairs, "pairs of the large maze library")->capture_default_str();
  app.add_option("--commits", o.commits, "adds and feedbacks per round")->capture_default_str();
  app.add_option("--rounds", o.rounds, "rounds per backend, alternating")->capture_default_str();
  app.add_option("--seed", o.seed, "seed of the libraries")->capture_default_str();
  app.add_flag("--json", o.json, "one JSON document on stdout");
  CLI11_PARSE(app, argc, argv);

  std::unique_ptr<trajlib::scratch::ScratchCluster> cluster;
  if (o.postgresql.empty()) {
    cluster = std::make_unique<trajlib::scratch::ScratchCluster>("trajlib-bench");
    o.postgresql = cluster->url();
    if (o.postgresql.empty()) {
      std::fprintf(stderr, "bench-store: deploy/pg-scratch gave no URL; pass --postgresql\n");
      return 1;
    }
  }
  const trajlib::scratch::ScratchSchema schema(o.postgresql,
                                               "bench_store_" + std::to_string(::getpid()));
  if (schema.url().empty()) {
    std::fprintf(stderr, "bench-store: %s\n", schema.error().c_str());
    return 1;
  }
  const std::string& pg_url = schema.url();
  TempDir dir("trajlib-bench-store");
  const std::string sqlite_path = (dir.path() / "store.db").string();

  StatusOr<std::unique_ptr<Store>> sqlite = storage::OpenSqliteStore(sqlite_path);
  Check(sqlite.status(), "open sqlite");
  StatusOr<std::unique_ptr<Store>> pg = storage::OpenPostgresStore(pg_url);
  Check(pg.status(), "open postgresql");
  std::array<Store*, 2> stores = {sqlite->get(), pg->get()};
  std::array<Side, 2> sides;
  sides[0].name = "sqlite";
  sides[1].name = "postgresql";
  const records::LibraryFile big = RandomMazeLibrary("big", o.pairs, o.seed);
  for (int b = 0; b < 2; ++b) {
    sides[b].store = stores[b]->Describe();
    Check(stores[b]->CreateLibrary(MazeLibraryInfo("small")).status(), "create");
    std::mt19937_64 rng(o.seed);
    std::vector<records::Trajectory> first = {RandomMazeTrajectory(rng, 0, 10)};
    Check(stores[b]->AddTrajectories("small", &first).status(), "add");
  }
  uint64_t request = 0;
  for (int r = 0; r < o.rounds; ++r) {
    for (int k = 0; k < 2; ++k) {
      const int b = (r % 2 == 0) ? k : 1 - k;
      Round(*stores[b], big, o, &request, &sides[b]);
    }
  }
  // The schema is dropped when `schema` goes, after the stores.

  const MachineInfo m = Machine();
  json out = {{"machine", {{"cpu", m.cpu}, {"cores", m.nproc}, {"kernel", m.kernel}}},
              {"pairs", o.pairs},
              {"commits_per_round", o.commits},
              {"rounds", o.rounds},
              {"backends", {Summary(sides[0]), Summary(sides[1])}}};
  if (o.json) {
    std::printf("%s\n", out.dump(2).c_str());
    return 0;
  }
  std::printf("bench-store on %s (%u cores), seed %llu: %zu-pair library, %d commits x %d rounds\n",
              m.cpu.c_str(), m.nproc, static_cast<unsigned long long>(o.seed), o.pairs, o.commits,
              o.rounds);
  std::printf("%-11s %22s %22s %22s %10s %10s\n", "backend", "journaled add p50/p99",
              "add as work p50/p99", "feedback p50/p99", "import", "load");
  for (const json& s : out["backends"]) {
    std::printf("%-11s %9.2f / %7.2f ms %9.2f / %7.2f ms %9.2f / %7.2f ms %8.2f s %8.3f s\n",
                s["backend"].get<std::string>().c_str(), s["add_ms"]["p50"].get<double>(),
                s["add_ms"]["p99"].get<double>(), s["add_as_work_ms"]["p50"].get<double>(),
                s["add_as_work_ms"]["p99"].get<double>(), s["feedback_ms"]["p50"].get<double>(),
                s["feedback_ms"]["p99"].get<double>(), s["import_s_median"].get<double>(),
                s["load_s_median"].get<double>());
  }
  return 0;
}

}  // namespace
}  // namespace trajlib::bench

int main(int argc, char** argv) { return trajlib::bench::Main(argc, argv); }
