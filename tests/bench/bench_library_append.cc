// bench-library-append: how much policy queries stall while trajectories are appended, in process
// (server/core) and end to end (trajlib-server over DDS with a Client adding trajectories).
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <span>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "clients/common/client.h"
#include "idl/dds/participant.h"
#include "idl/dds/rpc_client.h"
#include "idl/dds/services.h"
#include "server/core/policy_library.h"
#include "storage/sqlite_store.h"
#include "tests/bench/bench_support.h"

namespace trajlib::bench {
namespace {

using json = nlohmann::ordered_json;
using namespace std::chrono_literals;

struct Options {
  std::vector<int> threads = {1, 2};
  int appends = 1000;
  size_t pairs = 100000;
  double baseline_seconds = 1.0;
  uint64_t seed = 20080802;
  bool json = false;
  bool dds = true;
  int dds_clients = 4;
  double dds_rate_hz = 100;
  uint32_t domain = 0;
  std::string server;
};

/// The phases a query is attributed to, by the time it started.
enum Phase : int {
  kWarmup = 0,
  kBaseline = 1,  // nothing else runs
  kBusy = 2,      // the main thread spins: the CPU contention of appending, without appending
  kAppend = 3,    // the main thread appends
  kDone = 4,
};
constexpr int kMeasured = 3;  // baseline, busy, append
const char* const kPhaseNames[kMeasured] = {"baseline", "busy main thread", "appending"};

void CheckInterrupted() {
  if (Interrupted()) throw std::runtime_error("interrupted");
}

/// The trajectories to append: 20..100 pairs each, ids first_id, first_id + 1, ....
std::vector<records::Trajectory> AppendSet(int n, uint64_t first_id, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> len(20, 100);
  std::vector<records::Trajectory> out;
  out.reserve(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) {
    out.push_back(RandomMazeTrajectory(rng, first_id + static_cast<uint64_t>(k), len(rng)));
  }
  return out;
}

struct AppendStats {
  int appends = 0;
  uint64_t added_pairs = 0;
  double total_s = 0;
  LatencySummary per_append;
  std::vector<std::pair<int, double>> slowest;  // (index, ms)
};

AppendStats SummariseAppends(std::vector<uint32_t> ns, double total_s, uint64_t added_pairs) {
  AppendStats a;
  a.appends = static_cast<int>(ns.size());
  a.total_s = total_s;
  a.added_pairs = added_pairs;
  std::vector<int> order(ns.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&](int x, int y) { return ns[x] > ns[y]; });
  for (size_t i = 0; i < std::min<size_t>(5, order.size()); ++i) {
    a.slowest.push_back({order[i], ns[static_cast<size_t>(order[i])] / 1e6});
  }
  a.per_append = Summarise(&ns);
  return a;
}

// ---- in process ---------------------------------------------------------------------------------

struct InProcessResult {
  int threads = 0;
  size_t pairs_before = 0, pairs_after = 0;
  LatencySummary phase[kMeasured];
  double phase_s[kMeasured] = {};
  uint64_t unrecorded = 0;  // queries beyond the reserved memory (not in the figures)
  AppendStats append;
  // Slow queries of the append phase (over kSlowNs) and where they fell: across the end of an
  // Append (when the new snapshot is published and the old one released), and across the end
  // of a slow Append (a merge of the delta into the base, over 10x the median Append).
  uint64_t slow = 0, slow_across_end = 0, slow_across_merge_end = 0, slow_during_merge = 0;
  int worst_append = -1;          // the Append running when the worst query started
  double worst_append_ms = 0;     // its duration
  bool worst_across_end = false;  // the worst query spanned that Append's end
};

constexpr uint32_t kSlowNs = 200'000;

InProcessResult RunInProcess(const records::LibraryFile& file,
                             const std::vector<records::Trajectory>& extra, int threads,
                             double baseline_s, uint64_t seed) {
  auto built = core::PolicyLibrary::Build(file);
  if (!built.ok()) throw std::runtime_error(built.status().ToString());
  const std::unique_ptr<core::PolicyLibrary> lib = std::move(built).value();
  InProcessResult r;
  r.threads = threads;
  r.pairs_before = lib->pairs();
  std::atomic<int> phase{kWarmup};
  // Every query's latency, per thread and phase, into memory reserved up front.
  std::vector<std::array<std::vector<uint32_t>, kMeasured>> lat(static_cast<size_t>(threads));
  // Touched now, so that no page fault lands between two queries of a measured phase.
  for (auto& per_phase : lat) {
    for (auto& v : per_phase) {
      v.resize(12'000'000);
      v.clear();
    }
  }
  std::atomic<uint64_t> unrecorded{0};
  struct Span {
    Clock::time_point t0, t1;
  };
  std::vector<std::vector<Span>> slow(static_cast<size_t>(threads));
  for (auto& v : slow) v.reserve(100000);
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&, t] {
      std::mt19937_64 rng(seed + static_cast<uint64_t>(t));
      const std::vector<MazeState> states = RandomMazeStates(rng, 4096);
      core::PolicyAnswer answer;
      for (size_t i = 0;; ++i) {
        const int p = phase.load(std::memory_order_relaxed);
        if (p == kDone) break;
        const auto t0 = Clock::now();
        const Status st = lib->Query(std::span<const double>(states[i & 4095].v, 4), &answer);
        const auto t1 = Clock::now();
        if (!st.ok()) std::abort();  // a valid state on a non-empty library: an invariant
        if (p >= kBaseline) {
          auto& v = lat[static_cast<size_t>(t)][static_cast<size_t>(p - kBaseline)];
          if (v.size() < v.capacity()) {
            v.push_back(static_cast<uint32_t>(
                std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count()));
          } else {
            unrecorded.fetch_add(1, std::memory_order_relaxed);
          }
          auto& sv = slow[static_cast<size_t>(t)];
          if (p == kAppend && t1 - t0 > std::chrono::nanoseconds(kSlowNs) &&
              sv.size() < sv.capacity()) {
            sv.push_back({t0, t1});
          }
        }
      }
    });
  }
  std::this_thread::sleep_for(200ms);
  auto t = Clock::now();
  phase = kBaseline;
  std::this_thread::sleep_for(std::chrono::duration<double>(baseline_s));
  r.phase_s[0] = SecondsSince(t);
  t = Clock::now();
  phase = kBusy;
  volatile uint64_t spin = 0;
  while (SecondsSince(t) < baseline_s) spin = spin + 1;
  r.phase_s[1] = SecondsSince(t);
  std::vector<uint32_t> append_ns;
  uint64_t added = 0;
  uint64_t version = file.library().version();
  t = Clock::now();
  phase = kAppend;
  std::vector<Span> append_spans;
  append_spans.reserve(extra.size());
  for (const records::Trajectory& traj : extra) {
    const auto a0 = Clock::now();
    const Status st = lib->Append({traj}, ++version);
    const auto a1 = Clock::now();
    append_spans.push_back({a0, a1});
    append_ns.push_back(static_cast<uint32_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(a1 - a0).count()));
    if (!st.ok()) {
      phase = kDone;
      for (std::thread& th : pool) th.join();
      throw std::runtime_error("Append: " + st.ToString());
    }
    added += static_cast<uint64_t>(traj.states_size() / 4);
    if (Interrupted()) break;
  }
  r.phase_s[2] = SecondsSince(t);
  phase = kDone;
  for (std::thread& th : pool) th.join();
  r.pairs_after = lib->pairs();
  r.unrecorded = unrecorded.load();
  // Where the slow queries fell relative to the appends.
  std::vector<uint32_t> sorted_ns = append_ns;
  std::sort(sorted_ns.begin(), sorted_ns.end());
  const double merge_ns = sorted_ns.empty() ? 0 : 10.0 * sorted_ns[sorted_ns.size() / 2];
  auto append_at = [&](Clock::time_point t0) -> int {
    auto it = std::upper_bound(append_spans.begin(), append_spans.end(), t0,
                               [](Clock::time_point x, const Span& a) { return x < a.t0; });
    return static_cast<int>(it - append_spans.begin()) - 1;
  };
  Span worst{};
  for (const auto& per_thread : slow) {
    for (const Span& q : per_thread) {
      ++r.slow;
      if (q.t1 - q.t0 > worst.t1 - worst.t0) worst = q;
      const int k = append_at(q.t0);
      if (k < 0) continue;
      const Span& a = append_spans[static_cast<size_t>(k)];
      const bool merge = static_cast<double>(append_ns[static_cast<size_t>(k)]) > merge_ns;
      // The query may also run into the next append's end; count the end it spans.
      const bool across = q.t0 <= a.t1 && q.t1 >= a.t1;
      if (across) ++r.slow_across_end;
      if (across && merge) ++r.slow_across_merge_end;
      if (!across && merge && q.t1 <= a.t1) ++r.slow_during_merge;
    }
  }
  if (r.slow > 0) {
    r.worst_append = append_at(worst.t0);
    if (r.worst_append >= 0) {
      const Span& a = append_spans[static_cast<size_t>(r.worst_append)];
      r.worst_append_ms = append_ns[static_cast<size_t>(r.worst_append)] / 1e6;
      r.worst_across_end = worst.t0 <= a.t1 && worst.t1 >= a.t1;
    }
  }
  r.append = SummariseAppends(std::move(append_ns), r.phase_s[2], added);
  for (int p = 0; p < kMeasured; ++p) {
    std::vector<uint32_t> all;
    for (auto& per_phase : lat) {
      all.insert(all.end(), per_phase[static_cast<size_t>(p)].begin(),
                 per_phase[static_cast<size_t>(p)].end());
    }
    r.phase[p] = Summarise(&all);
  }
  return r;
}

// ---- end to end over DDS ------------------------------------------------------------------------

struct DdsResult {
  bool ran = false;
  int clients = 0;
  double rate_hz = 0;
  LatencySummary phase[2];  // baseline, adding
  double phase_s[2] = {};
  uint64_t lost = 0, errors = 0, foreign = 0;
  AppendStats add;
  int failed_adds = 0;
  std::string first_error;
  uint64_t pairs_after = 0;
  bool server_clean = false;
};

DdsResult RunDds(const Options& opt, const records::LibraryFile& file,
                 const std::vector<records::Trajectory>& extra) {
  DdsResult r;
  r.ran = true;
  r.clients = opt.dds_clients;
  r.rate_hz = opt.dds_rate_hz;
  const uint32_t domain = opt.domain != 0 ? opt.domain : PrivateDomainId();
  const std::string server_path =
      opt.server.empty() ? (SelfDir() / "trajlib-server").string() : opt.server;
  if (access(server_path.c_str(), X_OK) != 0) {
    throw std::runtime_error(server_path + " is not executable (build target trajlib-server)");
  }
  TempDir tmp("trajlib-bench-append-");
  const std::string store_path = (tmp.path() / "store.db").string();
  {
    auto store = storage::OpenSqliteStore(store_path);
    if (!store.ok()) throw std::runtime_error(store.status().ToString());
    auto v = (*store)->ImportLibrary(file, false);
    if (!v.ok()) throw std::runtime_error("import: " + v.status().ToString());
  }
  const std::string name = file.library().name();
  std::fprintf(stderr, "starting %s on domain %u...\n", server_path.c_str(), domain);
  ChildProcess server = ChildProcess::Spawn({server_path, "--store", store_path, "--domain",
                                             std::to_string(domain), "--log-level", "warn"},
                                            2);
  auto participant = dds::CreateParticipant(domain);
  if (!participant.ok()) throw std::runtime_error(participant.status().ToString());
  using PolicyClient = dds::RpcClient<dds::PolicyService>;
  std::vector<std::unique_ptr<PolicyClient>> clients;
  for (int k = 0; k < opt.dds_clients; ++k) {
    auto c = PolicyClient::Create(participant->get());
    if (!c.ok()) throw std::runtime_error(c.status().ToString());
    clients.push_back(std::move(c).value());
  }
  const auto t_start = Clock::now();
  for (auto& c : clients) {
    while (!c->WaitForServer(200ms).ok()) {
      CheckInterrupted();
      if (!server.Alive()) throw std::runtime_error("trajlib-server exited before it answered");
      if (SecondsSince(t_start) > 120) throw std::runtime_error("trajlib-server did not appear");
    }
  }
  client::ClientOptions copt;
  copt.domain = domain;
  auto adder = client::Client::Connect(copt);
  if (!adder.ok()) throw std::runtime_error(adder.status().ToString());

  std::atomic<int> phase{kWarmup};
  struct PerClient {
    std::vector<uint32_t> lat[2];
    uint64_t lost = 0, errors = 0, foreign0 = 0, foreign = 0;
    std::string first_error;
  };
  std::vector<PerClient> per(clients.size());
  std::vector<std::thread> pool;
  for (size_t k = 0; k < clients.size(); ++k) {
    pool.emplace_back([&, k] {
      PolicyClient* c = clients[k].get();
      PerClient& pc = per[k];
      for (auto& v : pc.lat) v.reserve(opt.dds_rate_hz > 0 ? 200000 : 2000000);
      pc.foreign0 = c->foreign_replies();
      dds::Sample<trajlib_PolicyRequest> req(&trajlib_PolicyRequest_desc);
      dds::Sample<trajlib_PolicyReply> rep(&trajlib_PolicyReply_desc);
      dds::CopyString(req->library, name);
      std::mt19937_64 rng(opt.seed + 100 + k);
      const std::vector<MazeState> states = RandomMazeStates(rng, 4096);
      dds::AssignSequence(req->state, states[0].v, 4);
      dds::CallOptions call;
      call.deadline = 2s;
      call.first_attempt = 500ms;
      const auto period = opt.dds_rate_hz > 0
                              ? std::chrono::duration_cast<Clock::duration>(
                                    std::chrono::duration<double>(1.0 / opt.dds_rate_hz))
                              : Clock::duration::zero();
      // Unsynchronised robots: each starts at its own phase of the period.
      Clock::time_point next =
          Clock::now() + period * static_cast<int64_t>(k) / static_cast<int64_t>(clients.size());
      for (size_t i = 0;; ++i) {
        if (period > Clock::duration::zero()) {
          std::this_thread::sleep_until(next);
          next += period;
          while (next <= Clock::now()) next += period;
        }
        const int p = phase.load(std::memory_order_relaxed);
        if (p == kDone || Interrupted()) break;
        std::memcpy(req->state._buffer, states[i & 4095].v, sizeof(double) * 4);
        const auto t0 = Clock::now();
        const Status st = c->Call(req.get(), rep.get(), call);
        const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0);
        if (p == kBaseline || p == kAppend) {
          pc.lat[p == kBaseline ? 0 : 1].push_back(
              static_cast<uint32_t>(std::min<int64_t>(ns.count(), UINT32_MAX)));
          if (!st.ok() || rep->status != 0) {
            if (st.code() == StatusCode::kDeadlineExceeded) {
              ++pc.lost;
            } else {
              ++pc.errors;
            }
            if (pc.first_error.empty()) {
              pc.first_error = st.ok() ? std::string(dds::ViewString(rep->error)) : st.ToString();
            }
          }
        }
      }
      pc.foreign = c->foreign_replies() - pc.foreign0;
    });
  }
  auto stop_pool = [&] {
    phase = kDone;
    for (std::thread& th : pool) th.join();
    pool.clear();
  };
  try {
    std::this_thread::sleep_for(500ms);
    auto t = Clock::now();
    phase = kBaseline;
    std::this_thread::sleep_for(std::chrono::duration<double>(opt.baseline_seconds));
    r.phase_s[0] = SecondsSince(t);
    std::vector<uint32_t> add_ns;
    uint64_t added = 0;
    t = Clock::now();
    phase = kAppend;
    for (const records::Trajectory& traj : extra) {
      records::Trajectory copy = traj;
      copy.set_id(0);  // the store assigns ids
      const auto a0 = Clock::now();
      auto res = (*adder)->AddTrajectories(name, {copy});
      add_ns.push_back(static_cast<uint32_t>(std::min<int64_t>(
          std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - a0).count(),
          UINT32_MAX)));
      if (!res.ok()) {
        ++r.failed_adds;
        if (r.first_error.empty()) r.first_error = "add: " + res.status().ToString();
      } else {
        added += static_cast<uint64_t>(traj.states_size() / 4);
      }
      if (Interrupted()) break;
    }
    r.phase_s[1] = SecondsSince(t);
    stop_pool();
    r.add = SummariseAppends(std::move(add_ns), r.phase_s[1], added);
    auto summary = (*adder)->GetLibrary(name);
    if (summary.ok()) r.pairs_after = summary->pairs();
  } catch (...) {
    stop_pool();
    throw;
  }
  for (int p = 0; p < 2; ++p) {
    std::vector<uint32_t> all;
    for (PerClient& pc : per) all.insert(all.end(), pc.lat[p].begin(), pc.lat[p].end());
    r.phase[p] = Summarise(&all);
  }
  for (const PerClient& pc : per) {
    r.lost += pc.lost;
    r.errors += pc.errors;
    r.foreign = std::max(r.foreign, pc.foreign);
    if (r.first_error.empty()) r.first_error = pc.first_error;
  }
  adder->reset();
  clients.clear();
  participant->Reset();
  const int st = server.Stop();
  r.server_clean = WIFEXITED(st) && WEXITSTATUS(st) == 0;
  return r;
}

// ---- output -------------------------------------------------------------------------------------

json ToJson(const LatencySummary& s) {
  return {{"count", s.count},         {"mean_us", s.mean_ns / 1e3}, {"p50_us", s.p50_ns / 1e3},
          {"p90_us", s.p90_ns / 1e3}, {"p99_us", s.p99_ns / 1e3},   {"p999_us", s.p999_ns / 1e3},
          {"max_us", s.max_ns / 1e3}};
}

json ToJson(const AppendStats& a) {
  json slow = json::array();
  for (const auto& [i, ms] : a.slowest) slow.push_back({{"index", i}, {"ms", ms}});
  return {{"count", a.appends},
          {"added_pairs", a.added_pairs},
          {"total_s", a.total_s},
          {"mean_ms", a.per_append.mean_ns / 1e6},
          {"p50_ms", a.per_append.p50_ns / 1e6},
          {"p99_ms", a.per_append.p99_ns / 1e6},
          {"max_ms", a.per_append.max_ns / 1e6},
          {"slowest", slow}};
}

void PrintLatencyRow(FILE* out, const char* label, const LatencySummary& s, double seconds) {
  std::fprintf(out, "  %-18s %10" PRIu64 " %11.0f %8.2f %8.2f %8.2f %10.1f\n", label, s.count,
               seconds > 0 ? static_cast<double>(s.count) / seconds : 0.0, s.p50_ns / 1e3,
               s.p99_ns / 1e3, s.p999_ns / 1e3, s.max_ns / 1e3);
}

void PrintAppends(FILE* out, const char* what, const AppendStats& a) {
  std::fprintf(out,
               "  %s: %d in %.3f s (+%" PRIu64
               " pairs); per call mean %.3f ms, p50 %.3f ms, p99 %.3f ms, max %.3f ms\n",
               what, a.appends, a.total_s, a.added_pairs, a.per_append.mean_ns / 1e6,
               a.per_append.p50_ns / 1e6, a.per_append.p99_ns / 1e6, a.per_append.max_ns / 1e6);
  std::fprintf(out, "  slowest:");
  for (const auto& [i, ms] : a.slowest) std::fprintf(out, " #%d %.2f ms", i, ms);
  std::fprintf(out, "\n");
}

int Run(const Options& opt) {
  const Clock::time_point t_begin = Clock::now();
  FILE* out = opt.json ? stderr : stdout;
  const std::string uri = UseLoopbackProfile();
  const MachineInfo machine = Machine();
  std::fprintf(out, "bench-library-append: seed %" PRIu64 ", %zu-pair maze library, %d appends\n",
               opt.seed, opt.pairs, opt.appends);
  std::fprintf(out, "machine: %u cpus, %s, %s\n\n", machine.nproc, machine.cpu.c_str(),
               machine.kernel.c_str());

  std::fprintf(stderr, "generating the library and %d trajectories...\n", opt.appends);
  const records::LibraryFile file = RandomMazeLibrary("maze-append", opt.pairs, opt.seed);
  const std::vector<records::Trajectory> extra =
      AppendSet(opt.appends, static_cast<uint64_t>(file.trajectories_size()) + 1, opt.seed + 1);

  std::vector<InProcessResult> in_process;
  for (int threads : opt.threads) {
    std::fprintf(stderr, "in process, %d query thread(s)...\n", threads);
    in_process.push_back(RunInProcess(file, extra, threads, opt.baseline_seconds, opt.seed + 2));
    CheckInterrupted();
  }
  DdsResult e2e;
  if (opt.dds) {
    std::fprintf(stderr, "end to end over DDS...\n");
    e2e = RunDds(opt, file, extra);
  }

  const core::PolicyLibraryOptions lib_opt;
  std::fprintf(out,
               "in process: PolicyLibrary::Query flat out on N threads while the main thread "
               "appends one trajectory per Append (delta merge at max(%zu, base/%zu) pairs)\n",
               lib_opt.min_merge, lib_opt.merge_ratio);
  for (const InProcessResult& r : in_process) {
    std::fprintf(out, "\n%d query thread(s), %zu -> %zu pairs\n", r.threads, r.pairs_before,
                 r.pairs_after);
    std::fprintf(out, "  %-18s %10s %11s %8s %8s %8s %10s\n", "phase", "queries", "queries/s",
                 "p50 us", "p99 us", "p99.9 us", "max us");
    for (int p = 0; p < kMeasured; ++p) {
      PrintLatencyRow(out, kPhaseNames[p], r.phase[p], r.phase_s[p]);
    }
    std::fprintf(out, "  worst query stall while appending: %.1f us (baseline max %.1f us)\n",
                 r.phase[2].max_ns / 1e3, r.phase[0].max_ns / 1e3);
    if (r.worst_append >= 0) {
      std::fprintf(out, "    it started during Append #%d (%.2f ms)%s\n", r.worst_append,
                   r.worst_append_ms,
                   r.worst_across_end ? " and lasted past its end (snapshot swap)" : "");
    }
    std::fprintf(out,
                 "  queries over %u us while appending: %" PRIu64
                 "; spanning the end of an "
                 "Append: %" PRIu64 " (of a merging Append: %" PRIu64
                 "); inside a merging Append: %" PRIu64 "\n",
                 kSlowNs / 1000, r.slow, r.slow_across_end, r.slow_across_merge_end,
                 r.slow_during_merge);
    PrintAppends(out, "appends", r.append);
    if (r.unrecorded > 0) {
      std::fprintf(out, "  (%" PRIu64 " queries beyond the reserved memory were not recorded)\n",
                   r.unrecorded);
    }
  }
  if (e2e.ran) {
    std::fprintf(out,
                 "\nend to end: trajlib-server process, %d policy clients %s, one Client adding "
                 "%d trajectories, one AddTrajectories request each\n",
                 e2e.clients,
                 e2e.rate_hz > 0
                     ? ("at " + std::to_string(static_cast<int>(e2e.rate_hz)) + " Hz").c_str()
                     : "flat out",
                 opt.appends);
    std::fprintf(out, "  %-18s %10s %11s %8s %8s %8s %10s\n", "phase", "queries", "queries/s",
                 "p50 us", "p99 us", "p99.9 us", "max us");
    PrintLatencyRow(out, "baseline", e2e.phase[0], e2e.phase_s[0]);
    PrintLatencyRow(out, "adding", e2e.phase[1], e2e.phase_s[1]);
    std::fprintf(out, "  worst round trip during the adds: %.1f us (baseline max %.1f us)\n",
                 e2e.phase[1].max_ns / 1e3, e2e.phase[0].max_ns / 1e3);
    PrintAppends(out, "adds", e2e.add);
    std::fprintf(out,
                 "  lost %" PRIu64 ", errors %" PRIu64 ", foreign replies (max per client) %" PRIu64
                 ", failed adds %d; library now %" PRIu64 " pairs; server stopped %s\n",
                 e2e.lost, e2e.errors, e2e.foreign, e2e.failed_adds, e2e.pairs_after,
                 e2e.server_clean ? "cleanly" : "with a non-zero status");
    if (!e2e.first_error.empty()) std::fprintf(out, "  first error: %s\n", e2e.first_error.c_str());
  }
  std::fprintf(out, "\ntotal run %.1f s\n", SecondsSince(t_begin));

  if (opt.json) {
    json j;
    j["bench"] = "library-append";
    j["seed"] = opt.seed;
    j["machine"] = {{"nproc", machine.nproc},
                    {"cpu", machine.cpu},
                    {"kernel", machine.kernel},
                    {"host", machine.host}};
    j["config"] = {{"pairs", opt.pairs},
                   {"appends", opt.appends},
                   {"baseline_s", opt.baseline_seconds},
                   {"min_merge", lib_opt.min_merge},
                   {"merge_ratio", lib_opt.merge_ratio},
                   {"cyclonedds_uri", uri}};
    json ip = json::array();
    for (const InProcessResult& r : in_process) {
      json phases;
      for (int p = 0; p < kMeasured; ++p) {
        json ph = ToJson(r.phase[p]);
        ph["seconds"] = r.phase_s[p];
        phases[kPhaseNames[p]] = ph;
      }
      ip.push_back({{"threads", r.threads},
                    {"pairs_before", r.pairs_before},
                    {"pairs_after", r.pairs_after},
                    {"phases", phases},
                    {"worst_stall_us", r.phase[2].max_ns / 1e3},
                    {"worst_stall_append", r.worst_append},
                    {"worst_stall_append_ms", r.worst_append_ms},
                    {"worst_stall_spans_append_end", r.worst_across_end},
                    {"slow_queries",
                     {{"threshold_us", kSlowNs / 1000},
                      {"count", r.slow},
                      {"spanning_append_end", r.slow_across_end},
                      {"spanning_merge_end", r.slow_across_merge_end},
                      {"inside_merge", r.slow_during_merge}}},
                    {"appends", ToJson(r.append)}});
    }
    j["in_process"] = ip;
    if (e2e.ran) {
      json d = {{"clients", e2e.clients},
                {"rate_hz", e2e.rate_hz},
                {"baseline", ToJson(e2e.phase[0])},
                {"adding", ToJson(e2e.phase[1])},
                {"baseline_s", e2e.phase_s[0]},
                {"worst_round_trip_us", e2e.phase[1].max_ns / 1e3},
                {"adds", ToJson(e2e.add)},
                {"lost", e2e.lost},
                {"errors", e2e.errors},
                {"foreign_replies_max", e2e.foreign},
                {"failed_adds", e2e.failed_adds},
                {"pairs_after", e2e.pairs_after},
                {"server_exit_clean", e2e.server_clean}};
      if (!e2e.first_error.empty()) d["first_error"] = e2e.first_error;
      j["dds"] = d;
    }
    j["total_s"] = SecondsSince(t_begin);
    std::printf("%s\n", j.dump(2).c_str());
  }
  return 0;
}

}  // namespace
}  // namespace trajlib::bench

int main(int argc, char** argv) {
  trajlib::bench::Options opt;
  CLI::App app{
      "bench-library-append: policy-query latency while trajectories are appended to a maze "
      "library, in process (PolicyLibrary) and end to end (trajlib-server over DDS)."};
  app.add_option("--threads", opt.threads, "query-thread counts to run, one case each")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  app.add_option("--appends", opt.appends, "trajectories appended, one call each")
      ->capture_default_str()
      ->check(CLI::Range(1, 65536));
  app.add_option("--pairs", opt.pairs, "pairs of the library before appending")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000000));
  app.add_option("--baseline-seconds", opt.baseline_seconds,
                 "length of the baseline and busy phases")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--seed", opt.seed, "seed of the library, the appended trajectories, the queries")
      ->capture_default_str();
  app.add_flag("--json", opt.json, "print one JSON document on stdout (the table goes to stderr)");
  app.add_flag("!--no-dds", opt.dds, "skip the end-to-end variant over DDS");
  app.add_option("--dds-clients", opt.dds_clients, "policy clients of the DDS variant")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  app.add_option("--dds-rate", opt.dds_rate_hz, "rate of each DDS policy client, 0: flat out")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--domain", opt.domain, "DDS domain of the server (default: from the pid)")
      ->check(CLI::Range(1, 230));
  app.add_option("--server", opt.server, "trajlib-server executable (default: beside this one)");
  CLI11_PARSE(app, argc, argv);
  trajlib::bench::InstallInterruptHandler();
  try {
    return trajlib::bench::Run(opt);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench-library-append: %s\n", e.what());
    return 1;
  }
}
