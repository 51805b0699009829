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
#include <pqxx/pqxx>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "clients/common/client.h"
#include "tests/experiments/common/own_server.h"
#include "tests/experiments/faults/maze_data.h"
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

// A folder under /tmp, removed at the end unless kept; with a throw-away PostgreSQL cluster of
// deploy/pg-scratch in it when no URL was given.
class RunPlace {
 public:
  RunPlace(bool keep) : keep_(keep) {
    std::string pattern = "/tmp/exp-servers-XXXXXX";
    if (mkdtemp(pattern.data()) != nullptr) path_ = pattern;
  }
  ~RunPlace() {
    if (!cluster_.empty()) {
      const std::string cmd = Script() + " stop " + cluster_ + " >/dev/null 2>&1";
      if (std::system(cmd.c_str()) != 0)
        std::fprintf(stderr, "%s: %s failed\n", kProgram, cmd.c_str());
    }
    std::error_code ignored;
    if (!path_.empty() && !keep_) std::filesystem::remove_all(path_, ignored);
  }
  const std::string& path() const { return path_; }

  // Starts a cluster (in a folder of its own under /tmp: pg-scratch hands it to the postgres
  // user when run as root) and returns its URL.
  StatusOr<std::string> StartCluster() {
    std::string pattern = "/tmp/exp-servers-pg-XXXXXX";
    if (mkdtemp(pattern.data()) == nullptr) return Status::Unavailable("cannot make " + pattern);
    cluster_ = pattern;
    const std::string cmd = Script() + " start " + cluster_;
    FILE* p = ::popen(cmd.c_str(), "r");
    if (p == nullptr) return Status::Unavailable("cannot run " + cmd);
    std::array<char, 512> line{};
    std::string url;
    if (std::fgets(line.data(), line.size(), p) != nullptr) url = line.data();
    ::pclose(p);
    while (!url.empty() && (url.back() == '\n' || url.back() == ' ')) url.pop_back();
    if (url.empty()) return Status::Unavailable(cmd + " gave no URL");
    return url;
  }

 private:
  static std::string Script() {
    return (std::filesystem::read_symlink("/proc/self/exe").parent_path() / ".." / ".." / "deploy" /
            "pg-scratch")
        .lexically_normal()
        .string();
  }

  bool keep_;
  std::string path_;
  std::string cluster_;
};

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

int RunConsistency(const ConsistencyOptions& o) {
  client::UseLoopbackProfileIfUnset();
  RunPlace place(o.keep);
  if (place.path().empty()) return Fail(Status::Unavailable("cannot make a run folder"), o.as_json);
  std::string base = o.postgresql;
  if (base.empty()) {
    StatusOr<std::string> url = place.StartCluster();
    if (!url.ok()) return Fail(url.status(), o.as_json);
    base = *url;
  }
  const std::string schema = "exp_servers_" + std::to_string(::getpid());
  try {
    pqxx::connection admin(base);
    pqxx::nontransaction(admin).exec("CREATE SCHEMA " + schema);
  } catch (const std::exception& e) {
    return Fail(Status::Unavailable(std::string("cannot make schema ") + schema + ": " + e.what()),
                o.as_json);
  }
  struct DropSchema {
    std::string base, schema;
    ~DropSchema() {
      try {
        pqxx::connection admin(base);
        pqxx::nontransaction(admin).exec("DROP SCHEMA IF EXISTS " + schema + " CASCADE");
      } catch (const std::exception&) {
      }
    }
  } drop{base, schema};
  const std::string url = base + (base.find('?') == std::string::npos ? "?" : "&") +
                          "options=-csearch_path%3D" + schema;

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
    const records::LibraryFile file = faults::RandomMazeLibrary(name, 2, 50, rng);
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
  CLI11_PARSE(app, argc, argv);
  if (consistency->parsed()) return RunConsistency(c);
  return 1;
}

}  // namespace
}  // namespace trajlib

int main(int argc, char** argv) { return trajlib::Main(argc, argv); }
