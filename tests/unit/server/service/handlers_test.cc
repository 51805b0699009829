// Tests of the request handlers, called directly with wire samples on a real SQLite store.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <new>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "idl/dds/entity.h"
#include "idl/dds/payload.h"
#include "idl/segment_id.h"
#include "server/service/services.h"
#include "storage/sqlite_store.h"
#include "tests/support/server_process.h"

// Counts operator new calls of the current thread, to show the policy path allocates nothing.
// (GCC cannot see that the replaced new and delete below are a matching malloc/free pair.)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
namespace {
thread_local size_t g_allocations = 0;
}
void* operator new(size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }

namespace trajlib::service {
namespace {

using dds::Sample;

class HandlersTest : public ::testing::Test {
 protected:
  void SetUp() override { Open(); }
  void Open() {
    services_.reset();
    registry_ = std::make_unique<LibraryRegistry>();
    auto s = storage::OpenSqliteStore(dir_.path() + "/store.db");
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    store_ = std::move(s).value();
    services_ = std::make_unique<Services>(store_.get(), registry_.get(), HandlerOptions{});
    services_->LoadAll();
  }

  // Imports a maze library of `n` trajectories of 10 pairs along x through the handler.
  int32_t Import(const std::string& name, int n,
                 const records::PolicyTracking& tracking = records::PolicyTracking(),
                 storage::RequestKey key = {}) {
    records::LibraryFile file;
    file.mutable_library()->set_robot(records::ROBOT_MAZE);
    if (tracking.gains_size() > 0 || tracking.max_action() != 0) {
      *file.mutable_library()->mutable_tracking() = tracking;
    }
    for (int k = 0; k < n; ++k) {
      records::Trajectory* t = file.add_trajectories();
      t->set_state_dim(4);
      t->set_action_dim(2);
      for (int i = 0; i < 10; ++i) {
        for (double v : {0.01 * i, 0.01 * k, 0.0, 0.0}) t->add_states(v);
        for (double v : {0.001 * i, 0.001 * k}) t->add_actions(v);
      }
    }
    const std::string bytes = file.SerializeAsString();
    Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
    Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
    req->client_id = key.client;
    req->request_id = key.request;
    req->op = trajlib_LibraryImport;
    dds::CopyString(req->name, name);
    req->robot = trajlib_RobotMaze;
    dds::AssignSequence(req->payload, reinterpret_cast<const uint8_t*>(bytes.data()),
                        static_cast<uint32_t>(bytes.size()));
    services_->library().Handle(*req, rep.get());
    return rep->status;
  }

  // Operator-new calls of 1,000 policy queries on `lib` from `state` with its x swept, after
  // one query that warms the reply (its action buffer is sized once). *rep: the last reply.
  // Each query is handled as the served endpoint handles it: counted in the metrics, its
  // service time recorded (Services::HandlePolicy).
  size_t QueryAllocations(const std::string& lib, const std::vector<double>& state,
                          Sample<trajlib_PolicyReply>* rep) {
    Sample<trajlib_PolicyRequest> req(&trajlib_PolicyRequest_desc);
    dds::CopyString(req->library, lib);
    dds::AssignSequence(req->state, state.data(), static_cast<uint32_t>(state.size()));
    services_->HandlePolicy(*req, rep->get());
    EXPECT_EQ((*rep)->status, trajlib_StatusOk) << (*rep)->error;
    const size_t before = g_allocations;
    for (int i = 0; i < 1000; ++i) {
      req->state._buffer[0] = 0.0001 * i;
      services_->HandlePolicy(*req, rep->get());
    }
    return g_allocations - before;
  }

  trajlib::testing::TempDir dir_;
  std::unique_ptr<storage::Store> store_;
  std::unique_ptr<LibraryRegistry> registry_;
  std::unique_ptr<Services> services_;
};

TEST_F(HandlersTest, PolicyQueryAllocatesNothing) {
  ASSERT_EQ(Import("lib", 20), trajlib_StatusOk);
  Sample<trajlib_PolicyReply> rep(&trajlib_PolicyReply_desc);
  EXPECT_EQ(QueryAllocations("lib", {0.051, 0.07, 0.0, 0.0}, &rep), 0u);
  EXPECT_EQ(rep->status, trajlib_StatusOk);
  EXPECT_EQ(rep->action._length, 2u);
  EXPECT_EQ(SegmentTrajectory(rep->segment), 8u);  // y = 0.07 is trajectory k = 7, id 8
  EXPECT_EQ(services_->policy().policy_queries(), 1001u);
  // With the metrics on (the default): every query counted and timed.
  ASSERT_TRUE(services_->metrics().enabled());
  const records::ServerMetrics m = services_->metrics().Snapshot(Metrics::NowNs());
  EXPECT_EQ(m.requests().at("policy"), 1001u);
  EXPECT_TRUE(m.errors().empty());
  EXPECT_EQ(m.policy_latency().count(), 1001u);
  EXPECT_GT(m.policy_latency().max_s(), 0);
}

TEST_F(HandlersTest, StatusReportsRequestsErrorsStoreAndLibrariesNotServed) {
  ASSERT_EQ(Import("lib", 2), trajlib_StatusOk);
  ASSERT_EQ(Import("other", 2), trajlib_StatusOk);
  Sample<trajlib_PolicyRequest> req(&trajlib_PolicyRequest_desc);
  Sample<trajlib_PolicyReply> rep(&trajlib_PolicyReply_desc);
  dds::CopyString(req->library, "nosuch");
  const double state[4] = {0, 0, 0, 0};
  dds::AssignSequence(req->state, state, 4);
  services_->HandlePolicy(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusNotFound);
  // "other" is stored but not in memory: one never loaded, one that failed to load.
  registry_->Erase("other");
  registry_->Erase("lib");
  registry_->PutLoadError("lib", Status::DataLoss("trajectory 1 is damaged"));

  Sample<trajlib_StatusRequest> sreq(&trajlib_StatusRequest_desc);
  Sample<trajlib_StatusReply> srep(&trajlib_StatusReply_desc);
  services_->status().Handle(*sreq, srep.get());
  ASSERT_EQ(srep->status, trajlib_StatusOk) << srep->error;
  records::ServerMetrics m;
  ASSERT_TRUE(dds::ParsePayload(srep->metrics, &m));
  EXPECT_TRUE(m.enabled());
  EXPECT_EQ(m.requests().at("policy"), 1u);
  EXPECT_EQ(m.errors().at("NOT_FOUND"), 1u);
  EXPECT_EQ(m.policy_latency().count(), 1u);
  EXPECT_EQ(m.store_bytes(), std::filesystem::file_size(dir_.path() + "/store.db") +
                                 (std::filesystem::exists(dir_.path() + "/store.db-wal")
                                      ? std::filesystem::file_size(dir_.path() + "/store.db-wal")
                                      : 0));
  EXPECT_GT(m.store_bytes(), 0u);
  EXPECT_EQ(m.libraries_stored(), 2u);
  EXPECT_EQ(m.libraries_loaded(), 0u);
  EXPECT_EQ(m.libraries_not_served(), 2u);
  ASSERT_EQ(m.not_served_size(), 2);
  EXPECT_EQ(m.not_served(0).name(), "lib");
  EXPECT_EQ(m.not_served(0).reason(), "DATA_LOSS: trajectory 1 is damaged");
  EXPECT_EQ(m.not_served(1).name(), "other");
  EXPECT_EQ(m.not_served(1).reason(), "not loaded");
  // The handlers called directly (the library imports above) are not counted: only what the
  // served endpoints and HandlePolicy handle.
  EXPECT_EQ(m.requests().at("library"), 0u);
}

TEST_F(HandlersTest, MetricsOffCountNothing) {
  HandlerOptions off;
  off.metrics = false;
  services_ = std::make_unique<Services>(store_.get(), registry_.get(), off);
  services_->LoadAll();
  ASSERT_EQ(Import("lib", 20), trajlib_StatusOk);
  Sample<trajlib_PolicyReply> rep(&trajlib_PolicyReply_desc);
  EXPECT_EQ(QueryAllocations("lib", {0.051, 0.07, 0.0, 0.0}, &rep), 0u);
  const records::ServerMetrics m = services_->metrics().Snapshot(Metrics::NowNs());
  EXPECT_FALSE(m.enabled());
  EXPECT_EQ(m.requests().at("policy"), 0u);
  EXPECT_EQ(m.policy_latency().count(), 0u);
}

records::PolicyTracking MazePd(double kp, double kd) {
  records::PolicyTracking t;
  for (double g : {kp, 0.0, kd, 0.0, 0.0, kp, 0.0, kd}) t.add_gains(g);
  t.set_max_action(0.007);
  return t;
}

// The action of `lib` at `state` through the policy handler.
std::vector<double> PolicyAction(Services& s, const std::string& lib,
                                 const std::vector<double>& state) {
  Sample<trajlib_PolicyRequest> req(&trajlib_PolicyRequest_desc);
  Sample<trajlib_PolicyReply> rep(&trajlib_PolicyReply_desc);
  dds::CopyString(req->library, lib);
  dds::AssignSequence(req->state, state.data(), static_cast<uint32_t>(state.size()));
  s.policy().Handle(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusOk) << rep->error;
  return {rep->action._buffer, rep->action._buffer + rep->action._length};
}

TEST_F(HandlersTest, TrackedLibrariesCorrectTheActionAllocationFreeAndPersist) {
  ASSERT_EQ(Import("plain", 20), trajlib_StatusOk);
  ASSERT_EQ(Import("tracked", 20, MazePd(0.5, 0.1)), trajlib_StatusOk);
  // Nearest pair: i = 5, k = 7, state (0.05, 0.07, 0, 0), action (0.005, 0.007).
  const std::vector<double> state = {0.051, 0.0705, 0.002, 0.0};
  const std::vector<double> plain = PolicyAction(*services_, "plain", state);
  const std::vector<double> tracked = PolicyAction(*services_, "tracked", state);
  ASSERT_EQ(plain.size(), 2u);
  ASSERT_EQ(tracked.size(), 2u);
  EXPECT_DOUBLE_EQ(plain[0], 0.005);
  EXPECT_NEAR(tracked[0], 0.005 + 0.5 * (0.05 - 0.051) + 0.1 * (0.0 - 0.002), 1e-12);
  EXPECT_NEAR(tracked[1], std::min(0.007, 0.007 + 0.5 * (0.07 - 0.0705)), 1e-12);

  Sample<trajlib_PolicyReply> rep(&trajlib_PolicyReply_desc);
  EXPECT_EQ(QueryAllocations("tracked", state, &rep), 0u);
  EXPECT_EQ(rep->status, trajlib_StatusOk);

  Open();  // a restarted server serves the stored gains
  EXPECT_EQ(PolicyAction(*services_, "tracked", state), tracked);
}

TEST_F(HandlersTest, BadTrackingIsRefusedAndStoresNothing) {
  records::PolicyTracking short_gains;
  short_gains.add_gains(0.3);
  short_gains.set_max_action(0.007);
  EXPECT_EQ(Import("a", 2, short_gains), trajlib_StatusInvalidArgument);
  records::PolicyTracking unbounded = MazePd(0.3, 0.07);
  unbounded.set_max_action(0);
  EXPECT_EQ(Import("b", 2, unbounded), trajlib_StatusInvalidArgument);

  // LibraryCreate takes the gains from its payload.
  Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
  Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
  req->op = trajlib_LibraryCreate;
  req->robot = trajlib_RobotMaze;
  dds::CopyString(req->name, "c");
  records::Library extra;
  *extra.mutable_tracking() = MazePd(std::nan(""), 0.07);
  const std::string bytes = extra.SerializeAsString();
  dds::AssignSequence(req->payload, reinterpret_cast<const uint8_t*>(bytes.data()),
                      static_cast<uint32_t>(bytes.size()));
  services_->library().Handle(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusInvalidArgument);
  EXPECT_NE(std::string(rep->error).find("gains[0] is not finite"), std::string::npos)
      << rep->error;
  EXPECT_EQ(registry_->size(), 0u);
  EXPECT_TRUE(store_->ListLibraries()->empty());

  *extra.mutable_tracking() = MazePd(0.3, 0.07);
  const std::string good = extra.SerializeAsString();
  dds::AssignSequence(req->payload, reinterpret_cast<const uint8_t*>(good.data()),
                      static_cast<uint32_t>(good.size()));
  services_->library().Handle(*req, rep.get());
  ASSERT_EQ(rep->status, trajlib_StatusOk) << rep->error;
  auto stored = store_->GetLibrary("c");
  ASSERT_TRUE(stored.ok());
  EXPECT_EQ(stored->library().tracking().gains_size(), 8);
  EXPECT_EQ(registry_->Find("c")->info().tracking().gains(0), 0.3);

  // Gains each valid, and a metric of valid weights, that cannot be served together (a gain over
  // a weight of 1e-300 overflows): refused, nothing stored, and its retry refused alike.
  dds::CopyString(req->name, "d");
  req->client_id = 0x44;
  req->request_id = 1;
  const std::vector<double> tiny(4, 1e-300);
  dds::AssignSequence(req->weights, tiny.data(), static_cast<uint32_t>(tiny.size()));
  req->group_size = 4;
  *extra.mutable_tracking() = MazePd(1e10, 1e10);
  const std::string huge = extra.SerializeAsString();
  dds::AssignSequence(req->payload, reinterpret_cast<const uint8_t*>(huge.data()),
                      static_cast<uint32_t>(huge.size()));
  for (int attempt = 0; attempt < 2; ++attempt) {
    services_->library().Handle(*req, rep.get());
    EXPECT_EQ(rep->status, trajlib_StatusInvalidArgument) << rep->error;
    EXPECT_NE(std::string(rep->error).find("the library would not load"), std::string::npos)
        << rep->error;
    EXPECT_FALSE(store_->GetLibrary("d").ok());
    EXPECT_EQ(registry_->Find("d"), nullptr);
  }
}

TEST_F(HandlersTest, PolicyErrorsNameTheProblem) {
  ASSERT_EQ(Import("lib", 2), trajlib_StatusOk);
  Sample<trajlib_PolicyRequest> req(&trajlib_PolicyRequest_desc);
  Sample<trajlib_PolicyReply> rep(&trajlib_PolicyReply_desc);
  dds::CopyString(req->library, "lib");
  const double bad[4] = {0, std::nan(""), 0, 0};
  dds::AssignSequence(req->state, bad, 4);
  services_->policy().Handle(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusInvalidArgument);
  EXPECT_STREQ(rep->error, "state[1] is NaN");
  EXPECT_EQ(rep->action._length, 0u);
  dds::AssignSequence(req->state, bad, 2);
  services_->policy().Handle(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusInvalidArgument);
  dds::CopyString(req->library, "nope");
  services_->policy().Handle(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusNotFound);
  EXPECT_STREQ(rep->error, "no library 'nope'");
}

TEST_F(HandlersTest, ImportValidatesRobotAndPayload) {
  records::LibraryFile dog;
  dog.mutable_library()->set_robot(records::ROBOT_DOG);
  const std::string bytes = dog.SerializeAsString();
  Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
  Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
  req->op = trajlib_LibraryImport;
  dds::CopyString(req->name, "x");
  req->robot = trajlib_RobotMaze;  // the file says dog
  dds::AssignSequence(req->payload, reinterpret_cast<const uint8_t*>(bytes.data()),
                      static_cast<uint32_t>(bytes.size()));
  services_->library().Handle(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusInvalidArgument);
  req->robot = 3;
  services_->library().Handle(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusInvalidArgument);
  req->op = 0;
  services_->library().Handle(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusInvalidArgument);
  EXPECT_EQ(std::string(rep->error), "unknown library op 0");
  EXPECT_EQ(registry_->size(), 0u);
  EXPECT_TRUE(store_->ListLibraries()->empty());
}

// What `trajlib import` may send that must not reach the store: an empty file (no library
// record: with --replace it would empty the library), a file cut short between trajectories, texts
// longer than the wire allows, a maze layout the server cannot read.
TEST_F(HandlersTest, ImportRefusesEmptyCutOversizedAndUnplannableFiles) {
  ASSERT_EQ(Import("lib", 2), trajlib_StatusOk);
  auto send = [&](const records::LibraryFile& file, bool replace) {
    Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
    Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
    req->op = trajlib_LibraryImport;
    dds::CopyString(req->name, "lib");
    req->robot = trajlib_RobotMaze;
    req->replace = replace;
    EXPECT_TRUE(dds::SetPayload(file, &req->payload).ok());
    services_->library().Handle(*req, rep.get());
    return std::make_pair(rep->status, std::string(dds::ViewString(rep->error)));
  };
  auto unchanged = [&] {
    auto stored = store_->LoadLibrary("lib");
    ASSERT_TRUE(stored.ok());
    EXPECT_EQ(stored->trajectories_size(), 2);
    EXPECT_EQ(stored->library().version(), 1u);
    EXPECT_EQ(registry_->Find("lib")->trajectories(), 2u);
  };

  auto [code, error] = send(records::LibraryFile(), /*replace=*/true);
  EXPECT_EQ(code, trajlib_StatusInvalidArgument);
  EXPECT_NE(error.find("no library record"), std::string::npos) << error;
  unchanged();

  // Exported: the file says how many trajectories it holds.
  Sample<trajlib_LibraryRequest> ereq(&trajlib_LibraryRequest_desc);
  Sample<trajlib_LibraryReply> erep(&trajlib_LibraryReply_desc);
  ereq->op = trajlib_LibraryExport;
  dds::CopyString(ereq->name, "lib");
  services_->library().Handle(*ereq, erep.get());
  ASSERT_EQ(erep->status, trajlib_StatusOk);
  records::LibraryFile exported;
  ASSERT_TRUE(dds::ParsePayload(erep->payload, &exported));
  ASSERT_TRUE(exported.library().has_file_trajectories());
  EXPECT_EQ(exported.library().file_trajectories(), 2u);
  records::LibraryFile cut = exported;
  cut.mutable_trajectories()->RemoveLast();
  std::tie(code, error) = send(cut, true);
  EXPECT_EQ(code, trajlib_StatusInvalidArgument);
  EXPECT_EQ(error, "the library file was cut short: it holds 1 of its 2 trajectories");
  unchanged();

  for (auto [field, length] : {std::pair<int, size_t>{0, 33}, {1, 129}, {2, 257}, {3, 1u << 21}}) {
    records::LibraryFile big = exported;
    const std::string text(length, 'k');
    if (field == 0) big.mutable_library()->set_kind(text);
    if (field == 1) big.mutable_library()->set_environment_id(text);
    if (field == 2) big.mutable_library()->set_description(text);
    if (field == 3) big.mutable_library()->set_environment(text);
    std::tie(code, error) = send(big, true);
    EXPECT_EQ(code, trajlib_StatusInvalidArgument) << field;
    EXPECT_NE(error.find("bytes; at most"), std::string::npos) << error;
  }
  records::LibraryFile long_note = exported;
  long_note.mutable_trajectories(0)->set_note(std::string(1025, 'n'));
  EXPECT_EQ(send(long_note, true).first, trajlib_StatusInvalidArgument);
  records::LibraryFile bad_layout = exported;
  bad_layout.mutable_library()->set_environment("{\"name\": \"some maze\"}");
  std::tie(code, error) = send(bad_layout, true);
  EXPECT_EQ(code, trajlib_StatusInvalidArgument);
  EXPECT_NE(error.find("layout"), std::string::npos) << error;
  unchanged();

  // Finite states that overflow the metric (positions weigh 100): the store would hold a library
  // the server cannot load, so nothing is stored; nor added to the library there is.
  records::LibraryFile overflowing = exported;
  overflowing.mutable_trajectories(1)->set_states(0, 1e307);
  std::tie(code, error) = send(overflowing, true);
  EXPECT_EQ(code, trajlib_StatusInvalidArgument);
  EXPECT_NE(error.find("too large for the library's metric"), std::string::npos) << error;
  unchanged();
  records::TrajectoryList more;
  *more.add_trajectories() = overflowing.trajectories(1);
  more.mutable_trajectories(0)->set_id(0);
  Sample<trajlib_AddTrajectoriesRequest> add(&trajlib_AddTrajectoriesRequest_desc);
  Sample<trajlib_AddTrajectoriesReply> added(&trajlib_AddTrajectoriesReply_desc);
  dds::CopyString(add->library, "lib");
  ASSERT_TRUE(dds::SetPayload(more, &add->trajectories).ok());
  services_->trajectories().Handle(*add, added.get());
  EXPECT_EQ(added->status, trajlib_StatusInvalidArgument) << dds::ViewString(added->error);
  unchanged();

  // The whole export goes back in, and its count is not stored.
  ASSERT_EQ(send(exported, true).first, trajlib_StatusOk);
  auto stored = store_->LoadLibrary("lib");
  ASSERT_TRUE(stored.ok());
  EXPECT_EQ(stored->trajectories_size(), 2);
  EXPECT_FALSE(stored->library().has_file_trajectories());
}

TEST_F(HandlersTest, ImportTwiceNeedsReplace) {
  ASSERT_EQ(Import("lib", 2), trajlib_StatusOk);
  EXPECT_EQ(Import("lib", 3), trajlib_StatusAlreadyExists);
  EXPECT_EQ(registry_->Find("lib")->trajectories(), 2u);
}

TEST_F(HandlersTest, FeedbackDiscountsEachUsedSegmentOnce) {
  ASSERT_EQ(Import("lib", 2), trajlib_StatusOk);
  Sample<trajlib_FeedbackRequest> req(&trajlib_FeedbackRequest_desc);
  Sample<trajlib_FeedbackReply> rep(&trajlib_FeedbackReply_desc);
  dds::CopyString(req->library, "lib");
  const uint64_t used[] = {SegmentId(1, 3), SegmentId(1, 3), SegmentId(2, 0)};
  dds::AssignSequence(req->segments, used, 3);
  req->outcome = trajlib_OutcomeFailure;
  req->discount_step = 0.25;
  services_->feedback().Handle(*req, rep.get());
  ASSERT_EQ(rep->status, trajlib_StatusOk) << rep->error;
  EXPECT_EQ(rep->updated, 2u);
  auto lib = registry_->Find("lib");
  EXPECT_EQ(lib->GetSegment(SegmentId(1, 3))->discount, 0.25);
  EXPECT_EQ(lib->GetSegment(SegmentId(2, 0))->discount, 0.25);
  EXPECT_EQ(lib->GetSegment(SegmentId(2, 1))->discount, 0.0);
  // The store has the same discounts: a fresh server loads them.
  Open();
  EXPECT_EQ(registry_->Find("lib")->GetSegment(SegmentId(1, 3))->discount, 0.25);
  EXPECT_EQ(registry_->Find("lib")->version(), 2u);
}

// Model update (thesis 3.3.2): observed transitions arrive with feedback, are stored with the
// discounts in one version, and are what a restarted server holds in memory.
TEST_F(HandlersTest, FeedbackStoresObservationsAcrossRestarts) {
  ASSERT_EQ(Import("lib", 2), trajlib_StatusOk);
  Sample<trajlib_FeedbackRequest> req(&trajlib_FeedbackRequest_desc);
  Sample<trajlib_FeedbackReply> rep(&trajlib_FeedbackReply_desc);
  dds::CopyString(req->library, "lib");
  const uint64_t used[] = {SegmentId(1, 3)};
  dds::AssignSequence(req->segments, used, 1);
  req->outcome = trajlib_OutcomeFailure;
  std::vector<double> observed;
  for (int i = 0; i < 30; ++i) observed.push_back(0.001 * i);
  dds::AssignSequence(req->observations, observed.data(), 30);
  services_->feedback().Handle(*req, rep.get());
  ASSERT_EQ(rep->status, trajlib_StatusOk) << rep->error;
  EXPECT_EQ(rep->updated, 1u);
  EXPECT_EQ(rep->observed, 3u);
  EXPECT_EQ(rep->observations, 3u);
  EXPECT_EQ(rep->version, 2u);  // discounts and observations: one mutation
  auto stored = store_->LoadObservations("lib");
  ASSERT_TRUE(stored.ok()) << stored.status().ToString();
  EXPECT_EQ(*stored, observed);

  // A success with observations stores them and discounts nothing.
  Open();
  Sample<trajlib_FeedbackRequest> more(&trajlib_FeedbackRequest_desc);
  Sample<trajlib_FeedbackReply> more_rep(&trajlib_FeedbackReply_desc);
  dds::CopyString(more->library, "lib");
  dds::AssignSequence(more->segments, used, 1);
  more->outcome = trajlib_OutcomeSuccess;
  dds::AssignSequence(more->observations, observed.data(), 10);
  services_->feedback().Handle(*more, more_rep.get());
  ASSERT_EQ(more_rep->status, trajlib_StatusOk) << more_rep->error;
  EXPECT_EQ(more_rep->updated, 0u);
  EXPECT_EQ(more_rep->observed, 1u);
  EXPECT_EQ(more_rep->observations, 4u);  // the restarted server loaded the first three
  EXPECT_EQ(registry_->Find("lib")->version(), 3u);

  // Deleting the library deletes what was observed with it.
  Sample<trajlib_LibraryRequest> del(&trajlib_LibraryRequest_desc);
  Sample<trajlib_LibraryReply> del_rep(&trajlib_LibraryReply_desc);
  del->op = trajlib_LibraryDelete;
  dds::CopyString(del->name, "lib");
  services_->library().Handle(*del, del_rep.get());
  ASSERT_EQ(del_rep->status, trajlib_StatusOk) << del_rep->error;
  ASSERT_EQ(Import("lib", 1), trajlib_StatusOk);
  services_->feedback().Handle(*more, more_rep.get());
  ASSERT_EQ(more_rep->status, trajlib_StatusOk) << more_rep->error;
  EXPECT_EQ(more_rep->observations, 1u);
}

// The request journal: a client whose reply was lost retries with the same (client_id,
// request_id); when the retry reaches a restarted server (whose in-memory reply cache is empty)
// it is answered with the first answer, and the mutation is not applied a second time.
TEST_F(HandlersTest, RetriedMutationsReachingARestartedServerAreAnsweredNotApplied) {
  constexpr uint64_t kClient = 0x9e3779b97f4a7c15u;
  ASSERT_EQ(Import("lib", 2), trajlib_StatusOk);

  Sample<trajlib_AddTrajectoriesRequest> add(&trajlib_AddTrajectoriesRequest_desc);
  Sample<trajlib_AddTrajectoriesReply> add_rep(&trajlib_AddTrajectoriesReply_desc);
  add->client_id = kClient;
  add->request_id = 7;
  dds::CopyString(add->library, "lib");
  records::TrajectoryList list;
  records::Trajectory* t = list.add_trajectories();
  t->set_state_dim(4);
  t->set_action_dim(2);
  for (double v : {0.5, 0.5, 0.0, 0.0}) t->add_states(v);
  for (double v : {0.002, 0.0}) t->add_actions(v);
  ASSERT_TRUE(dds::SetPayload(list, &add->trajectories).ok());
  services_->trajectories().Handle(*add, add_rep.get());
  ASSERT_EQ(add_rep->status, trajlib_StatusOk) << add_rep->error;
  ASSERT_EQ(add_rep->ids._length, 1u);
  EXPECT_EQ(add_rep->ids._buffer[0], 3u);
  EXPECT_EQ(add_rep->version, 2u);

  Sample<trajlib_FeedbackRequest> feedback(&trajlib_FeedbackRequest_desc);
  Sample<trajlib_FeedbackReply> feedback_rep(&trajlib_FeedbackReply_desc);
  feedback->client_id = kClient;
  feedback->request_id = 8;
  dds::CopyString(feedback->library, "lib");
  const uint64_t used[] = {SegmentId(1, 3)};
  dds::AssignSequence(feedback->segments, used, 1);
  feedback->outcome = trajlib_OutcomeFailure;
  feedback->discount_step = 0.25;
  services_->feedback().Handle(*feedback, feedback_rep.get());
  ASSERT_EQ(feedback_rep->status, trajlib_StatusOk) << feedback_rep->error;
  EXPECT_EQ(feedback_rep->version, 3u);

  Sample<trajlib_LibraryRequest> create(&trajlib_LibraryRequest_desc);
  Sample<trajlib_LibraryReply> create_rep(&trajlib_LibraryReply_desc);
  create->client_id = kClient;
  create->request_id = 9;
  create->op = trajlib_LibraryCreate;
  dds::CopyString(create->name, "made");
  create->robot = trajlib_RobotMaze;
  services_->library().Handle(*create, create_rep.get());
  ASSERT_EQ(create_rep->status, trajlib_StatusOk) << create_rep->error;
  ASSERT_EQ(Import("imported", 1, {}, {kClient, 12}), trajlib_StatusOk);
  ASSERT_EQ(Import("doomed", 1), trajlib_StatusOk);
  Sample<trajlib_LibraryRequest> del(&trajlib_LibraryRequest_desc);
  Sample<trajlib_LibraryReply> del_rep(&trajlib_LibraryReply_desc);
  del->client_id = kClient;
  del->request_id = 13;
  del->op = trajlib_LibraryDelete;
  dds::CopyString(del->name, "doomed");
  services_->library().Handle(*del, del_rep.get());
  ASSERT_EQ(del_rep->status, trajlib_StatusOk) << del_rep->error;

  Open();  // the server restarts; the replies were lost and the client retries each request

  add_rep->ids._length = 0;
  add_rep->version = 0;
  services_->trajectories().Handle(*add, add_rep.get());
  ASSERT_EQ(add_rep->status, trajlib_StatusOk) << add_rep->error;
  ASSERT_EQ(add_rep->ids._length, 1u);
  EXPECT_EQ(add_rep->ids._buffer[0], 3u);
  EXPECT_EQ(add_rep->version, 2u);
  services_->feedback().Handle(*feedback, feedback_rep.get());
  ASSERT_EQ(feedback_rep->status, trajlib_StatusOk) << feedback_rep->error;
  EXPECT_EQ(feedback_rep->version, 3u);
  EXPECT_EQ(feedback_rep->updated, 1u);
  services_->library().Handle(*create, create_rep.get());
  EXPECT_EQ(create_rep->status, trajlib_StatusOk) << create_rep->error;  // not ALREADY_EXISTS
  EXPECT_EQ(create_rep->version, 1u);
  EXPECT_EQ(Import("imported", 1, {}, {kClient, 12}), trajlib_StatusOk);  // not ALREADY_EXISTS
  EXPECT_EQ(Import("imported", 1), trajlib_StatusAlreadyExists);  // a new request: checked again
  services_->library().Handle(*del, del_rep.get());
  EXPECT_EQ(del_rep->status, trajlib_StatusOk) << del_rep->error;  // not NOT_FOUND

  auto lib = registry_->Find("lib");
  ASSERT_NE(lib, nullptr);
  EXPECT_EQ(lib->version(), 3u);
  EXPECT_EQ(lib->GetSegment(SegmentId(1, 3))->discount, 0.25);  // not 0.5
  auto summary = store_->GetLibrary("lib");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->trajectories(), 3u);

  // A new request of the same client is applied.
  add->request_id = 10;
  services_->trajectories().Handle(*add, add_rep.get());
  ASSERT_EQ(add_rep->status, trajlib_StatusOk) << add_rep->error;
  EXPECT_EQ(add_rep->ids._buffer[0], 4u);
  EXPECT_EQ(add_rep->version, 4u);
  // A rejected request records nothing: sent again, it is checked again.
  add->request_id = 11;
  dds::CopyString(add->library, "missing");
  services_->trajectories().Handle(*add, add_rep.get());
  EXPECT_EQ(add_rep->status, trajlib_StatusNotFound);
  auto none = store_->FindAnswer({kClient, 11});
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());
  // A damaged journal is answered with an error, never by applying the request again.
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open((dir_.path() + "/store.db").c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, "UPDATE answers SET record = x'ff' WHERE request = 8", nullptr,
                           nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  services_->feedback().Handle(*feedback, feedback_rep.get());
  EXPECT_EQ(feedback_rep->status, trajlib_StatusDataLoss);
  EXPECT_NE(
      std::string(dds::ViewString(feedback_rep->error)).find("whether this request was applied"),
      std::string::npos)
      << feedback_rep->error;
  EXPECT_EQ(registry_->Find("lib")->GetSegment(SegmentId(1, 3))->discount, 0.25);
}

TEST_F(HandlersTest, MalformedObservationsAreRejectedAndChangeNothing) {
  ASSERT_EQ(Import("lib", 2), trajlib_StatusOk);
  const uint64_t used[] = {SegmentId(1, 3)};
  auto send = [&](const std::vector<double>& observed) {
    Sample<trajlib_FeedbackRequest> req(&trajlib_FeedbackRequest_desc);
    Sample<trajlib_FeedbackReply> rep(&trajlib_FeedbackReply_desc);
    dds::CopyString(req->library, "lib");
    dds::AssignSequence(req->segments, used, 1);
    req->outcome = trajlib_OutcomeFailure;
    dds::AssignSequence(req->observations, observed.data(), static_cast<uint32_t>(observed.size()));
    services_->feedback().Handle(*req, rep.get());
    EXPECT_EQ(rep->updated, 0u);
    EXPECT_EQ(rep->observed, 0u);
    return std::make_pair(rep->status, std::string(dds::ViewString(rep->error)));
  };
  std::vector<double> partial(13, 0.01);
  auto [code, error] = send(partial);
  EXPECT_EQ(code, trajlib_StatusInvalidArgument);
  EXPECT_NE(error.find("observations hold 13 numbers; a transition of this library has 10"),
            std::string::npos)
      << error;
  std::vector<double> nan(20, 0.01);
  nan[17] = NAN;
  std::tie(code, error) = send(nan);
  EXPECT_EQ(code, trajlib_StatusInvalidArgument);
  EXPECT_NE(error.find("observations[17] (transition 1) is NaN"), std::string::npos) << error;
  std::vector<double> inf(10, 0.01);
  inf[0] = INFINITY;
  std::tie(code, error) = send(inf);
  EXPECT_EQ(code, trajlib_StatusInvalidArgument);
  // Nothing changed: no discount, no version, no observation, in memory and in the store.
  auto lib = registry_->Find("lib");
  EXPECT_EQ(lib->GetSegment(SegmentId(1, 3))->discount, 0.0);
  EXPECT_EQ(lib->version(), 1u);
  auto stored = store_->LoadObservations("lib");
  ASSERT_TRUE(stored.ok());
  EXPECT_TRUE(stored->empty());
  auto summary = store_->GetLibrary("lib");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->library().version(), 1u);
}

TEST_F(HandlersTest, CorruptLibraryIsReportedAndTheOthersLoad) {
  ASSERT_EQ(Import("good", 2), trajlib_StatusOk);
  ASSERT_EQ(Import("bad", 2), trajlib_StatusOk);
  ASSERT_EQ(Import("bad-record", 2), trajlib_StatusOk);
  services_.reset();
  store_.reset();
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((dir_.path() + "/store.db").c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "UPDATE trajectories SET record = x'00ff00ff' WHERE library = 'bad'",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "UPDATE libraries SET record = x'0102' WHERE name = 'bad-record'",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  Open();
  EXPECT_NE(registry_->Find("good"), nullptr);
  EXPECT_EQ(registry_->Find("bad"), nullptr);
  EXPECT_EQ(registry_->Find("bad-record"), nullptr);
  EXPECT_EQ(registry_->LoadError("bad-record").code(), StatusCode::kDataLoss);
  Sample<trajlib_PolicyRequest> req(&trajlib_PolicyRequest_desc);
  Sample<trajlib_PolicyReply> rep(&trajlib_PolicyReply_desc);
  dds::CopyString(req->library, "bad");
  const double s[4] = {0, 0, 0, 0};
  dds::AssignSequence(req->state, s, 4);
  services_->policy().Handle(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusNotFound);
  EXPECT_NE(std::string(rep->error).find("DATA_LOSS"), std::string::npos) << rep->error;
  dds::CopyString(req->library, "good");
  services_->policy().Handle(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusOk);

  // The listing and Get say which libraries are not served and why (`trajlib ls`, `show`): the
  // store alone reads only the library record, which is whole for "bad".
  Sample<trajlib_LibraryRequest> lreq(&trajlib_LibraryRequest_desc);
  Sample<trajlib_LibraryReply> lrep(&trajlib_LibraryReply_desc);
  lreq->op = trajlib_LibraryList;
  services_->library().Handle(*lreq, lrep.get());
  ASSERT_EQ(lrep->status, trajlib_StatusOk);
  records::LibraryList list;
  ASSERT_TRUE(dds::ParsePayload(lrep->payload, &list));
  std::map<std::string, std::string> errors;
  for (const auto& l : list.libraries()) errors[l.library().name()] = l.error();
  EXPECT_EQ(errors.at("good"), "");
  EXPECT_NE(errors.at("bad").find("not served: DATA_LOSS"), std::string::npos) << errors.at("bad");
  EXPECT_FALSE(errors.at("bad-record").empty());
  lreq->op = trajlib_LibraryGet;
  dds::CopyString(lreq->name, "bad");
  services_->library().Handle(*lreq, lrep.get());
  ASSERT_EQ(lrep->status, trajlib_StatusOk);
  records::LibrarySummary one;
  ASSERT_TRUE(dds::ParsePayload(lrep->payload, &one));
  EXPECT_NE(one.error().find("not served"), std::string::npos) << one.error();
}

// The list carries no layouts (up to 1 MiB each); a library's own Get has it.
TEST_F(HandlersTest, TheListLeavesLayoutsToGet) {
  std::ifstream f(testing::SourceDir() + "/drivers/maze/data/brio-8-holes.json");
  const std::string layout((std::istreambuf_iterator<char>(f)), {});
  ASSERT_FALSE(layout.empty());
  records::Library extra;
  extra.set_environment(layout);
  Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
  Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
  req->op = trajlib_LibraryCreate;
  dds::CopyString(req->name, "board");
  req->robot = trajlib_RobotMaze;
  ASSERT_TRUE(dds::SetPayload(extra, &req->payload).ok());
  services_->library().Handle(*req, rep.get());
  ASSERT_EQ(rep->status, trajlib_StatusOk) << dds::ViewString(rep->error);

  Sample<trajlib_LibraryRequest> list(&trajlib_LibraryRequest_desc);
  list->op = trajlib_LibraryList;
  services_->library().Handle(*list, rep.get());
  ASSERT_EQ(rep->status, trajlib_StatusOk);
  records::LibraryList libraries;
  ASSERT_TRUE(dds::ParsePayload(rep->payload, &libraries));
  ASSERT_EQ(libraries.libraries_size(), 1);
  EXPECT_EQ(libraries.libraries(0).library().name(), "board");
  EXPECT_TRUE(libraries.libraries(0).library().environment().empty());

  Sample<trajlib_LibraryRequest> get(&trajlib_LibraryRequest_desc);
  get->op = trajlib_LibraryGet;
  dds::CopyString(get->name, "board");
  services_->library().Handle(*get, rep.get());
  ASSERT_EQ(rep->status, trajlib_StatusOk);
  records::LibrarySummary one;
  ASSERT_TRUE(dds::ParsePayload(rep->payload, &one));
  EXPECT_EQ(one.library().environment(), layout);
}

TEST_F(HandlersTest, StatusReportsLibrariesAndQueries) {
  ASSERT_EQ(Import("lib", 1), trajlib_StatusOk);
  Sample<trajlib_StatusRequest> req(&trajlib_StatusRequest_desc);
  Sample<trajlib_StatusReply> rep(&trajlib_StatusReply_desc);
  services_->status().Handle(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusOk);
  EXPECT_EQ(rep->libraries, 1u);
  EXPECT_GE(rep->uptime_s, 0.0);
  EXPECT_NE(std::string(rep->store).find("store.db"), std::string::npos);
}

}  // namespace
}  // namespace trajlib::service
