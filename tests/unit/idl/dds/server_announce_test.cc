// Tests of the servers' announcements (server_announce.h) and of the clients' one-server check
// (server_match.h) over real Cyclone DDS, in one process on a private domain.
#include "idl/dds/server_announce.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "idl/dds/participant.h"
#include "idl/dds/rpc_client.h"
#include "idl/dds/rpc_server.h"
#include "idl/dds/server_match.h"
#include "idl/dds/services.h"
#include "tests/support/dds_env.h"

namespace trajlib::dds {
namespace {

using namespace std::chrono_literals;

Entity NewParticipant() {
  trajlib::testing::UseLoopbackProfile();
  auto p = CreateParticipant(trajlib::testing::PrivateDomainId());
  EXPECT_TRUE(p.ok()) << p.status().ToString();
  return p.ok() ? std::move(p).value() : Entity();
}

/// The servers `directory` lists once it lists `n` (or after 5 s).
std::vector<ServerInfo> AwaitServers(const ServerDirectory& directory, size_t n) {
  const auto give_up = std::chrono::steady_clock::now() + 5s;
  for (;;) {
    auto servers = directory.Servers();
    EXPECT_TRUE(servers.ok()) << servers.status().ToString();
    if (!servers.ok() || servers->size() == n || std::chrono::steady_clock::now() >= give_up) {
      return servers.ok() ? *servers : std::vector<ServerInfo>{};
    }
    (void)directory.WaitForNews(dds_time() + DDS_MSECS(50));
  }
}

/// A stand-in trajlib server on a participant of its own: a status service that answers with
/// `store` in its reply, and (unless `announce` is false) an announcement.
struct StandIn {
  StandIn(const std::string& store, bool shared, bool announce = true)
      : participant(NewParticipant()) {
    auto s = RpcServer<StatusService>::Create(
        participant.get(), RpcServer<StatusService>::Mode::kInline,
        [store](const trajlib_StatusRequest&, trajlib_StatusReply* rep) {
          CopyString(rep->store, store);
          SetReplyStatus(rep, Status::Ok());
        });
    EXPECT_TRUE(s.ok()) << s.status().ToString();
    if (s.ok()) server = std::move(s).value();
    if (!announce) return;
    ServerInfo info = ThisProcess();
    info.id = RandomClientId();
    info.store = store;
    info.version = "trajlib test";
    info.shared_store = shared;
    auto a = ServerAnnouncer::Create(participant.get(), info);
    EXPECT_TRUE(a.ok()) << a.status().ToString();
    if (a.ok()) announcer = std::move(a).value();
  }
  ~StandIn() {
    announcer.reset();
    server.reset();
    participant.Reset();
  }
  Entity participant;
  std::unique_ptr<RpcServer<StatusService>> server;
  std::unique_ptr<ServerAnnouncer> announcer;
};

/// A status client with a directory of the servers, on a participant of its own.
struct Caller {
  Caller() : participant(NewParticipant()) {
    auto d = ServerDirectory::Create(participant.get());
    EXPECT_TRUE(d.ok()) << d.status().ToString();
    if (d.ok()) directory = std::move(d).value();
    auto c = RpcClient<StatusService>::Create(participant.get(), 0, directory.get());
    EXPECT_TRUE(c.ok()) << c.status().ToString();
    if (c.ok()) client = std::move(c).value();
  }
  /// The store named in the reply to one call, or the call's error.
  StatusOr<std::string> Ask() {
    Sample<trajlib_StatusRequest> req(&trajlib_StatusRequest_desc);
    Sample<trajlib_StatusReply> rep(&trajlib_StatusReply_desc);
    TRAJLIB_RETURN_IF_ERROR(client->Call(req.get(), rep.get()));
    return std::string(ViewString(rep->store));
  }
  Entity participant;
  std::unique_ptr<ServerDirectory> directory;
  std::unique_ptr<RpcClient<StatusService>> client;
};

TEST(ServerAnnounceTest, AServerIsListedWhileItsAnnouncerLives) {
  Entity participant = NewParticipant();
  auto directory = ServerDirectory::Create(participant.get());
  ASSERT_TRUE(directory.ok()) << directory.status().ToString();
  {
    StandIn a("/stores/a.db", false);
    const std::vector<ServerInfo> servers = AwaitServers(**directory, 1);
    ASSERT_EQ(servers.size(), 1u);
    EXPECT_EQ(servers[0].id, a.announcer->info().id);
    EXPECT_NE(servers[0].id, 0u);
    EXPECT_EQ(servers[0].store, "/stores/a.db");
    EXPECT_EQ(servers[0].pid, static_cast<int32_t>(getpid()));
    EXPECT_EQ(servers[0].host, ThisProcess().host);
    EXPECT_EQ(servers[0].version, "trajlib test");
    EXPECT_FALSE(servers[0].shared_store);
    EXPECT_TRUE(SameParticipant(servers[0].participant, a.announcer->info().participant));
    EXPECT_EQ(DescribeServer(servers[0]), "store '/stores/a.db' on host '" + servers[0].host +
                                              "' (pid " + std::to_string(getpid()) + ")");
    ServerInfo update = a.announcer->info();
    update.listening = true;
    ASSERT_TRUE(a.announcer->Update(update).ok());
    bool listening = false;
    for (int i = 0; i < 100 && !listening; ++i) {
      const std::vector<ServerInfo> now = AwaitServers(**directory, 1);
      listening = now.size() == 1 && now[0].listening;
      if (!listening) std::this_thread::sleep_for(10ms);
    }
    EXPECT_TRUE(listening);
  }
  // Deleting the announcer disposed the instance: the server is no longer listed.
  EXPECT_TRUE(AwaitServers(**directory, 0).empty());
}

TEST(ServerAnnounceTest, AServerWhoseProcessIsGoneIsLeftOut) {
  ServerInfo self = ThisProcess();
  ASSERT_FALSE(self.process.empty()) << "/proc gives no boot id, pid namespace or start time";
  EXPECT_TRUE(MayBeAlive(self));
  const pid_t child = fork();
  if (child == 0) _exit(0);
  ASSERT_GT(child, 0);
  ASSERT_EQ(waitpid(child, nullptr, 0), child);
  ServerInfo gone = self;
  gone.pid = child;  // a pid that no process has now (or one started at another time)
  EXPECT_FALSE(MayBeAlive(gone));
  ServerInfo reused = self;
  reused.process = self.process + "1";  // this pid, but a process started at another time
  EXPECT_FALSE(MayBeAlive(reused));
  ServerInfo elsewhere = gone;
  elsewhere.process = "another-boot-id " + self.process.substr(self.process.find(' ') + 1);
  EXPECT_TRUE(MayBeAlive(elsewhere));  // another kernel: only its lease can tell
  ServerInfo unknown = gone;
  unknown.process.clear();
  EXPECT_TRUE(MayBeAlive(unknown));
}

TEST(ServerMatchTest, AClientThatMatchesTwoServersStopsNamingBoth) {
  StandIn a("/stores/a.db", false), b("/stores/b.db", false);
  Caller caller;
  AwaitServers(*caller.directory, 2);
  const Status st = caller.client->WaitForServer(5s);
  ASSERT_EQ(st.code(), StatusCode::kFailedPrecondition) << st.ToString();
  EXPECT_NE(st.message().find("2 trajlib servers answer on trajlib/status/request"),
            std::string::npos)
      << st.message();
  EXPECT_NE(st.message().find("store '/stores/a.db' on host '"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("store '/stores/b.db' on host '"), std::string::npos) << st.message();
  // And it stays stopped: no call is sent.
  EXPECT_EQ(caller.Ask().status().code(), StatusCode::kFailedPrecondition);
}

TEST(ServerMatchTest, AnUnannouncedSecondServerCountsToo) {
  StandIn a("/stores/a.db", false), b("/stores/b.db", false, /*announce=*/false);
  Caller caller;
  AwaitServers(*caller.directory, 1);
  Status st;
  // Both of b's endpoints are discovered within a second or so; until then a call is served.
  for (int i = 0; i < 50; ++i) {
    st = caller.client->WaitForServer(5s);
    if (!st.ok()) break;
    auto asked = caller.Ask();
    st = asked.status();
    if (!st.ok()) break;
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_EQ(st.code(), StatusCode::kFailedPrecondition) << st.ToString();
  EXPECT_NE(st.message().find("store '/stores/a.db'"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("an unannounced server (DDS participant "), std::string::npos)
      << st.message();
}

TEST(ServerMatchTest, ServersOfASharedStoreAreOne) {
  StandIn a("/stores/shared.db", true), b("/stores/shared.db", true);
  Caller caller;
  AwaitServers(*caller.directory, 2);
  ASSERT_TRUE(caller.client->WaitForServer(5s).ok());
  for (int i = 0; i < 20; ++i) {
    auto store = caller.Ask();
    ASSERT_TRUE(store.ok()) << store.status().ToString();
    EXPECT_EQ(*store, "/stores/shared.db");
  }
}

TEST(ServerMatchTest, AReplyFromASecondServerStopsAClientServedByTheFirst) {
  auto a = std::make_unique<StandIn>("/stores/a.db", false);
  Caller caller;
  ASSERT_TRUE(caller.client->WaitForServer(5s).ok());
  auto first = caller.Ask();
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  EXPECT_EQ(*first, "/stores/a.db");
  // A second server appears (its discovery of the first failed, say): both answer every
  // request, and the client stops at the first reply from the second.
  StandIn b("/stores/b.db", false);
  Status st;
  for (int i = 0; i < 250 && st.ok(); ++i) {
    auto asked = caller.Ask();
    st = asked.status();
    if (st.ok()) {
      EXPECT_EQ(*asked, "/stores/a.db");
    }
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_EQ(st.code(), StatusCode::kFailedPrecondition) << st.ToString();
  EXPECT_NE(st.message().find("store '/stores/a.db'"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("store '/stores/b.db'"), std::string::npos) << st.message();
}

TEST(ServerMatchTest, ARestartedServerServesTheSameClient) {
  auto a = std::make_unique<StandIn>("/stores/a.db", false);
  Caller caller;
  ASSERT_TRUE(caller.client->WaitForServer(5s).ok());
  ASSERT_TRUE(caller.Ask().ok());
  a.reset();  // the server stops (its participant leaves), and another starts on the store
  a = std::make_unique<StandIn>("/stores/a.db", false);
  for (int i = 0; i < 20; ++i) {
    auto store = caller.Ask();
    ASSERT_TRUE(store.ok()) << store.status().ToString();
    EXPECT_EQ(*store, "/stores/a.db");
  }
}

}  // namespace
}  // namespace trajlib::dds
