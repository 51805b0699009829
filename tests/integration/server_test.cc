// Integration tests: a real trajlib-server process on a temporary store and a private DDS
// domain, driven through the typed client, raw DDS endpoints and the trajlib CLI.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "clients/common/client.h"
#include "idl/dds/participant.h"
#include "idl/dds/payload.h"
#include "idl/dds/qos.h"
#include "idl/dds/rpc_client.h"
#include "idl/dds/services.h"
#include "tests/bench/uniform_maze.h"
#include "tests/support/maze_libraries.h"
#include "tests/support/server_process.h"

namespace trajlib {
namespace {

using client::Client;
using client::ClientOptions;
using testing::ServerProcess;
using testing::TempDir;

// The thesis metric, written out here independently of server/core so that the server is
// checked against the definition rather than against itself.
double MazeDistance(const double* a, const double* b) {
  const double w[4] = {100, 100, 10, 10};
  double s = 0;
  for (int i = 0; i < 4; ++i) s += (w[i] * (a[i] - b[i])) * (w[i] * (a[i] - b[i]));
  return std::sqrt(s);
}
double DogDistance(const double* a, const double* b) {
  double s = 0;
  for (int f = 0; f < 4; ++f) {
    double q = 0;
    for (int k = 0; k < 3; ++k) q += (a[3 * f + k] - b[3 * f + k]) * (a[3 * f + k] - b[3 * f + k]);
    s += std::sqrt(q);
  }
  return s;
}

struct Brute {
  uint64_t segment = 0;
  double distance = std::numeric_limits<double>::infinity();
  std::vector<double> action;
};

Brute BruteForce(const records::LibraryFile& stored, const double* q, bool dog) {
  Brute best;
  for (const records::Trajectory& t : stored.trajectories()) {
    const int dim = static_cast<int>(t.state_dim());
    const int n = t.states_size() / dim;
    for (int i = 0; i < n; ++i) {
      const double d0 = dog ? DogDistance(q, t.states().data() + i * dim)
                            : MazeDistance(q, t.states().data() + i * dim);
      const double disc = t.discounts_size() ? t.discounts(i) : 0.0;
      const double pen = t.penalties_size() ? t.penalties(i) : 0.0;
      const double d = d0 * (1 + disc) + pen;
      if (d < best.distance) {
        best.distance = d;
        best.segment = (t.id() << 32) | static_cast<uint64_t>(i);
        best.action.assign(t.actions().begin() + i * t.action_dim(),
                           t.actions().begin() + (i + 1) * t.action_dim());
      }
    }
  }
  return best;
}

class ServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::UseLoopbackProfile();
    domain_ = testing::PrivateDomainId();
    store_ = dir_.path() + "/store.db";
    log_ = dir_.path() + "/server.log";
    server_ = std::make_unique<ServerProcess>(store_, domain_, log_);
    ASSERT_TRUE(server_->Start());
    ClientOptions opts;
    opts.domain = domain_;
    auto c = Client::Connect(opts);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    client_ = std::move(c).value();
  }
  void TearDown() override {
    client_.reset();
    if (server_ != nullptr && server_->running()) {
      EXPECT_EQ(server_->Stop(SIGTERM), 0);
    }
    if (HasFailure()) std::printf("---- server log ----\n%s\n", testing::Slurp(log_).c_str());
  }
  void Restart() {
    client_.reset();
    ASSERT_EQ(server_->Stop(SIGTERM), 0);
    ASSERT_TRUE(server_->Start());
    ClientOptions opts;
    opts.domain = domain_;
    auto c = Client::Connect(opts);
    ASSERT_TRUE(c.ok());
    client_ = std::move(c).value();
  }
  // A good query still answers: the server survived whatever came before.
  void ExpectServing(const std::string& lib) {
    const std::vector<double> s = {0.1, 0.1, 0, 0};
    auto r = client_->Query(lib, s);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_EQ(r->action.size(), 2u);
  }

  TempDir dir_;
  uint32_t domain_ = 0;
  std::string store_;
  std::string log_;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<Client> client_;
};

TEST_F(ServerTest, QueriesEqualBruteForceAndSurviveRestart) {
  auto v = client_->ImportLibrary(bench::SeededUniformMazeLibrary("maze-a", 40, 100, 1), false);
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  EXPECT_EQ(*v, 1u);
  auto stored = client_->ExportLibrary("maze-a");
  ASSERT_TRUE(stored.ok());
  ASSERT_EQ(stored->trajectories_size(), 40);
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> pos(-0.02, 0.32), vel(-0.12, 0.12);
  std::vector<std::vector<double>> queries;
  std::vector<client::PolicyResult> first;
  for (int q = 0; q < 300; ++q) {
    queries.push_back({pos(rng), pos(rng), vel(rng), vel(rng)});
    auto r = client_->Query("maze-a", queries.back());
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    const Brute b = BruteForce(*stored, queries.back().data(), false);
    ASSERT_NEAR(r->distance, b.distance, 1e-9);
    EXPECT_EQ(r->segment, b.segment);
    EXPECT_EQ(r->action, b.action);
    first.push_back(*r);
  }
  Restart();
  auto list = client_->ListLibraries();
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list->size(), 1u);
  EXPECT_EQ((*list)[0].pairs(), 4000u);
  EXPECT_EQ((*list)[0].library().version(), 1u);
  for (size_t q = 0; q < queries.size(); ++q) {
    auto r = client_->Query("maze-a", queries[q]);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->segment, first[q].segment);
    EXPECT_EQ(r->distance, first[q].distance);
  }
}

TEST_F(ServerTest, BadQueriesGetErrorsAndTheServerKeepsServing) {
  ASSERT_TRUE(
      client_->ImportLibrary(bench::SeededUniformMazeLibrary("good", 5, 20, 3), false).ok());
  records::Library empty;
  empty.set_name("empty");
  empty.set_robot(records::ROBOT_MAZE);
  ASSERT_TRUE(client_->CreateLibrary(empty).ok());

  const double nan = std::nan("");
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    std::string lib;
    std::vector<double> state;
    StatusCode code;
  } cases[] = {
      {"good", {nan, 0, 0, 0}, StatusCode::kInvalidArgument},
      {"good", {0, inf, 0, 0}, StatusCode::kInvalidArgument},
      {"good", {0, 0, -inf, 0}, StatusCode::kInvalidArgument},
      {"good", {0, 0, 0}, StatusCode::kInvalidArgument},
      {"good", {}, StatusCode::kInvalidArgument},
      {"good", std::vector<double>(12, 0.0), StatusCode::kInvalidArgument},
      {"missing", {0, 0, 0, 0}, StatusCode::kNotFound},
      {std::string(64, 'x'), {0, 0, 0, 0}, StatusCode::kNotFound},
      {"empty", {0, 0, 0, 0}, StatusCode::kFailedPrecondition},
  };
  for (const Case& c : cases) {
    auto r = client_->Query(c.lib, c.state);
    EXPECT_EQ(r.status().code(), c.code) << c.lib << ": " << r.status().ToString();
    EXPECT_FALSE(r.status().message().empty());
    ExpectServing("good");
  }
  // Over-long strings cannot be put on the wire: the client refuses them before sending.
  EXPECT_EQ(client_->Query(std::string(65, 'x'), std::vector<double>{0, 0, 0, 0}).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(client_->Query("good", std::vector<double>(65, 0.0)).status().code(),
            StatusCode::kInvalidArgument);
  ExpectServing("good");
}

// A client's reply is lost and the server restarts before the client retries: the retry, with
// the same (client_id, request_id), reaches a new server process whose in-memory reply cache is
// empty. The store's request journal answers it with the first answer; the trajectory is added
// once. Raw DDS endpoints, so that the test chooses the request id (a typed client draws its own).
TEST_F(ServerTest, ARetryReachingARestartedServerIsAnsweredFromTheJournal) {
  ASSERT_TRUE(client_->ImportLibrary(bench::SeededUniformMazeLibrary("lib", 3, 10, 5), false).ok());
  auto participant = dds::CreateParticipant(domain_);
  ASSERT_TRUE(participant.ok()) << participant.status().ToString();
  const dds_entity_t p = participant->get();
  dds::QosPtr qos = dds::RequestReplyQos();
  const dds_entity_t request_topic =
      dds_create_topic(p, &trajlib_AddTrajectoriesRequest_desc,
                       dds::TrajectoriesService::kRequestTopic, qos.get(), nullptr);
  const dds_entity_t reply_topic =
      dds_create_topic(p, &trajlib_AddTrajectoriesReply_desc, dds::TrajectoriesService::kReplyTopic,
                       qos.get(), nullptr);
  ASSERT_GT(request_topic, 0);
  ASSERT_GT(reply_topic, 0);
  const dds_entity_t writer = dds_create_writer(p, request_topic, qos.get(), nullptr);
  const dds_entity_t reader = dds_create_reader(p, reply_topic, qos.get(), nullptr);
  ASSERT_GT(writer, 0);
  ASSERT_GT(reader, 0);

  dds::Sample<trajlib_AddTrajectoriesRequest> req(&trajlib_AddTrajectoriesRequest_desc);
  req->client_id = 0x0123456789abcdefu;
  req->request_id = 77;
  dds::CopyString(req->library, "lib");
  records::TrajectoryList list;
  *list.add_trajectories() = bench::SeededUniformMazeLibrary("x", 1, 5, 9).trajectories(0);
  ASSERT_TRUE(dds::SetPayload(list, &req->trajectories).ok());

  // Sends the request once a server has matched (the `matched`-th server reader and reply
  // writer this process has seen) and returns its reply.
  auto send = [&](uint32_t matched, trajlib_AddTrajectoriesReply* reply) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    dds_publication_matched_status_t pub{};
    dds_subscription_matched_status_t sub{};
    while ((pub.total_count < matched || pub.current_count == 0 || sub.total_count < matched ||
            sub.current_count == 0) &&
           std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      ASSERT_EQ(dds_get_publication_matched_status(writer, &pub), 0);
      ASSERT_EQ(dds_get_subscription_matched_status(reader, &sub), 0);
    }
    ASSERT_GT(pub.current_count, 0) << "no server matched the request writer";
    ASSERT_EQ(dds_write(writer, req.get()), 0);
    while (std::chrono::steady_clock::now() < deadline) {
      void* buffers[1] = {reply};
      dds_sample_info_t info;
      if (dds_take(reader, buffers, &info, 1, 1) == 1 && info.valid_data &&
          reply->client_id == req->client_id && reply->request_id == req->request_id) {
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ADD_FAILURE() << "no reply";
  };

  dds::Sample<trajlib_AddTrajectoriesReply> first(&trajlib_AddTrajectoriesReply_desc);
  send(1, first.get());
  ASSERT_EQ(first->status, trajlib_StatusOk) << first->error;
  ASSERT_EQ(first->ids._length, 1u);
  EXPECT_EQ(first->ids._buffer[0], 4u);

  Restart();
  dds::Sample<trajlib_AddTrajectoriesReply> again(&trajlib_AddTrajectoriesReply_desc);
  send(2, again.get());
  ASSERT_EQ(again->status, trajlib_StatusOk) << again->error;
  ASSERT_EQ(again->ids._length, 1u);
  EXPECT_EQ(again->ids._buffer[0], first->ids._buffer[0]);
  EXPECT_EQ(again->version, first->version);
  auto summary = client_->GetLibrary("lib");
  ASSERT_TRUE(summary.ok()) << summary.status().ToString();
  EXPECT_EQ(summary->trajectories(), 4u);
  EXPECT_EQ(summary->library().version(), first->version);
  EXPECT_NE(testing::Slurp(log_).find("answered from the journal"), std::string::npos);
}

TEST_F(ServerTest, MalformedRequestsChangeNothing) {
  ASSERT_TRUE(
      client_->ImportLibrary(bench::SeededUniformMazeLibrary("keep", 3, 10, 4), false).ok());
  auto before = client_->GetLibrary("keep");
  ASSERT_TRUE(before.ok());

  // Raw endpoints, to send what the typed client would never send.
  auto participant = dds::CreateParticipant(domain_);
  ASSERT_TRUE(participant.ok());
  auto lib_rpc = dds::RpcClient<dds::LibraryService>::Create(participant->get());
  ASSERT_TRUE(lib_rpc.ok());
  ASSERT_TRUE((*lib_rpc)->WaitForServer(std::chrono::seconds(5)).ok());
  dds::Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
  dds::Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
  // Garbage instead of a library file.
  req->op = trajlib_LibraryImport;
  dds::CopyString(req->name, "keep");
  req->replace = true;
  const uint8_t junk[] = {0xff, 0xff, 0xff, 0xff, 0x0f, 0x01, 0x02};
  dds::AssignSequence(req->payload, junk, sizeof junk);
  ASSERT_TRUE((*lib_rpc)->Call(req.get(), rep.get()).ok());
  EXPECT_EQ(rep->status, trajlib_StatusInvalidArgument) << rep->error;
  // An unknown op, a bad robot, a bad name.
  req->op = 99;
  ASSERT_TRUE((*lib_rpc)->Call(req.get(), rep.get()).ok());
  EXPECT_EQ(rep->status, trajlib_StatusInvalidArgument);
  req->op = trajlib_LibraryCreate;
  dds::CopyString(req->name, "new-lib");
  req->robot = 7;
  ASSERT_TRUE((*lib_rpc)->Call(req.get(), rep.get()).ok());
  EXPECT_EQ(rep->status, trajlib_StatusInvalidArgument);
  req->robot = trajlib_RobotMaze;
  dds::CopyString(req->name, "bad name!");
  ASSERT_TRUE((*lib_rpc)->Call(req.get(), rep.get()).ok());
  EXPECT_EQ(rep->status, trajlib_StatusInvalidArgument);
  // A trajectory with a NaN, another of the wrong dimension.
  records::Trajectory t;
  t.set_state_dim(4);
  t.set_action_dim(2);
  for (double v : {0.0, 0.0, std::nan(""), 0.0}) t.add_states(v);
  for (double v : {0.0, 0.0}) t.add_actions(v);
  EXPECT_EQ(client_->AddTrajectories("keep", {t}).status().code(), StatusCode::kInvalidArgument);
  t.set_state_dim(3);
  EXPECT_EQ(client_->AddTrajectories("keep", {t}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(client_->AddTrajectories("missing", {t}).status().code(), StatusCode::kNotFound);
  // Feedback on a segment that does not exist, with an unknown outcome, with a NaN step.
  const uint64_t missing[] = {(99ull << 32) | 0};
  EXPECT_EQ(client_->Feedback("keep", missing, client::Outcome::kFailure).status().code(),
            StatusCode::kNotFound);
  const uint64_t real[] = {(1ull << 32) | 0};
  EXPECT_EQ(client_->Feedback("keep", real, static_cast<client::Outcome>(5)).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(
      client_->Feedback("keep", real, client::Outcome::kFailure, std::nan("")).status().code(),
      StatusCode::kInvalidArgument);
  EXPECT_EQ(client_->DeleteLibrary("missing").code(), StatusCode::kNotFound);

  auto after = client_->GetLibrary("keep");
  ASSERT_TRUE(after.ok());
  EXPECT_EQ(after->library().version(), before->library().version());
  EXPECT_EQ(after->pairs(), before->pairs());
  auto list = client_->ListLibraries();
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->size(), 1u);
  ExpectServing("keep");
}

TEST_F(ServerTest, AddedTrajectoriesAndDiscountsAreServedAndPersist) {
  records::Library lib;
  lib.set_name("grow");
  lib.set_robot(records::ROBOT_MAZE);
  ASSERT_TRUE(client_->CreateLibrary(lib).ok());
  records::Trajectory t;
  t.set_state_dim(4);
  t.set_action_dim(2);
  // Two segments 1 cm and 1.5 cm from the origin.
  for (double v : {0.01, 0.0, 0.0, 0.0, -0.015, 0.0, 0.0, 0.0}) t.add_states(v);
  for (double v : {0.001, 0.0, 0.002, 0.0}) t.add_actions(v);
  auto added = client_->AddTrajectories("grow", {t});
  ASSERT_TRUE(added.ok()) << added.status().ToString();
  ASSERT_EQ(added->ids.size(), 1u);
  const uint64_t id = added->ids[0];
  const std::vector<double> origin = {0, 0, 0, 0};
  auto r = client_->Query("grow", origin);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->segment, id << 32);
  EXPECT_NEAR(r->distance, 1.0, 1e-9);
  // A failed trial that used the near segment discounts it (default step 0.5: 1.0 -> 1.5).
  // With 1.5 for both, the server's answer may be either; a second failure settles it.
  const uint64_t used[] = {id << 32};
  auto n = client_->Feedback("grow", used, client::Outcome::kFailure);
  ASSERT_TRUE(n.ok()) << n.status().ToString();
  EXPECT_EQ(*n, 1u);
  ASSERT_TRUE(client_->Feedback("grow", used, client::Outcome::kStall).ok());
  r = client_->Query("grow", origin);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->segment, (id << 32) | 1);
  EXPECT_NEAR(r->distance, 1.5, 1e-9);
  // A success changes nothing.
  auto s = client_->Feedback("grow", used, client::Outcome::kSuccess);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(*s, 0u);
  Restart();
  r = client_->Query("grow", origin);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->segment, (id << 32) | 1);
  auto info = client_->GetLibrary("grow");
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->library().version(), 4u);  // create, add, two discounts
}

TEST_F(ServerTest, DogLibraryUsesTheSumOfFootDistances) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  records::LibraryFile file;
  file.mutable_library()->set_name("dog-steps");
  file.mutable_library()->set_robot(records::ROBOT_DOG);
  for (int k = 0; k < 10; ++k) {
    records::Trajectory* t = file.add_trajectories();
    t->set_state_dim(12);
    t->set_action_dim(4);
    for (int i = 0; i < 30; ++i) {
      for (int d = 0; d < 12; ++d) t->add_states(u(rng));
      for (int d = 0; d < 4; ++d) t->add_actions(u(rng));
    }
  }
  ASSERT_TRUE(client_->ImportLibrary(file, false).ok());
  auto stored = client_->ExportLibrary("dog-steps");
  ASSERT_TRUE(stored.ok());
  for (int q = 0; q < 100; ++q) {
    std::vector<double> s(12);
    for (double& x : s) x = u(rng);
    auto r = client_->Query("dog-steps", s);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    const Brute b = BruteForce(*stored, s.data(), true);
    ASSERT_NEAR(r->distance, b.distance, 1e-9);
    EXPECT_EQ(r->segment, b.segment);
  }
  EXPECT_EQ(client_->Query("dog-steps", std::vector<double>{0, 0, 0, 0}).status().code(),
            StatusCode::kInvalidArgument);
}

// SIGTERM while mutations stream in: the server exits 0, and every acknowledged mutation is
// there after a restart (at most the one in flight when the signal came may be there too).
TEST_F(ServerTest, SigtermKeepsEveryAcknowledgedMutation) {
  records::Library lib;
  lib.set_name("busy");
  lib.set_robot(records::ROBOT_MAZE);
  ASSERT_TRUE(client_->CreateLibrary(lib).ok());
  ClientOptions opts;
  opts.domain = domain_;
  opts.call_timeout = std::chrono::seconds(2);
  auto writer = Client::Connect(opts);
  ASSERT_TRUE(writer.ok());
  std::atomic<int> acknowledged{0};
  std::thread adder([&] {
    records::Trajectory t;
    t.set_state_dim(4);
    t.set_action_dim(2);
    for (int i = 0; i < 200; ++i) {
      for (double v : {0.001 * i, 0.0, 0.0, 0.0}) t.add_states(v);
      for (double v : {0.0, 0.0}) t.add_actions(v);
    }
    for (;;) {
      if (!(*writer)->AddTrajectories("busy", {t}).ok()) return;
      ++acknowledged;
    }
  });
  while (acknowledged.load() < 20) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  server_->Signal(SIGTERM);
  EXPECT_EQ(server_->Wait(), 0);
  adder.join();
  const int acked = acknowledged.load();
  ASSERT_TRUE(server_->Start());
  auto info = client_->GetLibrary("busy");
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_GE(info->trajectories(), static_cast<uint64_t>(acked));
  EXPECT_LE(info->trajectories(), static_cast<uint64_t>(acked) + 1);
  EXPECT_EQ(info->pairs(), info->trajectories() * 200);
}

// SIGTERM while a growth request of a thousand plans of up to a minute each is in hand: the
// plan in progress ends at once, the plans made so far join the library, the server exits 0
// within seconds instead of hours.
// One server per store: a second one on the same file refuses to start (it would serve stale
// libraries); the first serves on. Once the first has stopped, the store is free again.
TEST_F(ServerTest, ASecondServerOnTheSameStoreRefusesToStart) {
  ASSERT_TRUE(client_->ImportLibrary(bench::SeededUniformMazeLibrary("lib", 2, 10, 5), false).ok());
  const testing::ProgramRun second =
      testing::RunProgram(dir_.path(), "trajlib-server",
                          "--store " + dir_.path() + "/store.db --domain " +
                              std::to_string(testing::PrivateDomainId()));
  EXPECT_NE(second.code, 0);
  EXPECT_NE(second.err.find("in use by another trajlib-server"), std::string::npos) << second.err;
  ExpectServing("lib");
  ASSERT_EQ(server_->Stop(SIGTERM), 0);
  ASSERT_TRUE(server_->Start());
  ExpectServing("lib");
}

TEST_F(ServerTest, SigtermEndsALongGrowthRequestAtOnce) {
  ASSERT_TRUE(client_->CreateLibrary(testing::Brio8HolesLibrary("long")).ok());
  ClientOptions opts;
  opts.domain = domain_;
  opts.call_timeout = std::chrono::seconds(120);
  auto grower = Client::Connect(opts);
  ASSERT_TRUE(grower.ok());
  std::thread grow([&] {
    (void)(*grower)->Grow("long", client::GrowMode::kInitial, {}, 1000, 3, /*time_limit_s=*/60);
  });
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const auto signalled = std::chrono::steady_clock::now();
  server_->Signal(SIGTERM);
  EXPECT_EQ(server_->Wait(), 0);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count();
  EXPECT_LT(seconds, 10.0);
  grow.join();
  ASSERT_TRUE(server_->Start());
  auto info = client_->GetLibrary("long");
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_GE(info->trajectories(), 1u);
  EXPECT_LT(info->trajectories(), 1001u);
}

// A growth request outlives its server: killed -9 while it plans, the restarted server takes
// the request's work over (it held the store alone, so the lease left running was its
// predecessor's) and answers the client's next copy of the request; the trajectories are added
// once.
TEST_F(ServerTest, AGrowthWhoseServerWasKilledIsAnsweredByTheRestartedServer) {
  ASSERT_TRUE(client_->CreateLibrary(testing::Brio8HolesLibrary("long")).ok());
  client_.reset();
  ASSERT_EQ(server_->Stop(SIGTERM), 0);
  // Each growth plans for 2 s at most and adds what it planned.
  server_ = std::make_unique<ServerProcess>(store_, domain_, log_,
                                            std::vector<std::string>{"--max-growth-time", "2"});
  ASSERT_TRUE(server_->Start());
  ClientOptions opts;
  opts.domain = domain_;
  opts.grow_timeout = std::chrono::seconds(60);
  auto grower = Client::Connect(opts);
  ASSERT_TRUE(grower.ok()) << grower.status().ToString();
  StatusOr<client::GrowResult> grown = Status::Internal("not run");
  std::thread grow([&] {
    grown = (*grower)->Grow("long", client::GrowMode::kInitial, {}, 1000, 3, /*time_limit_s=*/60);
  });
  // Killed once it plans (`trajlib transfer jobs` lists the growth's item running).
  auto watcher = Client::Connect(opts);
  ASSERT_TRUE(watcher.ok()) << watcher.status().ToString();
  bool running = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!running && std::chrono::steady_clock::now() < deadline) {
    auto jobs = (*watcher)->TransferJobs();
    ASSERT_TRUE(jobs.ok()) << jobs.status().ToString();
    for (const records::TransferJobEntry& j : jobs->jobs()) {
      running = running ||
                (j.kind() == "growth" && j.items_size() == 1 && j.items(0).state() == "running");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(running) << "the growth was never seen running";
  watcher->reset();
  server_->Stop(SIGKILL);
  ASSERT_TRUE(server_->Start());
  grow.join();
  ASSERT_TRUE(grown.ok()) << grown.status().ToString();
  EXPECT_GE(grown->added, 1u);
  grower->reset();
  auto reconnected = Client::Connect(opts);
  ASSERT_TRUE(reconnected.ok()) << reconnected.status().ToString();
  client_ = std::move(reconnected).value();
  auto info = client_->GetLibrary("long");
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->trajectories(), grown->added);
  EXPECT_NE(testing::Slurp(log_).find("taken over (claim 2)"), std::string::npos);
}

TEST_F(ServerTest, GrowthPlansOnTheServerAndServesThePlans) {
  std::ifstream f(testing::SourceDir() + "/drivers/maze/data/brio-8-holes.json");
  const std::string layout((std::istreambuf_iterator<char>(f)), {});
  records::Library lib;
  lib.set_name("grown");
  lib.set_robot(records::ROBOT_MAZE);
  lib.set_environment(layout);
  lib.set_environment_id("brio-8-holes");
  ASSERT_TRUE(client_->CreateLibrary(lib).ok());
  auto grown = client_->Grow("grown", client::GrowMode::kInitial, {}, 2, 7);
  ASSERT_TRUE(grown.ok()) << grown.status().ToString();
  EXPECT_GE(grown->added, 1u);
  EXPECT_GT(grown->pairs, 0u);
  EXPECT_EQ(grown->planner_status.empty(), false);
  // The first trajectory starts at the layout's start: a query there answers from it.
  const std::vector<double> start = {0.1405, 0.222, 0, 0};
  auto r = client_->Query("grown", start);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->segment >> 32, 1u);
  EXPECT_NEAR(r->distance, 0.0, 1e-9);
  // Backing up: a state in a hole is skipped, the next one planned from.
  const std::vector<double> states = {0.0315, 0.1865, 0, 0, 0.1405, 0.222, 0, 0};
  auto from = client_->Grow("grown", client::GrowMode::kFrom, states);
  ASSERT_TRUE(from.ok()) << from.status().ToString();
  EXPECT_EQ(from->added, 1u);
  EXPECT_GT(from->pairs, grown->pairs);
  // Errors: no layout, not a maze library, bad states, unknown mode.
  records::Library bare;
  bare.set_name("bare");
  bare.set_robot(records::ROBOT_MAZE);
  ASSERT_TRUE(client_->CreateLibrary(bare).ok());
  EXPECT_EQ(client_->Grow("bare", client::GrowMode::kInitial, {}).status().code(),
            StatusCode::kFailedPrecondition);
  EXPECT_EQ(client_->Grow("grown", client::GrowMode::kFrom, std::vector<double>{NAN, 0, 0, 0})
                .status()
                .code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(client_->Grow("grown", client::GrowMode::kFrom, {}).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(client_->Grow("grown", static_cast<client::GrowMode>(9), {}).status().code(),
            StatusCode::kInvalidArgument);
  records::Library bad = bare;
  bad.set_name("bad-layout");
  bad.set_environment("{\"name\": 1}");
  EXPECT_EQ(client_->CreateLibrary(bad).status().code(), StatusCode::kInvalidArgument);
  ExpectServing("grown");
}

// ---- the trajlib CLI against the same server --------------------------------------------------

using testing::ProgramRun;

ProgramRun RunCli(const std::string& dir, const std::string& args) {
  return testing::RunProgram(dir, "trajlib", args);
}

TEST_F(ServerTest, CliImportsCsvAndPrintsJson) {
  const std::string d = "--domain " + std::to_string(domain_) + " ";
  {
    std::ofstream csv(dir_.path() + "/lib.csv");
    csv << "trajectory,x,y,dx,dy,fx,fy\n"
           "a,0.00,0.00,0.0,0.0,0.001,0.000\n"
           "a,0.01,0.00,0.1,0.0,0.002,0.000\n"
           "b,0.10,0.10,0.0,0.0,0.000,-0.003\n";
  }
  ProgramRun r =
      RunCli(dir_.path(), d + "import " + dir_.path() + "/lib.csv --name csvlib --robot maze");
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunCli(dir_.path(), d + "--json ls");
  ASSERT_EQ(r.code, 0) << r.err;
  auto ls = nlohmann::json::parse(r.out);
  ASSERT_EQ(ls.size(), 1u);
  EXPECT_EQ(ls[0]["name"], "csvlib");
  EXPECT_EQ(ls[0]["robot"], "maze");
  EXPECT_EQ(ls[0]["trajectories"], 2);
  EXPECT_EQ(ls[0]["pairs"], 3);
  r = RunCli(dir_.path(), d + "--json query csvlib --state 0.011,0,0.1,0");
  ASSERT_EQ(r.code, 0) << r.err;
  auto q = nlohmann::json::parse(r.out);
  EXPECT_EQ(q["action"], nlohmann::json({0.002, 0.0}));
  // The segment as its id (a string: 64 bits) and what it names.
  EXPECT_EQ(
      q["segment"],
      nlohmann::json({{"id", std::to_string((1ull << 32) | 1)}, {"trajectory", 1}, {"step", 1}}));
  EXPECT_NEAR(q["distance"].get<double>(), 0.1, 1e-9);
  r = RunCli(dir_.path(), d + "--json status");
  ASSERT_EQ(r.code, 0) << r.err;
  auto st = nlohmann::json::parse(r.out);  // one row per server on the domain
  ASSERT_EQ(st.size(), 1u) << r.out;
  EXPECT_EQ(st[0]["libraries"], 1);
  EXPECT_TRUE(st[0].contains("version"));
  EXPECT_TRUE(st[0].contains("uptime_s"));
  r = RunCli(dir_.path(), d + "--json show csvlib");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["metric"]["weights"], nlohmann::json({100, 100, 10, 10}));

  // Export, then import the exported file under another name: the same pairs.
  r = RunCli(dir_.path(), d + "export csvlib -o " + dir_.path() + "/lib.pb");
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunCli(dir_.path(), d + "--json import " + dir_.path() + "/lib.pb --name copy --robot maze");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["pairs"], 3);
  r = RunCli(dir_.path(), d + "rm copy");
  ASSERT_EQ(r.code, 0) << r.err;
}

// `trajlib add`: demonstrations join a library while the server serves it; what the store
// refuses (unknown library, wrong dimension, a malformed file) changes nothing.
TEST_F(ServerTest, CliAddsDemonstrationsToALibraryItServes) {
  const std::string d = "--domain " + std::to_string(domain_) + " ";
  ASSERT_TRUE(
      client_->ImportLibrary(bench::SeededUniformMazeLibrary("demo", 3, 20, 7), false).ok());
  {
    std::ofstream csv(dir_.path() + "/demo.csv");
    csv << "trajectory,x,y,dx,dy,fx,fy\n"
           "d1,0.40,0.40,0.0,0.0,0.004,0.000\n"
           "d1,0.41,0.40,0.1,0.0,0.005,0.000\n"
           "d2,0.50,0.50,0.0,0.0,0.000,0.006\n";
  }
  ProgramRun r = RunCli(dir_.path(),
                        d + "--json add demo " + dir_.path() + "/demo.csv --note \"alice, run 3\"");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto added = nlohmann::json::parse(r.out);
  EXPECT_EQ(added["added"], 2);
  EXPECT_EQ(added["pairs"], 3);
  EXPECT_EQ(added["version"], 2);
  ASSERT_EQ(added["ids"].size(), 2u);
  const uint64_t d1 = std::stoull(added["ids"][0].get<std::string>());  // ids are strings
  // Served at once: the state 1 mm from d1's second pair is answered with its action.
  auto q = client_->Query("demo", std::vector<double>{0.411, 0.40, 0.1, 0.0});
  ASSERT_TRUE(q.ok()) << q.status().ToString();
  EXPECT_EQ(q->segment, (d1 << 32) | 1);
  EXPECT_EQ(q->action, (std::vector<double>{0.005, 0.0}));
  auto file = client_->ExportLibrary("demo");
  ASSERT_TRUE(file.ok());
  ASSERT_EQ(file->trajectories_size(), 5);
  for (int i = 3; i < 5; ++i) {
    EXPECT_EQ(file->trajectories(i).origin(), records::ORIGIN_DEMONSTRATION);
    EXPECT_EQ(file->trajectories(i).note(), "alice, run 3");
  }
  r = RunCli(dir_.path(), d + "add demo " + dir_.path() + "/demo.csv --origin planner");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("added 2 trajectories (3 pairs, planner) to demo"), std::string::npos)
      << r.out;
  r = RunCli(dir_.path(), d + "--json show demo --trajectories");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto shown = nlohmann::json::parse(r.out);
  EXPECT_EQ(shown["origins"], nlohmann::json({{"demonstration", 2}, {"planner", 5}}));
  EXPECT_EQ(shown["version"], 3);
  EXPECT_EQ(shown["trajectories"], 7);
  EXPECT_EQ(shown["pairs"], 66);
  ASSERT_EQ(shown["trajectory_list"].size(), 7u);
  EXPECT_EQ(shown["trajectory_list"][3]["note"], "alice, run 3");
  EXPECT_EQ(shown["trajectory_list"][3]["pairs"], 2);
  EXPECT_EQ(shown["trajectory_list"][6]["origin"], "planner");
  EXPECT_EQ(shown["trajectory_list"][6]["note"], "demo.csv, trajectory d2");

  // Refused, each with one line, and the library stays at version 3 with 7 trajectories.
  {
    records::LibraryFile three;
    three.mutable_library()->set_name("three");
    records::Trajectory* t = three.add_trajectories();
    t->set_state_dim(3);
    t->set_action_dim(2);
    for (double v : {0.1, 0.1, 0.0}) t->add_states(v);
    for (double v : {0.0, 0.0}) t->add_actions(v);
    std::ofstream pb(dir_.path() + "/three.pb", std::ios::binary);
    ASSERT_TRUE(three.SerializeToOstream(&pb));
  }
  {
    std::ofstream bad(dir_.path() + "/bad.csv");
    bad << "trajectory,x,y,dx,dy,fx,fy\nd1,0.4,0.4,inf,0,0,0\n";
  }
  const std::pair<std::string, std::string> refused[] = {
      {"add nosuch " + dir_.path() + "/demo.csv", "NOT_FOUND"},
      {"add demo " + dir_.path() + "/three.pb",
       "INVALID_ARGUMENT: library 'demo' trajectory 1 of 1 added: dimensions 3/2"},
      {"add 'bad name' " + dir_.path() + "/demo.csv", "INVALID_ARGUMENT: library name"},
      {"add demo " + dir_.path() + "/bad.csv", "line 2: dx 'inf' is not finite"},
      {"add demo " + dir_.path() + "/demo.csv --origin robot", "--origin"},
      {"add demo " + dir_.path() + "/demo.csv --note " + std::string(1025, 'n'), "at most 1024"},
  };
  for (const auto& [args, expected] : refused) {
    r = RunCli(dir_.path(), d + args);
    EXPECT_EQ(r.code, 1) << args;
    EXPECT_NE(r.err.find(expected), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  auto info = client_->GetLibrary("demo");
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->library().version(), 3u);
  EXPECT_EQ(info->trajectories(), 7u);
}

// `import --maze FILE` stores the layout with a library made from a CSV (which holds none), so
// that render (and growth) need no layout file afterwards.
TEST_F(ServerTest, CliImportStoresAMazeLayoutWithTheLibrary) {
  const std::string d = "--domain " + std::to_string(domain_) + " ";
  const std::string brio8 = testing::SourceDir() + "/drivers/maze/data/brio-8-holes.json";
  {
    std::ofstream csv(dir_.path() + "/runs.csv");
    csv << "trajectory,x,y,dx,dy,fx,fy\n"
           "a,0.020,0.020,0.10,0.00,0.0035,0.0\n"
           "a,0.026,0.020,0.10,0.00,0.0035,0.0\n";
  }
  ProgramRun r =
      RunCli(dir_.path(), d + "import " + dir_.path() + "/runs.csv --name plain --robot maze");
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunCli(dir_.path(), d + "render plain -o " + dir_.path() + "/plain.png");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("has no layout stored"), std::string::npos) << r.err;

  r = RunCli(dir_.path(),
             d + "import " + dir_.path() + "/runs.csv --name board --robot maze --maze " + brio8);
  ASSERT_EQ(r.code, 0) << r.err;
  auto info = client_->GetLibrary("board");
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->library().environment_id(), "brio-8-holes");
  EXPECT_FALSE(info->library().environment().empty());
  r = RunCli(dir_.path(), d + "render board -o " + dir_.path() + "/board.png");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir_.path() + "/board.png"));

  {
    records::LibraryFile unnamed;  // no robot of its own: --robot says it
    unnamed.mutable_library()->set_name("x");
    std::ofstream pb(dir_.path() + "/any.pb", std::ios::binary);
    ASSERT_TRUE(unnamed.SerializeToOstream(&pb));
  }
  r = RunCli(dir_.path(),
             d + "import " + dir_.path() + "/any.pb --name dog --robot dog --maze " + brio8);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("--maze is for maze libraries"), std::string::npos) << r.err;
  EXPECT_FALSE(client_->GetLibrary("dog").ok());
}

TEST_F(ServerTest, CliRejectsMalformedFilesWithTheLineAndChangesNothing) {
  const std::string d = "--domain " + std::to_string(domain_) + " ";
  const std::pair<std::string, std::string> bad[] = {
      {"trajectory,x,y,dx,dy,fx,fy\n1,0,0,0,0,0\n", "line 2: expected 7 fields, found 6"},
      {"trajectory,x,y,dx,dy,fx,fy\n1,0,0,0,0,0,0\n1,0,abc,0,0,0,0\n",
       "line 3: y 'abc' is not a number"},
      {"trajectory,x,y,dx,dy,fx,fy\n1,0,0,nan,0,0,0\n", "line 2: dx 'nan' is not finite"},
      {"trajectory,x,y,vx,vy,fx,fy\n", "line 1: the header must be"},
      {"trajectory,x,y,dx,dy,fx,fy\n1,0,0,0,0,0,0\n2,0,0,0,0,0,0\n1,0,0,0,0,0,0\n",
       "line 4: trajectory '1' continues"},
  };
  for (const auto& [text, expected] : bad) {
    {
      std::ofstream csv(dir_.path() + "/bad.csv");
      csv << text;
    }
    ProgramRun r =
        RunCli(dir_.path(), d + "import " + dir_.path() + "/bad.csv --name bad --robot maze");
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  {
    std::ofstream junk(dir_.path() + "/junk.pb", std::ios::binary);
    junk << "\xff\xff\xff\xff\x0f garbage";
  }
  ProgramRun r =
      RunCli(dir_.path(), d + "import " + dir_.path() + "/junk.pb --name bad --robot maze");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("not a trajlib library file"), std::string::npos) << r.err;
  r = RunCli(dir_.path(), d + "query nothing --state 1,2,3,4");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("NOT_FOUND"), std::string::npos) << r.err;
  r = RunCli(dir_.path(), d + "query nothing --state 1,x");
  EXPECT_EQ(r.code, 1);
  auto list = client_->ListLibraries();
  ASSERT_TRUE(list.ok());
  EXPECT_TRUE(list->empty());
}

// Usage errors, an empty file imported over a library, and a .csv export: exit status 1 and one
// line on stderr for every error, and the library as it was.
TEST_F(ServerTest, CliUsageErrorsAndEmptyFilesKeepTheContract) {
  const std::string d = "--domain " + std::to_string(domain_) + " ";
  for (const std::string& args :
       {std::string("show"), std::string("lss"), std::string("--timeout abc status"),
        std::string("--timeout 0 ls"), std::string("query x --state 1,2,3,4,")}) {
    ProgramRun r = RunCli(dir_.path(), d + args);
    EXPECT_EQ(r.code, 1) << args;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
  }
  EXPECT_NE(RunCli(dir_.path(), d + "lss").err.find("unknown command 'lss'"), std::string::npos);
  EXPECT_EQ(RunCli(dir_.path(), d + "--help").code, 0);
  // The robot clients keep the same contract, and check numbers before they move a robot.
  const std::pair<std::string, std::string> robots[] = {
      {"trajlib-dog", "runn"},
      {"trajlib-dog", "run --terrain t --library l --goal nan,0"},
      {"trajlib-dog", "run --terrain t --library l --goal 1,0 --plan-time -1"},
      {"trajlib-dog", "walk --terrain flat --distance 0.3 --start nan 0"},
      {"trajlib-maze", "--maze /tmp --library x"},
      {"trajlib-maze", "--maze x.json --library x --seed nan"},
      {"trajlib-maze",
       "--maze " + testing::SourceDir() +
           "/drivers/maze/data/brio-8-holes.json --library x --trace /no/such/t.json"}};
  for (const auto& [program, args] : robots) {
    const testing::ProgramRun r = testing::RunProgram(dir_.path(), program, args);
    EXPECT_EQ(r.code, 1) << program << " " << args;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1)
        << program << " " << args << ": " << r.err;
  }

  {
    std::ofstream csv(dir_.path() + "/lib.csv");
    csv << "trajectory,x,y,dx,dy,fx,fy\na,0.01,0,0.1,0,0.001,0\na,0.02,0,0.1,0,0.001,0\n"
           "b,0.1,0.1,0,0,0,0\n";
    std::ofstream empty(dir_.path() + "/empty.pb");
  }
  ProgramRun r =
      RunCli(dir_.path(), d + "import " + dir_.path() + "/lib.csv --name kept --robot maze");
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunCli(dir_.path(),
             d + "import " + dir_.path() + "/empty.pb --name kept --robot maze --replace");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("the file is empty"), std::string::npos) << r.err;
  auto info = client_->GetLibrary("kept");
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->pairs(), 3u);
  EXPECT_EQ(info->library().version(), 1u);

  // Exported as CSV and read back: the same pairs, the same answers.
  r = RunCli(dir_.path(), d + "export kept -o " + dir_.path() + "/kept.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunCli(dir_.path(),
             d + "--json import " + dir_.path() + "/kept.csv --name again --robot maze");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["pairs"], 3);
  const std::vector<double> state = {0.019, 0.001, 0.1, 0};
  auto a = client_->Query("kept", state), b = client_->Query("again", state);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->action, b->action);
  EXPECT_EQ(a->distance, b->distance);
}

// A server started with --exit-with-parent by a process that is then killed outright (no
// destructor runs) ends by itself; without the flag it would outlive its parent.
bool ProcessEnded(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string pid_field, comm, state;
  if (!(stat >> pid_field >> comm >> state)) return true;
  return state == "Z" || state == "X";
}

// Starts trajlib-server (with `flag`) under a shell that is then SIGKILLed; returns the server's
// pid once it serves, or -1.
pid_t ServerUnderKilledParent(const TempDir& dir, const std::string& flag) {
  testing::UseLoopbackProfile();
  const std::string pid_file = dir.path() + "/server.pid" + flag;
  const std::string script = testing::BinDir() + "/trajlib-server --store " + dir.path() +
                             "/store" + flag + ".db --domain " +
                             std::to_string(testing::PrivateDomainId()) + " " + flag +
                             " & echo $! > " + pid_file + "; wait";
  const pid_t shell = testing::Spawn({"/bin/sh", "-c", script}, dir.path() + "/server.log");
  if (shell <= 0) return -1;
  pid_t server = -1;
  for (int i = 0; i < 200 && server <= 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
    std::ifstream f(pid_file);
    f >> server;
  }
  // Serving: its status answers before the parent goes.
  ClientOptions opts;
  opts.domain = testing::PrivateDomainId();
  auto client = Client::Connect(opts);
  const bool serving = client.ok() && (*client)->GetStatus().ok();
  kill(shell, SIGKILL);
  waitpid(shell, nullptr, 0);
  return serving ? server : -1;
}

TEST(ServerParent, ExitWithParentEndsTheServerWhenItsParentIsKilled) {
  TempDir dir;
  const pid_t server = ServerUnderKilledParent(dir, "--exit-with-parent");
  ASSERT_GT(server, 0) << testing::Slurp(dir.path() + "/server.log");
  bool ended = false;
  for (int i = 0; i < 200 && !ended; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    ended = ProcessEnded(server);
  }
  if (!ended) kill(server, SIGKILL);
  EXPECT_TRUE(ended) << testing::Slurp(dir.path() + "/server.log");
  EXPECT_NE(testing::Slurp(dir.path() + "/server.log").find("SIGTERM received"), std::string::npos);
}

TEST(ServerParent, WithoutTheFlagTheServerOutlivesItsParent) {
  TempDir dir;
  const pid_t server = ServerUnderKilledParent(dir, "");
  ASSERT_GT(server, 0) << testing::Slurp(dir.path() + "/server.log");
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  EXPECT_FALSE(ProcessEnded(server));
  kill(server, SIGTERM);
  // Gone before this process (and its DDS domain) is: a later test on the domain starts its
  // own server, which would refuse to start while this one still serves it.
  for (int i = 0; i < 200 && !ProcessEnded(server); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_TRUE(ProcessEnded(server));
}

}  // namespace
}  // namespace trajlib
