// Integration tests of one server per DDS domain: real trajlib-server processes on temporary
// stores and one private domain, a second server that refuses to start, servers of a shared
// store, clients that hear two servers, restarted servers.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "clients/common/client.h"
#include "tests/support/server_process.h"

namespace trajlib {
namespace {

using client::Client;
using client::ClientOptions;
using testing::ProgramRun;
using testing::ServerProcess;
using testing::TempDir;
using namespace std::chrono_literals;

std::string HostName() {
  char host[HOST_NAME_MAX + 1] = {};
  gethostname(host, sizeof(host) - 1);
  return host;
}

int Lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

records::LibraryFile SmallMazeLibrary(const std::string& name) {
  records::LibraryFile file;
  file.mutable_library()->set_name(name);
  file.mutable_library()->set_robot(records::ROBOT_MAZE);
  records::Trajectory* t = file.add_trajectories();
  t->set_state_dim(4);
  t->set_action_dim(2);
  for (int i = 0; i < 5; ++i) {
    for (double v : {0.01 * i, 0.02, 0.0, 0.0}) t->add_states(v);
    for (double v : {0.001, 0.0}) t->add_actions(v);
  }
  return file;
}

class ServersTest : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::UseLoopbackProfile();
    domain_ = testing::PrivateDomainId();
  }
  void TearDown() override {
    for (auto& s : servers_) {
      if (s->running()) {
        EXPECT_EQ(s->Stop(SIGTERM), 0);
      }
    }
    if (HasFailure()) {
      for (const std::string& log : logs_) {
        std::printf("---- %s ----\n%s\n", log.c_str(), testing::Slurp(log).c_str());
      }
    }
  }
  std::string Store(const std::string& name) const { return dir_.path() + "/" + name + ".db"; }
  /// Starts a trajlib-server on Store(name) with `extra` flags; the process stays in servers_.
  ServerProcess* StartServer(const std::string& name, std::vector<std::string> extra = {}) {
    logs_.push_back(dir_.path() + "/" + name + ".log");
    servers_.push_back(
        std::make_unique<ServerProcess>(Store(name), domain_, logs_.back(), std::move(extra)));
    EXPECT_TRUE(servers_.back()->Start());
    return servers_.back().get();
  }
  std::unique_ptr<Client> Connect() {
    ClientOptions opts;
    opts.domain = domain_;
    auto c = Client::Connect(opts);
    EXPECT_TRUE(c.ok()) << c.status().ToString();
    return c.ok() ? std::move(c).value() : nullptr;
  }
  /// Waits until a client hears `n` servers announced as serving (not starting), up to 20 s.
  std::vector<client::AnnouncedServer> AwaitServing(size_t n) {
    std::vector<client::AnnouncedServer> servers;
    const auto give_up = std::chrono::steady_clock::now() + 20s;
    while (std::chrono::steady_clock::now() < give_up) {
      auto c = Connect();
      if (c == nullptr) break;
      auto heard = c->ListServers();
      if (heard.ok()) {
        servers = *heard;
        const bool serving =
            std::none_of(servers.begin(), servers.end(), [](const auto& s) { return s.listening; });
        if (servers.size() == n && serving) return servers;
      }
      std::this_thread::sleep_for(100ms);
    }
    ADD_FAILURE() << "heard " << servers.size() << " servers, not " << n;
    return servers;
  }
  ProgramRun Cli(const std::string& args) {
    return testing::RunProgram(dir_.path(), "trajlib",
                               "--domain " + std::to_string(domain_) + " " + args);
  }
  /// A Cyclone profile like the loopback one for a server that the servers on the other such
  /// profiles do not discover, while clients on the loopback profile discover them all, as when
  /// discovery between two hosts fails one way. Unicast discovery sends to the ports of the
  /// participant indices 0..MaxAutoParticipantIndex of each peer: a server with a fixed index
  /// above 40 that sends to 0..40 only is found by clients (indices from 0, sending to 0..149)
  /// and finds them, but is never found by another such server.
  std::string IsolatedProfile(int index) const {
    std::string xml = testing::Slurp(testing::SourceDir() + "/deploy/cyclonedds-loopback.xml");
    const auto replace = [&xml](const std::string& from, const std::string& to) {
      const size_t at = xml.find(from);
      ASSERT_NE(at, std::string::npos) << from;
      xml.replace(at, from.size(), to);
    };
    replace("<ParticipantIndex>auto</ParticipantIndex>",
            "<ParticipantIndex>" + std::to_string(index) + "</ParticipantIndex>");
    replace("<MaxAutoParticipantIndex>149</MaxAutoParticipantIndex>",
            "<MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>");
    const std::string path = dir_.path() + "/isolated-" + std::to_string(index) + ".xml";
    std::ofstream(path) << xml;
    return path;
  }

  TempDir dir_;
  uint32_t domain_ = 0;
  std::vector<std::string> logs_;
  std::vector<std::unique_ptr<ServerProcess>> servers_;
};

// A second server on the domain, on another store, refuses to start: exit status 1 and one line
// naming the first's store, host and pid and how to proceed. It leaves no store behind, and the
// first serves on.
TEST_F(ServersTest, ASecondServerOnAnotherStoreRefusesNamingTheFirst) {
  ServerProcess* first = StartServer("first");
  const std::vector<client::AnnouncedServer> heard = AwaitServing(1);
  ASSERT_EQ(heard.size(), 1u);
  EXPECT_EQ(heard[0].store, Store("first"));
  EXPECT_EQ(heard[0].pid, first->pid());
  auto c = Connect();
  ASSERT_NE(c, nullptr);
  ASSERT_TRUE(c->ImportLibrary(SmallMazeLibrary("lib"), false).ok());

  const auto started = std::chrono::steady_clock::now();
  const ProgramRun second =
      testing::RunProgram(dir_.path(), "trajlib-server",
                          "--store " + Store("second") + " --domain " + std::to_string(domain_));
  EXPECT_LT(std::chrono::steady_clock::now() - started, 10s);
  EXPECT_EQ(second.code, 1);
  EXPECT_EQ(Lines(second.err), 1) << second.err;
  EXPECT_EQ(second.err.rfind("trajlib-server: FAILED_PRECONDITION: another trajlib-server serves "
                             "on DDS domain " +
                                 std::to_string(domain_),
                             0),
            0u)
      << second.err;
  for (const std::string& part : {"store '" + Store("first") + "'", "on host '" + HostName() + "'",
                                  "(pid " + std::to_string(first->pid()) + ")",
                                  std::string("another --domain"), std::string("--shared-store")}) {
    EXPECT_NE(second.err.find(part), std::string::npos) << part << " in " << second.err;
  }
  EXPECT_FALSE(std::filesystem::exists(Store("second")));
  EXPECT_FALSE(std::filesystem::exists(Store("second") + "-wal"));

  auto status = c->GetStatus();
  ASSERT_TRUE(status.ok()) << status.status().ToString();
  EXPECT_EQ(status->server_id, heard[0].id);
  EXPECT_EQ(status->libraries, 1u);
  const std::vector<double> state = {0.02, 0.02, 0, 0};
  EXPECT_TRUE(c->Query("lib", state).ok());
}

// Servers started with --shared-store on both coexist; `trajlib status` lists both (ids as
// strings in --json). A server without the flag still refuses to join them.
TEST_F(ServersTest, ServersOfASharedStoreCoexistAndStatusListsEach) {
  ServerProcess* a = StartServer("a", {"--shared-store"});
  AwaitServing(1);
  ServerProcess* b = StartServer("b", {"--shared-store"});
  const std::vector<client::AnnouncedServer> heard = AwaitServing(2);
  ASSERT_EQ(heard.size(), 2u);
  EXPECT_TRUE(a->running());
  EXPECT_TRUE(b->running());

  ProgramRun r = Cli("--json status");
  ASSERT_EQ(r.code, 0) << r.err;
  nlohmann::json rows;
  ASSERT_NO_THROW(rows = nlohmann::json::parse(r.out)) << r.out;
  ASSERT_TRUE(rows.is_array()) << r.out;
  ASSERT_EQ(rows.size(), 2u) << r.out;
  std::set<std::string> stores, ids;
  std::set<int> pids;
  int answered = 0;
  for (const nlohmann::json& row : rows) {
    ASSERT_TRUE(row["id"].is_string()) << row;
    ids.insert(row["id"].get<std::string>());
    EXPECT_NE(std::stoull(row["id"].get<std::string>()), 0u);
    stores.insert(row["store"].get<std::string>());
    pids.insert(row["pid"].get<int>());
    EXPECT_EQ(row["host"], HostName());
    EXPECT_EQ(row["version"], "trajlib 0.1.0");
    EXPECT_EQ(row["shared_store"], true);
    EXPECT_EQ(row["starting"], false);
    EXPECT_GE(row["uptime_s"].get<double>(), 0);
    answered += row.contains("libraries") ? 1 : 0;
  }
  EXPECT_EQ(ids.size(), 2u);
  EXPECT_EQ(stores, (std::set<std::string>{Store("a"), Store("b")}));
  EXPECT_EQ(pids, (std::set<int>{a->pid(), b->pid()}));
  EXPECT_EQ(answered, 1);  // the server that answered the status call

  r = Cli("status");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find(Store("a")), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(Store("b")), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("shared store"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("refuse"), std::string::npos) << r.out;

  const ProgramRun plain =
      testing::RunProgram(dir_.path(), "trajlib-server",
                          "--store " + Store("c") + " --domain " + std::to_string(domain_));
  EXPECT_EQ(plain.code, 1);
  EXPECT_EQ(Lines(plain.err), 1) << plain.err;
  EXPECT_NE(plain.err.find("FAILED_PRECONDITION: another trajlib-server serves"), std::string::npos)
      << plain.err;
  EXPECT_NE(plain.err.find("for a shared store"), std::string::npos) << plain.err;
}

// Two servers that did not hear each other (their discovery failed) both serve the domain. A
// client that hears both stops with FAILED_PRECONDITION naming both stores instead of mixing
// their answers: a new client at its first call, and a client served by the first server since
// before the second appeared, at the second's first reply. `trajlib status` lists both and says
// that clients refuse them.
TEST_F(ServersTest, AClientThatHearsTwoServersStopsNamingBoth) {
  StartServer("first", {"--config", IsolatedProfile(58)});
  AwaitServing(1);
  auto robot = Connect();
  ASSERT_NE(robot, nullptr);
  ASSERT_TRUE(robot->ImportLibrary(SmallMazeLibrary("lib"), false).ok());
  const std::vector<double> state = {0.02, 0.02, 0, 0};
  ASSERT_TRUE(robot->Query("lib", state).ok());

  StartServer("second", {"--config", IsolatedProfile(59)});
  ASSERT_EQ(AwaitServing(2).size(), 2u);
  EXPECT_TRUE(servers_[0]->running());
  EXPECT_TRUE(servers_[1]->running());
  const auto names_both = [this](const Status& st) {
    return st.code() == StatusCode::kFailedPrecondition &&
           st.message().find("2 trajlib servers answer on") != std::string::npos &&
           st.message().find("store '" + Store("first") + "' on host '" + HostName() + "'") !=
               std::string::npos &&
           st.message().find("store '" + Store("second") + "' on host '" + HostName() + "'") !=
               std::string::npos;
  };

  // The robot's client, served by the first: the second answers its queries too, and the first
  // reply from it stops the client.
  Status robot_status;
  for (int i = 0; i < 500 && robot_status.ok(); ++i) {
    robot_status = robot->Query("lib", state).status();
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_TRUE(names_both(robot_status)) << robot_status.ToString();
  EXPECT_TRUE(names_both(robot->Query("lib", state).status()));  // and it stays stopped

  // A new client: at its first call.
  auto fresh = Connect();
  ASSERT_NE(fresh, nullptr);
  const auto listed = fresh->ListLibraries();
  EXPECT_TRUE(names_both(listed.status())) << listed.status().ToString();

  // The command line: one line, the status code first.
  ProgramRun r = Cli("ls");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("trajlib: FAILED_PRECONDITION: 2 trajlib servers answer on", 0), 0u)
      << r.err;
  EXPECT_NE(r.err.find(Store("first")), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(Store("second")), std::string::npos) << r.err;

  r = Cli("--json status");
  ASSERT_EQ(r.code, 0) << r.err;
  nlohmann::json rows;
  ASSERT_NO_THROW(rows = nlohmann::json::parse(r.out)) << r.out;
  ASSERT_EQ(rows.size(), 2u) << r.out;
  for (const nlohmann::json& row : rows) {
    EXPECT_EQ(row["shared_store"], false);
    EXPECT_FALSE(row.contains("libraries"));  // no status call to servers clients refuse
  }
  r = Cli("status");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("clients refuse"), std::string::npos) << r.out;
}

// A restarted server is served on by the clients of the old one and found by new clients:
// after a SIGTERM (its participant leaves at once), and after a SIGKILL (its participant and
// announcement stay known until their 60 s lease runs out, but name a process that is gone).
TEST_F(ServersTest, ARestartedServerIsStillServed) {
  ServerProcess* server = StartServer("store");
  AwaitServing(1);
  auto robot = Connect();
  ASSERT_NE(robot, nullptr);
  ASSERT_TRUE(robot->ImportLibrary(SmallMazeLibrary("lib"), false).ok());
  const std::vector<double> state = {0.02, 0.02, 0, 0};
  ASSERT_TRUE(robot->Query("lib", state).ok());

  for (const int sig : {SIGTERM, SIGKILL}) {
    SCOPED_TRACE(sig == SIGTERM ? "SIGTERM" : "SIGKILL");
    server->Stop(sig);
    ASSERT_TRUE(server->Start());
    const std::vector<client::AnnouncedServer> heard = AwaitServing(1);
    ASSERT_EQ(heard.size(), 1u);
    EXPECT_EQ(heard[0].pid, server->pid());
    auto r = robot->Query("lib", state);
    EXPECT_TRUE(r.ok()) << r.status().ToString();
    for (int i = 0; i < 20; ++i) EXPECT_TRUE(robot->Query("lib", state).ok());
    auto fresh = Connect();
    ASSERT_NE(fresh, nullptr);
    auto status = fresh->GetStatus();
    ASSERT_TRUE(status.ok()) << status.status().ToString();
    EXPECT_EQ(status->server_id, heard[0].id);
    EXPECT_EQ(status->libraries, 1u);
  }
  EXPECT_TRUE(server->running());
}

}  // namespace
}  // namespace trajlib
