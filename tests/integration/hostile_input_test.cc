// Hostile input: a table of bad requests to every service of a real trajlib-server, sent through
// the typed client the CLI uses, through the CLI itself (bad files), and as raw DDS samples
// where the client would refuse to send them (corrupt protobuf bytes, wrong-sized arrays, a
// client_id of another client, a request_id replayed with other content). Each row must be
// answered with its documented error (idl/README.md, idl/trajlib.idl), the server must still
// answer a good policy query after it, and at the end the store file must be byte-for-byte the
// one it was before the first row, with `PRAGMA integrity_check` ok.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "clients/common/client.h"
#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/terrain_record.h"
#include "drivers/maze/layout.h"
#include "idl/dds/participant.h"
#include "idl/dds/payload.h"
#include "idl/dds/qos.h"
#include "idl/dds/reply_routes.h"
#include "idl/dds/services.h"
#include "tests/support/dog_behaviours.h"
#include "tests/support/dog_steps.h"
#include "tests/support/dog_terrains.h"
#include "tests/support/maze_layouts.h"
#include "tests/support/server_process.h"

namespace trajlib {
namespace {

using client::Client;
using client::ClientOptions;
using testing::ServerProcess;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// What the server (or the CLI) answered: a status code and its message.
struct Answer {
  int32_t code = -1;
  std::string message;
};

Answer Of(const Status& s) { return {static_cast<int32_t>(s.code()), s.message()}; }
template <typename T>
Answer Of(const StatusOr<T>& s) {
  return Of(s.status());
}

/// The store file's bytes, hashed (FNV-1a, 64 bits): equal before and after means unchanged.
uint64_t FileChecksum(const std::string& path) {
  const std::string bytes = testing::Slurp(path);
  uint64_t h = 1469598103934665603ull;
  for (const char c : bytes) h = (h ^ static_cast<uint8_t>(c)) * 1099511628211ull;
  return h ^ bytes.size();
}

/// `PRAGMA integrity_check` of the store, read-only ("ok" when sound).
std::string IntegrityCheck(const std::string& path) {
  sqlite3* db = nullptr;
  std::string result = "cannot open";
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* stmt = nullptr;
    if (sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &stmt, nullptr) == SQLITE_OK &&
        sqlite3_step(stmt) == SQLITE_ROW) {
      result = reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0));
    }
    sqlite3_finalize(stmt);
  }
  sqlite3_close(db);
  return result;
}

/// Raw endpoints of service S: writes a request with the client_id and request_id the caller
/// chooses, and takes the reply to exactly that pair. Its reply reader is in the default
/// partition and in the reply partition of every client id it has sent under, so it receives
/// a reply whichever writer the server answers through.
template <typename S>
class Raw {
 public:
  using Request = typename S::Request;
  using Reply = typename S::Reply;

  explicit Raw(dds_entity_t participant) : participant_(participant) {}
  ~Raw() { Close(); }
  Raw(const Raw&) = delete;
  Raw& operator=(const Raw&) = delete;

  /// Sends `*request` as (client, request_id) and waits up to 10 s for its reply into `*reply`.
  Answer Send(Request* request, uint64_t client, uint64_t request_id, Reply* reply) {
    if (!Open(client)) return {-1, "cannot create raw DDS endpoints"};
    request->client_id = client;
    request->request_id = request_id;
    if (dds_write(writer_, request) != 0) return {-1, "dds_write failed"};
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (std::chrono::steady_clock::now() < deadline) {
      void* buffers[1] = {reply};
      dds_sample_info_t info;
      if (dds_take(reader_, buffers, &info, 1, 1) == 1 && info.valid_data &&
          reply->client_id == client && reply->request_id == request_id) {
        return {reply->status, reply->error};
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return {-1, "no reply within 10 s"};
  }

 private:
  // (Re)creates the endpoints when `client`'s reply partition is not among the reader's yet,
  // and waits until a server has matched both.
  bool Open(uint64_t client) {
    if (writer_ > 0 && client == client_) return true;
    Close();
    client_ = client;
    dds::QosPtr qos = dds::RequestReplyQos();
    const dds_entity_t req_topic = dds_create_topic(participant_, S::RequestDescriptor(),
                                                    S::kRequestTopic, qos.get(), nullptr);
    const dds_entity_t rep_topic =
        dds_create_topic(participant_, S::ReplyDescriptor(), S::kReplyTopic, qos.get(), nullptr);
    if (req_topic < 0 || rep_topic < 0) return false;
    writer_ = dds_create_writer(participant_, req_topic, qos.get(), nullptr);
    dds::QosPtr sub_qos(dds_create_qos());
    const std::string partition = dds::ReplyPartition(client);
    const char* partitions[2] = {"", partition.c_str()};
    dds_qset_partition(sub_qos.get(), 2, partitions);
    subscriber_ = dds_create_subscriber(participant_, sub_qos.get(), nullptr);
    reader_ = dds_create_reader(subscriber_, rep_topic, qos.get(), nullptr);
    if (writer_ < 0 || reader_ < 0) return false;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (std::chrono::steady_clock::now() < deadline) {
      dds_publication_matched_status_t pub{};
      dds_subscription_matched_status_t sub{};
      dds_get_publication_matched_status(writer_, &pub);
      dds_get_subscription_matched_status(reader_, &sub);
      // The server's shared reply writer and, once it has seen this reader, its route.
      if (pub.current_count > 0 && sub.current_count > 0 &&
          (dds::HasOwnReplyRoute(reader_, client) ||
           std::chrono::steady_clock::now() + std::chrono::milliseconds(9500) > deadline)) {
        return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }
  void Close() {
    if (reader_ > 0) dds_delete(reader_);
    if (subscriber_ > 0) dds_delete(subscriber_);
    if (writer_ > 0) dds_delete(writer_);
    reader_ = subscriber_ = writer_ = 0;
  }

  dds_entity_t participant_;
  uint64_t client_ = 0;
  dds_entity_t writer_ = 0;
  dds_entity_t subscriber_ = 0;
  dds_entity_t reader_ = 0;
};

/// A maze trajectory of `n` pairs in the middle of the one-wall board.
records::Trajectory MazeTrajectory(int n, double x = 0.1) {
  records::Trajectory t;
  t.set_state_dim(4);
  t.set_action_dim(2);
  t.set_origin(records::ORIGIN_DEMONSTRATION);
  for (int i = 0; i < n; ++i) {
    for (double v : {x + 0.01 * i, 0.1, 0.05, 0.0}) t.add_states(v);
    for (double v : {0.002, 0.0}) t.add_actions(v);
  }
  return t;
}

/// The seeded maze library: the one-wall board as its environment, two trajectories.
records::LibraryFile MazeLibrary(const std::string& name) {
  records::LibraryFile file;
  records::Library* lib = file.mutable_library();
  lib->set_name(name);
  lib->set_robot(records::ROBOT_MAZE);
  lib->set_environment_id("one-wall");
  lib->set_environment(maze::LayoutToJson(testing::OneWallBoard()));
  *file.add_trajectories() = MazeTrajectory(5, 0.05);
  *file.add_trajectories() = MazeTrajectory(5, 0.1);
  return file;
}

/// A one-row-per-line text file in `dir`.
std::string WriteFile(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

/// One bad request: which service, what is wrong with it, how it is sent, and what the answer
/// must be (the status code and a substring of the message).
struct Row {
  std::string service;
  std::string wrong;
  std::function<Answer()> send;
  StatusCode code;
  std::string message;
};

// The raw client ids: one for the seeded mutation whose request id is replayed, one for
// requests that need an id no typed client holds.
constexpr uint64_t kSeedClient = 0x5eed5eed5eed5eedull;
constexpr uint64_t kSeedRequest = 1000;
constexpr uint64_t kRawClient = 0x0bad0bad0bad0badull;

class HostileInputTest : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::UseLoopbackProfile();
    domain_ = testing::PrivateDomainId();
    store_ = dir_.path() + "/store.db";
    log_ = dir_.path() + "/server.log";
  }
  void TearDown() override {
    raw_participant_.Reset();
    client_.reset();
    if (server_ != nullptr && server_->running()) server_->Stop(SIGKILL);
    if (HasFailure()) std::printf("---- server log ----\n%s\n", testing::Slurp(log_).c_str());
  }
  void StartServer() {
    server_ = std::make_unique<ServerProcess>(store_, domain_, log_);
    ASSERT_TRUE(server_->Start());
    ClientOptions opts;
    opts.domain = domain_;
    opts.call_timeout = std::chrono::seconds(10);
    auto c = Client::Connect(opts);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    client_ = std::move(c).value();
    auto p = dds::CreateParticipant(domain_);
    ASSERT_TRUE(p.ok()) << p.status().ToString();
    raw_participant_ = std::move(p).value();
  }
  void StopServer() {
    raw_participant_.Reset();
    client_.reset();
    ASSERT_EQ(server_->Stop(SIGTERM), 0);
  }
  dds_entity_t raw() const { return raw_participant_.get(); }

  // Libraries (maze, dog steps, dog behaviours), a terrain, and one mutation sent raw as
  // (kSeedClient, kSeedRequest) whose request id the table replays.
  void Seed() {
    ASSERT_TRUE(client_->ImportLibrary(MazeLibrary("maze"), false).ok());
    rocks_ = testing::RocksCourse(3);
    ASSERT_TRUE(client_->ImportTerrain(dog::TerrainToRecord(rocks_, "rocks", "test"), false).ok());
    const dog::Heightmap flat(-0.5, -0.5, 0.01, 201, 101);
    ASSERT_TRUE(client_->ImportTerrain(dog::TerrainToRecord(flat, "flat", "test"), false).ok());
    records::LibraryFile steps = testing::EmptyStepLibrary("steps");
    steps.mutable_library()->set_environment_id("rocks");
    testing::AddCrawlPlan(&steps, rocks_, 0.3, 0.0, 8);
    auto sv = client_->ImportLibrary(steps, false);
    ASSERT_TRUE(sv.ok()) << sv.status().ToString();
    records::LibraryFile demos = testing::EmptyBehaviourLibrary("demos", "rocks");
    {
      const dog::Recording r = testing::CrawlRecording(0.5, 0.0, 0.0, 0.0, 2);
      const dog::Segmentation seg = dog::Segment(r, "crawl.csv").value();
      *demos.add_trajectories() = dog::BehaviourTrajectory(seg.steps, "synthetic", "crawl");
      demo_step_ = dog::BehaviourTrajectory({seg.steps[0]}, "one step", "crawl");
    }
    auto dv = client_->ImportLibrary(demos, false);
    ASSERT_TRUE(dv.ok()) << dv.status().ToString();

    Raw<dds::TrajectoriesService> add(raw());
    dds::Sample<trajlib_AddTrajectoriesRequest> req(&trajlib_AddTrajectoriesRequest_desc);
    dds::Sample<trajlib_AddTrajectoriesReply> rep(&trajlib_AddTrajectoriesReply_desc);
    dds::CopyString(req->library, "maze");
    records::TrajectoryList list;
    *list.add_trajectories() = MazeTrajectory(3, 0.2);
    ASSERT_TRUE(dds::SetPayload(list, &req->trajectories).ok());
    const Answer a = add.Send(req.get(), kSeedClient, kSeedRequest, rep.get());
    ASSERT_EQ(a.code, 0) << a.message;
    ASSERT_EQ(rep->ids._length, 1u);
    seed_trajectory_ = rep->ids._buffer[0];
    seed_version_ = rep->version;
  }

  Answer Cli(const std::string& args) {
    const testing::ProgramRun r = testing::RunProgram(
        dir_.path(), "trajlib", "--json --domain " + std::to_string(domain_) + " " + args);
    if (r.code == 0) return {0, r.out};
    try {
      const nlohmann::json doc = nlohmann::json::parse(r.out);
      const std::string code = doc.at("error").at("code");
      for (int c = 0; c <= static_cast<int>(StatusCode::kCancelled); ++c) {
        if (code == StatusCodeName(static_cast<StatusCode>(c))) {
          return {c, doc.at("error").at("message")};
        }
      }
      return {-1, "unknown code " + code};
    } catch (const std::exception& e) {
      return {-1, std::string("no JSON error (") + e.what() + "): " + r.out + r.err};
    }
  }

  // A good policy query is still answered as before.
  void ExpectServing(const std::string& after) {
    const std::vector<double> s = {0.1, 0.1, 0.05, 0};
    auto r = client_->Query("maze", s);
    ASSERT_TRUE(r.ok()) << "after " << after << ": " << r.status().ToString();
    ASSERT_EQ(r->action.size(), 2u) << after;
    EXPECT_EQ(r->segment, good_segment_) << after;
  }

  testing::TempDir dir_;
  uint32_t domain_ = 0;
  std::string store_;
  std::string log_;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<Client> client_;
  dds::Entity raw_participant_;
  dog::Heightmap rocks_;
  records::Trajectory demo_step_;  // one demonstrated step, well formed
  uint64_t seed_trajectory_ = 0;
  uint64_t seed_version_ = 0;
  uint64_t good_segment_ = 0;
};

TEST_F(HostileInputTest, EveryBadRequestIsAnsweredAsDocumentedAndTheStoreStaysUnchanged) {
  ASSERT_NO_FATAL_FAILURE(StartServer());
  ASSERT_NO_FATAL_FAILURE(Seed());
  ASSERT_NO_FATAL_FAILURE(StopServer());
  const uint64_t before = FileChecksum(store_);
  ASSERT_EQ(IntegrityCheck(store_), "ok");
  ASSERT_NO_FATAL_FAILURE(StartServer());
  {
    const std::vector<double> s = {0.1, 0.1, 0.05, 0};
    auto r = client_->Query("maze", s);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    good_segment_ = r->segment;
  }

  const std::string dir = dir_.path();
  const std::string long_name(65, 'a');
  const std::string maze_csv = WriteFile(dir, "good.csv",
                                         "trajectory,x,y,dx,dy,fx,fy\n"
                                         "r,0.02,0.02,0.1,0,0.0035,0\n"
                                         "r,0.03,0.02,0.1,0,0.0035,0\n");
  const std::vector<double> maze_state = {0.1, 0.1, 0.05, 0};
  const uint64_t real_segment = (1ull << 32) | 0;
  records::Recording recording =
      dog::RecordingToRecord(testing::CrawlRecording(0.5, 0.0, 0.0, 0.0, 2), "crawl.csv");
  dds::Sample<trajlib_LibraryRequest> lreq(&trajlib_LibraryRequest_desc);
  dds::Sample<trajlib_LibraryReply> lrep(&trajlib_LibraryReply_desc);
  dds::Sample<trajlib_PolicyRequest> preq(&trajlib_PolicyRequest_desc);
  dds::Sample<trajlib_PolicyReply> prep(&trajlib_PolicyReply_desc);
  dds::Sample<trajlib_AddTrajectoriesRequest> treq(&trajlib_AddTrajectoriesRequest_desc);
  dds::Sample<trajlib_AddTrajectoriesReply> trep(&trajlib_AddTrajectoriesReply_desc);
  dds::Sample<trajlib_TerrainRequest> terreq(&trajlib_TerrainRequest_desc);
  dds::Sample<trajlib_TerrainReply> terrep(&trajlib_TerrainReply_desc);
  dds::Sample<trajlib_FeedbackRequest> freq(&trajlib_FeedbackRequest_desc);
  dds::Sample<trajlib_FeedbackReply> frep(&trajlib_FeedbackReply_desc);
  Raw<dds::LibraryService> raw_library(raw());
  Raw<dds::PolicyService> raw_policy(raw());
  Raw<dds::TrajectoriesService> raw_trajectories(raw());
  Raw<dds::TerrainService> raw_terrain(raw());
  Raw<dds::FeedbackService> raw_feedback(raw());
  uint64_t raw_request = 1;

  // A library request sent raw with `payload` as its bytes.
  auto library_raw = [&](int32_t op, const std::string& name, const std::string& payload) {
    lreq->op = op;
    lreq->replace = false;
    dds::CopyString(lreq->name, name);
    dds::CopyString(lreq->environment_id, "rocks");
    dds::AssignSequence(lreq->payload, reinterpret_cast<const uint8_t*>(payload.data()),
                        payload.size());
    return raw_library.Send(lreq.get(), kRawClient, ++raw_request, lrep.get());
  };
  auto terrain_raw = [&](int32_t op, const std::string& name, const std::string& payload) {
    terreq->op = op;
    terreq->replace = false;
    dds::CopyString(terreq->name, name);
    dds::AssignSequence(terreq->payload, reinterpret_cast<const uint8_t*>(payload.data()),
                        payload.size());
    return raw_terrain.Send(terreq.get(), kRawClient, ++raw_request, terrep.get());
  };
  auto policy_raw = [&](const std::string& name, std::vector<double> state) {
    dds::CopyString(preq->library, name);
    dds::AssignSequence(preq->state, state.data(), state.size());
    return raw_policy.Send(preq.get(), kRawClient, ++raw_request, prep.get());
  };
  auto trajectories_raw = [&](uint64_t client, uint64_t request, const std::string& library,
                              const std::string& payload) {
    dds::CopyString(treq->library, library);
    dds::AssignSequence(treq->trajectories, reinterpret_cast<const uint8_t*>(payload.data()),
                        payload.size());
    return raw_trajectories.Send(treq.get(), client, request, trep.get());
  };
  auto list_of = [](const records::Trajectory& t) {
    records::TrajectoryList list;
    *list.add_trajectories() = t;
    return list.SerializeAsString();
  };
  auto maze_with = [&](auto change) {
    records::LibraryFile f = MazeLibrary("maze2");
    change(&f);
    return client_->ImportLibrary(f, false);
  };
  auto terrain_with = [&](auto change) {
    records::Terrain t = dog::TerrainToRecord(rocks_, "rocks2", "test");
    change(&t);
    return client_->ImportTerrain(t, false);
  };
  auto demo_with = [&](auto change) {
    records::Recording r = recording;
    change(&r);
    return client_->AddDemonstration("demos", "rocks", r, false);
  };
  const std::string good_library = MazeLibrary("maze2").SerializeAsString();
  const std::string good_terrain = dog::TerrainToRecord(rocks_, "rocks2", "t").SerializeAsString();

  const std::vector<Row> rows = {
      // ---- policy ----
      {"policy", "NaN in the state",
       [&] {
         return Of(client_->Query("maze", {{kNaN, 0, 0, 0}}));
       },
       StatusCode::kInvalidArgument, "NaN"},
      {"policy", "Inf in the state",
       [&] {
         return Of(client_->Query("maze", {{0, 0, 0, kInf}}));
       },
       StatusCode::kInvalidArgument, "inf"},
      {"policy", "3 numbers for a maze library",
       [&] {
         return Of(client_->Query("maze", {{0.1, 0.1, 0}}));
       },
       StatusCode::kInvalidArgument, "4"},
      {"policy", "4 numbers for a dog library",
       [&] { return Of(client_->Query("steps", maze_state)); }, StatusCode::kInvalidArgument, "12"},
      {"policy", "an empty state", [&] { return policy_raw("maze", {}); },
       StatusCode::kInvalidArgument, "state has 0 numbers"},
      {"policy", "a state too large for the metric",
       [&] {
         return Of(client_->Query("maze", {{1e306, 0, 0, 0}}));
       },
       StatusCode::kInvalidArgument, "overflows"},
      {"policy", "an unknown library", [&] { return Of(client_->Query("nosuch", maze_state)); },
       StatusCode::kNotFound, "nosuch"},
      {"policy", "a name with a control character",
       [&] { return Of(client_->Query("ma\x01ze", maze_state)); }, StatusCode::kInvalidArgument,
       "name"},
      {"policy", "a name starting with a dot",
       [&] { return Of(client_->Query(".maze", maze_state)); }, StatusCode::kInvalidArgument,
       "name"},
      {"policy", "an empty name", [&] { return policy_raw("", maze_state); },
       StatusCode::kInvalidArgument, "name"},
      {"policy", "an over-long name (65 bytes)",
       [&] { return Of(client_->Query(long_name, maze_state)); }, StatusCode::kInvalidArgument,
       "65"},
      // ---- status ----
      {"status", "a request with a client_id of another client (answered to that client)",
       [&] {
         Raw<dds::StatusService> st(raw());
         dds::Sample<trajlib_StatusRequest> q(&trajlib_StatusRequest_desc);
         dds::Sample<trajlib_StatusReply> a(&trajlib_StatusReply_desc);
         return st.Send(q.get(), client_->client_id(), 1, a.get());
       },
       StatusCode::kOk, ""},
      // ---- library ----
      {"library", "an unknown op", [&] { return library_raw(99, "maze", ""); },
       StatusCode::kInvalidArgument, "op"},
      {"library", "corrupt protobuf as an import",
       [&] { return library_raw(5, "maze", "\xff\xff\xff\xff\x0f\x01"); },
       StatusCode::kInvalidArgument, "records.LibraryFile"},
      {"library", "a truncated import (the file cut in its library record)",
       [&] { return library_raw(5, "maze2", good_library.substr(0, good_library.size() / 3)); },
       StatusCode::kInvalidArgument, "records.LibraryFile"},
      {"library", "an import with an empty payload", [&] { return library_raw(5, "maze2", ""); },
       StatusCode::kInvalidArgument, "no library record"},
      {"library", "create with an unknown robot",
       [&] {
         records::Library l;
         l.set_name("r7");
         l.set_robot(static_cast<records::Robot>(7));
         return Of(client_->CreateLibrary(l));
       },
       StatusCode::kInvalidArgument, "robot"},
      {"library", "create with a name holding a newline",
       [&] {
         records::Library l;
         l.set_name("bad\nname");
         l.set_robot(records::ROBOT_MAZE);
         return Of(client_->CreateLibrary(l));
       },
       StatusCode::kInvalidArgument, "name"},
      {"library", "create with a description that is not UTF-8 (Latin-1)",
       [&] {
         records::Library l;
         l.set_name("latin1");
         l.set_robot(records::ROBOT_MAZE);
         l.set_description("Gel\xe4nde");
         return Of(client_->CreateLibrary(l));
       },
       StatusCode::kInvalidArgument, "description is not UTF-8"},
      {"library", "create with a NaN metric weight",
       [&] {
         records::Library l;
         l.set_name("w");
         l.set_robot(records::ROBOT_MAZE);
         for (double w : {1.0, kNaN, 1.0, 1.0}) l.mutable_metric()->add_weights(w);
         return Of(client_->CreateLibrary(l));
       },
       StatusCode::kInvalidArgument, "weight"},
      {"library", "create with 3 metric weights for a 4-number state",
       [&] {
         records::Library l;
         l.set_name("w");
         l.set_robot(records::ROBOT_MAZE);
         for (double w : {1.0, 1.0, 1.0}) l.mutable_metric()->add_weights(w);
         return Of(client_->CreateLibrary(l));
       },
       StatusCode::kInvalidArgument, "weights"},
      {"library", "create with a metric group_size not dividing the state (3 of 4)",
       [&] {
         records::Library l;
         l.set_name("g");
         l.set_robot(records::ROBOT_MAZE);
         for (double w : {1.0, 1.0, 1.0, 1.0}) l.mutable_metric()->add_weights(w);
         l.mutable_metric()->set_group_size(3);
         return Of(client_->CreateLibrary(l));
       },
       StatusCode::kInvalidArgument, "group size 3"},
      {"library", "create over an existing library",
       [&] {
         records::Library l;
         l.set_name("maze");
         l.set_robot(records::ROBOT_MAZE);
         return Of(client_->CreateLibrary(l));
       },
       StatusCode::kAlreadyExists, "maze"},
      {"library", "import with maze layout JSON that does not parse",
       [&] {
         return Of(maze_with([](records::LibraryFile* f) {
           f->mutable_library()->set_environment("{\"width\": 0.3, \"walls\": [");
         }));
       },
       StatusCode::kInvalidArgument, "layout"},
      {"library", "import with a maze layout of negative width",
       [&] {
         maze::Layout l = testing::OneWallBoard();
         l.width = -1;
         return Of(maze_with([&](records::LibraryFile* f) {
           f->mutable_library()->set_environment(maze::LayoutToJson(l));
         }));
       },
       StatusCode::kInvalidArgument, "width"},
      {"library", "import with a trajectory holding Inf",
       [&] {
         return Of(maze_with(
             [](records::LibraryFile* f) { f->mutable_trajectories(0)->set_states(2, kInf); }));
       },
       StatusCode::kInvalidArgument, "states[2] is inf"},
      {"library", "import with a trajectory of the wrong dimension",
       [&] {
         return Of(maze_with(
             [](records::LibraryFile* f) { f->mutable_trajectories(1)->set_state_dim(3); }));
       },
       StatusCode::kInvalidArgument, "state_dim"},
      {"library", "import with an over-long description (300 bytes)",
       [&] {
         return Of(maze_with([](records::LibraryFile* f) {
           f->mutable_library()->set_description(std::string(300, 'd'));
         }));
       },
       StatusCode::kInvalidArgument, "description"},
      {"library", "import with an over-long kind (40 bytes)",
       [&] {
         return Of(maze_with([](records::LibraryFile* f) {
           f->mutable_library()->set_kind(std::string(40, 'k'));
         }));
       },
       StatusCode::kInvalidArgument, "kind"},
      {"library", "import with an oversize environment (1 MiB + 1)",
       [&] {
         return Of(maze_with([](records::LibraryFile* f) {
           f->mutable_library()->set_environment(std::string((1 << 20) + 1, ' '));
         }));
       },
       StatusCode::kInvalidArgument, "environment"},
      {"library", "import with a negative discount",
       [&] {
         return Of(maze_with([](records::LibraryFile* f) {
           records::Trajectory* t = f->mutable_trajectories(0);
           for (int i = 0; i < 5; ++i) t->add_discounts(i == 2 ? -0.5 : 0.0);
         }));
       },
       StatusCode::kInvalidArgument, "discount"},
      {"library", "import with a NaN penalty",
       [&] {
         return Of(maze_with([](records::LibraryFile* f) {
           records::Trajectory* t = f->mutable_trajectories(1);
           for (int i = 0; i < 5; ++i) t->add_penalties(i == 4 ? kNaN : 0.0);
         }));
       },
       StatusCode::kInvalidArgument, "penalt"},
      {"library", "import with an over-long label (200 bytes)",
       [&] {
         return Of(maze_with([](records::LibraryFile* f) {
           f->mutable_trajectories(0)->set_label(std::string(200, 'l'));
         }));
       },
       StatusCode::kInvalidArgument, "label"},
      {"library", "import with an over-long note (2 KiB)",
       [&] {
         return Of(maze_with([](records::LibraryFile* f) {
           f->mutable_trajectories(0)->set_note(std::string(2048, 'n'));
         }));
       },
       StatusCode::kInvalidArgument, "note"},
      {"library", "import cut short between trajectories (file_trajectories says 3)",
       [&] {
         return Of(maze_with(
             [](records::LibraryFile* f) { f->mutable_library()->set_file_trajectories(3); }));
       },
       StatusCode::kInvalidArgument, "3"},
      {"library", "import of a behaviour library whose steps are missing",
       [&] {
         records::LibraryFile f = testing::EmptyBehaviourLibrary("demos2", "rocks");
         records::Trajectory t = MazeTrajectory(2);
         t.set_state_dim(12);
         t.set_action_dim(4);
         t.clear_states();
         t.clear_actions();
         for (int i = 0; i < 24; ++i) t.add_states(0.1);
         for (double v : {-1.0, 0.0, 70.0, 1.0, -1.0, 1.0, 70.0, 2.0}) t.add_actions(v);
         *f.add_trajectories() = t;
         return Of(client_->ImportLibrary(f, false));
       },
       StatusCode::kInvalidArgument, "leg"},
      {"library", "import of a dog step library whose step moves leg 9",
       [&] {
         records::LibraryFile f = testing::EmptyStepLibrary("steps2");
         f.mutable_library()->set_environment_id("rocks");
         testing::AddCrawlPlan(&f, rocks_, 0.3, 0.0, 4);
         f.mutable_trajectories(0)->set_actions(4, 9);
         return Of(client_->ImportLibrary(f, false));
       },
       StatusCode::kInvalidArgument, "leg"},
      {"library", "import of a maze file as a dog library (raw robot field)",
       [&] {
         lreq->robot = trajlib_RobotDog;
         const Answer a = library_raw(5, "maze2", good_library);
         lreq->robot = 0;
         return a;
       },
       StatusCode::kInvalidArgument, "another robot"},
      {"library", "import over an existing library without replace",
       [&] {
         return Of(
             maze_with([](records::LibraryFile* f) { f->mutable_library()->set_name("maze"); }));
       },
       StatusCode::kAlreadyExists, "maze"},
      {"library", "delete of an unknown library",
       [&] { return Of(client_->DeleteLibrary("nosuch")); }, StatusCode::kNotFound, "nosuch"},
      {"library", "get of a name with a control character",
       [&] { return Of(client_->GetLibrary("ma\tze")); }, StatusCode::kInvalidArgument, "name"},
      // ---- library: demonstrations ----
      {"library", "a demonstration of corrupt protobuf",
       [&] { return library_raw(8, "demos", "\x0a\xff\xff\xff\xff\xff\x01"); },
       StatusCode::kInvalidArgument, "records.Recording"},
      {"library", "a demonstration with NaN joint angles",
       [&] {
         return Of(demo_with(
             [](records::Recording* r) { r->mutable_rows()->set_joint_angles(5, kNaN); }));
       },
       StatusCode::kInvalidArgument, "nan is not finite"},
      {"library", "a demonstration whose rows are cut short (columns of unequal length)",
       [&] {
         return Of(demo_with(
             [](records::Recording* r) { r->mutable_rows()->mutable_t()->RemoveLast(); }));
       },
       StatusCode::kInvalidArgument, "columns disagree"},
      {"library", "a demonstration on a terrain not in the store",
       [&] { return Of(client_->AddDemonstration("demos", "nosuch", recording, false)); },
       StatusCode::kFailedPrecondition, "nosuch"},
      {"library", "a demonstration into a maze library",
       [&] { return Of(client_->AddDemonstration("maze", "flat", recording, false)); },
       StatusCode::kFailedPrecondition, "maze"},
      {"library", "a demonstration into a behaviour library of another terrain",
       [&] { return Of(client_->AddDemonstration("demos", "flat", recording, false)); },
       StatusCode::kFailedPrecondition, "rocks"},
      {"library", "a demonstration whose feet are not on the terrain",
       [&] { return Of(client_->AddDemonstration("demos", "rocks", recording, false)); },
       StatusCode::kInvalidArgument, "below the terrain"},
      {"library", "a demonstration with a zero quaternion",
       [&] {
         return Of(demo_with([](records::Recording* r) {
           for (int k = 3; k < 7; ++k) r->mutable_rows()->set_trunk_poses(7 * 4 + k, 0);
         }));
       },
       StatusCode::kInvalidArgument, "row 4"},
      {"library", "a demonstration with an over-long note (2 KiB)",
       [&] {
         return Of(demo_with([](records::Recording* r) { r->set_note(std::string(2048, 'n')); }));
       },
       StatusCode::kInvalidArgument, "note"},
      {"library", "a demonstration of one row (into a library it would create)",
       [&] {
         records::Recording r = recording;
         records::RecordingRows* rows = r.mutable_rows();
         rows->mutable_t()->Truncate(1);
         rows->mutable_trunk_poses()->Truncate(7);
         rows->mutable_joint_angles()->Truncate(12);
         rows->mutable_contacts()->Truncate(4);
         return Of(client_->AddDemonstration("new-demos", "flat", r, false));
       },
       StatusCode::kInvalidArgument, "touchdown"},
      // ---- trajectories ----
      {"trajectories", "corrupt protobuf",
       [&] {
         return trajectories_raw(kRawClient, ++raw_request, "maze", "\x0a\x80\x80\x80\x80\x80");
       },
       StatusCode::kInvalidArgument, "records.TrajectoryList"},
      {"trajectories", "NaN in a state",
       [&] {
         records::Trajectory t = MazeTrajectory(2);
         t.set_states(1, kNaN);
         return Of(client_->AddTrajectories("maze", {t}));
       },
       StatusCode::kInvalidArgument, "finite"},
      {"trajectories", "a dog trajectory into a maze library",
       [&] {
         records::Trajectory t;
         t.set_state_dim(12);
         t.set_action_dim(4);
         for (int i = 0; i < 12; ++i) t.add_states(0.1);
         for (int i = 0; i < 4; ++i) t.add_actions(0);
         return Of(client_->AddTrajectories("maze", {t}));
       },
       StatusCode::kInvalidArgument, "dimensions 12/4, library takes 4/2"},
      {"trajectories", "states holding half a segment",
       [&] {
         records::Trajectory t = MazeTrajectory(2);
         t.add_states(0.1);
         return Of(client_->AddTrajectories("maze", {t}));
       },
       StatusCode::kInvalidArgument, "whole segments"},
      {"trajectories", "a step moving leg 9 into a dog step library",
       [&] {
         records::LibraryFile f = testing::EmptyStepLibrary("x");
         testing::AddCrawlPlan(&f, rocks_, 0.5, 0.0, 2);
         f.mutable_trajectories(0)->set_actions(0, 9);
         return Of(client_->AddTrajectories("steps", {f.trajectories(0)}));
       },
       StatusCode::kInvalidArgument, "leg"},
      {"trajectories", "a malformed demonstrated step into a behaviour library",
       [&] {
         records::Trajectory t = demo_step_;
         t.mutable_behaviours(0)->clear_rows();
         return Of(client_->AddTrajectories("demos", {t}));
       },
       StatusCode::kInvalidArgument, "segment 0"},
      {"trajectories", "a demonstrated step whose state is not its step's into a behaviour library",
       [&] {
         records::Trajectory t = demo_step_;
         t.set_states(0, t.states(0) + 0.01);
         return Of(client_->AddTrajectories("demos", {t}));
       },
       StatusCode::kInvalidArgument, "start_feet"},
      {"trajectories", "demonstrated steps into a maze library",
       [&] {
         records::Trajectory t = MazeTrajectory(1);
         *t.add_behaviours() = demo_step_.behaviours(0);
         return Of(client_->AddTrajectories("maze", {t}));
       },
       StatusCode::kInvalidArgument, "only dog libraries"},
      {"trajectories", "no trajectories",
       [&] { return trajectories_raw(kRawClient, ++raw_request, "maze", ""); },
       StatusCode::kInvalidArgument, "no trajectories"},
      {"trajectories", "an unknown library",
       [&] { return Of(client_->AddTrajectories("nosuch", {MazeTrajectory(2)})); },
       StatusCode::kNotFound, "nosuch"},
      {"trajectories", "a refused request, then its request_id replayed with good content",
       [&] {
         const uint64_t id = ++raw_request;
         const Answer first =
             trajectories_raw(kRawClient, id, "nosuch", list_of(MazeTrajectory(2)));
         if (first.code != static_cast<int32_t>(StatusCode::kNotFound)) return first;
         return trajectories_raw(kRawClient, id, "maze", list_of(MazeTrajectory(2)));
       },
       StatusCode::kNotFound, "nosuch"},
      {"trajectories",
       "an applied request's request_id replayed with other content after a restart",
       [&] {
         const Answer a =
             trajectories_raw(kSeedClient, kSeedRequest, "demos", list_of(MazeTrajectory(7)));
         if (a.code == 0 && (trep->ids._length != 1 || trep->ids._buffer[0] != seed_trajectory_ ||
                             trep->version != seed_version_)) {
           return Answer{-1, "not the first answer"};
         }
         return a;
       },
       StatusCode::kOk, ""},
      {"trajectories", "a client_id of another client, with NaN",
       [&] {
         records::Trajectory t = MazeTrajectory(2);
         t.set_actions(0, kNaN);
         return trajectories_raw(client_->client_id(), ++raw_request, "maze", list_of(t));
       },
       StatusCode::kInvalidArgument, "actions[0] is NaN"},
      {"trajectories", "client_id 0 (no trajlib client sends it), with Inf",
       [&] {
         records::Trajectory t = MazeTrajectory(2);
         t.set_states(3, kInf);
         return trajectories_raw(0, ++raw_request, "maze", list_of(t));
       },
       StatusCode::kInvalidArgument, "state 0[3] is not finite"},
      {"trajectories", "oversize: 65537 trajectories in one request",
       [&] {
         records::TrajectoryList list;
         const records::Trajectory t = MazeTrajectory(1);
         for (int i = 0; i < 65537; ++i) *list.add_trajectories() = t;
         return trajectories_raw(kRawClient, ++raw_request, "maze", list.SerializeAsString());
       },
       StatusCode::kInvalidArgument, "65536"},
      // ---- feedback ----
      {"feedback", "NaN discount step",
       [&] {
         const uint64_t seg[] = {real_segment};
         return Of(client_->Feedback("maze", seg, client::Outcome::kFailure, kNaN));
       },
       StatusCode::kInvalidArgument, "discount_step"},
      {"feedback", "a negative discount step",
       [&] {
         const uint64_t seg[] = {real_segment};
         return Of(client_->Feedback("maze", seg, client::Outcome::kStall, -1));
       },
       StatusCode::kInvalidArgument, "discount_step"},
      {"feedback", "an unknown outcome",
       [&] {
         const uint64_t seg[] = {real_segment};
         return Of(client_->Feedback("maze", seg, static_cast<client::Outcome>(9)));
       },
       StatusCode::kInvalidArgument, "outcome"},
      {"feedback", "a segment that does not exist",
       [&] {
         const uint64_t seg[] = {(99ull << 32) | 3};
         return Of(client_->Feedback("maze", seg, client::Outcome::kFailure));
       },
       StatusCode::kNotFound, "no segment"},
      {"feedback", "observations that are not whole transitions",
       [&] {
         const uint64_t seg[] = {real_segment};
         const std::vector<double> obs(13, 0.1);
         return Of(client_->Feedback("maze", seg, client::Outcome::kFailure, obs));
       },
       StatusCode::kInvalidArgument, "observations"},
      {"feedback", "an observation holding Inf",
       [&] {
         const uint64_t seg[] = {real_segment};
         std::vector<double> obs(10, 0.1);
         obs[7] = -kInf;
         return Of(client_->Feedback("maze", seg, client::Outcome::kFailure, obs));
       },
       StatusCode::kInvalidArgument, "observations[7]"},
      {"feedback", "a repeated step from a NaN state",
       [&] {
         std::vector<double> s(12, 0.1);
         s[4] = kNaN;
         return Of(client_->PenalizeRepeated("steps", (1ull << 32) | 1, s));
       },
       StatusCode::kInvalidArgument, "state[4] is NaN"},
      {"feedback", "a repeated step naming two segments (raw)",
       [&] {
         dds::CopyString(freq->library, "steps");
         const uint64_t seg[] = {(1ull << 32) | 1, (1ull << 32) | 2};
         dds::AssignSequence(freq->segments, seg, 2);
         freq->outcome = trajlib_OutcomeRepeated;
         std::vector<double> s(12, 0.1);
         dds::AssignSequence(freq->state, s.data(), s.size());
         return raw_feedback.Send(freq.get(), kRawClient, ++raw_request, frep.get());
       },
       StatusCode::kInvalidArgument, "exactly one segment"},
      // ---- grow ----
      {"grow", "a NaN state",
       [&] {
         const std::vector<double> s = {0.1, kNaN, 0, 0};
         return Of(client_->Grow("maze", client::GrowMode::kFrom, s));
       },
       StatusCode::kInvalidArgument, "states[1]"},
      {"grow", "states that are not whole (5 numbers)",
       [&] {
         const std::vector<double> s = {0.1, 0.1, 0, 0, 0.1};
         return Of(client_->Grow("maze", client::GrowMode::kFrom, s));
       },
       StatusCode::kInvalidArgument, "5 numbers"},
      {"grow", "an unknown mode",
       [&] { return Of(client_->Grow("maze", static_cast<client::GrowMode>(5), maze_state)); },
       StatusCode::kInvalidArgument, "mode"},
      {"grow", "an Inf time limit",
       [&] { return Of(client_->Grow("maze", client::GrowMode::kFrom, maze_state, 0, 0, kInf)); },
       StatusCode::kInvalidArgument, "time_limit"},
      {"grow", "extra beyond its bound (1001)",
       [&] { return Of(client_->Grow("maze", client::GrowMode::kInitial, {}, 1001)); },
       StatusCode::kInvalidArgument, "extra"},
      {"grow", "a dog library",
       [&] { return Of(client_->Grow("steps", client::GrowMode::kInitial, {})); },
       StatusCode::kFailedPrecondition, "steps"},
      // ---- footstep ----
      {"footstep", "a NaN start",
       [&] {
         client::FootstepQuery q;
         q.start.assign(12, 0.3);
         q.start[2] = kNaN;
         q.goal_x = 1;
         return Of(client_->PlanFootsteps("steps", q));
       },
       StatusCode::kInvalidArgument, "start[2]"},
      {"footstep", "an Inf goal",
       [&] {
         client::FootstepQuery q;
         q.start.assign(12, 0.3);
         q.goal_x = kInf;
         return Of(client_->PlanFootsteps("steps", q));
       },
       StatusCode::kInvalidArgument, "goal_x"},
      {"footstep", "a start of 11 numbers",
       [&] {
         client::FootstepQuery q;
         q.start.assign(11, 0.3);
         return Of(client_->PlanFootsteps("steps", q));
       },
       StatusCode::kInvalidArgument, "12"},
      {"footstep", "a maze library",
       [&] {
         client::FootstepQuery q;
         q.start.assign(12, 0.3);
         return Of(client_->PlanFootsteps("maze", q));
       },
       StatusCode::kFailedPrecondition, "maze"},
      {"footstep", "a leg 7 to move first",
       [&] {
         client::FootstepQuery q;
         q.start.assign(12, 0.3);
         q.first_leg = 7;
         return Of(client_->PlanFootsteps("steps", q));
       },
       StatusCode::kInvalidArgument, "first_leg"},
      {"footstep", "a goal radius beyond its bound (11 m)",
       [&] {
         client::FootstepQuery q;
         q.start.assign(12, 0.3);
         q.goal_radius = 11;
         return Of(client_->PlanFootsteps("steps", q));
       },
       StatusCode::kInvalidArgument, "goal_radius"},
      {"footstep", "a NaN slope limit",
       [&] {
         client::FootstepQuery q;
         q.start.assign(12, 0.3);
         q.max_slope = kNaN;
         return Of(client_->PlanFootsteps("steps", q));
       },
       StatusCode::kInvalidArgument, "max_slope"},
      // ---- terrain ----
      {"terrain", "corrupt protobuf",
       [&] { return terrain_raw(1, "rocks2", "\x3a\xff\xff\xff\xff\x7f"); },
       StatusCode::kInvalidArgument, "records.Terrain"},
      {"terrain", "a truncated terrain",
       [&] { return terrain_raw(1, "rocks2", good_terrain.substr(0, good_terrain.size() / 2)); },
       StatusCode::kInvalidArgument, "records.Terrain"},
      {"terrain", "a NaN height",
       [&] { return Of(terrain_with([](records::Terrain* t) { t->set_heights(17, kNaN); })); },
       StatusCode::kInvalidArgument, "heights[17]"},
      {"terrain", "heights fewer than nx * ny",
       [&] {
         return Of(terrain_with([](records::Terrain* t) { t->mutable_heights()->RemoveLast(); }));
       },
       StatusCode::kInvalidArgument, "heights"},
      {"terrain", "an Inf resolution",
       [&] { return Of(terrain_with([](records::Terrain* t) { t->set_resolution(kInf); })); },
       StatusCode::kInvalidArgument, "resolution"},
      {"terrain", "a NaN origin",
       [&] { return Of(terrain_with([](records::Terrain* t) { t->set_y0(kNaN); })); },
       StatusCode::kInvalidArgument, "y0"},
      {"terrain", "nx * ny beyond the node limit",
       [&] {
         return Of(terrain_with([](records::Terrain* t) {
           t->set_nx(100000);
           t->set_ny(100000);
         }));
       },
       StatusCode::kInvalidArgument, "at most 16000000"},
      {"terrain", "an origin so far away that a 2 cm step does not move it",
       [&] { return Of(terrain_with([](records::Terrain* t) { t->set_x0(1e17); })); },
       StatusCode::kInvalidArgument, "x0 is 1e+17 m; must be within"},
      {"terrain", "a side longer than 20 m (1000 nodes at 1 m)",
       [&] {
         return Of(terrain_with([](records::Terrain* t) {
           t->set_resolution(1.0);
           t->set_nx(1000);
           t->mutable_heights()->Resize(static_cast<int>(t->nx() * t->ny()), 0.0f);
         }));
       },
       StatusCode::kInvalidArgument, "long along x; at most 20 m"},
      {"terrain", "a payload named other than the request",
       [&] { return terrain_raw(1, "other", good_terrain); }, StatusCode::kInvalidArgument,
       "rocks2"},
      {"terrain", "a name with a control character",
       [&] {
         return Of(terrain_with([](records::Terrain* t) {
           t->set_name(
               "ro\x7f"
               "cks");
         }));
       },
       StatusCode::kInvalidArgument, "name"},
      {"terrain", "import over an existing terrain without replace",
       [&] { return Of(terrain_with([](records::Terrain* t) { t->set_name("rocks"); })); },
       StatusCode::kAlreadyExists, "rocks"},
      {"terrain", "delete of a terrain a library names",
       [&] { return Of(client_->DeleteTerrain("rocks")); }, StatusCode::kFailedPrecondition,
       "rocks"},
      {"terrain", "an unknown op", [&] { return terrain_raw(42, "rocks", ""); },
       StatusCode::kInvalidArgument, "op"},
      // ---- transfer (a few rows: the service is being changed) ----
      {"transfer", "an unknown source library",
       [&] { return Of(client_->TransferLibraries({"nosuch"}, "rocks", "out", false)); },
       StatusCode::kNotFound, "nosuch"},
      {"transfer", "a search from a NaN start",
       [&] {
         client::SearchQuery q;
         q.start_x = kNaN;
         q.goal_x = 1;
         return Of(client_->SearchTransferred("demos", q, "path"));
       },
       StatusCode::kInvalidArgument, "start x is not finite"},
      {"transfer", "a search to a goal 1e12 m off its terrain",
       [&] {
         client::SearchQuery q;
         q.start_x = 0.7;
         q.goal_x = 1e12;
         return Of(client_->SearchTransferred("demos", q, "path"));
       },
       StatusCode::kInvalidArgument, "is off terrain"},
      // ---- files the CLI reads (refused before anything is sent) ----
      {"terrain (CLI)", "a PCD file of garbage",
       [&] {
         const std::string f = WriteFile(dir, "bad.pcd", "this is not a point cloud\n\x01\x02");
         return Cli("terrain import " + f + " --name pcd1");
       },
       StatusCode::kInvalidArgument, "bad.pcd"},
      {"terrain (CLI)", "a PLY file cut after its header",
       [&] {
         const std::string f = WriteFile(dir, "cut.ply",
                                         "ply\nformat ascii 1.0\nelement vertex 100\n"
                                         "property float x\nproperty float y\nproperty float z\n"
                                         "end_header\n0 0 0\n0.1 0 0\n");
         return Cli("terrain import " + f + " --name ply1");
       },
       StatusCode::kInvalidArgument, "cut.ply"},
      {"library (CLI)", "a maze layout JSON that does not parse",
       [&] {
         const std::string f = WriteFile(dir, "bad.json", "{\"width\": 0.3, \"height\": [}");
         return Cli("import " + maze_csv + " --name maze3 --robot maze --maze " + f);
       },
       StatusCode::kInvalidArgument, "bad.json"},
      {"library (CLI)", "a maze CSV with a NaN",
       [&] {
         const std::string f = WriteFile(dir, "nan.csv",
                                         "trajectory,x,y,dx,dy,fx,fy\n"
                                         "r,0.02,nan,0.1,0,0.0035,0\n");
         return Cli("add maze " + f);
       },
       StatusCode::kInvalidArgument, "line 2"},
      {"library (CLI)", "a demonstration CSV with a row that is not numbers",
       [&] {
         const std::string f = WriteFile(dir, "demo.csv", "t,x,y,z\n0,abc,0,0\n");
         return Cli("demo add " + f + " --terrain rocks --library demos");
       },
       StatusCode::kInvalidArgument, "demo.csv"},
  };

  ASSERT_GE(rows.size(), 40u);
  size_t documented = 0;
  for (const Row& row : rows) {
    const std::string what = row.service + ": " + row.wrong;
    const Answer a = row.send();
    std::printf("  %-14s %-66s -> %s: %s\n", row.service.c_str(), row.wrong.c_str(),
                std::string(StatusCodeName(static_cast<StatusCode>(a.code))).c_str(),
                a.message.substr(0, 160).c_str());
    EXPECT_EQ(a.code, static_cast<int32_t>(row.code))
        << what << ": answered " << a.code << " '" << a.message << "'";
    EXPECT_NE(a.message.find(row.message), std::string::npos)
        << what << ": message '" << a.message << "' lacks '" << row.message << "'";
    if (a.code == static_cast<int32_t>(row.code) &&
        a.message.find(row.message) != std::string::npos) {
      ++documented;
    }
    ASSERT_TRUE(server_->running()) << "the server died at " << what;
    ASSERT_NO_FATAL_FAILURE(ExpectServing(what));
  }
  std::printf("hostile input: %zu of %zu rows answered as documented\n", documented, rows.size());

  ASSERT_NO_FATAL_FAILURE(StopServer());
  EXPECT_EQ(FileChecksum(store_), before) << "the store file changed";
  EXPECT_EQ(IntegrityCheck(store_), "ok");
}

}  // namespace
}  // namespace trajlib
