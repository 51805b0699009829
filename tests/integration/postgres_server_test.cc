// trajlib-server on a PostgreSQL store, as real processes: what a server on SQLite promises holds
// there too (a kill -9 during adds loses no acknowledged add, one server per store), and its
// backup is a SQLite file another server serves. The database is TRAJLIB_TEST_POSTGRESQL's
// (deploy/test starts a throw-away cluster); each test works in a schema of its own.
#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "clients/common/client.h"
#include "drivers/dog/terrain_record.h"
#include "tests/bench/pg_scratch.h"
#include "tests/support/dog_behaviours.h"
#include "tests/support/dog_terrains.h"
#include "tests/support/maze_libraries.h"
#include "tests/support/server_process.h"

namespace trajlib {
namespace {

using client::Client;
using client::ClientOptions;
using testing::ServerProcess;
using testing::TempDir;

records::Trajectory Walk(int pairs, double base) {
  records::Trajectory t;
  t.set_state_dim(4);
  t.set_action_dim(2);
  for (int i = 0; i < pairs; ++i) {
    for (double v : {base + 0.001 * i, 0.1, 0.0, 0.0}) t.add_states(v);
    for (double v : {0.001, 0.0}) t.add_actions(v);
  }
  return t;
}

// Reads the jobs list every 20 ms until `find` names something, `done` is set or `limit` has
// passed; returns what `find` named ("" when it never did). A jobs list the server does not give
// fails the test.
std::string PollJobs(Client& watcher, const std::atomic<bool>& done, std::chrono::seconds limit,
                     const std::function<std::string(const records::TransferJobList&)>& find) {
  const auto until = std::chrono::steady_clock::now() + limit;
  while (!done && std::chrono::steady_clock::now() < until) {
    auto jobs = watcher.TransferJobs();
    EXPECT_TRUE(jobs.ok()) << jobs.status().ToString();
    if (!jobs.ok()) return "";
    std::string found = find(*jobs);
    if (!found.empty()) return found;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return "";
}

class PostgresServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* base = std::getenv("TRAJLIB_TEST_POSTGRESQL");
    if (base == nullptr || *base == '\0') {
      GTEST_SKIP() << "TRAJLIB_TEST_POSTGRESQL is not set (deploy/test starts a cluster and sets "
                      "it; or deploy/pg-scratch start DIR)";
    }
    base_ = base;
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    schema_ = "it_" + std::to_string(::getpid()) + "_" +
              std::to_string(std::hash<std::string>{}(info->name()) % 100000000);
    scratch_ = std::make_unique<scratch::ScratchSchema>(base_, schema_);
    ASSERT_FALSE(scratch_->url().empty()) << scratch_->error();
    url_ = scratch_->url();
    testing::UseLoopbackProfile();
    domain_ = testing::PrivateDomainId();
    log_ = dir_.path() + "/server.log";
    server_ = std::make_unique<ServerProcess>(url_, domain_, log_);
    ASSERT_TRUE(server_->Start());
    client_ = Connect();
    ASSERT_NE(client_, nullptr);
  }

  void TearDown() override {
    client_.reset();
    if (server_ != nullptr && server_->running()) {
      EXPECT_EQ(server_->Stop(SIGTERM), 0);
    }
    if (HasFailure()) std::printf("---- server log ----\n%s\n", testing::Slurp(log_).c_str());
    scratch_.reset();  // drops the schema
  }

  std::unique_ptr<Client> Connect() {
    ClientOptions opts;
    opts.domain = domain_;
    opts.call_timeout = std::chrono::seconds(5);
    auto c = Client::Connect(opts);
    EXPECT_TRUE(c.ok()) << c.status().ToString();
    return c.ok() ? std::move(c).value() : nullptr;
  }

  void CreateMaze(const std::string& name) {
    records::Library lib;
    lib.set_name(name);
    lib.set_robot(records::ROBOT_MAZE);
    ASSERT_TRUE(client_->CreateLibrary(lib).ok());
  }

  TempDir dir_;
  std::string base_;
  std::string schema_;
  std::unique_ptr<scratch::ScratchSchema> scratch_;
  std::string url_;
  uint32_t domain_ = 0;
  std::string log_;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<Client> client_;
};

// kill -9 while a client adds trajectories as fast as it is answered: after a restart every
// acknowledged add is there (at most the one in flight too), whole.
TEST_F(PostgresServerTest, KillNineDuringAddsLosesNoAcknowledgedAdd) {
  CreateMaze("busy");
  std::unique_ptr<Client> writer = Connect();
  ASSERT_NE(writer, nullptr);
  std::atomic<int> acknowledged{0};
  std::thread adder([&] {
    const records::Trajectory t = Walk(200, 0.01);
    while (writer->AddTrajectories("busy", {t}).ok()) ++acknowledged;
  });
  while (acknowledged.load() < 20) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  server_->Signal(SIGKILL);
  server_->Wait();
  adder.join();
  const int acked = acknowledged.load();
  ASSERT_TRUE(server_->Start());
  client_ = Connect();
  ASSERT_NE(client_, nullptr);
  auto info = client_->GetLibrary("busy");
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_GE(info->trajectories(), static_cast<uint64_t>(acked));
  EXPECT_LE(info->trajectories(), static_cast<uint64_t>(acked) + 1);
  EXPECT_EQ(info->pairs(), info->trajectories() * 200);
}

// One server per store on PostgreSQL too: a second one on the same database refuses at once,
// and once the first is gone (even by kill -9: PostgreSQL drops its lock with its connection)
// the store is free again.
TEST_F(PostgresServerTest, ASecondServerOnTheSameStoreRefusesToStart) {
  CreateMaze("lib");
  ASSERT_TRUE(client_->AddTrajectories("lib", {Walk(50, 0.02)}).ok());
  // The store is locked before the domain is claimed: this is the refusal a second server on
  // the same store gets whatever its domain.
  const testing::ProgramRun second = testing::RunProgram(
      dir_.path(), "trajlib-server", "--store '" + url_ + "' --domain " + std::to_string(domain_));
  EXPECT_NE(second.code, 0);
  EXPECT_NE(second.err.find("in use by another trajlib-server"), std::string::npos) << second.err;
  EXPECT_EQ(second.err.find("password"), std::string::npos);
  server_->Signal(SIGKILL);
  server_->Wait();
  client_.reset();
  ASSERT_TRUE(server_->Start());
  client_ = Connect();
  ASSERT_NE(client_, nullptr);
  auto info = client_->GetLibrary("lib");
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->pairs(), 50u);
  auto answer = client_->Query("lib", std::vector<double>{0.03, 0.1, 0, 0});
  ASSERT_TRUE(answer.ok()) << answer.status().ToString();
}

// `trajlib backup` of a PostgreSQL store writes a SQLite file, which a second server serves with
// the same libraries; `trajlib verify` checks the PostgreSQL store through the server.
TEST_F(PostgresServerTest, ItsBackupIsASqliteFileAnotherServerServes) {
  CreateMaze("kept");
  ASSERT_TRUE(client_->AddTrajectories("kept", {Walk(30, 0.05), Walk(40, 0.1)}).ok());
  const std::string copy = dir_.path() + "/copy.db";
  auto report = client_->Backup(copy, false);
  ASSERT_TRUE(report.ok()) << report.status().ToString();
  ASSERT_EQ(report->libraries_size(), 1);
  EXPECT_EQ(report->libraries(0).pairs(), 70u);
  auto verified = client_->Verify();
  ASSERT_TRUE(verified.ok()) << verified.status().ToString();
  EXPECT_EQ(verified->damage_size(), 0);
  EXPECT_EQ(verified->trajectories(), 2u);
  EXPECT_NE(verified->store().find("postgresql://"), std::string::npos) << verified->store();
  // And without a server: `trajlib verify --store URL` reads it on a connection of its own.
  const testing::ProgramRun local =
      testing::RunProgram(dir_.path(), "trajlib", "verify --store '" + url_ + "'");
  EXPECT_EQ(local.code, 0) << local.err;
  EXPECT_NE(local.out.find("no damage in 1 library, 2 trajectories"), std::string::npos)
      << local.out;

  // The copy served in the PostgreSQL server's place, on the same domain.
  client_.reset();
  ASSERT_EQ(server_->Stop(SIGTERM), 0);
  ServerProcess restored(copy, domain_, dir_.path() + "/restored.log");
  ASSERT_TRUE(restored.Start());
  std::unique_ptr<Client> reader = Connect();
  ASSERT_NE(reader, nullptr);
  auto info = reader->GetLibrary("kept");
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->pairs(), 70u);
  EXPECT_EQ(info->library().version(), 2u);
  auto answer = reader->Query("kept", std::vector<double>{0.06, 0.1, 0, 0});
  ASSERT_TRUE(answer.ok()) << answer.status().ToString();
  reader.reset();
  EXPECT_EQ(restored.Stop(SIGTERM), 0);
}

// Two servers of one shared PostgreSQL store (--shared-store), each on a domain of its own: what
// a client changes through one, the other serves within seconds (it hears of the commit and
// reloads), deletes included; both answer a query alike.
TEST_F(PostgresServerTest, TwoServersOfOneSharedStoreServeEachOthersChanges) {
  // The fixture's server holds the store alone: these two share it. (Stopped once it answers,
  // so that its signal handler is in place.)
  ASSERT_TRUE(client_->ListLibraries().ok());
  client_.reset();
  ASSERT_EQ(server_->Stop(SIGTERM), 0);
  const uint32_t domain_b = testing::SecondPrivateDomainId();
  ServerProcess a(url_, domain_, dir_.path() + "/a.log", {"--shared-store"});
  ServerProcess b(url_, domain_b, dir_.path() + "/b.log", {"--shared-store"});
  ASSERT_TRUE(a.Start());
  ASSERT_TRUE(b.Start());
  std::unique_ptr<Client> on_a = Connect();
  ClientOptions opts;
  opts.domain = domain_b;
  opts.call_timeout = std::chrono::seconds(5);
  auto made = Client::Connect(opts);
  ASSERT_TRUE(made.ok()) << made.status().ToString();
  std::unique_ptr<Client> on_b = std::move(made).value();
  ASSERT_NE(on_a, nullptr);

  // Waits (up to 5 s) until `pred` holds.
  const auto eventually = [](const std::function<bool()>& pred) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (!pred()) {
      if (std::chrono::steady_clock::now() > until) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return true;
  };
  records::Library lib;
  lib.set_name("shared");
  lib.set_robot(records::ROBOT_MAZE);
  ASSERT_TRUE(on_a->CreateLibrary(lib).ok());
  ASSERT_TRUE(on_a->AddTrajectories("shared", {Walk(40, 0.05)}).ok());
  const std::vector<double> state = {0.06, 0.1, 0, 0};
  EXPECT_TRUE(eventually([&] {
    auto r = on_b->GetLibrary("shared");
    return r.ok() && r->pairs() == 40u;
  })) << testing::Slurp(dir_.path() + "/b.log");
  auto from_a = on_a->Query("shared", state);
  auto from_b = on_b->Query("shared", state);
  ASSERT_TRUE(from_a.ok() && from_b.ok());
  EXPECT_EQ(from_b->action, from_a->action);
  EXPECT_EQ(from_b->segment, from_a->segment);

  // The other way, then a delete.
  ASSERT_TRUE(on_b->AddTrajectories("shared", {Walk(60, 0.2)}).ok());
  EXPECT_TRUE(eventually([&] {
    auto r = on_a->Query("shared", std::vector<double>{0.21, 0.1, 0, 0});
    return r.ok() && r->distance < 0.05;
  }));
  ASSERT_TRUE(on_a->DeleteLibrary("shared").ok());
  EXPECT_TRUE(eventually([&] {
    auto r = on_b->Query("shared", state);
    return !r.ok() && r.status().code() == StatusCode::kNotFound;
  }));
  on_a.reset();
  on_b.reset();
  EXPECT_EQ(a.Stop(SIGTERM), 0);
  EXPECT_EQ(b.Stop(SIGTERM), 0);
}

// Two servers of one shared store on one domain: each request is answered by exactly one of
// them (each client is routed to one: dds::RequestRouter), a mutation is applied once and
// answered ok, and when one server is killed its clients are answered by the other.
TEST_F(PostgresServerTest, TwoServersOnOneDomainAnswerEachRequestOnce) {
  ASSERT_TRUE(client_->ListLibraries().ok());
  client_.reset();
  ASSERT_EQ(server_->Stop(SIGTERM), 0);
  ServerProcess a(url_, domain_, dir_.path() + "/a.log", {"--shared-store"});
  ServerProcess b(url_, domain_, dir_.path() + "/b.log", {"--shared-store"});
  ASSERT_TRUE(a.Start());
  ASSERT_TRUE(b.Start());
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // both serve, routers settled
  std::vector<std::unique_ptr<Client>> clients;
  for (int i = 0; i < 6; ++i) {
    clients.push_back(Connect());
    ASSERT_NE(clients.back(), nullptr);
  }
  records::Library lib;
  lib.set_name("once");
  lib.set_robot(records::ROBOT_MAZE);
  ASSERT_TRUE(clients[0]->CreateLibrary(lib).ok());
  // Every client adds (a mutation, answered ok: not a second server's refusal), then queries.
  for (size_t i = 0; i < clients.size(); ++i) {
    const Status added =
        clients[i]->AddTrajectories("once", {Walk(10, 0.01 * static_cast<double>(i))}).status();
    ASSERT_TRUE(added.ok()) << added.ToString();
  }
  const std::vector<double> state = {0.02, 0.1, 0, 0};
  const auto query_all = [&](int rounds) {
    for (int k = 0; k < rounds; ++k) {
      for (auto& c : clients) {
        auto r = c->Query("once", state);
        ASSERT_TRUE(r.ok()) << r.status().ToString();
      }
    }
  };
  query_all(30);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // a second answer would be here
  query_all(1);
  for (auto& c : clients) {
    EXPECT_EQ(c->policy_counters().stale_replies, 0u) << "a query answered twice";
  }
  auto info = clients[0]->GetLibrary("once");
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->trajectories(), clients.size());  // each add applied once
  // One server gone: its clients are answered by the other (after a resend).
  b.Stop(SIGKILL);
  query_all(5);
  for (auto& c : clients) EXPECT_EQ(c->policy_counters().stale_replies, 0u);
  clients.clear();
  EXPECT_EQ(a.Stop(SIGTERM), 0);
}

// The worker name a server claims batch work under: its id (logged as "server id N") in hex.
std::string WorkerName(const std::string& log) {
  const std::string text = testing::Slurp(log);
  const size_t at = text.find("server id ");
  if (at == std::string::npos) return "";
  const uint64_t id = std::strtoull(text.c_str() + at + 10, nullptr, 10);
  char name[24];
  std::snprintf(name, sizeof name, "%016" PRIx64, id);
  return name;
}

records::TransferBatchSpec SearchingBatch(const std::string& prefix, int terrains) {
  records::TransferBatchSpec spec;
  spec.add_sources("demos");
  for (int i = 0; i < terrains; ++i) {
    records::TransferBatchTarget* t = spec.add_targets();
    std::string name = "t";  // not "t" + ...: GCC 12's -Wrestrict misfires on it
    name += std::to_string(i);
    t->set_terrain(name);
    t->set_search(true);
    t->set_has_start(true);
    t->set_start_x(0.7);
    t->set_has_goal(true);
    t->set_goal_x(0.85);
  }
  spec.set_out_prefix(prefix);
  spec.set_algorithm(1);
  return spec;
}

// A batch opened on one server of a shared store is worked on by both servers' batch workers;
// a server killed with a terrain in hand loses it to the other once its lease has run out, and
// every terrain is stored once. `trajlib transfer jobs` shows each terrain's server. When the
// server that opened a batch stops, the request's next copy reaches another, which finishes it.
TEST_F(PostgresServerTest, SharedServersSplitABatchAndTakeOverADeadServersTerrain) {
  ASSERT_TRUE(
      client_->ImportTerrain(dog::TerrainToRecord(testing::RocksCourse(3), "rocks", "test"), false)
          .ok());
  constexpr int kTerrains = 8;
  for (int i = 0; i < kTerrains; ++i) {
    const dog::Heightmap moved = testing::MovedTerrain(
        testing::RocksCourse(3), 0, Eigen::Vector2d(0.02 * (i % 4), 0.01 * (i / 4)));
    std::string name = "t";
    name += std::to_string(i);
    ASSERT_TRUE(client_->ImportTerrain(dog::TerrainToRecord(moved, name, "test"), false).ok());
  }
  records::LibraryFile demos = testing::EmptyBehaviourLibrary("demos", "rocks");
  testing::AddDemonstration(&demos, testing::CrawlRecording(0.7, 0, 0.0002, 0, 4), "crawl");
  ASSERT_TRUE(client_->ImportLibrary(demos, false).ok());
  ASSERT_TRUE(client_->FitTransferBasis({}).ok());
  client_.reset();
  ASSERT_EQ(server_->Stop(SIGTERM), 0);
  const std::vector<std::string> flags = {"--shared-store", "--batch-terrains", "1", "--work-lease",
                                          "2"};
  const std::string a_log = dir_.path() + "/a.log", b_log = dir_.path() + "/b.log";
  ServerProcess a(url_, domain_, a_log, flags);
  ServerProcess b(url_, domain_, b_log, flags);
  ASSERT_TRUE(a.Start());
  ASSERT_TRUE(b.Start());
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // both serve, routers settled
  const std::string a_name = WorkerName(a_log), b_name = WorkerName(b_log);
  ASSERT_FALSE(a_name.empty());
  ASSERT_FALSE(b_name.empty());
  client_ = Connect();
  ASSERT_NE(client_, nullptr);
  auto watcher = Connect();
  ASSERT_NE(watcher, nullptr);

  // Split: both servers' workers stored terrains of the one batch.
  auto first = client_->TransferBatch(SearchingBatch("b", kTerrains));
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  EXPECT_EQ(first->terrains_done(), static_cast<uint32_t>(kTerrains));
  auto jobs = watcher->TransferJobs();
  ASSERT_TRUE(jobs.ok()) << jobs.status().ToString();
  std::set<std::string> workers;
  for (const records::TransferJobEntry& j : jobs->jobs()) {
    if (j.server().empty()) continue;
    ASSERT_EQ(j.items_size(), kTerrains);
    for (const records::TransferJobItem& i : j.items()) {
      EXPECT_EQ(i.state(), "done") << i.terrain();
      workers.insert(i.server());
    }
  }
  EXPECT_EQ(workers, (std::set<std::string>{a_name, b_name}));

  // Takeover: the server that did not open the batch is killed while it holds a terrain.
  std::atomic<bool> finished{false};
  StatusOr<records::TransferBatchReport> second = Status::Internal("not run");
  std::thread run([&] {
    second = client_->TransferBatch(SearchingBatch("c", kTerrains));
    finished = true;
  });
  std::string opener;
  const std::string victim_terrain = PollJobs(
      *watcher, finished, std::chrono::seconds(60), [&](const records::TransferJobList& now) {
        for (const records::TransferJobEntry& j : now.jobs()) {
          if (j.server().empty() || j.status() != "running") continue;
          for (const records::TransferJobItem& i : j.items()) {
            if (i.state() == "running" && i.server() != j.server()) {
              opener = j.server();
              return i.terrain();
            }
          }
        }
        return std::string();
      });
  ASSERT_FALSE(victim_terrain.empty()) << "no terrain ran on the server that did not open it";
  ServerProcess& victim = opener == a_name ? b : a;
  victim.Stop(SIGKILL);
  run.join();
  ASSERT_TRUE(second.ok()) << second.status().ToString();
  EXPECT_EQ(second->terrains_done(), static_cast<uint32_t>(kTerrains));
  for (const records::TransferBatchRow& row : second->rows()) {
    EXPECT_EQ(row.status(), "done") << row.terrain() << ": " << row.error();
    auto lib = watcher->GetLibrary(row.library());
    ASSERT_TRUE(lib.ok()) << row.library() << ": " << lib.status().ToString();
    EXPECT_EQ(lib->library().version(), 1u) << row.library();  // stored once
  }
  jobs = watcher->TransferJobs();
  ASSERT_TRUE(jobs.ok());
  bool taken_over = false;
  for (const records::TransferJobEntry& j : jobs->jobs()) {
    for (const records::TransferJobItem& i : j.items()) {
      if (i.terrain() == victim_terrain && j.server() == opener && i.attempts() >= 2) {
        EXPECT_EQ(i.server(), opener);
        taken_over = true;
      }
    }
  }
  EXPECT_TRUE(taken_over) << victim_terrain << " was not taken over";
  // The table of `trajlib transfer jobs`: each terrain's state and server.
  const testing::ProgramRun table = testing::RunProgram(
      dir_.path(), "trajlib", "transfer jobs --domain " + std::to_string(domain_));
  ASSERT_EQ(table.code, 0) << table.err;
  EXPECT_NE(table.out.find("opened by server " + opener), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("(claim 2)"), std::string::npos) << table.out;

  // The server that opened a batch stops: the client's request, sent again (kBatchResend),
  // reaches the other server, which joins the batch's work, takes the stopped server's
  // terrains over and answers.
  ServerProcess& survivor = opener == a_name ? a : b;
  const std::string c_log = dir_.path() + "/c.log";
  ServerProcess c(url_, domain_, c_log, flags);
  ASSERT_TRUE(c.Start());
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  const std::string c_name = WorkerName(c_log);
  ASSERT_FALSE(c_name.empty());
  std::atomic<bool> third_done{false};
  StatusOr<records::TransferBatchReport> third = Status::Internal("not run");
  std::thread run_third([&] {
    third = client_->TransferBatch(SearchingBatch("d", kTerrains));
    third_done = true;
  });
  const std::string third_opener = PollJobs(
      *watcher, third_done, std::chrono::seconds(60), [](const records::TransferJobList& now) {
        for (const records::TransferJobEntry& j : now.jobs()) {
          if (j.server().empty() || j.status() != "running") continue;
          for (const records::TransferJobItem& i : j.items()) {
            if (i.state() == "running" && i.server() == j.server()) return j.server();
          }
        }
        return std::string();
      });
  ASSERT_FALSE(third_opener.empty()) << "the third batch's opener never held a terrain";
  ServerProcess& opener_process = third_opener == c_name ? c : survivor;
  ServerProcess& last = third_opener == c_name ? survivor : c;
  // Stopped the way an operator stops it (SIGTERM): the batch request in hand is left
  // unanswered and the terrains it holds are handed on at once.
  EXPECT_EQ(opener_process.Stop(SIGTERM), 0);
  run_third.join();
  ASSERT_TRUE(third.ok()) << third.status().ToString();
  EXPECT_EQ(third->terrains_done(), static_cast<uint32_t>(kTerrains));
  for (const records::TransferBatchRow& row : third->rows()) {
    EXPECT_EQ(row.status(), "done") << row.terrain() << ": " << row.error();
    auto lib = watcher->GetLibrary(row.library());
    ASSERT_TRUE(lib.ok()) << row.library() << ": " << lib.status().ToString();
    EXPECT_EQ(lib->library().version(), 1u) << row.library();
  }
  watcher.reset();
  client_.reset();
  EXPECT_EQ(last.Stop(SIGTERM), 0);
}

// A growth request is shared work too: its server is killed -9 while it plans; the client's next
// copy of the request reaches the other server, whose worker has taken the request over after its
// lease, and is answered once, the trajectories added once.
TEST_F(PostgresServerTest, AGrowthWhoseServerWasKilledIsPlannedByAnotherAndAnsweredOnce) {
  ASSERT_TRUE(client_->CreateLibrary(testing::Brio8HolesLibrary("grown")).ok());
  client_.reset();
  ASSERT_EQ(server_->Stop(SIGTERM), 0);
  // Each growth plans for 3 s at most and adds what it planned.
  const std::vector<std::string> flags = {"--shared-store", "--work-lease", "1",
                                          "--max-growth-time", "3"};
  const std::string a_log = dir_.path() + "/a.log", b_log = dir_.path() + "/b.log";
  ServerProcess a(url_, domain_, a_log, flags);
  ServerProcess b(url_, domain_, b_log, flags);
  ASSERT_TRUE(a.Start());
  ASSERT_TRUE(b.Start());
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // both serve, routers settled
  const std::string a_name = WorkerName(a_log);
  ASSERT_FALSE(a_name.empty());
  ClientOptions opts;
  opts.domain = domain_;
  opts.call_timeout = std::chrono::seconds(5);
  opts.grow_timeout = std::chrono::seconds(90);
  auto grower = Client::Connect(opts);
  ASSERT_TRUE(grower.ok()) << grower.status().ToString();
  auto watcher = Connect();
  ASSERT_NE(watcher, nullptr);
  std::atomic<bool> finished{false};
  StatusOr<client::GrowResult> grown = Status::Internal("not run");
  std::thread run([&] {
    grown = (*grower)->Grow("grown", client::GrowMode::kInitial, {}, 1000, 7, 60);
    finished = true;
  });
  const std::string holder = PollJobs(*watcher, finished, std::chrono::seconds(30),
                                      [](const records::TransferJobList& now) {
                                        for (const records::TransferJobEntry& j : now.jobs()) {
                                          if (j.kind() != "growth" || j.items_size() != 1) continue;
                                          EXPECT_EQ(j.library(), "grown");
                                          if (j.items(0).state() == "running")
                                            return j.items(0).server();
                                        }
                                        return std::string();
                                      });
  ASSERT_FALSE(holder.empty()) << "the growth was never seen running";
  ServerProcess& victim = holder == a_name ? a : b;
  ServerProcess& survivor = holder == a_name ? b : a;
  victim.Stop(SIGKILL);
  run.join();
  ASSERT_TRUE(grown.ok()) << grown.status().ToString();
  EXPECT_GE(grown->added, 1u);
  auto info = watcher->GetLibrary("grown");
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->trajectories(), grown->added);  // added once, by the server that took it over
  EXPECT_EQ(info->pairs(), grown->pairs);
  auto jobs = watcher->TransferJobs();
  ASSERT_TRUE(jobs.ok()) << jobs.status().ToString();
  bool taken_over = false;
  for (const records::TransferJobEntry& j : jobs->jobs()) {
    if (j.kind() != "growth" || j.items_size() != 1) continue;
    EXPECT_EQ(j.items(0).state(), "done");
    EXPECT_NE(j.items(0).server(), holder);
    taken_over = j.items(0).attempts() >= 2;
  }
  EXPECT_TRUE(taken_over) << "the growth was not taken over";
  // The table of `trajlib transfer jobs` shows it, with its library.
  const testing::ProgramRun table = testing::RunProgram(
      dir_.path(), "trajlib", "transfer jobs --domain " + std::to_string(domain_));
  ASSERT_EQ(table.code, 0) << table.err;
  EXPECT_NE(table.out.find("grow"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("grown"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("(claim 2)"), std::string::npos) << table.out;
  watcher.reset();
  grower->reset();
  EXPECT_EQ(survivor.Stop(SIGTERM), 0);
}

}  // namespace
}  // namespace trajlib
