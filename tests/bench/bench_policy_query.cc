// bench-policy-query: policy-query round trips through a real trajlib-server over Cyclone DDS,
// compared with ddsperf ping/pong, and the in-process kd-tree query against a linear scan.
#include <dds/dds.h>
#include <fcntl.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "idl/dds/participant.h"
#include "idl/dds/rpc_client.h"
#include "idl/dds/security.h"
#include "idl/dds/services.h"
#include "server/core/policy_library.h"
#include "storage/sqlite_store.h"
#include "tests/bench/bench_dog_libraries.h"
#include "tests/bench/bench_support.h"

namespace trajlib::bench {
namespace {

using json = nlohmann::ordered_json;
using PolicyClient = dds::RpcClient<dds::PolicyService>;
using namespace std::chrono_literals;

/// What a client process is told (hidden --worker-* options). Once matched with the server it
/// creates `ready`, then waits for `go` to hold the case's start, measured start and end (ns on
/// the steady clock, which Linux shares between processes).
struct WorkerOptions {
  std::string out;  // where the worker writes its ClientResult as JSON
  std::string ready, go;
  std::string library;
  double rate_hz = 0;
  int64_t phase_ns = 0;
  uint64_t seed = 0;
  std::string config;  // a Cyclone profile (path) instead of CYCLONEDDS_URI; empty: that
};

struct Options {
  double seconds = 3;
  bool quick = false;
  bool json = false;
  uint64_t seed = 20080801;
  uint32_t domain = 0;
  uint32_t ddsperf_domain = 0;
  std::string server;
  std::string ddsperf = "/usr/bin/ddsperf";
  bool skip_ddsperf = false;
  std::vector<std::string> only;  // case names to run; empty: all
  std::vector<size_t> pairs;      // library sizes; empty: the default set
  size_t dog_steps = 240;         // steps of the behaviour and the step library; 0: neither
  int dog_rounds = 4;             // rounds of each dog case per library, seconds / rounds each
  double spin_us = 0;             // CallOptions::spin of the query clients
  std::string slow_calls;         // --slow-calls: append every call over 1 ms to this file
  std::string security;           // --security: a make-certs PKI folder (see RunSecured)
  int security_rounds = 6;        // rounds of the secured comparison, each case on and off
  bool metrics_ab = false;        // --metrics-ab: metrics on against off (see RunMetricsAb)
  int metrics_rounds = 6;         // rounds of that comparison, each case on and off
  std::vector<int> procs;         // --procs: robot-process counts of the robots cases (see Robots)
  double hz = 100;                // --hz: their query rate per process
  double warmup = 0.5;            // --warmup: their unmeasured seconds after all matched
  bool udp_floor = true;          // run bench-udp-floor beside each robots case
  std::string ab_config;          // --ab-config: side B's Cyclone profile (see RunRobots)
  std::string ab_server;          // --ab-server: side B's trajlib-server (default: side A's)
  int ab_rounds = 2;              // rounds of each robots case per side, alternating
  WorkerOptions worker;           // set: run as one client process of a case
};

/// One case of the DDS measurement: how many clients, at what rate (0: flat out).
struct Case {
  std::string name;
  int clients;
  double rate_hz;
  /// Diagnostic: meanwhile another thread connects a fresh client, calls once and deletes it,
  /// every 100 ms (robots coming and going).
  bool churn = false;
  /// Each client in a process of its own (this program re-run with --worker-out), each with
  /// its own DDS participant, as robots are; otherwise client threads share one participant.
  bool processes = false;
};

/// What the first calls of freshly connected clients cost (WaitForServer returned already).
struct ConnectResult {
  int clients = 0;
  double wait_for_server_ms = 0;  // all clients, one after the other
  LatencySummary first_call;      // each client's first call
  LatencySummary first_100;       // each client's first 100 calls
  uint64_t over_50ms = 0;         // calls among those that took longer than 50 ms
};

struct LibrarySetup {
  std::string name;
  std::string kind = "maze";  // "maze", or the dog library's kind ("step", "behaviour")
  size_t pairs = 0;
  size_t trajectories = 0;
  uint64_t seed = 0;
  double generate_s = 0;
  double import_s = 0;
  double build_s = 0;
  /// The states its clients query, state_dim numbers each, back to back; empty for a maze
  /// library (each client draws RandomMazeStates from its own seed).
  std::vector<double> queries;
  int state_dim = 4;
};

/// The query states of `lib` for a client seeded `rng`, state_dim numbers each: a maze
/// library's drawn afresh, a dog library's its shared states from a seeded start.
std::vector<double> ClientQueries(const LibrarySetup& lib, std::mt19937_64& rng, size_t n) {
  std::vector<double> v;
  if (lib.queries.empty()) {
    for (const MazeState& m : RandomMazeStates(rng, n)) v.insert(v.end(), m.v, m.v + 4);
    return v;
  }
  const size_t count = lib.queries.size() / static_cast<size_t>(lib.state_dim);
  const size_t first = static_cast<size_t>(rng() % count);
  v.insert(v.end(), lib.queries.begin() + static_cast<std::ptrdiff_t>(first * lib.state_dim),
           lib.queries.end());
  v.insert(v.end(), lib.queries.begin(),
           lib.queries.begin() + static_cast<std::ptrdiff_t>(first * lib.state_dim));
  return v;
}

struct InProcessResult {
  std::string library;
  size_t pairs = 0;
  uint64_t tree_queries = 0;
  double tree_ns = 0;
  uint64_t linear_queries = 0;
  double linear_ns = 0;
  uint64_t mismatches = 0;  // tree and linear answers at different distances
  double speedup() const { return tree_ns > 0 ? linear_ns / tree_ns : 0; }
};

struct DdsperfResult {
  std::string mode;
  bool ok = false;
  std::string note;
  int intervals = 0;
  uint64_t count = 0;
  // Round trips. ddsperf prints half of each round trip ((t_pong_taken - t_ping_sent) / 2 in
  // process_pong of ddsperf.c, a one-way estimate); these are its figures doubled, so that they
  // measure what a policy call measures.
  double mean_us = 0, p50_us = 0, p90_us = 0, p99_us = 0, max_us = 0;
  uint64_t all_round_trips = 0;  // every interval, the first included
  double ping_cpu_us = 0;        // CPU per round trip of the ping and the pong process
  double pong_cpu_us = 0;
};

struct ClientResult {
  uint64_t calls = 0;         // measured calls (after warm-up)
  uint64_t calls_total = 0;   // warm-up included
  uint64_t lost = 0;          // calls that ended in kDeadlineExceeded
  uint64_t errors = 0;        // replies with a non-zero status, or other call failures
  uint64_t missed_slots = 0;  // paced clients: periods skipped because a call overran
  uint64_t replies_taken = 0, foreign = 0, stale = 0, retries = 0;
  std::string first_error;
  std::vector<uint32_t> latencies_ns;
  /// Measured calls over kSlowNs: when they began (ns after the measured window's start; the
  /// steady clock is shared by the processes) and how long they took.
  std::vector<std::pair<int64_t, uint32_t>> slow;
  /// For the same calls, how much of it went before the server wrote the reply (request and
  /// the server's work; the rest is the reply's way back and the caller's wake-up), ns.
  std::vector<int64_t> slow_to_reply;
};

constexpr uint32_t kSlowNs = 1'000'000;

struct CaseResult {
  std::string library;
  size_t pairs = 0;
  Case c;
  int round = 0;              // a dog library's round of this case (0, 1, ...); 0 for a maze one
  uint64_t churned = 0;       // clients connected and deleted meanwhile
  double server_cpu_us = -1;  // CPU per call (warm-up included) of the server process
  double bench_cpu_us = 0;    // and of this process (its clients)
  uint64_t calls_over_50ms = 0;
  /// Diagnostic of the tail: calls over kSlowNs, and how many of them overlapped in time a slow
  /// call of at least one / at least half of the other clients (a stall of the machine or of
  /// the server shows as slow calls of many clients at once; a client's own delay does not).
  uint64_t slow = 0, slow_shared = 0, slow_shared_half = 0;
  /// Of the slow calls, those where most of the time went before the server wrote its reply.
  uint64_t slow_before_reply = 0;
  /// Of the slow calls, the median of the part before the server wrote the reply (request,
  /// server's wake-up and work) and of the rest (the reply's way back and the caller's
  /// wake-up), in us; 0 without slow calls.
  double slow_before_reply_median_us = 0, slow_after_reply_median_us = 0;
  /// The median over the clients of each client's own p99 (us).
  double client_p99_median_us = 0;
  /// The host's UDP datagrams received and receive-buffer drops (/proc/net/snmp) over the
  /// measured window, whoever sent them; -1 when unreadable.
  int64_t udp_in = -1, udp_rcvbuf_errors = -1;
  /// Client processes only: what the scheduler counted over the measured window for the
  /// server's threads and for the client processes' threads, summed by thread name.
  std::map<std::string, ThreadSched> server_threads, client_threads;
  /// The part of the measured window they cover (from its start; per-call figures count the
  /// calls as that part of the window's).
  double threads_fraction = 1;
  /// The robots cases' side ("A": CYCLONEDDS_URI and the bench's server, "B": --ab-config /
  /// --ab-server); empty in the other cases.
  std::string side;
  double window_s = 0;
  LatencySummary latency;
  double throughput = 0;
  uint64_t calls = 0, lost = 0, errors = 0, missed_slots = 0, retries = 0, stale = 0;
  uint64_t taken_min = 0, taken_max = 0, foreign_max = 0;
  std::vector<ClientResult> clients;  // latencies cleared
  std::string first_error;
};

// ---- setup --------------------------------------------------------------------------------------

std::string SizeName(size_t pairs) {
  if (pairs >= 1000000 && pairs % 1000000 == 0) return std::to_string(pairs / 1000000) + "m";
  if (pairs >= 1000 && pairs % 1000 == 0) return std::to_string(pairs / 1000) + "k";
  return std::to_string(pairs);
}

void CheckInterrupted() {
  if (Interrupted()) throw std::runtime_error("interrupted");
}

InProcessResult MeasureInProcess(const core::PolicyLibrary& lib, const LibrarySetup& setup,
                                 double seconds, uint64_t seed) {
  InProcessResult r;
  r.library = lib.name();
  r.pairs = lib.pairs();
  std::mt19937_64 rng(seed);
  const size_t dim = static_cast<size_t>(setup.state_dim);
  const std::vector<double> queries = ClientQueries(setup, rng, 4096);
  const size_t count = queries.size() / dim;
  auto state = [&](size_t i) { return std::span<const double>(&queries[(i % count) * dim], dim); };
  core::PolicyAnswer answer;
  uint64_t sink = 0;
  auto query = [&](size_t i, bool linear) {
    const std::span<const double> s = state(i);
    const Status st = linear ? lib.QueryLinear(s, &answer) : lib.Query(s, &answer);
    if (!st.ok()) throw std::runtime_error("in-process query: " + st.ToString());
    sink += answer.segment;
  };
  for (size_t i = 0; i < 1000; ++i) query(i, false);  // warm the caches
  auto start = Clock::now();
  size_t i = 0;
  do {
    for (size_t k = 0; k < 1024; ++k) query(i++, false);
  } while (SecondsSince(start) < seconds);
  r.tree_ns = SecondsSince(start) * 1e9 / static_cast<double>(i);
  r.tree_queries = i;
  start = Clock::now();
  i = 0;
  do {
    query(i++, true);
  } while (SecondsSince(start) < seconds || i < 5);
  r.linear_ns = SecondsSince(start) * 1e9 / static_cast<double>(i);
  r.linear_queries = i;
  // Exactness check on the states just scanned (outside the timings).
  for (size_t k = 0; k < i; ++k) {
    const std::span<const double> s = state(k);
    core::PolicyAnswer tree, linear;
    if (!lib.Query(s, &tree).ok() || !lib.QueryLinear(s, &linear).ok() ||
        std::abs(tree.distance - linear.distance) > 1e-9) {
      ++r.mismatches;
    }
  }
  if (sink == 42) std::fputc(' ', stderr);  // keeps the answers observable
  return r;
}

// ---- ddsperf ------------------------------------------------------------------------------------

/// Runs `ddsperf pong` and `ddsperf ping <ping_args>` on `domain` and summarises the ping side.
DdsperfResult RunDdsperf(const Options& opt, uint32_t domain, int seconds,
                         const std::vector<std::string>& ping_args) {
  DdsperfResult r;
  r.mode = "ping";
  for (const std::string& a : ping_args) r.mode += " " + a;
  if (ping_args.empty()) r.mode += " listener";
  if (access(opt.ddsperf.c_str(), X_OK) != 0) {
    r.note = opt.ddsperf + " is not executable (package cyclonedds-tools)";
    return r;
  }
  const int devnull = open("/dev/null", O_WRONLY | O_CLOEXEC);
  std::string text;
  {
    CapturePipe pipe;
    ChildProcess pong = ChildProcess::Spawn(
        {opt.ddsperf, "-D", std::to_string(seconds + 1), "-i", std::to_string(domain), "pong"},
        devnull);
    std::vector<std::string> args = {
        opt.ddsperf, "-D", std::to_string(seconds), "-i", std::to_string(domain), "ping"};
    args.insert(args.end(), ping_args.begin(), ping_args.end());
    ChildProcess ping = ChildProcess::Spawn(args, pipe.write_fd());
    pipe.CloseWriteEnd();
    ping.Wait(std::chrono::seconds(seconds + 15));
    pong.Stop();
    text = pipe.Take();
    r.ping_cpu_us = ping.cpu_seconds() * 1e6;
    r.pong_cpu_us = pong.cpu_seconds() * 1e6;
  }
  if (devnull >= 0) close(devnull);
  // "[2760] 2.000  vm:2749 size 12 mean 18.831us min 11.046us 50% 17.378us 90% 19.297us
  //  99% 45.490us max 1112.352us cnt 26395"
  static const std::regex line(
      R"(size \d+ mean ([0-9.]+)us min [0-9.]+us 50% ([0-9.]+)us 90% ([0-9.]+)us )"
      R"(99% ([0-9.]+)us max ([0-9.]+)us cnt (\d+))");
  struct Interval {
    double mean, p50, p90, p99, max;
    uint64_t cnt;
  };
  std::vector<Interval> all;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) {
    std::smatch m;
    if (!std::regex_search(l, m, line)) continue;
    all.push_back({std::stod(m[1]), std::stod(m[2]), std::stod(m[3]), std::stod(m[4]),
                   std::stod(m[5]), std::stoull(m[6])});
  }
  if (all.empty()) {
    r.note = "no latency lines in ddsperf's output";
    return r;
  }
  for (const Interval& i : all) r.all_round_trips += i.cnt;
  if (r.all_round_trips > 0) {
    r.ping_cpu_us /= static_cast<double>(r.all_round_trips);
    r.pong_cpu_us /= static_cast<double>(r.all_round_trips);
  }
  // The first interval holds discovery and warm-up; leave it out when there are others.
  if (all.size() > 2) all.erase(all.begin());
  double w = 0;
  for (const Interval& i : all) {
    const double c = static_cast<double>(i.cnt);
    r.mean_us += i.mean * c;
    r.p50_us += i.p50 * c;
    r.p90_us += i.p90 * c;
    r.p99_us += i.p99 * c;
    r.max_us = std::max(r.max_us, i.max);
    r.count += i.cnt;
    w += c;
  }
  if (w > 0) {
    r.mean_us *= 2 / w;
    r.p50_us *= 2 / w;
    r.p90_us *= 2 / w;
    r.p99_us *= 2 / w;
  }
  r.max_us *= 2;
  r.intervals = static_cast<int>(all.size());
  r.ok = r.count > 0;
  if (!r.ok) r.note = "ddsperf reported no round trips";
  return r;
}

// ---- policy queries over DDS --------------------------------------------------------------------

double g_spin_us = 0;  // set from --spin-us before the clients start

void RunClient(PolicyClient* client, const LibrarySetup* lib, double rate_hz, Clock::duration phase,
               Clock::time_point start, Clock::time_point measure_from, Clock::time_point end,
               uint64_t seed, ClientResult* out) {
  dds::Sample<trajlib_PolicyRequest> req(&trajlib_PolicyRequest_desc);
  dds::Sample<trajlib_PolicyReply> rep(&trajlib_PolicyReply_desc);
  dds::CopyString(req->library, lib->name);
  std::mt19937_64 rng(seed);
  const size_t dim = static_cast<size_t>(lib->state_dim);
  const std::vector<double> states = ClientQueries(*lib, rng, 4096);
  const size_t count = states.size() / dim;
  dds::AssignSequence(req->state, states.data(), static_cast<uint32_t>(dim));
  dds::CallOptions call;
  call.deadline = 2s;
  call.first_attempt = 500ms;
  call.spin = std::chrono::nanoseconds(static_cast<int64_t>(g_spin_us * 1000));
  const uint64_t taken0 = client->replies_taken(), foreign0 = client->foreign_replies();
  const uint64_t stale0 = client->stale_replies(), retries0 = client->retries();
  const auto period = rate_hz > 0 ? std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(1.0 / rate_hz))
                                  : Clock::duration::zero();
  std::this_thread::sleep_until(start);
  Clock::time_point next = start + phase;
  for (size_t i = 0; !Interrupted(); ++i) {
    if (rate_hz > 0) {
      std::this_thread::sleep_until(next);
      next += period;
      // A robot that overran its period skips the missed ticks instead of bursting.
      const auto now = Clock::now();
      while (next <= now) {
        next += period;
        ++out->missed_slots;
      }
    }
    std::memcpy(req->state._buffer, &states[(i % count) * dim], sizeof(double) * dim);
    req->state._length = static_cast<uint32_t>(dim);
    const auto t0 = Clock::now();
    if (t0 >= end) break;
    const dds_time_t sent = dds_time();
    const Status st = client->Call(req.get(), rep.get(), call);
    const auto t1 = Clock::now();
    ++out->calls_total;
    if (t0 < measure_from) continue;
    ++out->calls;
    const int64_t ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count();
    out->latencies_ns.push_back(static_cast<uint32_t>(std::min<int64_t>(ns, UINT32_MAX)));
    if (ns > kSlowNs) {
      out->slow.emplace_back(
          std::chrono::duration_cast<std::chrono::nanoseconds>(t0 - measure_from).count(),
          static_cast<uint32_t>(std::min<int64_t>(ns, UINT32_MAX)));
      // Realtime (dds_time) against the server's source timestamp: one host, one clock.
      out->slow_to_reply.push_back(st.ok() ? client->last_reply_written_at() - sent : -1);
    }
    if (!st.ok()) {
      if (st.code() == StatusCode::kDeadlineExceeded) {
        ++out->lost;
      } else {
        ++out->errors;
      }
      if (out->first_error.empty()) out->first_error = st.ToString();
    } else if (rep->status != 0) {
      ++out->errors;
      if (out->first_error.empty()) {
        out->first_error = "reply status " + std::to_string(rep->status) + ": " +
                           std::string(dds::ViewString(rep->error));
      }
    }
  }
  out->replies_taken = client->replies_taken() - taken0;
  out->foreign = client->foreign_replies() - foreign0;
  out->stale = client->stale_replies() - stale0;
  out->retries = client->retries() - retries0;
}

/// Creates `n` policy clients on `participant` and waits until the server matches each.
std::vector<std::unique_ptr<PolicyClient>> MakeClients(dds_entity_t participant, int n) {
  std::vector<std::unique_ptr<PolicyClient>> clients;
  for (int k = 0; k < n; ++k) {
    auto c = PolicyClient::Create(participant);
    if (!c.ok()) throw std::runtime_error(c.status().ToString());
    clients.push_back(std::move(c).value());
  }
  for (auto& c : clients) {
    const Status st = c->WaitForServer(10s);
    if (!st.ok()) throw std::runtime_error(st.ToString());
  }
  return clients;
}

/// The first 100 calls of each client, one client after the other.
ConnectResult MeasureFirstCalls(const std::vector<std::unique_ptr<PolicyClient>>& clients,
                                const std::string& library, double wait_ms) {
  ConnectResult r;
  r.clients = static_cast<int>(clients.size());
  r.wait_for_server_ms = wait_ms;
  std::vector<uint32_t> first, all;
  dds::Sample<trajlib_PolicyRequest> req(&trajlib_PolicyRequest_desc);
  dds::Sample<trajlib_PolicyReply> rep(&trajlib_PolicyReply_desc);
  dds::CopyString(req->library, library);
  std::mt19937_64 rng(7);
  const std::vector<MazeState> states = RandomMazeStates(rng, 100);
  for (const auto& c : clients) {
    for (size_t i = 0; i < states.size(); ++i) {
      dds::AssignSequence(req->state, states[i].v, 4);
      const auto t0 = Clock::now();
      const Status st = c->Call(req.get(), rep.get());
      const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0);
      if (!st.ok() || rep->status != 0) throw std::runtime_error("first calls: " + st.ToString());
      const auto v = static_cast<uint32_t>(std::min<int64_t>(ns.count(), UINT32_MAX));
      if (i == 0) first.push_back(v);
      all.push_back(v);
      if (ns > 50ms) ++r.over_50ms;
    }
  }
  r.first_call = Summarise(&first);
  r.first_100 = Summarise(&all);
  return r;
}

json ToJson(const ClientResult& r) {
  return {{"calls", r.calls},
          {"calls_total", r.calls_total},
          {"lost", r.lost},
          {"errors", r.errors},
          {"missed_slots", r.missed_slots},
          {"replies_taken", r.replies_taken},
          {"foreign", r.foreign},
          {"stale", r.stale},
          {"retries", r.retries},
          {"first_error", r.first_error},
          {"latencies_ns", r.latencies_ns},
          {"slow", r.slow},
          {"slow_to_reply", r.slow_to_reply}};
}

ClientResult ClientResultFromJson(const json& j) {
  ClientResult r;
  r.calls = j.at("calls");
  r.calls_total = j.at("calls_total");
  r.lost = j.at("lost");
  r.errors = j.at("errors");
  r.missed_slots = j.at("missed_slots");
  r.replies_taken = j.at("replies_taken");
  r.foreign = j.at("foreign");
  r.stale = j.at("stale");
  r.retries = j.at("retries");
  r.first_error = j.at("first_error");
  r.latencies_ns = j.at("latencies_ns").get<std::vector<uint32_t>>();
  r.slow = j.at("slow").get<std::vector<std::pair<int64_t, uint32_t>>>();
  r.slow_to_reply = j.at("slow_to_reply").get<std::vector<int64_t>>();
  return r;
}

Clock::time_point FromNs(int64_t ns) {
  return Clock::time_point(
      std::chrono::duration_cast<Clock::duration>(std::chrono::nanoseconds(ns)));
}

int64_t ToNs(Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

/// How long a client process may take to match the server, and then to get its go.
constexpr auto kWorkerReadyTimeout = std::chrono::milliseconds(300'000);

/// One client process of a case: its own participant and client, matched before the start.
int RunWorker(const Options& opt) {
  const WorkerOptions& w = opt.worker;
  if (!w.config.empty()) {
    const std::string uri = "file://" + std::filesystem::absolute(w.config).string();
    setenv("CYCLONEDDS_URI", uri.c_str(), 1);
  }
  (void)UseLoopbackProfile();
  auto participant = dds::CreateParticipant(opt.domain);
  if (!participant.ok()) throw std::runtime_error(participant.status().ToString());
  auto client = PolicyClient::Create(participant->get());
  if (!client.ok()) throw std::runtime_error(client.status().ToString());
  // Many processes discovering each other on two loaded cores may take a while.
  const Status st = (*client)->WaitForServer(kWorkerReadyTimeout);
  if (!st.ok()) throw std::runtime_error("no server: " + st.ToString());
  if (!std::ofstream(w.ready)) throw std::runtime_error("cannot write " + w.ready);
  int64_t start_ns = 0, measure_from_ns = 0, end_ns = 0;
  for (const auto t0 = Clock::now();; std::this_thread::sleep_for(20ms)) {
    std::ifstream go(w.go);
    if (go >> start_ns >> measure_from_ns >> end_ns) break;
    if (Clock::now() - t0 > kWorkerReadyTimeout) throw std::runtime_error("no go from the bench");
    CheckInterrupted();
  }
  ClientResult r;
  const double expect = w.rate_hz > 0
                            ? w.rate_hz * 1e-9 * static_cast<double>(end_ns - start_ns) * 1.2
                            : 20000.0 * 1e-9 * static_cast<double>(end_ns - start_ns);
  r.latencies_ns.reserve(static_cast<size_t>(expect));
  LibrarySetup lib;  // a maze library: "procs" cases run on maze libraries only
  lib.name = w.library;
  RunClient(client->get(), &lib, w.rate_hz, std::chrono::nanoseconds(w.phase_ns), FromNs(start_ns),
            FromNs(measure_from_ns), FromNs(end_ns), w.seed, &r);
  FILE* f = std::fopen(w.out.c_str(), "w");
  if (f == nullptr) throw std::runtime_error("cannot write " + w.out);
  const std::string text = ToJson(r).dump();
  const bool written = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (std::fclose(f) != 0 || !written) throw std::runtime_error("cannot write " + w.out);
  return 0;
}

/// The client processes of a case, started and matched with the server, waiting for their go.
struct ClientProcesses {
  TempDir tmp{"trajlib-bench-workers-"};
  std::vector<ChildProcess> workers;
  std::vector<std::string> outs;
  std::string go;
};

/// Starts the clients of case `c` as processes (see Case::processes), on the Cyclone profile
/// `config` (a path; empty: CYCLONEDDS_URI), and waits until each has matched the server (at
/// most kWorkerReadyTimeout). Throws std::runtime_error when one exits or times out.
std::unique_ptr<ClientProcesses> StartClientProcesses(const Options& opt, uint32_t domain,
                                                      const LibrarySetup& lib, const Case& c,
                                                      std::mt19937_64& rng,
                                                      const std::string& config) {
  auto p = std::make_unique<ClientProcesses>();
  p->go = (p->tmp.path() / "go").string();
  std::vector<std::string> ready;
  const std::string self = (SelfDir() / "bench-policy-query").string();
  for (int k = 0; k < c.clients; ++k) {
    const int64_t phase =
        c.rate_hz > 0
            ? static_cast<int64_t>(std::uniform_real_distribution<double>(0, 1e9 / c.rate_hz)(rng))
            : 0;
    p->outs.push_back((p->tmp.path() / ("client-" + std::to_string(k) + ".json")).string());
    ready.push_back(p->outs.back() + ".ready");
    char spin[32];
    std::snprintf(spin, sizeof(spin), "%g", opt.spin_us);
    std::vector<std::string> args = {self,
                                     "--domain",
                                     std::to_string(domain),
                                     "--spin-us",
                                     spin,
                                     "--worker-out",
                                     p->outs.back(),
                                     "--worker-ready",
                                     ready.back(),
                                     "--worker-go",
                                     p->go,
                                     "--worker-library",
                                     lib.name,
                                     "--worker-rate",
                                     std::to_string(c.rate_hz),
                                     "--worker-phase-ns",
                                     std::to_string(phase),
                                     "--worker-seed",
                                     std::to_string(rng())};
    if (!config.empty()) {
      args.push_back("--worker-config");
      args.push_back(config);
    }
    p->workers.push_back(ChildProcess::Spawn(args, 2));
  }
  const auto t0 = Clock::now();
  for (size_t k = 0; k < ready.size();) {
    if (std::filesystem::exists(ready[k])) {
      ++k;
      continue;
    }
    CheckInterrupted();
    if (!p->workers[k].Alive()) {
      throw std::runtime_error("client process " + std::to_string(k) +
                               " exited before it was ready (wait status " +
                               std::to_string(p->workers[k].status()) + ")");
    }
    if (Clock::now() - t0 > kWorkerReadyTimeout + 10s) {
      throw std::runtime_error("client process " + std::to_string(k) + " was not ready in time");
    }
    std::this_thread::sleep_for(20ms);
  }
  std::fprintf(stderr, "  %d client processes matched in %.1f s\n", c.clients, SecondsSince(t0));
  return p;
}

/// Tells the processes of `p` the case's times, waits for them to finish and fills r->clients
/// and *clients_cpu_s (their CPU time).
void FinishClientProcesses(ClientProcesses* p, Clock::time_point start,
                           Clock::time_point measure_from, Clock::time_point end, CaseResult* r,
                           double* clients_cpu_s) {
  {
    const std::string tmp = p->go + ".tmp";
    std::ofstream(tmp) << ToNs(start) << ' ' << ToNs(measure_from) << ' ' << ToNs(end) << '\n';
    std::filesystem::rename(tmp, p->go);  // whole or not at all for the workers' reads
  }
  const auto timeout = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now()) +
                       std::chrono::seconds(30);
  *clients_cpu_s = 0;
  for (size_t k = 0; k < p->workers.size(); ++k) {
    const int status = p->workers[k].Wait(timeout);
    *clients_cpu_s += p->workers[k].cpu_seconds();
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      throw std::runtime_error("client process " + std::to_string(k) + " failed (wait status " +
                               std::to_string(status) + ")");
    }
    std::ifstream in(p->outs[k]);
    r->clients[k] = ClientResultFromJson(json::parse(in));
  }
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

/// Fills r->slow*: for every slow call, the other clients with a slow call overlapping it
/// (the slow calls of all clients sorted by start, so that many clients stay cheap).
void CountSharedSlowCalls(CaseResult* r) {
  const int n = static_cast<int>(r->clients.size());
  std::vector<double> before, after;
  struct Slow {
    int64_t start;
    int64_t ns;
    int client;
  };
  std::vector<Slow> all;
  int64_t longest = 0;
  for (int k = 0; k < n; ++k) {
    const ClientResult& c = r->clients[k];
    for (size_t i = 0; i < c.slow.size(); ++i) {
      if (i < c.slow_to_reply.size() && 2 * c.slow_to_reply[i] > c.slow[i].second) {
        ++r->slow_before_reply;
      }
      if (i < c.slow_to_reply.size() && c.slow_to_reply[i] >= 0) {
        before.push_back(static_cast<double>(c.slow_to_reply[i]) / 1e3);
        after.push_back(static_cast<double>(c.slow[i].second - c.slow_to_reply[i]) / 1e3);
      }
      all.push_back({c.slow[i].first, static_cast<int64_t>(c.slow[i].second), k});
      longest = std::max<int64_t>(longest, c.slow[i].second);
    }
  }
  r->slow_before_reply_median_us = Median(before);
  r->slow_after_reply_median_us = Median(after);
  std::sort(all.begin(), all.end(), [](const Slow& x, const Slow& y) { return x.start < y.start; });
  std::vector<size_t> seen(static_cast<size_t>(n), SIZE_MAX);  // last call index that counted it
  for (size_t i = 0; i < all.size(); ++i) {
    const Slow& s = all[i];
    // Overlapping calls start before s ends and end after it starts: at most `longest` earlier.
    auto first = std::lower_bound(all.begin(), all.end(), s.start - longest,
                                  [](const Slow& x, int64_t t) { return x.start < t; });
    int others = 0;
    for (auto it = first; it != all.end() && it->start < s.start + s.ns; ++it) {
      if (it->client == s.client || it->start + it->ns <= s.start) continue;
      if (seen[static_cast<size_t>(it->client)] == i) continue;
      seen[static_cast<size_t>(it->client)] = i;
      ++others;
    }
    ++r->slow;
    if (others >= 1) ++r->slow_shared;
    if (2 * others >= n - 1 && n > 1) ++r->slow_shared_half;
  }
}

/// The host's UDP counters InDatagrams and RcvbufErrors from /proc/net/snmp; -1, -1 when
/// unreadable.
std::pair<int64_t, int64_t> UdpCounters() {
  std::ifstream in("/proc/net/snmp");
  std::string header, values;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("Udp: ", 0) != 0) continue;
    if (header.empty()) {
      header = line;
    } else {
      values = line;
      break;
    }
  }
  std::istringstream h(header), v(values);
  int64_t in_datagrams = -1, rcvbuf = -1;
  for (std::string name, value; h >> name && v >> value;) {
    if (name == "InDatagrams") in_datagrams = std::stoll(value);
    if (name == "RcvbufErrors") rcvbuf = std::stoll(value);
  }
  return {in_datagrams, rcvbuf};
}

/// Runs case `c` on `lib` against the server process `server` on `domain` for `seconds`
/// (after a warm-up); thread clients use `clients` on `participant`, client processes the
/// Cyclone profile `worker_config` (a path; empty: CYCLONEDDS_URI).
CaseResult RunCase(const Options& opt, uint32_t domain, pid_t server, dds_entity_t participant,
                   const std::vector<std::unique_ptr<PolicyClient>>& clients,
                   const LibrarySetup& lib, const Case& c, double seconds, uint64_t seed,
                   const std::string& worker_config = {}) {
  CaseResult r;
  r.library = lib.name;
  r.pairs = lib.pairs;
  r.c = c;
  r.clients.resize(static_cast<size_t>(c.clients));
  // Room for every latency up front: flat-out clients stay well below 150k calls/s.
  const double expect = c.rate_hz > 0 ? c.rate_hz * seconds * 1.2 : 150000.0 * seconds;
  for (ClientResult& cr : r.clients) cr.latencies_ns.reserve(static_cast<size_t>(expect));
  const double warmup =
      !opt.procs.empty() && c.processes ? opt.warmup : std::min(0.5, std::max(0.1, seconds / 5));
  std::mt19937_64 rng(seed);
  // Client processes start, discover the server and are matched by it before the case starts.
  std::unique_ptr<ClientProcesses> processes;
  if (c.processes) processes = StartClientProcesses(opt, domain, lib, c, rng, worker_config);
  const auto start = Clock::now() + (c.processes ? 500ms : 50ms);
  const auto measure_from =
      start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(warmup));
  const auto end = measure_from + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(seconds));
  std::vector<std::thread> threads;
  // The host's UDP counters and, with client processes, the threads of the server and of the
  // clients over the measured window (joined on every way out).
  std::vector<pid_t> worker_pids;
  if (processes) {
    for (const ChildProcess& w : processes->workers) worker_pids.push_back(w.pid());
  }
  std::jthread udp_counters([&r, measure_from, end, server, worker_pids] {
    const auto clients = [&worker_pids] {
      std::map<std::string, ThreadSched> sum;
      for (const pid_t pid : worker_pids) {
        for (const auto& [name, t] : ThreadsByName(pid)) sum[name] += t;
      }
      return sum;
    };
    std::this_thread::sleep_until(measure_from);
    const auto [in0, drops0] = UdpCounters();
    const auto server0 = worker_pids.empty() ? decltype(clients()){} : ThreadsByName(server);
    const auto clients0 = clients();
    // The threads are read again a little before the end, while every client still runs.
    const auto threads_end = end - std::min<Clock::duration>(1s, (end - measure_from) / 10);
    std::this_thread::sleep_until(threads_end);
    if (!worker_pids.empty()) {
      r.server_threads = ThreadsDelta(server0, ThreadsByName(server));
      r.client_threads = ThreadsDelta(clients0, clients());
      r.threads_fraction = std::chrono::duration<double>(threads_end - measure_from) /
                           std::chrono::duration<double>(end - measure_from);
    }
    std::this_thread::sleep_until(end);
    const auto [in1, drops1] = UdpCounters();
    if (in0 >= 0 && in1 >= 0) r.udp_in = in1 - in0;
    if (drops0 >= 0 && drops1 >= 0) r.udp_rcvbuf_errors = drops1 - drops0;
  });
  const double server_cpu0 = ProcessCpuSeconds(server);
  const double bench_cpu0 = SelfCpuSeconds();
  double clients_cpu_s = 0;  // client processes
  if (c.processes) {
    FinishClientProcesses(processes.get(), start, measure_from, end, &r, &clients_cpu_s);
  }
  for (int k = 0; !c.processes && k < c.clients; ++k) {
    // Paced clients start at spread phases, as unsynchronised robots would.
    const auto phase =
        c.rate_hz > 0 ? std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                            std::uniform_real_distribution<double>(0, 1.0 / c.rate_hz)(rng)))
                      : Clock::duration::zero();
    threads.emplace_back(RunClient, clients[static_cast<size_t>(k)].get(), &lib, c.rate_hz, phase,
                         start, measure_from, end, rng(), &r.clients[static_cast<size_t>(k)]);
  }
  std::atomic<bool> stop_churn{false};
  std::thread churn;
  if (c.churn) {
    churn = std::thread([&] {
      dds::Sample<trajlib_PolicyRequest> req(&trajlib_PolicyRequest_desc);
      dds::Sample<trajlib_PolicyReply> rep(&trajlib_PolicyReply_desc);
      dds::CopyString(req->library, lib.name);
      const double state[4] = {0.1, 0.1, 0, 0};
      dds::AssignSequence(req->state, state, 4);
      std::this_thread::sleep_until(start);
      while (!stop_churn.load() && !Interrupted()) {
        auto fresh = PolicyClient::Create(participant);
        if (fresh.ok() && (*fresh)->WaitForServer(5s).ok()) {
          (void)(*fresh)->Call(req.get(), rep.get());
        }
        fresh = Status::Cancelled("deleted");  // deletes the client's DDS endpoints
        ++r.churned;
        std::this_thread::sleep_for(100ms);
      }
    });
  }
  for (std::thread& t : threads) t.join();
  udp_counters.join();
  stop_churn = true;
  if (churn.joinable()) churn.join();
  const double server_cpu = ProcessCpuSeconds(server) - server_cpu0;
  const double bench_cpu = SelfCpuSeconds() - bench_cpu0 + clients_cpu_s;
  r.window_s = seconds;
  std::vector<uint32_t> all;
  std::vector<double> client_p99;
  r.taken_min = UINT64_MAX;
  for (ClientResult& cr : r.clients) {
    all.insert(all.end(), cr.latencies_ns.begin(), cr.latencies_ns.end());
    if (!cr.latencies_ns.empty()) client_p99.push_back(Summarise(&cr.latencies_ns).p99_ns / 1e3);
    cr.latencies_ns = {};
    r.calls += cr.calls;
    r.lost += cr.lost;
    r.errors += cr.errors;
    r.missed_slots += cr.missed_slots;
    r.retries += cr.retries;
    r.stale += cr.stale;
    r.taken_min = std::min(r.taken_min, cr.replies_taken);
    r.taken_max = std::max(r.taken_max, cr.replies_taken);
    r.foreign_max = std::max(r.foreign_max, cr.foreign);
    if (r.first_error.empty()) r.first_error = cr.first_error;
  }
  uint64_t calls_total = 0;
  for (const ClientResult& cr : r.clients) calls_total += cr.calls_total;
  if (calls_total > 0) {
    if (server_cpu0 >= 0) r.server_cpu_us = server_cpu * 1e6 / static_cast<double>(calls_total);
    r.bench_cpu_us = bench_cpu * 1e6 / static_cast<double>(calls_total);
  }
  r.client_p99_median_us = Median(client_p99);
  for (uint32_t ns : all) r.calls_over_50ms += ns > 50'000'000 ? 1 : 0;
  CountSharedSlowCalls(&r);
  if (!opt.slow_calls.empty()) {
    // One tab-separated line per slow call, for matching against a trace (perf record -k
    // CLOCK_MONOTONIC): library, case, client, start (steady clock = CLOCK_MONOTONIC, s), round
    // trip and the part before the server wrote the reply (us; dds_time's realtime clock, the
    // server's on the same host).
    FILE* f = std::fopen(opt.slow_calls.c_str(), "a");
    if (f == nullptr) throw std::runtime_error("cannot write " + opt.slow_calls);
    const double from_s = static_cast<double>(ToNs(measure_from)) * 1e-9;
    for (size_t k = 0; k < r.clients.size(); ++k) {
      const ClientResult& cr = r.clients[k];
      for (size_t i = 0; i < cr.slow.size(); ++i) {
        std::fprintf(
            f, "%s\t%s\t%zu\t%.6f\t%.1f\t%.1f\n", lib.name.c_str(), c.name.c_str(), k,
            from_s + static_cast<double>(cr.slow[i].first) * 1e-9,
            static_cast<double>(cr.slow[i].second) * 1e-3,
            i < cr.slow_to_reply.size() ? static_cast<double>(cr.slow_to_reply[i]) * 1e-3 : -1.0);
      }
    }
    std::fclose(f);
  }
  r.latency = Summarise(&all);
  r.throughput = static_cast<double>(r.calls) / seconds;
  return r;
}

// ---- robot processes at a fixed rate, beside the UDP floor (--procs) ----------------------------

/// bench-udp-floor's paced round trips for the same number of processes, rate and seconds.
struct UdpFloor {
  int clients = 0;
  bool ok = false;
  std::string note;
  uint64_t round_trips = 0;
  double p50_us = 0, p90_us = 0, p99_us = 0, p999_us = 0, max_us = 0;
  /// Per round trip over the window: the echo process's and the clients' CPU and run-queue waits.
  double echo_cpu_us = 0, echo_wait_us = 0, client_cpu_us = 0, client_wait_us = 0;
};

/// Runs build/bin/bench-udp-floor (beside this program) with `clients` processes at `hz` for
/// `seconds` and reads its JSON; a failure is reported in the result, not thrown.
UdpFloor RunUdpFloor(int clients, double hz, double seconds) {
  UdpFloor f;
  f.clients = clients;
  const std::string exe = (SelfDir() / "bench-udp-floor").string();
  if (access(exe.c_str(), X_OK) != 0) {
    f.note = exe + " is not executable (build target bench-udp-floor)";
    return f;
  }
  char rate[32], secs[32];
  std::snprintf(rate, sizeof(rate), "%g", hz);
  std::snprintf(secs, sizeof(secs), "%g", seconds);
  CapturePipe pipe;
  ChildProcess floor = ChildProcess::Spawn(
      {exe, "--clients", std::to_string(clients), "--rate", rate, "--seconds", secs, "--json"},
      pipe.write_fd());
  pipe.CloseWriteEnd();
  const int status =
      floor.Wait(std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000)) + 60s);
  const std::string text = pipe.Take();
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    f.note = "bench-udp-floor failed (wait status " + std::to_string(status) + ")";
    return f;
  }
  try {
    const json j = json::parse(text);
    f.round_trips = j.at("round_trips");
    f.p50_us = j.at("p50_us");
    f.p90_us = j.at("p90_us");
    f.p99_us = j.at("p99_us");
    f.p999_us = j.at("p999_us");
    f.max_us = j.at("max_us");
    f.echo_cpu_us = j.at("echo_cpu_us_per_call");
    f.echo_wait_us = j.at("echo_runqueue_wait_us_per_call");
    f.client_cpu_us = j.at("client_cpu_us_per_call");
    f.client_wait_us = j.at("client_runqueue_wait_us_per_call");
    f.ok = true;
  } catch (const std::exception& e) {
    f.note = std::string("bench-udp-floor's output: ") + e.what();
  }
  return f;
}

/// A server the robots cases run against: side A is the bench's own server, side B one started
/// with --ab-config / --ab-server on a copy of the store and a domain of its own.
struct RobotSide {
  std::string label;
  uint32_t domain = 0;
  pid_t server = -1;
  std::string worker_config;  // the workers' Cyclone profile; empty: CYCLONEDDS_URI
};

/// Starts side B: `server_path` with --config `config` (when set) on `store` and `domain`, and
/// waits until it answers (a probe participant of this process on that domain and profile).
ChildProcess StartSideB(const std::string& server_path, const std::string& config,
                        const std::string& store, uint32_t domain, dds::Entity* participant) {
  std::fprintf(stderr, "starting side B: %s%s%s on domain %u...\n", server_path.c_str(),
               config.empty() ? "" : " --config ", config.c_str(), domain);
  std::vector<std::string> args = {
      server_path, "--store", store, "--domain", std::to_string(domain), "--log-level", "warn"};
  if (!config.empty()) {
    args.push_back("--config");
    args.push_back(config);
    // This process's participants on that domain take the same profile.
    const std::string uri = "file://" + std::filesystem::absolute(config).string();
    if (dds_create_domain(domain, uri.c_str()) < 0) {
      throw std::runtime_error("cannot create DDS domain " + std::to_string(domain) + " from " +
                               config);
    }
  }
  ChildProcess server = ChildProcess::Spawn(args, 2);
  auto p = dds::CreateParticipant(domain);
  if (!p.ok()) throw std::runtime_error(p.status().ToString());
  *participant = std::move(p).value();
  auto probe = PolicyClient::Create(participant->get());
  if (!probe.ok()) throw std::runtime_error(probe.status().ToString());
  const auto t0 = Clock::now();
  while (!(*probe)->WaitForServer(200ms).ok()) {
    CheckInterrupted();
    if (!server.Alive()) throw std::runtime_error("side B's trajlib-server exited");
    if (SecondsSince(t0) > 180) throw std::runtime_error("side B's trajlib-server did not appear");
  }
  return server;
}

/// The robots cases: for each N of opt.procs, N client processes at opt.hz on `lib`, each its
/// own participant, opt.ab_rounds rounds per side alternating (A B, B A, ...; one round of A
/// when there is no side B), `seconds` each, then bench-udp-floor for the same N, rate and
/// seconds. Appends the cases to `results` and the floors to `floors`.
void RunRobots(const Options& opt, const std::vector<RobotSide>& sides, const LibrarySetup& lib,
               double seconds, std::vector<CaseResult>* results, std::vector<UdpFloor>* floors) {
  const int rounds = sides.size() > 1 ? opt.ab_rounds : 1;
  for (const int n : opt.procs) {
    char name[64];
    std::snprintf(name, sizeof(name), "%d procs @ %g Hz", n, opt.hz);
    const Case c{name, n, opt.hz, false, true};
    for (int round = 0; round < rounds; ++round) {
      for (size_t k = 0; k < sides.size(); ++k) {
        const RobotSide& side = sides[round % 2 == 0 ? k : sides.size() - 1 - k];
        std::fprintf(stderr, "%s: %s, side %s (round %d)...\n", lib.name.c_str(), name,
                     side.label.c_str(), round + 1);
        CaseResult r;
        try {
          r = RunCase(opt, side.domain, side.server, 0, {}, lib, c, seconds,
                      opt.seed ^ (static_cast<uint64_t>(n) * 131 + round) * 7919,
                      side.worker_config);
        } catch (const std::exception& e) {
          // A case that could not run (a client process that never matched, say) is reported
          // as such and the others still run.
          CheckInterrupted();
          std::fprintf(stderr, "  failed: %s\n", e.what());
          r = CaseResult{};
          r.library = lib.name;
          r.pairs = lib.pairs;
          r.c = c;
          r.first_error = std::string("the case did not run: ") + e.what();
        }
        r.side = side.label;
        r.round = round;
        results->push_back(std::move(r));
        CheckInterrupted();
      }
    }
    if (opt.udp_floor) {
      std::fprintf(stderr, "bench-udp-floor: %d processes @ %g Hz...\n", n, opt.hz);
      floors->push_back(RunUdpFloor(n, opt.hz, seconds));
      CheckInterrupted();
    }
  }
}

/// The policy round trip with DDS Security on against off, in one run (--security).
struct SecuredComparison {
  std::vector<CaseResult> off, on;                                      // one per round
  double off_p50_us = 0, off_p99_us = 0, on_p50_us = 0, on_p99_us = 0;  // medians over rounds
  uint64_t lost = 0, errors = 0;                                        // security on
};

/// Starts a second, secured server (opt.security + "/server") on `secured_domain` and
/// `store`, connects one client to it as a robot (opt.security + "/robot"; from here on this
/// process's later participants are secured) and runs "1 flat out" on `lib` opt.security_rounds
/// times against each server, alternating (off on, on off, ...), `seconds` each. The unsecured
/// server is `server` on `domain` with `clients` on `participant`.
SecuredComparison RunSecured(const Options& opt, const std::string& server_path,
                             const std::string& store, uint32_t secured_domain, uint32_t domain,
                             pid_t server, dds_entity_t participant,
                             const std::vector<std::unique_ptr<PolicyClient>>& clients,
                             const LibrarySetup& lib, double seconds) {
  std::fprintf(stderr, "starting a secured %s on domain %u...\n", server_path.c_str(),
               secured_domain);
  ChildProcess secured = ChildProcess::Spawn(
      {server_path, "--store", store, "--domain", std::to_string(secured_domain), "--log-level",
       "warn", "--security", opt.security + "/server"},
      2);
  const Status use = dds::UseSecurity(opt.security + "/robot", false);
  if (!use.ok()) throw std::runtime_error(use.ToString());
  auto secured_participant = dds::CreateParticipant(secured_domain);
  if (!secured_participant.ok()) throw std::runtime_error(secured_participant.status().ToString());
  std::vector<std::unique_ptr<PolicyClient>> secured_clients;
  {
    auto c = PolicyClient::Create(secured_participant->get());
    if (!c.ok()) throw std::runtime_error(c.status().ToString());
    secured_clients.push_back(std::move(c).value());
  }
  const auto t0 = Clock::now();
  while (!secured_clients[0]->WaitForServer(200ms).ok()) {
    CheckInterrupted();
    if (!secured.Alive()) throw std::runtime_error("the secured trajlib-server exited");
    if (SecondsSince(t0) > 180)
      throw std::runtime_error("the secured trajlib-server did not appear");
  }
  const Case c{"1 flat out", 1, 0};
  // Each side warmed up once, unmeasured.
  (void)RunCase(opt, secured_domain, secured.pid(), secured_participant->get(), secured_clients,
                lib, c, 0.5, opt.seed);
  SecuredComparison r;
  for (int round = 0; round < opt.security_rounds; ++round) {
    for (int k = 0; k < 2; ++k) {
      const bool on = (round % 2 == 0) == (k == 1);
      std::fprintf(stderr, "%s: 1 flat out, security %s (round %d)...\n", lib.name.c_str(),
                   on ? "on" : "off", round + 1);
      const uint64_t seed = opt.seed ^ (static_cast<uint64_t>(round) + 1) * 104729;
      CaseResult cr =
          on ? RunCase(opt, secured_domain, secured.pid(), secured_participant->get(),
                       secured_clients, lib, c, seconds, seed)
             : RunCase(opt, domain, server, participant, clients, lib, c, seconds, seed);
      (on ? r.on : r.off).push_back(std::move(cr));
      CheckInterrupted();
    }
  }
  std::vector<double> off50, off99, on50, on99;
  for (const CaseResult& x : r.off) {
    off50.push_back(x.latency.p50_ns / 1e3);
    off99.push_back(x.latency.p99_ns / 1e3);
  }
  for (const CaseResult& x : r.on) {
    on50.push_back(x.latency.p50_ns / 1e3);
    on99.push_back(x.latency.p99_ns / 1e3);
    r.lost += x.lost;
    r.errors += x.errors;
  }
  r.off_p50_us = Median(off50);
  r.off_p99_us = Median(off99);
  r.on_p50_us = Median(on50);
  r.on_p99_us = Median(on99);
  secured_clients.clear();
  secured_participant->Reset();
  (void)secured.Stop();
  return r;
}

/// The policy round trip with the server's metrics on against off, in one run (--metrics-ab).
struct MetricsComparison {
  std::vector<CaseResult> off, on;  // one per round
  // Medians over the rounds.
  double off_p50_us = 0, off_p99_us = 0, on_p50_us = 0, on_p99_us = 0;
  double off_mean_us = 0, on_mean_us = 0;
  double off_server_cpu_us = 0, on_server_cpu_us = 0;  // server CPU per call
  uint64_t lost = 0, errors = 0;                       // both sides
};

/// Starts two fresh servers on copies of the store, `on_store` with the metrics on (the
/// default) on `on_domain` and `off_store` with --no-metrics on `off_domain`, and runs "1 flat
/// out" on `lib` opt.metrics_rounds times against each, alternating (off on, on off, ...),
/// `seconds` each, one client each. Both are new processes with the same history, so that only
/// the counting differs.
MetricsComparison RunMetricsAb(const Options& opt, const std::string& server_path,
                               const std::string& on_store, const std::string& off_store,
                               uint32_t on_domain, uint32_t off_domain, const LibrarySetup& lib,
                               double seconds) {
  struct Side {
    ChildProcess server;
    uint32_t domain = 0;
    dds::Entity participant;
    std::vector<std::unique_ptr<PolicyClient>> clients;
  };
  auto start = [&](const std::string& store, uint32_t domain, bool metrics) {
    std::fprintf(stderr, "starting %s with metrics %s on domain %u...\n", server_path.c_str(),
                 metrics ? "on" : "off", domain);
    std::vector<std::string> args = {
        server_path, "--store", store, "--domain", std::to_string(domain), "--log-level", "warn"};
    if (!metrics) args.push_back("--no-metrics");
    auto side = std::make_unique<Side>(Side{ChildProcess::Spawn(args, 2), domain, {}, {}});
    auto participant = dds::CreateParticipant(domain);
    if (!participant.ok()) throw std::runtime_error(participant.status().ToString());
    side->participant = std::move(participant).value();
    side->clients = MakeClients(side->participant.get(), 1);
    return side;
  };
  std::unique_ptr<Side> on = start(on_store, on_domain, true);
  std::unique_ptr<Side> off = start(off_store, off_domain, false);
  const Case c{"1 flat out", 1, 0};
  for (Side* side : {on.get(), off.get()}) {
    const auto t0 = Clock::now();
    while (!side->clients[0]->WaitForServer(200ms).ok()) {
      CheckInterrupted();
      if (!side->server.Alive())
        throw std::runtime_error("a trajlib-server of --metrics-ab exited");
      if (SecondsSince(t0) > 180) throw std::runtime_error("a trajlib-server did not appear");
    }
    // Each side warmed up once, unmeasured (the library is loaded, the caches warm).
    (void)RunCase(opt, side->domain, side->server.pid(), side->participant.get(), side->clients,
                  lib, c, 1.0, opt.seed);
  }
  MetricsComparison r;
  for (int round = 0; round < opt.metrics_rounds; ++round) {
    for (int k = 0; k < 2; ++k) {
      const bool metrics_on = (round % 2 == 0) == (k == 1);
      Side* side = metrics_on ? on.get() : off.get();
      std::fprintf(stderr, "%s: 1 flat out, metrics %s (round %d)...\n", lib.name.c_str(),
                   metrics_on ? "on" : "off", round + 1);
      const uint64_t seed = opt.seed ^ (static_cast<uint64_t>(round) + 1) * 7727;
      CaseResult cr = RunCase(opt, side->domain, side->server.pid(), side->participant.get(),
                              side->clients, lib, c, seconds, seed);
      r.lost += cr.lost;
      r.errors += cr.errors;
      (metrics_on ? r.on : r.off).push_back(std::move(cr));
      CheckInterrupted();
    }
  }
  auto medians = [](const std::vector<CaseResult>& rounds, double* p50, double* p99, double* mean,
                    double* cpu) {
    std::vector<double> a, b, m, u;
    for (const CaseResult& x : rounds) {
      a.push_back(x.latency.p50_ns / 1e3);
      b.push_back(x.latency.p99_ns / 1e3);
      m.push_back(x.latency.mean_ns / 1e3);
      u.push_back(x.server_cpu_us);
    }
    *p50 = Median(a);
    *p99 = Median(b);
    *mean = Median(m);
    *cpu = Median(u);
  };
  medians(r.off, &r.off_p50_us, &r.off_p99_us, &r.off_mean_us, &r.off_server_cpu_us);
  medians(r.on, &r.on_p50_us, &r.on_p99_us, &r.on_mean_us, &r.on_server_cpu_us);
  for (Side* side : {on.get(), off.get()}) {
    side->clients.clear();
    side->participant.Reset();
    (void)side->server.Stop();
  }
  return r;
}

// ---- output -------------------------------------------------------------------------------------

json ToJson(const LatencySummary& s) {
  return {{"count", s.count},         {"mean_us", s.mean_ns / 1e3}, {"p50_us", s.p50_ns / 1e3},
          {"p90_us", s.p90_ns / 1e3}, {"p99_us", s.p99_ns / 1e3},   {"p999_us", s.p999_ns / 1e3},
          {"max_us", s.max_ns / 1e3}};
}

json ToJson(const DdsperfResult& d) {
  json j = {{"mode", d.mode}, {"ok", d.ok}};
  if (!d.note.empty()) j["note"] = d.note;
  if (d.ok) {
    j["intervals"] = d.intervals;
    j["ping_cpu_us_per_round_trip"] = d.ping_cpu_us;
    j["pong_cpu_us_per_round_trip"] = d.pong_cpu_us;
    j["round_trips"] = d.count;
    // Round trips: twice what ddsperf prints (it prints half a round trip).
    j["round_trip_mean_us"] = d.mean_us;
    j["round_trip_p50_us"] = d.p50_us;
    j["round_trip_p90_us"] = d.p90_us;
    j["round_trip_p99_us"] = d.p99_us;
    j["round_trip_max_us"] = d.max_us;
    j["printed_p50_us"] = d.p50_us / 2;
    j["printed_p99_us"] = d.p99_us / 2;
  }
  return j;
}

int Run(const Options& opt) {
  const Clock::time_point t_begin = Clock::now();
  FILE* out = opt.json ? stderr : stdout;
  const std::string uri = UseLoopbackProfile();
  const MachineInfo machine = Machine();
  const uint32_t domain = opt.domain != 0 ? opt.domain : PrivateDomainId();
  const uint32_t perf_domain = opt.ddsperf_domain != 0 ? opt.ddsperf_domain : domain + 1;
  if (perf_domain == domain) throw std::runtime_error("ddsperf needs a domain of its own");
  const double seconds = opt.quick ? 0.5 : opt.seconds;
  std::vector<size_t> sizes =
      opt.quick ? std::vector<size_t>{1000} : std::vector<size_t>{1000, 100000, 1000000};
  if (!opt.pairs.empty()) sizes = opt.pairs;
  const std::string server_path =
      opt.server.empty() ? (SelfDir() / "trajlib-server").string() : opt.server;
  if (access(server_path.c_str(), X_OK) != 0) {
    throw std::runtime_error(server_path + " is not executable (build target trajlib-server)");
  }

  std::fprintf(out, "bench-policy-query: seed %" PRIu64 ", %.2f s per case%s\n", opt.seed, seconds,
               opt.quick ? " (quick)" : "");
  std::fprintf(out, "machine: %u cpus, %s, %s\n", machine.nproc, machine.cpu.c_str(),
               machine.kernel.c_str());
  std::fprintf(out, "CYCLONEDDS_URI=%s\nserver domain %u, ddsperf domain %u\n\n", uri.c_str(),
               domain, perf_domain);

  // ---- store and in-process figures
  TempDir tmp("trajlib-bench-query-");
  const std::string store_path = (tmp.path() / "store.db").string();
  std::vector<LibrarySetup> libs;
  std::vector<InProcessResult> in_process;
  {
    auto store = storage::OpenSqliteStore(store_path);
    if (!store.ok()) throw std::runtime_error(store.status().ToString());
    for (size_t k = 0; k < sizes.size(); ++k) {
      LibrarySetup s;
      s.name = "maze-" + SizeName(sizes[k]);
      s.seed = opt.seed + k;
      std::fprintf(stderr, "generating %s (%zu pairs, seed %" PRIu64 ")...\n", s.name.c_str(),
                   sizes[k], s.seed);
      auto t = Clock::now();
      records::LibraryFile file = RandomMazeLibrary(s.name, sizes[k], s.seed);
      s.generate_s = SecondsSince(t);
      s.pairs = sizes[k];
      s.trajectories = static_cast<size_t>(file.trajectories_size());
      t = Clock::now();
      auto version = (*store)->ImportLibrary(file, false);
      if (!version.ok()) throw std::runtime_error("import: " + version.status().ToString());
      s.import_s = SecondsSince(t);
      CheckInterrupted();
      t = Clock::now();
      auto lib = core::PolicyLibrary::Build(file);
      if (!lib.ok()) throw std::runtime_error("build: " + lib.status().ToString());
      s.build_s = SecondsSince(t);
      file.Clear();
      std::fprintf(stderr, "measuring %s in process...\n", s.name.c_str());
      in_process.push_back(MeasureInProcess(**lib, s, opt.quick ? 0.1 : 0.5, opt.seed ^ 0x51ULL));
      libs.push_back(s);
      CheckInterrupted();
    }
    if (opt.dog_steps > 0) {
      // A behaviour library and the same steps as a step library: the same states indexed,
      // queried with the same states, so that only the kind differs.
      const uint64_t dog_seed = opt.seed + 100;
      std::fprintf(stderr, "generating the dog libraries (%zu steps, seed %" PRIu64 ")...\n",
                   opt.dog_steps, dog_seed);
      auto t = Clock::now();
      const std::string size = SizeName(opt.dog_steps);
      records::LibraryFile behaviours =
          SyntheticBehaviourLibrary("behaviour-" + size, opt.dog_steps, dog_seed);
      const double behaviour_generate_s = SecondsSince(t);
      t = Clock::now();
      records::LibraryFile steps = StepLibraryOf(behaviours, "dog-step-" + size);
      const double step_generate_s = SecondsSince(t);
      std::mt19937_64 rng(dog_seed ^ 0xd06ULL);
      const std::vector<double> queries = DogQueryStates(behaviours, rng, 4096);
      for (records::LibraryFile* file : {&steps, &behaviours}) {
        LibrarySetup s;
        s.name = file->library().name();
        s.kind = file->library().kind();
        s.seed = dog_seed;
        s.generate_s = file == &steps ? step_generate_s : behaviour_generate_s;
        s.pairs = opt.dog_steps;
        s.trajectories = static_cast<size_t>(file->trajectories_size());
        s.queries = queries;
        s.state_dim = 12;
        t = Clock::now();
        auto version = (*store)->ImportLibrary(*file, false);
        if (!version.ok()) {
          throw std::runtime_error("import " + s.name + ": " + version.status().ToString());
        }
        s.import_s = SecondsSince(t);
        t = Clock::now();
        auto lib = core::PolicyLibrary::Build(*file);
        if (!lib.ok()) throw std::runtime_error("build: " + lib.status().ToString());
        s.build_s = SecondsSince(t);
        std::fprintf(stderr, "measuring %s in process...\n", s.name.c_str());
        in_process.push_back(MeasureInProcess(**lib, s, opt.quick ? 0.1 : 0.5, opt.seed ^ 0x51ULL));
        libs.push_back(std::move(s));
        CheckInterrupted();
      }
    }
  }

  // The secured comparison's server gets a copy of the store (one server per store).
  const std::string secured_store = (tmp.path() / "store-secured.db").string();
  if (!opt.security.empty()) std::filesystem::copy_file(store_path, secured_store);
  // And the metrics comparison's two servers, a copy each.
  const std::string metrics_on_store = (tmp.path() / "store-metrics-on.db").string();
  const std::string metrics_off_store = (tmp.path() / "store-metrics-off.db").string();
  if (opt.metrics_ab) {
    std::filesystem::copy_file(store_path, metrics_on_store);
    std::filesystem::copy_file(store_path, metrics_off_store);
  }
  // And side B of the robots cases.
  const bool side_b = !opt.procs.empty() && (!opt.ab_config.empty() || !opt.ab_server.empty());
  const std::string side_b_store = (tmp.path() / "store-side-b.db").string();
  if (side_b) std::filesystem::copy_file(store_path, side_b_store);

  // ---- the server
  std::fprintf(stderr, "starting %s on domain %u...\n", server_path.c_str(), domain);
  auto t_server = Clock::now();
  // The server's log (spdlog writes to stdout) goes to our stderr, keeping stdout for results.
  ChildProcess server = ChildProcess::Spawn({server_path, "--store", store_path, "--domain",
                                             std::to_string(domain), "--log-level", "warn"},
                                            2);
  auto participant = dds::CreateParticipant(domain);
  if (!participant.ok()) throw std::runtime_error(participant.status().ToString());
  {
    auto probe = PolicyClient::Create(participant->get());
    if (!probe.ok()) throw std::runtime_error(probe.status().ToString());
    for (;;) {
      if ((*probe)->WaitForServer(200ms).ok()) break;
      CheckInterrupted();
      if (!server.Alive()) {
        throw std::runtime_error("trajlib-server exited (wait status " +
                                 std::to_string(server.status()) + ") before it answered");
      }
      if (SecondsSince(t_server) > 180) throw std::runtime_error("trajlib-server did not appear");
    }
  }
  const double server_ready_s = SecondsSince(t_server);
  // One query per library proves it is loaded before anything is timed.
  // The clients of every case: made once, as long-running robots would be. Cases use the first
  // N of them.
  constexpr int kMaxClients = 16;
  const auto t_clients = Clock::now();
  std::vector<std::unique_ptr<PolicyClient>> clients = MakeClients(participant->get(), kMaxClients);
  const double wait_ms = SecondsSince(t_clients) * 1e3;
  for (const LibrarySetup& s : libs) {
    dds::Sample<trajlib_PolicyRequest> req(&trajlib_PolicyRequest_desc);
    dds::Sample<trajlib_PolicyReply> rep(&trajlib_PolicyReply_desc);
    dds::CopyString(req->library, s.name);
    const double state[4] = {0.1, 0.1, 0, 0};
    if (s.queries.empty()) {
      dds::AssignSequence(req->state, state, 4);
    } else {
      dds::AssignSequence(req->state, s.queries.data(), static_cast<uint32_t>(s.state_dim));
    }
    const Status st = clients[0]->Call(req.get(), rep.get());
    if (!st.ok() || rep->status != 0) {
      throw std::runtime_error("first query on " + s.name + " failed: " + st.ToString() + " / " +
                               std::string(dds::ViewString(rep->error)));
    }
  }
  std::fprintf(stderr, "server ready after %.2f s\n", server_ready_s);
  const ConnectResult connect = MeasureFirstCalls(clients, libs.front().name, wait_ms);
  // Then every client flat out for a moment, so that no case pays for the others' start.
  RunCase(opt, domain, server.pid(), participant->get(), clients, libs.front(),
          {"warm-up", kMaxClients, 0}, 0.5, opt.seed);

  // ---- ddsperf, while our server idles
  std::vector<DdsperfResult> perf;
  if (!opt.skip_ddsperf) {
    const int perf_seconds = opt.quick ? 3 : std::max(4, static_cast<int>(seconds) + 2);
    std::fprintf(stderr, "ddsperf ping/pong on domain %u for %d s...\n", perf_domain, perf_seconds);
    // The reference of the targets: ping and pong both answer in their listeners. Then, for
    // the reader of the figures, a ping that waits on a waitset as RpcClient does, and one at
    // 100 Hz as a paced robot.
    perf.push_back(RunDdsperf(opt, perf_domain, perf_seconds, {}));
    CheckInterrupted();
    if (!opt.quick) {
      for (const std::vector<std::string>& args :
           {std::vector<std::string>{"waitset"}, std::vector<std::string>{"100Hz", "waitset"}}) {
        std::fprintf(stderr, "ddsperf ping %s / pong for %d s...\n", args[0].c_str(), perf_seconds);
        perf.push_back(RunDdsperf(opt, perf_domain, perf_seconds, args));
        CheckInterrupted();
      }
    }
  }

  // ---- policy queries over DDS
  const std::vector<Case> cases = {{"1 flat out", 1, 0},
                                   {"4 flat out", 4, 0},
                                   {"16 @ 100 Hz", 16, 100},
                                   {"16 flat out", 16, 0},
                                   {"16 procs @ 100 Hz", 16, 100, false, true},
                                   {"16 procs flat out", 16, 0, false, true}};
  // The maze libraries one after the other; the dog libraries case by case, step library then
  // behaviour library, so that the two kinds meet the machine in the same state.
  struct Run {
    const LibrarySetup* lib;
    Case c;
    int round = 0;
  };
  std::vector<Run> runs;
  for (const LibrarySetup& s : libs) {
    if (s.kind != "maze" || !opt.procs.empty()) continue;  // --procs: the robots cases only
    for (const Case& c : cases) runs.push_back({&s, c});
    // Diagnostic on the first library: the 4 clients again while other clients come and go.
    if (&s == &libs.front()) runs.push_back({&s, Case{"4 + churn", 4, 0, true}});
  }
  std::vector<const LibrarySetup*> dog_libs;
  for (const LibrarySetup& s : libs) {
    if (s.kind != "maze") dog_libs.push_back(&s);
  }
  for (const Case& c : cases) {
    // Client processes draw maze states: the dog libraries take the thread cases.
    if (c.processes || !opt.procs.empty()) continue;
    for (int round = 0; round < opt.dog_rounds; ++round) {
      // Alternating A B, B A, ...: a drift of the machine's load meets both kinds alike.
      for (size_t k = 0; k < dog_libs.size(); ++k) {
        const size_t i = round % 2 == 0 ? k : dog_libs.size() - 1 - k;
        runs.push_back({dog_libs[i], c, round});
      }
    }
  }
  const double dog_seconds = seconds / std::max(1, opt.dog_rounds);
  std::vector<CaseResult> results;
  for (const Run& run : runs) {
    const Case& c = run.c;
    if (!opt.only.empty() &&
        std::find(opt.only.begin(), opt.only.end(), c.name) == opt.only.end()) {
      continue;
    }
    std::fprintf(stderr, "%s: %s...\n", run.lib->name.c_str(), c.name.c_str());
    results.push_back(RunCase(opt, domain, server.pid(), participant->get(), clients, *run.lib, c,
                              run.lib->kind == "maze" ? seconds : dog_seconds,
                              opt.seed ^ (results.size() + 1) * 7919));
    results.back().round = run.round;
    CheckInterrupted();
  }
  std::vector<UdpFloor> floors;
  if (!opt.procs.empty()) {
    std::vector<RobotSide> sides = {{"A", domain, server.pid(), ""}};
    ChildProcess b_server;
    dds::Entity b_participant;
    if (side_b) {
      // After the security and metrics comparisons' domains.
      const uint32_t b_domain = std::max(domain, perf_domain) + 3;
      b_server = StartSideB(opt.ab_server.empty() ? server_path : opt.ab_server, opt.ab_config,
                            side_b_store, b_domain, &b_participant);
      sides.push_back({"B", b_domain, b_server.pid(), opt.ab_config});
    }
    const LibrarySetup* maze = nullptr;
    for (const LibrarySetup& s : libs) {
      if (maze == nullptr && s.kind == "maze") maze = &s;
    }
    if (maze == nullptr) throw std::runtime_error("--procs needs a maze library (--pairs)");
    RunRobots(opt, sides, *maze, seconds, &results, &floors);
    b_participant.Reset();
    if (b_server.running()) (void)b_server.Stop();
  }
  SecuredComparison secured;
  if (!opt.security.empty()) {
    secured = RunSecured(opt, server_path, secured_store, std::max(domain, perf_domain) + 1, domain,
                         server.pid(), participant->get(), clients, libs.front(), seconds);
  }
  MetricsComparison metrics;
  if (opt.metrics_ab) {
    const uint32_t first = std::max(domain, perf_domain) + (opt.security.empty() ? 1 : 2);
    metrics = RunMetricsAb(opt, server_path, metrics_on_store, metrics_off_store, first, first + 1,
                           libs.front(), seconds);
  }
  clients.clear();
  participant->Reset();
  const int server_status = server.Stop();
  const bool server_clean = WIFEXITED(server_status) && WEXITSTATUS(server_status) == 0;

  // ---- report
  std::fprintf(out, "setup\n");
  std::fprintf(out, "  %-13s %9s %7s %10s %9s %9s\n", "library", "pairs", "trajs", "generate",
               "import", "build");
  for (const LibrarySetup& s : libs) {
    std::fprintf(out, "  %-13s %9zu %7zu %8.2f s %7.2f s %7.2f s\n", s.name.c_str(), s.pairs,
                 s.trajectories, s.generate_s, s.import_s, s.build_s);
  }
  std::fprintf(out, "  server: up and answering %.2f s after start (loads every library)\n",
               server_ready_s);
  std::fprintf(out,
               "  %d fresh clients: matched in %.1f ms; first call p50 %.1f us max %.1f us; "
               "first 100 calls each: p50 %.1f us p99 %.1f us max %.1f us, %" PRIu64
               " over 50 ms\n\n",
               connect.clients, connect.wait_for_server_ms, connect.first_call.p50_ns / 1e3,
               connect.first_call.max_ns / 1e3, connect.first_100.p50_ns / 1e3,
               connect.first_100.p99_ns / 1e3, connect.first_100.max_ns / 1e3, connect.over_50ms);

  std::fprintf(out, "in-process PolicyLibrary, 1 thread (target: speed-up >= 100x at 100k)\n");
  std::fprintf(out, "  %-13s %9s %12s %14s %10s %10s\n", "library", "pairs", "Query ns",
               "QueryLinear ns", "speed-up", "mismatch");
  for (const InProcessResult& r : in_process) {
    std::fprintf(out, "  %-13s %9zu %12.0f %14.0f %9.0fx %10" PRIu64 "\n", r.library.c_str(),
                 r.pairs, r.tree_ns, r.linear_ns, r.speedup(), r.mismatches);
  }
  std::fprintf(out, "\n");

  if (!perf.empty()) {
    std::fprintf(out,
                 "ddsperf ping/pong round trips (ddsperf prints half a round trip; these are "
                 "doubled)\n");
  }
  for (const DdsperfResult& d : perf) {
    if (d.ok) {
      std::fprintf(out,
                   "  %-22s p50 %7.1f us  p90 %7.1f us  p99 %7.1f us  max %8.1f us  "
                   "(%" PRIu64 " round trips; CPU per round trip: ping %.1f us, pong %.1f us)\n",
                   d.mode.c_str(), d.p50_us, d.p90_us, d.p99_us, d.max_us, d.count, d.ping_cpu_us,
                   d.pong_cpu_us);
    } else {
      std::fprintf(out, "  %s: %s\n", d.mode.c_str(), d.note.c_str());
    }
  }
  if (!perf.empty()) std::fprintf(out, "\n");

  std::fprintf(out,
               "policy queries over DDS (server process; client threads on one participant in "
               "this process, or \"procs\": a process and participant per client)\n");
  std::fprintf(out, "  %-13s %-12s %8s %8s %8s %9s %10s %5s %5s %7s %15s %7s %8s %8s\n", "library",
               "case", "p50 us", "p90 us", "p99 us", "max us", "queries/s", "lost", "err",
               "retries", "taken/client", "foreign", "srv cpu", "cli cpu");
  for (const CaseResult& r : results) {
    char taken[40];
    std::snprintf(taken, sizeof(taken), "%" PRIu64 "..%" PRIu64, r.taken_min, r.taken_max);
    std::fprintf(out,
                 "  %-13s %-12s %8.1f %8.1f %8.1f %9.1f %10.0f %5" PRIu64 " %5" PRIu64 " %7" PRIu64
                 " %15s %7" PRIu64 " %8.1f %8.1f\n",
                 r.library.c_str(), r.c.name.c_str(), r.latency.p50_ns / 1e3,
                 r.latency.p90_ns / 1e3, r.latency.p99_ns / 1e3, r.latency.max_ns / 1e3,
                 r.throughput, r.lost, r.errors, r.retries, taken, r.foreign_max, r.server_cpu_us,
                 r.bench_cpu_us);
  }
  for (const CaseResult& r : results) {
    if (!r.first_error.empty()) {
      std::fprintf(out, "  first error in %s %s: %s\n", r.library.c_str(), r.c.name.c_str(),
                   r.first_error.c_str());
    }
    if (r.c.churn || r.calls_over_50ms > 0) {
      std::fprintf(out,
                   "  %s %s: %" PRIu64 " calls over 50 ms; %" PRIu64
                   " clients connected and deleted meanwhile\n",
                   r.library.c_str(), r.c.name.c_str(), r.calls_over_50ms, r.churned);
    }
    if (r.missed_slots > 0) {
      std::fprintf(out, "  %s %s: %" PRIu64 " paced periods skipped (a call overran 10 ms)\n",
                   r.library.c_str(), r.c.name.c_str(), r.missed_slots);
    }
    if (r.slow > 0 && r.c.clients > 1 && r.c.rate_hz > 0) {  // paced: flat out queues
      std::fprintf(out,
                   "  %s %s: %" PRIu64 " calls over 1 ms; %" PRIu64
                   " overlap a slow call of another client, %" PRIu64
                   " of at least half the others; %" PRIu64
                   " spent most of their time before the server wrote the reply\n",
                   r.library.c_str(), r.c.name.c_str(), r.slow, r.slow_shared, r.slow_shared_half,
                   r.slow_before_reply);
    }
  }
  std::fprintf(out,
               "  (taken/client: replies taken by each client's reader over the case, "
               "warm-up included; foreign: max over clients, must be 0;\n"
               "   srv/cli cpu: CPU time per call of the server process and of this process, "
               "in us)\n\n");

  if (!opt.procs.empty()) {
    std::string b_text;
    if (!opt.ab_config.empty()) b_text += ", side B: profile " + opt.ab_config;
    if (!opt.ab_server.empty()) b_text += (b_text.empty() ? ", side B: " : ", ") + opt.ab_server;
    std::fprintf(out,
                 "robot processes at %g Hz (each a process and participant; %.0f s a case; "
                 "side A: CYCLONEDDS_URI%s), beside bench-udp-floor's paced UDP round trips\n",
                 opt.hz, seconds, b_text.c_str());
    std::fprintf(out, "  %5s %-4s %8s %8s %8s %9s %9s %9s %5s %5s %8s %6s %6s %7s %7s %7s %13s\n",
                 "procs", "side", "p50 us", "p90 us", "p99 us", "p99.9 us", "max us", "p99/cli",
                 "lost", "err", "srv cpu", "retry", "drops", ">1 ms", "half", "before",
                 "before/after");
    for (const int n : opt.procs) {
      for (const CaseResult& r : results) {
        if (r.side.empty() || r.c.clients != n) continue;
        std::fprintf(out,
                     "  %5d %-4s %8.1f %8.1f %8.1f %9.1f %9.1f %9.1f %5" PRIu64 " %5" PRIu64
                     " %8.1f %6" PRIu64 " %6" PRId64 " %7" PRIu64 " %7" PRIu64 " %7" PRIu64
                     " %6.0f/%-6.0f\n",
                     n, r.side.c_str(), r.latency.p50_ns / 1e3, r.latency.p90_ns / 1e3,
                     r.latency.p99_ns / 1e3, r.latency.p999_ns / 1e3, r.latency.max_ns / 1e3,
                     r.client_p99_median_us, r.lost, r.errors, r.server_cpu_us, r.retries,
                     r.udp_rcvbuf_errors, r.slow, r.slow_shared_half, r.slow_before_reply,
                     r.slow_before_reply_median_us, r.slow_after_reply_median_us);
        if (!r.first_error.empty())
          std::fprintf(out, "        first error: %s\n", r.first_error.c_str());
      }
      for (const UdpFloor& f : floors) {
        if (f.clients != n) continue;
        if (f.ok) {
          std::fprintf(out,
                       "  %5d %-4s %8.1f %8.1f %8.1f %9.1f %9.1f %29s %8.1f   (per call: echo "
                       "%.1f us waiting to run; clients %.1f us CPU, %.1f us waiting)\n",
                       n, "UDP", f.p50_us, f.p90_us, f.p99_us, f.p999_us, f.max_us, "",
                       f.echo_cpu_us, f.echo_wait_us, f.client_cpu_us, f.client_wait_us);
        } else {
          std::fprintf(out, "  %5d UDP  %s\n", n, f.note.c_str());
        }
      }
    }
    // Where the time went, thread by thread: per call of each case, summed over the threads of
    // one name (clients: over all client processes).
    std::fprintf(out,
                 "  threads over the window, per call: us on a CPU / us runnable waiting for one / "
                 "times run\n");
    const auto print_threads = [&](const char* who, const std::map<std::string, ThreadSched>& m,
                                   double calls) {
      std::vector<std::pair<std::string, ThreadSched>> v(m.begin(), m.end());
      std::sort(v.begin(), v.end(),
                [](const auto& a, const auto& b) { return a.second.cpu_ns > b.second.cpu_ns; });
      std::string line;
      for (const auto& [name, t] : v) {
        if (t.cpu_ns <= 0 && t.runs == 0) continue;
        char buf[160];
        std::snprintf(buf, sizeof(buf), "  %s(%d) %.1f/%.1f/%.2f", name.c_str(), t.threads,
                      t.cpu_ns / 1e3 / calls, t.wait_ns / 1e3 / calls,
                      static_cast<double>(t.runs) / calls);
        line += buf;
      }
      std::fprintf(out, "    %-7s%s\n", who, line.c_str());
    };
    for (const CaseResult& r : results) {
      if (r.side.empty() || r.calls == 0) continue;
      std::fprintf(out, "  %d procs, side %s, round %d:\n", r.c.clients, r.side.c_str(),
                   r.round + 1);
      const double calls = static_cast<double>(r.calls) * r.threads_fraction;
      print_threads("server", r.server_threads, calls);
      print_threads("clients", r.client_threads, calls);
    }
    std::fprintf(out,
                 "  (p99/cli: the median over the clients of each one's p99; srv cpu: server CPU "
                 "per call, us; retry: requests sent again after 0.5 s without a reply; drops: "
                 "the host's UDP receive-buffer drops over the window, anyone's; "
                 ">1 ms: calls over 1 ms, half: of those overlapping a slow call "
                 "of at least half the other clients, before: mostly spent before the server "
                 "wrote the reply; before/after: their medians of the time before and after "
                 "the reply was written, us)\n\n");
  }

  if (!opt.security.empty()) {
    std::fprintf(out,
                 "DDS Security on against off (%s, \"1 flat out\", %zu rounds of %.2f s each "
                 "way, alternating; medians over the rounds)\n",
                 libs.front().name.c_str(), secured.off.size(), seconds);
    std::fprintf(out, "  off: p50 %7.1f us  p99 %7.1f us\n", secured.off_p50_us,
                 secured.off_p99_us);
    std::fprintf(out, "  on:  p50 %7.1f us  p99 %7.1f us\n", secured.on_p50_us, secured.on_p99_us);
    std::fprintf(out,
                 "  on/off: p50 %.2fx, p99 %.2fx (target: p50 <= 1.5x); lost %" PRIu64
                 ", errors %" PRIu64 " with security on\n\n",
                 secured.on_p50_us / secured.off_p50_us, secured.on_p99_us / secured.off_p99_us,
                 secured.lost, secured.errors);
  }

  if (opt.metrics_ab) {
    std::fprintf(out,
                 "metrics on against off (%s, \"1 flat out\", %zu rounds of %.2f s each way, "
                 "alternating, two fresh servers; medians over the rounds)\n",
                 libs.front().name.c_str(), metrics.off.size(), seconds);
    std::fprintf(
        out, "  off: p50 %7.1f us  p99 %7.1f us  mean %7.1f us  server cpu %5.1f us/call\n",
        metrics.off_p50_us, metrics.off_p99_us, metrics.off_mean_us, metrics.off_server_cpu_us);
    std::fprintf(
        out, "  on:  p50 %7.1f us  p99 %7.1f us  mean %7.1f us  server cpu %5.1f us/call\n",
        metrics.on_p50_us, metrics.on_p99_us, metrics.on_mean_us, metrics.on_server_cpu_us);
    std::fprintf(out,
                 "  on/off: p50 %.3fx, p99 %.3fx, mean %.3fx (target: within 5 %%); lost %" PRIu64
                 ", errors %" PRIu64 "\n\n",
                 metrics.on_p50_us / metrics.off_p50_us, metrics.on_p99_us / metrics.off_p99_us,
                 metrics.on_mean_us / metrics.off_mean_us, metrics.lost, metrics.errors);
  }

  // The behaviour library against the step library of the same steps, case by case: the
  // medians over the rounds of each library's p50 and p99, and of the rounds' ratios.
  json dog_kinds = json::array();
  const auto kind_of = [&](const std::string& library) {
    for (const LibrarySetup& s : libs) {
      if (s.name == library) return s.kind;
    }
    return std::string();
  };
  const auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 == 1 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
  };
  for (const Case& c : cases) {
    std::vector<const CaseResult*> step, behaviour;
    for (const CaseResult& r : results) {
      if (r.c.name != c.name) continue;
      if (kind_of(r.library) == "step") step.push_back(&r);
      if (kind_of(r.library) == "behaviour") behaviour.push_back(&r);
    }
    const size_t rounds = std::min(step.size(), behaviour.size());
    if (rounds == 0) continue;
    if (dog_kinds.empty()) {
      std::fprintf(out,
                   "behaviour library vs step library (the same %zu steps and query states, "
                   "%.2f s rounds in turn; medians over the rounds; target: as fast)\n",
                   behaviour[0]->pairs, behaviour[0]->window_s);
    }
    std::vector<double> sp50, sp99, bp50, bp99, r50, r99;
    for (size_t k = 0; k < rounds; ++k) {
      sp50.push_back(step[k]->latency.p50_ns / 1e3);
      sp99.push_back(step[k]->latency.p99_ns / 1e3);
      bp50.push_back(behaviour[k]->latency.p50_ns / 1e3);
      bp99.push_back(behaviour[k]->latency.p99_ns / 1e3);
      r50.push_back(bp50.back() / std::max(1e-3, sp50.back()));
      r99.push_back(bp99.back() / std::max(1e-3, sp99.back()));
    }
    std::fprintf(out,
                 "  %-12s %zu rounds: step p50 %7.1f us p99 %7.1f us | behaviour p50 %7.1f us "
                 "p99 %7.1f us | ratio p50 %.2fx p99 %.2fx\n",
                 c.name.c_str(), rounds, median(sp50), median(sp99), median(bp50), median(bp99),
                 median(r50), median(r99));
    dog_kinds.push_back({{"case", c.name},
                         {"steps", behaviour[0]->pairs},
                         {"rounds", rounds},
                         {"round_s", behaviour[0]->window_s},
                         {"step_library", step[0]->library},
                         {"behaviour_library", behaviour[0]->library},
                         {"step_p50_us", median(sp50)},
                         {"step_p99_us", median(sp99)},
                         {"behaviour_p50_us", median(bp50)},
                         {"behaviour_p99_us", median(bp99)},
                         {"p50_ratio", median(r50)},
                         {"p99_ratio", median(r99)},
                         {"round_p50_ratios", r50},
                         {"round_p99_ratios", r99}});
  }
  if (!dog_kinds.empty()) std::fprintf(out, "\n");

  json ratios = json::array();
  const DdsperfResult* ref = !perf.empty() && perf[0].ok ? &perf[0] : nullptr;
  if (ref != nullptr) {
    std::fprintf(out, "1 client vs ddsperf (%s; targets p50 <= 1.5x, p99 <= 2x)\n",
                 ref->mode.c_str());
    for (const CaseResult& r : results) {
      if (r.c.clients != 1) continue;
      const double p50 = r.latency.p50_ns / 1e3 / ref->p50_us;
      const double p99 = r.latency.p99_ns / 1e3 / ref->p99_us;
      json j = {{"library", r.library},
                {"p50_ratio", p50},
                {"p99_ratio", p99},
                {"p50_met", p50 <= 1.5},
                {"p99_met", p99 <= 2.0}};
      std::fprintf(out, "  %-13s p50 %.2fx %-6s p99 %.2fx %-6s", r.library.c_str(), p50,
                   p50 <= 1.5 ? "(ok)" : "(MISS)", p99, p99 <= 2.0 ? "(ok)" : "(MISS)");
      if (perf.size() > 1 && perf[1].ok) {
        j["vs_waitset_ping"] = {{"p50_ratio", r.latency.p50_ns / 1e3 / perf[1].p50_us},
                                {"p99_ratio", r.latency.p99_ns / 1e3 / perf[1].p99_us}};
        std::fprintf(out, "   vs waitset ping: p50 %.2fx p99 %.2fx",
                     r.latency.p50_ns / 1e3 / perf[1].p50_us,
                     r.latency.p99_ns / 1e3 / perf[1].p99_us);
      }
      std::fprintf(out, "\n");
      ratios.push_back(j);
    }
  }
  std::fprintf(out, "\nserver stopped %s; total run %.1f s\n",
               server_clean ? "cleanly" : "with a non-zero status", SecondsSince(t_begin));

  if (opt.json) {
    json j;
    j["bench"] = "policy-query";
    j["seed"] = opt.seed;
    j["machine"] = {{"nproc", machine.nproc},
                    {"cpu", machine.cpu},
                    {"kernel", machine.kernel},
                    {"host", machine.host}};
    j["config"] = {
        {"seconds_per_case", seconds},   {"quick", opt.quick},    {"domain", domain},
        {"ddsperf_domain", perf_domain}, {"cyclonedds_uri", uri}, {"call_deadline_s", 2.0},
        {"first_attempt_s", 0.5},        {"spin_us", g_spin_us},  {"dog_steps", opt.dog_steps},
        {"dog_rounds", opt.dog_rounds}};
    json setup = json::array();
    for (const LibrarySetup& s : libs) {
      setup.push_back({{"library", s.name},
                       {"kind", s.kind},
                       {"pairs", s.pairs},
                       {"trajectories", s.trajectories},
                       {"seed", s.seed},
                       {"generate_s", s.generate_s},
                       {"import_s", s.import_s},
                       {"build_s", s.build_s}});
    }
    j["setup"] = {{"libraries", setup}, {"server_ready_s", server_ready_s}};
    j["connect"] = {{"clients", connect.clients},
                    {"wait_for_server_ms", connect.wait_for_server_ms},
                    {"first_call", ToJson(connect.first_call)},
                    {"first_100_calls", ToJson(connect.first_100)},
                    {"calls_over_50ms", connect.over_50ms}};
    json ip = json::array();
    for (const InProcessResult& r : in_process) {
      ip.push_back({{"library", r.library},
                    {"pairs", r.pairs},
                    {"query_ns", r.tree_ns},
                    {"query_count", r.tree_queries},
                    {"linear_ns", r.linear_ns},
                    {"linear_count", r.linear_queries},
                    {"speedup", r.speedup()},
                    {"mismatches", r.mismatches}});
    }
    j["in_process"] = ip;
    json dp = json::array();
    for (const DdsperfResult& d : perf) dp.push_back(ToJson(d));
    j["ddsperf"] = dp;
    json dds_cases = json::array();
    for (const CaseResult& r : results) {
      json per_client = json::array();
      for (const ClientResult& cr : r.clients) {
        per_client.push_back({{"calls", cr.calls},
                              {"calls_total", cr.calls_total},
                              {"replies_taken", cr.replies_taken},
                              {"foreign_replies", cr.foreign},
                              {"stale_replies", cr.stale},
                              {"retries", cr.retries},
                              {"lost", cr.lost},
                              {"errors", cr.errors}});
      }
      json cj = {{"library", r.library},
                 {"pairs", r.pairs},
                 {"case", r.c.name},
                 {"round", r.round},
                 {"clients", r.c.clients},
                 {"rate_hz", r.c.rate_hz},
                 {"window_s", r.window_s},
                 {"latency", ToJson(r.latency)},
                 {"throughput_qps", r.throughput},
                 {"calls", r.calls},
                 {"lost", r.lost},
                 {"errors", r.errors},
                 {"retries", r.retries},
                 {"stale_replies", r.stale},
                 {"missed_slots", r.missed_slots},
                 {"churn", r.c.churn},
                 {"churned_clients", r.churned},
                 {"calls_over_50ms", r.calls_over_50ms},
                 {"calls_over_1ms", r.slow},
                 {"calls_over_1ms_overlapping_another_client", r.slow_shared},
                 {"calls_over_1ms_overlapping_half_the_clients", r.slow_shared_half},
                 {"calls_over_1ms_mostly_before_the_reply_was_written", r.slow_before_reply},
                 {"server_cpu_us_per_call", r.server_cpu_us},
                 {"client_p99_median_us", r.client_p99_median_us},
                 {"host_udp_datagrams_in", r.udp_in},
                 {"host_udp_rcvbuf_errors", r.udp_rcvbuf_errors},
                 {"slow_before_reply_median_us", r.slow_before_reply_median_us},
                 {"slow_after_reply_median_us", r.slow_after_reply_median_us},
                 {"bench_cpu_us_per_call", r.bench_cpu_us},
                 {"replies_taken_min", r.taken_min},
                 {"replies_taken_max", r.taken_max},
                 {"foreign_replies_max", r.foreign_max},
                 {"per_client", per_client}};
      if (!r.first_error.empty()) cj["first_error"] = r.first_error;
      if (!r.side.empty()) cj["side"] = r.side;
      const auto threads_json = [](const std::map<std::string, ThreadSched>& m) {
        json t = json::object();
        for (const auto& [name, x] : m) {
          t[name] = {{"threads", x.threads},
                     {"cpu_ns", x.cpu_ns},
                     {"runqueue_wait_ns", x.wait_ns},
                     {"runs", x.runs}};
        }
        return t;
      };
      if (!r.server_threads.empty()) {
        cj["window_threads"] = {{"part_of_window", r.threads_fraction},
                                {"server", threads_json(r.server_threads)},
                                {"clients", threads_json(r.client_threads)}};
      }
      dds_cases.push_back(cj);
    }
    j["dds"] = dds_cases;
    j["ratios_vs_ddsperf"] = ratios;
    if (!opt.procs.empty()) {
      json fl = json::array();
      for (const UdpFloor& f : floors) {
        json fj = {{"clients", f.clients}, {"ok", f.ok}};
        if (!f.note.empty()) fj["note"] = f.note;
        if (f.ok) {
          fj["round_trips"] = f.round_trips;
          fj["p50_us"] = f.p50_us;
          fj["p90_us"] = f.p90_us;
          fj["p99_us"] = f.p99_us;
          fj["p999_us"] = f.p999_us;
          fj["max_us"] = f.max_us;
          fj["echo_cpu_us_per_call"] = f.echo_cpu_us;
          fj["echo_runqueue_wait_us_per_call"] = f.echo_wait_us;
          fj["client_cpu_us_per_call"] = f.client_cpu_us;
          fj["client_runqueue_wait_us_per_call"] = f.client_wait_us;
        }
        fl.push_back(fj);
      }
      j["robots"] = {{"procs", opt.procs},
                     {"hz", opt.hz},
                     {"rounds_per_side", side_b ? opt.ab_rounds : 1},
                     {"side_b_config", opt.ab_config},
                     {"side_b_server", opt.ab_server},
                     {"udp_floor", fl}};
    }
    j["behaviour_vs_step"] = dog_kinds;
    if (!opt.security.empty()) {
      json rounds = json::array();
      for (size_t k = 0; k < secured.off.size(); ++k) {
        rounds.push_back(
            {{"off", ToJson(secured.off[k].latency)}, {"on", ToJson(secured.on[k].latency)}});
      }
      j["security"] = {{"library", libs.front().name},
                       {"case", "1 flat out"},
                       {"round_s", seconds},
                       {"rounds", rounds},
                       {"off_p50_us", secured.off_p50_us},
                       {"off_p99_us", secured.off_p99_us},
                       {"on_p50_us", secured.on_p50_us},
                       {"on_p99_us", secured.on_p99_us},
                       {"p50_ratio", secured.on_p50_us / secured.off_p50_us},
                       {"p99_ratio", secured.on_p99_us / secured.off_p99_us},
                       {"lost_on", secured.lost},
                       {"errors_on", secured.errors}};
    }
    if (opt.metrics_ab) {
      json rounds = json::array();
      for (size_t k = 0; k < metrics.off.size(); ++k) {
        rounds.push_back({{"off", ToJson(metrics.off[k].latency)},
                          {"on", ToJson(metrics.on[k].latency)},
                          {"off_server_cpu_us_per_call", metrics.off[k].server_cpu_us},
                          {"on_server_cpu_us_per_call", metrics.on[k].server_cpu_us}});
      }
      j["metrics"] = {{"library", libs.front().name},
                      {"case", "1 flat out"},
                      {"round_s", seconds},
                      {"rounds", rounds},
                      {"off_p50_us", metrics.off_p50_us},
                      {"off_p99_us", metrics.off_p99_us},
                      {"off_mean_us", metrics.off_mean_us},
                      {"on_p50_us", metrics.on_p50_us},
                      {"on_p99_us", metrics.on_p99_us},
                      {"on_mean_us", metrics.on_mean_us},
                      {"off_server_cpu_us_per_call", metrics.off_server_cpu_us},
                      {"on_server_cpu_us_per_call", metrics.on_server_cpu_us},
                      {"p50_ratio", metrics.on_p50_us / metrics.off_p50_us},
                      {"p99_ratio", metrics.on_p99_us / metrics.off_p99_us},
                      {"mean_ratio", metrics.on_mean_us / metrics.off_mean_us},
                      {"lost", metrics.lost},
                      {"errors", metrics.errors}};
    }
    j["server_exit_clean"] = server_clean;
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
      "bench-policy-query: policy-query round trips through a real trajlib-server over DDS "
      "(1, 4, 16@100Hz and 16 clients), ddsperf ping/pong as the reference, and the in-process "
      "kd-tree against a linear scan, on seeded maze libraries of 1k, 100k and 1M pairs, and on "
      "a dog behaviour library of synthetic demonstrations against the same steps as a dog step "
      "library."};
  app.add_option("--seconds", opt.seconds, "measured seconds per DDS case")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_flag("--quick", opt.quick,
               "smoke run: 0.5 s per case, the 1k maze library and the dog libraries only");
  app.add_flag("--json", opt.json, "print one JSON document on stdout (the table goes to stderr)");
  app.add_option("--seed", opt.seed, "seed of the libraries and query states")
      ->capture_default_str();
  app.add_option("--domain", opt.domain, "DDS domain of the server (default: from the pid)")
      ->check(CLI::Range(1, 230));
  app.add_option("--ddsperf-domain", opt.ddsperf_domain,
                 "DDS domain of ddsperf (default: server domain + 1)")
      ->check(CLI::Range(1, 230));
  app.add_option("--server", opt.server, "trajlib-server executable (default: beside this one)");
  app.add_option("--ddsperf", opt.ddsperf, "ddsperf executable")->capture_default_str();
  app.add_flag("--no-ddsperf", opt.skip_ddsperf, "skip the ddsperf reference");
  app.add_option("--security", opt.security,
                 "a PKI folder of deploy/security/make-certs: also run \"1 flat out\" on the "
                 "first library against a second server with DDS Security on (DIR/server, the "
                 "client DIR/robot), alternating with this one, and report on against off");
  app.add_option("--security-rounds", opt.security_rounds,
                 "rounds of that comparison, each one case on and one off")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  app.add_flag("--metrics-ab", opt.metrics_ab,
               "also start two fresh servers on copies of the store, one with its metrics on "
               "(the default) and one with --no-metrics, and run \"1 flat out\" on the first "
               "library against each, alternating, and report on against off");
  app.add_option("--metrics-rounds", opt.metrics_rounds,
                 "rounds of that comparison, each one case on and one off")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  app.add_option("--slow-calls", opt.slow_calls,
                 "append every call over 1 ms to FILE, tab-separated (library, case, client, "
                 "CLOCK_MONOTONIC start s, "
                 "round trip us, us before the server wrote the reply), to match with a trace");
  app.add_option("--spin-us", opt.spin_us,
                 "clients poll this long for a reply before blocking (CallOptions::spin)")
      ->capture_default_str();
  app.add_option("--pairs", opt.pairs,
                 "library sizes to run (default 1000 100000 1000000; 1000 with --quick)")
      ->check(CLI::Range(size_t{1}, size_t{10000000}));
  app.add_option("--dog-steps", opt.dog_steps,
                 "steps of the dog behaviour library and of the step library of the same steps "
                 "(the thread cases run on both; 0: no dog libraries)")
      ->capture_default_str()
      ->check(CLI::Range(size_t{0}, size_t{100000}));
  app.add_option("--dog-rounds", opt.dog_rounds,
                 "rounds of each dog case per library, in turn, --seconds / rounds each")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  app.add_option("--procs", opt.procs,
                 "run the robots cases instead of the others: for each N, N client processes "
                 "at --hz, each its own DDS participant, on the first maze library, then "
                 "bench-udp-floor for the same N, rate and --seconds (e.g. --procs 16,32,64,128)")
      ->delimiter(',')
      ->check(CLI::Range(1, 140));
  app.add_option("--hz", opt.hz, "query rate of each process of the robots cases")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--warmup", opt.warmup,
                 "unmeasured seconds of each robots case after all its processes matched the "
                 "server")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_flag(
      "--no-udp-floor", [&opt](int64_t) { opt.udp_floor = false; },
      "robots cases without bench-udp-floor");
  app.add_option("--ab-config", opt.ab_config,
                 "robots cases against a second server too (side B, a copy of the store, a "
                 "domain of its own) whose server and client processes use this Cyclone "
                 "profile, alternating with side A (CYCLONEDDS_URI) round by round");
  app.add_option("--ab-server", opt.ab_server,
                 "side B's trajlib-server executable (default: side A's)");
  app.add_option("--ab-rounds", opt.ab_rounds,
                 "rounds of each robots case per side with --ab-config or --ab-server")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  app.add_option("--only", opt.only,
                 "run only the DDS cases of these names (\"1 flat out\", \"4 flat out\", "
                 "\"16 @ 100 Hz\", \"16 flat out\", \"16 procs @ 100 Hz\", \"16 procs flat "
                 "out\", \"4 + churn\"), e.g. for profiling");
  // One client process of a "procs" case (the program starts itself with these).
  auto& w = opt.worker;
  app.add_option("--worker-out", w.out)->group("");
  app.add_option("--worker-library", w.library)->group("");
  app.add_option("--worker-rate", w.rate_hz)->group("");
  app.add_option("--worker-phase-ns", w.phase_ns)->group("");
  app.add_option("--worker-ready", w.ready)->group("");
  app.add_option("--worker-go", w.go)->group("");
  app.add_option("--worker-seed", w.seed)->group("");
  app.add_option("--worker-config", w.config)->group("");
  CLI11_PARSE(app, argc, argv);
  trajlib::bench::g_spin_us = opt.spin_us;
  trajlib::bench::InstallInterruptHandler();
  try {
    return opt.worker.out.empty() ? trajlib::bench::Run(opt) : trajlib::bench::RunWorker(opt);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench-policy-query: %s\n", e.what());
    return 1;
  }
}
