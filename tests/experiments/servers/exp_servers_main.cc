// exp-servers: several trajlib-servers sharing one PostgreSQL store (--shared-store), as real
// processes. `consistency`: how soon a change committed through one server is served by another
// (each server on a DDS domain of its own, so that every answer is known to come from the
// server asked): libraries imported on server A until server B answers a policy query on them,
// and trajectories appended on A until B's nearest neighbour is one of them. The store is in
// --postgresql URL's database (a schema of its own, dropped at the end), or in a throw-away
// cluster of deploy/pg-scratch.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "clients/common/client.h"
#include "tests/bench/bench_support.h"
#include "tests/bench/pg_scratch.h"
#include "tests/bench/uniform_maze.h"
#include "tests/experiments/common/own_server.h"
#include "tests/experiments/faults/robot_process.h"
#include "tests/experiments/faults/server_child.h"

namespace trajlib {
namespace {

using json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;
constexpr char kProgram[] = "exp-servers";

int Fail(const Status& s, bool as_json) {
  std::fprintf(stderr, "%s: %s\n", kProgram, s.ToString().c_str());
  if (as_json) {
    std::printf("%s\n",
                json{{"error", {{"code", StatusCodeName(s.code())}, {"message", s.message()}}}}
                    .dump()
                    .c_str());
  }
  return 1;
}

// A folder under /tmp for a run's logs, removed at the end unless kept.
class RunPlace {
 public:
  RunPlace(bool keep) : keep_(keep) {
    std::string pattern = "/tmp/exp-servers-XXXXXX";
    if (mkdtemp(pattern.data()) != nullptr) path_ = pattern;
  }
  ~RunPlace() {
    std::error_code ignored;
    if (!path_.empty() && !keep_) std::filesystem::remove_all(path_, ignored);
  }
  const std::string& path() const { return path_; }

 private:
  bool keep_;
  std::string path_;
};

// "CPU, N cores, kernel" of this machine.
std::string ThisMachine() {
  const bench::MachineInfo m = bench::Machine();
  return m.cpu + ", " + std::to_string(m.nproc) + " cores, " + m.kernel;
}

struct Summary {
  size_t count = 0;
  double p50_ms = 0, p90_ms = 0, p99_ms = 0, max_ms = 0;
};

Summary Summarise(std::vector<double> ms) {
  Summary s;
  s.count = ms.size();
  if (ms.empty()) return s;
  std::sort(ms.begin(), ms.end());
  const auto at = [&](double q) {
    return ms[std::min(ms.size() - 1, static_cast<size_t>(q * static_cast<double>(ms.size())))];
  };
  s.p50_ms = at(0.5);
  s.p90_ms = at(0.9);
  s.p99_ms = at(0.99);
  s.max_ms = ms.back();
  return s;
}

json SummaryJson(const Summary& s) {
  return {{"count", s.count},
          {"p50_ms", s.p50_ms},
          {"p90_ms", s.p90_ms},
          {"p99_ms", s.p99_ms},
          {"max_ms", s.max_ms}};
}

// Polls `ready` until it holds or `limit` passes; the time from `since`, in ms, or -1.
template <typename Ready>
double Until(Clock::time_point since, std::chrono::seconds limit, Ready&& ready) {
  while (!ready()) {
    if (Clock::now() - since > limit) return -1;
  }
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

struct ConsistencyOptions {
  int adds = 100;
  std::string postgresql;
  uint64_t seed = 1;
  bool as_json = false;
  bool keep = false;
};

// The store of a run: a schema of its own in `base` (or in a throw-away cluster of
// deploy/pg-scratch when `base` is empty), dropped at the end. url() is what the servers get.
class RunStore {
 public:
  explicit RunStore(const std::string& base) {
    std::string db = base;
    if (db.empty()) {
      cluster_ = std::make_unique<scratch::ScratchCluster>("exp-servers");
      db = cluster_->url();
      if (db.empty()) {
        status_ = Status::Unavailable(cluster_->script() + " start gave no URL");
        return;
      }
    }
    schema_ =
        std::make_unique<scratch::ScratchSchema>(db, "exp_servers_" + std::to_string(::getpid()));
    if (schema_->url().empty()) status_ = Status::Unavailable(schema_->error());
  }
  const Status& status() const { return status_; }
  const std::string& url() const { return schema_->url(); }

 private:
  Status status_;
  std::unique_ptr<scratch::ScratchCluster> cluster_;  // before schema_: dropped after it
  std::unique_ptr<scratch::ScratchSchema> schema_;
};

int RunConsistency(const ConsistencyOptions& o) {
  client::UseLoopbackProfileIfUnset();
  RunPlace place(o.keep);
  if (place.path().empty()) return Fail(Status::Unavailable("cannot make a run folder"), o.as_json);
  RunStore store(o.postgresql);
  if (!store.status().ok()) return Fail(store.status(), o.as_json);
  const std::string& url = store.url();

  // Two servers of the store, each on a domain of its own.
  client::OwnServer domain_a_lock, domain_b_lock;
  StatusOr<uint32_t> domain_a = domain_a_lock.ReserveDomain();
  StatusOr<uint32_t> domain_b = domain_b_lock.ReserveDomain();
  if (!domain_a.ok()) return Fail(domain_a.status(), o.as_json);
  if (!domain_b.ok()) return Fail(domain_b.status(), o.as_json);
  faults::ServerChild a(url, *domain_a, place.path() + "/a.log", {"--shared-store"});
  faults::ServerChild b(url, *domain_b, place.path() + "/b.log", {"--shared-store"});
  for (faults::ServerChild* s : {&a, &b}) {
    if (auto started = s->Start(); !started.ok()) return Fail(started.status(), o.as_json);
  }
  auto on_a = a.Connect(std::chrono::seconds(10));
  auto on_b = b.Connect(std::chrono::seconds(10));
  if (!on_a.ok()) return Fail(on_a.status(), o.as_json);
  if (!on_b.ok()) return Fail(on_b.status(), o.as_json);
  std::FILE* out = o.as_json ? stderr : stdout;
  std::fprintf(out,
               "%s consistency: %d libraries imported and %d appends on server A (domain %u), "
               "each polled on server B (domain %u) until B serves it; store %s, logs in %s\n",
               kProgram, o.adds, o.adds, *domain_a, *domain_b, url.c_str(), place.path().c_str());

  // Each client's first policy query matches its policy endpoints (a one-time cost of the
  // client, not of the store): made before measuring, on a library that does not exist.
  const std::vector<double> probe = {0.15, 0.15, 0, 0};
  (void)(*on_a)->Query("warm-up", probe);
  (void)(*on_b)->Query("warm-up", probe);
  std::mt19937_64 rng(o.seed);
  std::vector<double> imports_ms, appends_ms;
  int missed = 0;
  for (int i = 0; i < o.adds; ++i) {
    const std::string name = "c" + std::to_string(i);
    const records::LibraryFile file = bench::UniformMazeLibrary(name, 2, 50, rng);
    if (auto v = (*on_a)->ImportLibrary(file, false); !v.ok()) return Fail(v.status(), o.as_json);
    const Clock::time_point acked = Clock::now();
    const double ms =
        Until(acked, std::chrono::seconds(10), [&] { return (*on_b)->Query(name, probe).ok(); });
    if (ms < 0) {
      ++missed;
    } else {
      imports_ms.push_back(ms);
    }
  }
  // Appends to one library: each trajectory sits at a corner of state space of its own, so B's
  // nearest neighbour there is it once B has it.
  const std::string grown = "c0";
  for (int i = 0; i < o.adds; ++i) {
    records::Trajectory t;
    t.set_state_dim(4);
    t.set_action_dim(2);
    const double x = 1.0 + 0.01 * i;  // off the board's 0..0.3 m: only this trajectory is near
    for (int k = 0; k < 5; ++k) {
      for (double v : {x, x, 0.0, 0.0}) t.add_states(v);
      for (double v : {0.001, 0.0}) t.add_actions(v);
    }
    if (auto v = (*on_a)->AddTrajectories(grown, {t}); !v.ok()) return Fail(v.status(), o.as_json);
    const Clock::time_point acked = Clock::now();
    const std::vector<double> there = {x, x, 0, 0};
    const double ms = Until(acked, std::chrono::seconds(10), [&] {
      auto r = (*on_b)->Query(grown, there);
      return r.ok() && r->distance < 1e-9;
    });
    if (ms < 0) {
      ++missed;
    } else {
      appends_ms.push_back(ms);
    }
  }
  const Summary imports = Summarise(imports_ms);
  const Summary appends = Summarise(appends_ms);
  const json doc = {{"program", kProgram},
                    {"case", "consistency"},
                    {"adds", o.adds},
                    {"missed", missed},
                    {"import_to_served", SummaryJson(imports)},
                    {"append_to_served", SummaryJson(appends)}};
  if (o.as_json) {
    std::printf("%s\n", doc.dump(2).c_str());
  } else {
    std::printf("%-24s %6s %9s %9s %9s %9s\n", "change on A, served by B", "count", "p50 ms",
                "p90 ms", "p99 ms", "max ms");
    for (const auto& [label, s] :
         {std::pair{"library imported", imports}, std::pair{"trajectory appended", appends}}) {
      std::printf("%-24s %6zu %9.1f %9.1f %9.1f %9.1f\n", label, s.count, s.p50_ms, s.p90_ms,
                  s.p99_ms, s.max_ms);
    }
    std::printf("not served within 10 s: %d\n", missed);
  }
  on_a->reset();
  on_b->reset();
  a.Terminate();
  b.Terminate();
  return missed == 0 ? 0 : 1;
}

struct ExactlyOnceOptions {
  int servers = 3;
  int robots = 16;
  double hz = 100;
  double seconds = 60;
  double warmup = 5;
  double adds_hz = 2;
  /// > 0: kill -9 the last server this long into the measured time (failover).
  double kill_after = 0;
  std::string postgresql;
  bool as_json = false;
  bool keep = false;
};

int RunExactlyOnce(const ExactlyOnceOptions& o) {
  client::UseLoopbackProfileIfUnset();
  RunPlace place(o.keep);
  if (place.path().empty()) return Fail(Status::Unavailable("cannot make a run folder"), o.as_json);
  RunStore store(o.postgresql);
  if (!store.status().ok()) return Fail(store.status(), o.as_json);
  client::OwnServer domain_lock;
  StatusOr<uint32_t> domain = domain_lock.ReserveDomain();
  if (!domain.ok()) return Fail(domain.status(), o.as_json);
  std::vector<std::unique_ptr<faults::ServerChild>> servers;
  for (int k = 0; k < o.servers; ++k) {
    servers.push_back(std::make_unique<faults::ServerChild>(
        store.url(), *domain, place.path() + "/server-" + std::to_string(k) + ".log",
        std::vector<std::string>{"--shared-store"}));
    if (auto started = servers.back()->Start(); !started.ok()) {
      return Fail(started.status(), o.as_json);
    }
  }
  auto op = servers.front()->Connect(std::chrono::seconds(10));
  if (!op.ok()) return Fail(op.status(), o.as_json);
  if (auto v = (*op)->ImportLibrary(faults::PolicyLibrary(), true); !v.ok()) {
    return Fail(v.status(), o.as_json);
  }
  auto before = (*op)->GetLibrary("policy");
  if (!before.ok()) return Fail(before.status(), o.as_json);
  std::this_thread::sleep_for(std::chrono::seconds(1));  // every server has it, routers settled
  std::FILE* out = o.as_json ? stderr : stdout;
  std::fprintf(out,
               "%s exactly-once: %d servers of one PostgreSQL store on DDS domain %u, %d robot "
               "processes at %.0f Hz for %.0f s (after %.0f s), an operator adding %.1f "
               "trajectories/s; logs in %s\n",
               kProgram, o.servers, *domain, o.robots, o.hz, o.seconds, o.warmup, o.adds_hz,
               place.path().c_str());
  const double start = faults::MonotonicSeconds();
  const double epoch = start + o.warmup;
  const double end = epoch + o.seconds;
  StatusOr<std::vector<pid_t>> robots =
      faults::SpawnRobots(place.path(), o.robots, *domain, end, o.hz, 0.5, epoch);
  if (!robots.ok()) return Fail(robots.status(), o.as_json);
  // The operator's adds, journaled; each acknowledged one must be in the library once.
  uint64_t acked = 0, add_failed = 0;
  std::mt19937_64 rng(11);
  double killed_at = 0;
  while (faults::MonotonicSeconds() < end) {
    if (o.kill_after > 0 && killed_at == 0 && faults::MonotonicSeconds() >= epoch + o.kill_after) {
      servers.back()->Kill();
      killed_at = faults::MonotonicSeconds();
      std::fprintf(out, "killed server %d (pid gone) at %.1f s\n", o.servers - 1,
                   killed_at - epoch);
    }
    if ((*op)->AddTrajectories("policy", {bench::UniformMazeTrajectory(20, rng)}).ok()) {
      ++acked;
    } else {
      ++add_failed;
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(1.0 / o.adds_hz));
  }
  const std::vector<faults::RobotReport> reports = faults::CollectRobots(place.path(), *robots);
  auto after = (*op)->GetLibrary("policy");
  if (!after.ok()) return Fail(after.status(), o.as_json);
  uint64_t answered = 0, failed = 0, stale = 0, retries = 0;
  std::vector<double> p99s;
  int interrupted = 0;       // robots with a span of no answers longer than 10 periods
  double longest_gap = 0;    // s, the longest such span
  double resumed_after = 0;  // s, the latest answer again after the kill
  for (const faults::RobotReport& r : reports) {
    answered += r.answered;
    failed += r.failed;
    stale += r.stale_replies;
    retries += r.retries;
    for (const faults::RobotMinute& m : r.minutes) p99s.push_back(m.p99_ms);
    if (!r.outages.empty()) ++interrupted;
    for (const auto& [from, to] : r.outages) {
      longest_gap = std::max(longest_gap, to - from);
      if (killed_at > 0 && to >= killed_at) resumed_after = std::max(resumed_after, to - killed_at);
    }
  }
  std::sort(p99s.begin(), p99s.end());
  const double p99_median = p99s.empty() ? 0 : p99s[p99s.size() / 2];
  const uint64_t stored = after->trajectories() - before->trajectories();
  const json doc = {{"program", kProgram},
                    {"case", "exactly-once"},
                    {"servers", o.servers},
                    {"robots", o.robots},
                    {"reports", reports.size()},
                    {"hz", o.hz},
                    {"seconds", o.seconds},
                    {"answered", answered},
                    {"lost", failed},
                    {"duplicates", stale},
                    {"retries", retries},
                    {"p99_ms_median_over_robot_minutes", p99_median},
                    {"killed_after_s", killed_at > 0 ? killed_at - epoch : 0.0},
                    {"robots_interrupted", interrupted},
                    {"longest_gap_s", longest_gap},
                    {"last_resumed_after_kill_s", resumed_after},
                    {"adds_acknowledged", acked},
                    {"adds_failed", add_failed},
                    {"trajectories_added", stored}};
  if (o.as_json) {
    std::printf("%s\n", doc.dump(2).c_str());
  } else {
    std::printf(
        "robots: %zu reports, %llu answered, %llu lost, %llu answered twice (stale "
        "replies), %llu sent again; p99 %.2f ms (median over robot-minutes)\n",
        reports.size(), static_cast<unsigned long long>(answered),
        static_cast<unsigned long long>(failed), static_cast<unsigned long long>(stale),
        static_cast<unsigned long long>(retries), p99_median);
    std::printf(
        "operator: %llu adds acknowledged (%llu failed), %llu trajectories added to the "
        "library\n",
        static_cast<unsigned long long>(acked), static_cast<unsigned long long>(add_failed),
        static_cast<unsigned long long>(stored));
  }
  op->reset();
  for (auto& s : servers) s->Terminate();
  // With a kill the queries of the killed server's robots in flight are lost; what must hold is
  // that they are answered again within 3 s, and that no acknowledged add is lost or doubled.
  const bool ok = stale == 0 && stored == acked &&
                  reports.size() == static_cast<size_t>(o.robots) &&
                  (killed_at > 0 ? resumed_after <= 3.0 : failed == 0);
  return ok ? 0 : 1;
}

struct ThroughputOptions {
  std::vector<int> servers = {1, 2, 3};
  int clients = 8;
  double seconds = 10;
  double warmup = 3;
  std::string postgresql;
  bool as_json = false;
  bool keep = false;
};

// Flat-out policy queries of `clients` robot processes against 1, 2, 3... servers of one store on
// one domain: queries per second, and the servers' CPU per query (each request reaches every
// server; each answers its share and drops the rest).
int RunThroughput(const ThroughputOptions& o) {
  client::UseLoopbackProfileIfUnset();
  RunPlace place(o.keep);
  if (place.path().empty()) return Fail(Status::Unavailable("cannot make a run folder"), o.as_json);
  RunStore store(o.postgresql);
  if (!store.status().ok()) return Fail(store.status(), o.as_json);
  std::FILE* out = o.as_json ? stderr : stdout;
  std::fprintf(out,
               "%s throughput: %d robot processes querying flat out for %.0f s (after %.0f s) "
               "against N servers of one store on one DDS domain; logs in %s\n",
               kProgram, o.clients, o.seconds, o.warmup, place.path().c_str());
  json cases = json::array();
  bool imported = false;
  for (const int n : o.servers) {
    client::OwnServer domain_lock;
    StatusOr<uint32_t> domain = domain_lock.ReserveDomain();
    if (!domain.ok()) return Fail(domain.status(), o.as_json);
    std::vector<std::unique_ptr<faults::ServerChild>> servers;
    for (int k = 0; k < n; ++k) {
      servers.push_back(std::make_unique<faults::ServerChild>(
          store.url(), *domain,
          place.path() + "/n" + std::to_string(n) + "-server-" + std::to_string(k) + ".log",
          std::vector<std::string>{"--shared-store"}));
      if (auto started = servers.back()->Start(); !started.ok()) {
        return Fail(started.status(), o.as_json);
      }
    }
    if (!imported) {
      auto op = servers.front()->Connect(std::chrono::seconds(10));
      if (!op.ok()) return Fail(op.status(), o.as_json);
      if (auto v = (*op)->ImportLibrary(faults::PolicyLibrary(), true); !v.ok()) {
        return Fail(v.status(), o.as_json);
      }
      imported = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // routers settled
    const std::string dir = place.path() + "/n" + std::to_string(n);
    std::filesystem::create_directories(dir);
    const double epoch = faults::MonotonicSeconds() + o.warmup;
    const double end = epoch + o.seconds;
    StatusOr<std::vector<pid_t>> robots =
        faults::SpawnRobots(dir, o.clients, *domain, end, 1e6, 0.5, epoch);
    if (!robots.ok()) return Fail(robots.status(), o.as_json);
    // The servers' CPU over the measured window.
    while (faults::MonotonicSeconds() < epoch)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    std::vector<double> cpu0;
    for (const auto& s : servers) cpu0.push_back(bench::ProcessCpuSeconds(s->pid()));
    while (faults::MonotonicSeconds() < end)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    double server_cpu = 0;
    for (size_t k = 0; k < servers.size(); ++k) {
      server_cpu += bench::ProcessCpuSeconds(servers[k]->pid()) - cpu0[k];
    }
    const std::vector<faults::RobotReport> reports = faults::CollectRobots(dir, *robots);
    uint64_t answered = 0, failed = 0, stale = 0;
    for (const faults::RobotReport& r : reports) {
      for (const faults::RobotMinute& m : r.minutes) {
        answered += m.answered;
        failed += m.failed;
      }
      stale += r.stale_replies;
    }
    const double qps = static_cast<double>(answered) / o.seconds;
    const double cpu_us = answered == 0 ? 0 : 1e6 * server_cpu / static_cast<double>(answered);
    std::fprintf(out,
                 "%d server%s: %.0f queries/s, servers' CPU %.1f us per query (%.2f cores), "
                 "%llu lost, %llu answered twice\n",
                 n, n == 1 ? "" : "s", qps, cpu_us, server_cpu / o.seconds,
                 static_cast<unsigned long long>(failed), static_cast<unsigned long long>(stale));
    cases.push_back({{"servers", n},
                     {"queries_per_s", qps},
                     {"server_cpu_us_per_query", cpu_us},
                     {"server_cores", server_cpu / o.seconds},
                     {"lost", failed},
                     {"duplicates", stale},
                     {"reports", reports.size()}});
    for (auto& s : servers) s->Terminate();
  }
  const json doc = {{"program", kProgram},  {"case", "throughput"},     {"clients", o.clients},
                    {"seconds", o.seconds}, {"machine", ThisMachine()}, {"cases", cases}};
  if (o.as_json) std::printf("%s\n", doc.dump(2).c_str());
  return 0;
}

int Main(int argc, char** argv) {
  CLI::App app{"exp-servers: several trajlib-servers sharing one PostgreSQL store"};
  app.require_subcommand(1);
  ConsistencyOptions c;
  CLI::App* consistency = app.add_subcommand(
      "consistency",
      "how soon a change committed through one server is served by another (imports and "
      "appends on server A, each polled on server B)");
  consistency->add_option("--adds", c.adds, "imports, and appends, on server A")
      ->capture_default_str();
  consistency->add_option("--postgresql", c.postgresql,
                          "PostgreSQL URL (a schema of its own is made and dropped); default: a "
                          "throw-away cluster of deploy/pg-scratch");
  consistency->add_option("--seed", c.seed, "seed of the libraries")->capture_default_str();
  consistency->add_flag("--json", c.as_json, "one JSON document on stdout");
  consistency->add_flag("--keep", c.keep, "keep the run folder (the servers' logs)");
  ExactlyOnceOptions e;
  CLI::App* once = app.add_subcommand(
      "exactly-once",
      "N servers of one store on one DDS domain, robot processes querying at a rate: every "
      "query answered once (lost, answered twice), every acknowledged add stored once");
  once->add_option("--servers", e.servers, "servers on the domain")->capture_default_str();
  once->add_option("--robots", e.robots, "robot processes")->capture_default_str();
  once->add_option("--hz", e.hz, "each robot's query rate")->capture_default_str();
  once->add_option("--seconds", e.seconds, "measured time")->capture_default_str();
  once->add_option("--warmup", e.warmup, "seconds before it")->capture_default_str();
  once->add_option("--adds-hz", e.adds_hz, "the operator's adds per second")->capture_default_str();
  once->add_option("--kill-after", e.kill_after,
                   "failover: kill -9 the last server this many seconds into the measured time")
      ->capture_default_str();
  once->add_option("--postgresql", e.postgresql, "as for consistency");
  once->add_flag("--json", e.as_json, "one JSON document on stdout");
  once->add_flag("--keep", e.keep, "keep the run folder (logs, robots' reports)");
  ThroughputOptions t;
  CLI::App* throughput = app.add_subcommand(
      "throughput",
      "robot processes querying flat out against 1, 2, 3... servers of one store on one domain: "
      "queries per second and the servers' CPU per query");
  throughput->add_option("--servers", t.servers, "server counts, comma-separated")
      ->delimiter(',')
      ->capture_default_str();
  throughput->add_option("--clients", t.clients, "robot processes")->capture_default_str();
  throughput->add_option("--seconds", t.seconds, "measured time per count")->capture_default_str();
  throughput->add_option("--warmup", t.warmup, "seconds before it")->capture_default_str();
  throughput->add_option("--postgresql", t.postgresql, "as for consistency");
  throughput->add_flag("--json", t.as_json, "one JSON document on stdout");
  throughput->add_flag("--keep", t.keep, "keep the run folder");
  // One robot process of exactly-once (faults::SpawnRobots starts this executable so).
  uint32_t robot_domain = 0;
  double robot_until = 0, robot_epoch = 0, robot_hz = 100, robot_deadline = 0.5;
  CLI::App* robot = app.add_subcommand("robot", "one robot process");
  robot->group("");  // hidden from --help
  robot->add_option("--domain", robot_domain)->required();
  robot->add_option("--until", robot_until)->required();
  robot->add_option("--epoch", robot_epoch);
  robot->add_option("--hz", robot_hz);
  robot->add_option("--policy-deadline", robot_deadline);
  CLI11_PARSE(app, argc, argv);
  if (consistency->parsed()) return RunConsistency(c);
  if (once->parsed()) return RunExactlyOnce(e);
  if (throughput->parsed()) return RunThroughput(t);
  if (robot->parsed()) {
    client::UseLoopbackProfileIfUnset();
    auto report =
        faults::RunRobot(robot_domain, robot_until, robot_hz, robot_deadline, robot_epoch);
    if (!report.ok()) return Fail(report.status(), false);
    std::printf("%s\n", faults::RobotReportJson(*report).c_str());
    return 0;
  }
  return 1;
}

}  // namespace
}  // namespace trajlib

int main(int argc, char** argv) { return trajlib::Main(argc, argv); }
