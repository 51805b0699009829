// Tests of the transfer and transfer control services (server/service/transfer_handler.cc,
// transfer_control_handler.cc), called directly with wire samples on a real SQLite store: a
// cancel that comes first stores nothing, a retried transfer is answered from the journal,
// refusals change nothing, the control service reports and cancels, and a changed terrain drops
// its gap plans.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/segmentation.h"
#include "drivers/dog/terrain_record.h"
#include "idl/dds/entity.h"
#include "idl/dds/payload.h"
#include "server/service/services.h"
#include "storage/sqlite_store.h"
#include "tests/support/dog_recordings.h"
#include "tests/support/dog_terrains.h"
#include "tests/support/server_process.h"

namespace trajlib::service {
namespace {

using dds::Sample;

class TransferHandlerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto s = storage::OpenSqliteStore(dir_.path() + "/store.db");
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    store_ = std::move(s).value();
    rocks_ = testing::RocksCourse(3);
    ASSERT_TRUE(store_->PutTerrain(dog::TerrainToRecord(rocks_, "rocks", "test"), false).ok());
    // Two demonstrated steps of a dog standing at (0.7, 0).
    std::vector<std::array<bool, dog::kNumLegs>> c;
    testing::Append(&c, 20, testing::kAllDown);
    testing::Append(&c, 20, testing::Lifted(dog::kFL));
    testing::Append(&c, 20, testing::kAllDown);
    testing::Append(&c, 20, testing::Lifted(dog::kHR));
    testing::Append(&c, 20, testing::kAllDown);
    dog::Recording r = testing::StandingRecording(c);
    for (dog::RecordingRow& row : r.rows) row.trunk_position.x() += 0.7;
    records::LibraryFile file;
    records::Library* lib = file.mutable_library();
    lib->set_name("demos");
    lib->set_robot(records::ROBOT_DOG);
    lib->set_kind("behaviour");
    lib->set_environment_id("rocks");
    lib->set_state_dim(12);
    lib->set_action_dim(4);
    *file.add_trajectories() =
        dog::BehaviourTrajectory(dog::Segment(r, "demo.csv").value().steps, "", "");
    ASSERT_TRUE(store_->ImportLibrary(file, false).ok());
    services_ = std::make_unique<Services>(store_.get(), &registry_, HandlerOptions{});
    ASSERT_EQ(services_->LoadAll(), 1u);
  }

  struct Answer {
    int32_t status = -1;
    std::string error;
    uint64_t version = 0;
    std::string payload;
  };

  Answer Transfer(int32_t op, const std::string& names, const std::string& terrain,
                  const std::string& name, storage::RequestKey key, bool replace = false,
                  const std::string& library = "") {
    Sample<trajlib_TransferRequest> req(&trajlib_TransferRequest_desc);
    Sample<trajlib_TransferReply> rep(&trajlib_TransferReply_desc);
    req->client_id = key.client;
    req->request_id = key.request;
    req->op = op;
    dds::CopyString(req->names, names);
    dds::CopyString(req->terrain, terrain);
    dds::CopyString(req->name, name);
    dds::CopyString(req->library, library);
    req->replace = replace;
    req->start_x = 0.7;
    req->goal_x = 0.8;
    services_->transfer().Handle(*req, rep.get());
    return {rep->status, std::string(dds::ViewString(rep->error)), rep->version,
            std::string(reinterpret_cast<const char*>(rep->payload._buffer), rep->payload._length)};
  }

  Answer Batch(const records::TransferBatchSpec& spec, storage::RequestKey key) {
    Sample<trajlib_TransferRequest> req(&trajlib_TransferRequest_desc);
    Sample<trajlib_TransferReply> rep(&trajlib_TransferReply_desc);
    req->client_id = key.client;
    req->request_id = key.request;
    req->op = trajlib_TransferOpBatch;
    EXPECT_TRUE(dds::SetPayload(spec, &req->spec).ok());
    services_->transfer().Handle(*req, rep.get());
    return {rep->status, std::string(dds::ViewString(rep->error)), rep->version,
            std::string(reinterpret_cast<const char*>(rep->payload._buffer), rep->payload._length)};
  }

  trajlib_TransferControlReply Control(int32_t op, storage::RequestKey of) {
    Sample<trajlib_TransferControlRequest> req(&trajlib_TransferControlRequest_desc);
    trajlib_TransferControlReply rep{};
    req->client_id = of.client;
    req->request_id = 1;
    req->op = op;
    req->transfer_request_id = of.request;
    services_->transfer_control().Handle(*req, &rep);
    return rep;
  }

  testing::TempDir dir_;
  std::unique_ptr<storage::Store> store_;
  LibraryRegistry registry_;
  std::unique_ptr<Services> services_;
  dog::Heightmap rocks_;
};

TEST_F(TransferHandlerTest, ACancelThatComesFirstStoresNothing) {
  const trajlib_TransferControlReply c = Control(trajlib_TransferControlCancel, {9, 4});
  EXPECT_EQ(c.status, trajlib_StatusOk);
  EXPECT_TRUE(c.cancelled);
  EXPECT_FALSE(c.running);
  const Answer a = Transfer(trajlib_TransferOpLibraries, "demos", "rocks", "out", {9, 4});
  EXPECT_EQ(a.status, trajlib_StatusCancelled) << a.error;
  EXPECT_EQ(store_->GetLibrary("out").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(store_->LoadTransferBasis("default").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(services_->transfer_jobs().in_flight(), 0u);
  // The control service knows no request in flight.
  const trajlib_TransferControlReply p = Control(trajlib_TransferControlProgress, {9, 4});
  EXPECT_EQ(p.status, trajlib_StatusOk);
  EXPECT_FALSE(p.running);
  EXPECT_EQ(Control(77, {9, 4}).status, trajlib_StatusInvalidArgument);
}

TEST_F(TransferHandlerTest, ATransferIsStoredOnceAndItsRetryAnsweredFromTheJournal) {
  const Answer a = Transfer(trajlib_TransferOpLibraries, "demos", "rocks", "out", {5, 1});
  ASSERT_EQ(a.status, trajlib_StatusOk) << a.error;
  records::TransferReport report;
  ASSERT_TRUE(report.ParseFromString(a.payload));
  EXPECT_EQ(report.library(), "out");
  EXPECT_EQ(report.source_steps(), 2u);
  EXPECT_EQ(report.matches_size(), 2);
  EXPECT_EQ(report.basis_version(), 1u);  // fitted on first need, stored with it
  EXPECT_TRUE(store_->LoadTransferBasis("default").ok());
  auto summary = store_->GetLibrary("out");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->library().kind(), "behaviour");
  EXPECT_EQ(summary->library().environment_id(), "rocks");
  EXPECT_TRUE(services_->libraries().Loaded("out").ok());  // in memory too
  // The retry (same key) is the first answer; nothing applied again.
  const Answer retry = Transfer(trajlib_TransferOpLibraries, "demos", "rocks", "out", {5, 1});
  EXPECT_EQ(retry.status, trajlib_StatusOk) << retry.error;
  EXPECT_EQ(retry.version, a.version);
  EXPECT_EQ(retry.payload, a.payload);
  EXPECT_EQ(store_->GetLibrary("out")->library().version(), summary->library().version());
  // A new request for an existing OUT is refused without replace.
  const Answer again = Transfer(trajlib_TransferOpLibraries, "demos", "rocks", "out", {5, 2});
  EXPECT_EQ(again.status, trajlib_StatusAlreadyExists) << again.error;
}

TEST_F(TransferHandlerTest, RefusalsChangeNothing) {
  records::Library maze;
  maze.set_name("maze");
  maze.set_robot(records::ROBOT_MAZE);
  maze.set_kind("trajectory");
  maze.set_state_dim(4);
  maze.set_action_dim(2);
  ASSERT_TRUE(store_->CreateLibrary(maze).ok());
  struct Refusal {
    int32_t op;
    std::string names, terrain, name, library;
    int32_t status;
    std::string says;
  };
  const std::vector<Refusal> refusals = {
      {trajlib_TransferOpLibraries, "nosuch", "rocks", "out", "", trajlib_StatusNotFound,
       "'nosuch'"},
      {trajlib_TransferOpLibraries, "demos", "nowhere", "out", "", trajlib_StatusNotFound,
       "'nowhere'"},
      {trajlib_TransferOpLibraries, "maze", "rocks", "out", "", trajlib_StatusFailedPrecondition,
       "'maze'"},
      {trajlib_TransferOpLibraries, "", "rocks", "out", "", trajlib_StatusInvalidArgument,
       "no source"},
      {trajlib_TransferOpLibraries, "demos,", "rocks", "out", "", trajlib_StatusInvalidArgument,
       "empty"},
      {trajlib_TransferOpLibraries, "demos", "rocks", "bad name", "", trajlib_StatusInvalidArgument,
       ""},
      {trajlib_TransferOpBasis, "rocks,nowhere", "", "", "", trajlib_StatusNotFound, "'nowhere'"},
      {trajlib_TransferOpSearch, "", "", "path", "nosuch", trajlib_StatusNotFound, "'nosuch'"},
      {trajlib_TransferOpSearch, "", "", "path", "maze", trajlib_StatusFailedPrecondition,
       "'maze'"},
      {trajlib_TransferOpSearch, "", "", "demos", "demos", trajlib_StatusInvalidArgument, ""},
      {99, "", "", "", "", trajlib_StatusInvalidArgument, "unknown transfer op"},
  };
  uint64_t request = 1;
  for (const Refusal& r : refusals) {
    const Answer a = Transfer(r.op, r.names, r.terrain, r.name, {3, request++}, false, r.library);
    EXPECT_EQ(a.status, r.status) << r.names << " " << r.library << ": " << a.error;
    EXPECT_NE(a.error.find(r.says), std::string::npos) << a.error;
    EXPECT_TRUE(a.payload.empty());
  }
  EXPECT_EQ(store_->ListLibraries()->size(), 2u);
  EXPECT_EQ(store_->LoadTransferBasis("default").status().code(), StatusCode::kNotFound);
}

TEST_F(TransferHandlerTest, ASearchCachesItsGapsUntilTheTerrainChanges) {
  ASSERT_EQ(Transfer(trajlib_TransferOpLibraries, "demos", "rocks", "out", {1, 1}).status,
            trajlib_StatusOk);
  const Answer a = Transfer(trajlib_TransferOpSearch, "", "", "path", {1, 2}, false, "out");
  ASSERT_EQ(a.status, trajlib_StatusOk) << a.error;
  records::SearchReport report;
  ASSERT_TRUE(report.ParseFromString(a.payload));
  EXPECT_TRUE(report.found());
  EXPECT_GT(report.gap_plans(), 0u);
  EXPECT_GT(services_->transfer().cached_gaps("rocks"), 0u);
  EXPECT_TRUE(store_->GetLibrary("path").ok());
  // The terrain replaced: its gap plans go.
  Sample<trajlib_TerrainRequest> req(&trajlib_TerrainRequest_desc);
  Sample<trajlib_TerrainReply> rep(&trajlib_TerrainReply_desc);
  req->client_id = 1;
  req->request_id = 3;
  req->op = trajlib_TerrainImport;
  dds::CopyString(req->name, "rocks");
  req->replace = true;
  ASSERT_TRUE(dds::SetPayload(dog::TerrainToRecord(rocks_, "rocks", "again"), &req->payload).ok());
  services_->terrain().Handle(*req, rep.get());
  ASSERT_EQ(rep->status, trajlib_StatusOk) << dds::ViewString(rep->error);
  EXPECT_EQ(services_->transfer().cached_gaps("rocks"), 0u);
}

// A goal the terrain does not hold is refused before any gap is planned (its gap's time limit
// grew with the distance: 1e12 m gave a plan of 3e11 s).
TEST_F(TransferHandlerTest, ASearchToAGoalOffItsTerrainIsRefused) {
  ASSERT_EQ(Transfer(trajlib_TransferOpLibraries, "demos", "rocks", "out", {1, 1}).status,
            trajlib_StatusOk);
  Sample<trajlib_TransferRequest> req(&trajlib_TransferRequest_desc);
  Sample<trajlib_TransferReply> rep(&trajlib_TransferReply_desc);
  req->client_id = 1;
  req->request_id = 2;
  req->op = trajlib_TransferOpSearch;
  dds::CopyString(req->name, "path");
  dds::CopyString(req->library, "out");
  req->start_x = 0.7;
  req->goal_x = 1e12;
  services_->transfer().Handle(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusInvalidArgument);
  EXPECT_NE(std::string(dds::ViewString(rep->error)).find("goal (1e+12, 0) is off terrain 'rocks'"),
            std::string::npos)
      << dds::ViewString(rep->error);
  EXPECT_FALSE(store_->GetLibrary("path").ok());
  EXPECT_EQ(services_->transfer().cached_gaps("rocks"), 0u);
}

/// A batch of `sources` onto `terrains` as OUT prefix "b", without search.
records::TransferBatchSpec Spec(const std::vector<std::string>& sources,
                                const std::vector<std::string>& terrains) {
  records::TransferBatchSpec spec;
  for (const std::string& s : sources) spec.add_sources(s);
  for (const std::string& t : terrains) spec.add_targets()->set_terrain(t);
  spec.set_out_prefix("b");
  return spec;
}

TEST_F(TransferHandlerTest, ABatchIsStoredPerTerrainAndItsRetryAnsweredFromTheJournal) {
  ASSERT_TRUE(store_->PutTerrain(dog::TerrainToRecord(rocks_, "rocks2", "test"), false).ok());
  records::TransferBatchSpec spec = Spec({"demos"}, {"rocks", "rocks2"});
  spec.mutable_targets(1)->set_search(true);
  spec.mutable_targets(1)->set_has_start(true);
  spec.mutable_targets(1)->set_start_x(0.7);
  spec.mutable_targets(1)->set_has_goal(true);
  spec.mutable_targets(1)->set_goal_x(0.8);
  const Answer a = Batch(spec, {6, 1});
  ASSERT_EQ(a.status, trajlib_StatusOk) << a.error;
  records::TransferBatchReport report;
  ASSERT_TRUE(report.ParseFromString(a.payload));
  ASSERT_EQ(report.rows_size(), 2);
  EXPECT_EQ(report.terrains_done(), 2u);
  EXPECT_FALSE(report.cancelled());
  EXPECT_EQ(report.rows(0).library(), "b-rocks");
  EXPECT_EQ(report.rows(0).status(), "done");
  EXPECT_EQ(report.rows(0).matches(), 2u);
  EXPECT_FALSE(report.rows(0).searched());
  EXPECT_TRUE(report.rows(1).found()) << report.rows(1).error();
  EXPECT_EQ(report.rows(1).path_library(), "b-rocks2-path");
  EXPECT_TRUE(store_->LoadTransferBasis("default").ok());
  EXPECT_TRUE(services_->libraries().Loaded("b-rocks").ok());
  EXPECT_TRUE(services_->libraries().Loaded("b-rocks2-path").ok());
  const uint64_t version = store_->GetLibrary("b-rocks")->library().version();
  EXPECT_EQ(version, report.rows(0).version());
  // The retry is the first answer; nothing applied again.
  const Answer retry = Batch(spec, {6, 1});
  EXPECT_EQ(retry.status, trajlib_StatusOk) << retry.error;
  EXPECT_EQ(retry.payload, a.payload);
  EXPECT_EQ(store_->GetLibrary("b-rocks")->library().version(), version);
  // A new request is refused: its libraries exist, and it stores nothing.
  const Answer again = Batch(spec, {6, 2});
  EXPECT_EQ(again.status, trajlib_StatusAlreadyExists) << again.error;
  EXPECT_NE(again.error.find("'b-rocks'"), std::string::npos) << again.error;
  // The job list has it, finished.
  const trajlib_TransferControlReply list = Control(trajlib_TransferControlList, {6, 0});
  ASSERT_EQ(list.status, trajlib_StatusOk);
  records::TransferJobList jobs;
  ASSERT_TRUE(jobs.ParseFromArray(list.payload._buffer, static_cast<int>(list.payload._length)));
  ASSERT_GE(jobs.jobs_size(), 1);
  EXPECT_EQ(jobs.jobs(jobs.jobs_size() - 1).request_id(), 1u);
  EXPECT_EQ(jobs.jobs(jobs.jobs_size() - 1).terrains_done(), 2u);
  EXPECT_EQ(jobs.jobs(jobs.jobs_size() - 1).status(), "ok");
  dds_free(list.payload._buffer);
}

// A request id that names open work of another request is refused before anything is done: a
// growth's one-item work (the batch would wait for it and read rows of two terrains from it), or
// a batch of other terrains.
TEST_F(TransferHandlerTest, ABatchWhoseIdNamesOtherWorkIsRefused) {
  storage::WorkBatch grow;
  grow.key = {6, 5};
  grow.kind = "grow";
  grow.owner = "test";
  grow.items = 1;
  ASSERT_TRUE(store_->OpenWorkBatch(grow).ok());
  ASSERT_TRUE(store_->PutTerrain(dog::TerrainToRecord(rocks_, "rocks2", "test"), false).ok());
  const records::TransferBatchSpec spec = Spec({"demos"}, {"rocks", "rocks2"});
  const Answer a = Batch(spec, {6, 5});
  EXPECT_EQ(a.status, trajlib_StatusFailedPrecondition) << a.error;
  EXPECT_NE(a.error.find("batch transfer 6:5 names work of another kind (grow)"), std::string::npos)
      << a.error;

  storage::WorkBatch other;
  other.key = {6, 6};
  other.kind = kBatchWorkKind;
  other.owner = "test";
  other.items = 1;
  other.spec = Spec({"demos"}, {"rocks2"}).SerializeAsString();
  ASSERT_TRUE(store_->OpenWorkBatch(other).ok());
  const Answer b = Batch(spec, {6, 6});
  EXPECT_EQ(b.status, trajlib_StatusFailedPrecondition) << b.error;
  EXPECT_NE(b.error.find("names work of another request"), std::string::npos) << b.error;
  EXPECT_FALSE(store_->GetLibrary("b-rocks").ok());
  EXPECT_FALSE(store_->GetLibrary("b-rocks2").ok());
}

// A batch with Algorithm 2 matches as a single transfer with it does: every stored step says it
// came from Algorithm 2, and there are at least as many matches as Algorithm 1 finds.
TEST_F(TransferHandlerTest, ABatchTransfersWithAlgorithmTwo) {
  records::TransferBatchSpec one = Spec({"demos"}, {"rocks"});
  one.set_out_prefix("a1");
  const Answer a1 = Batch(one, {7, 1});
  ASSERT_EQ(a1.status, trajlib_StatusOk) << a1.error;
  records::TransferBatchSpec two = Spec({"demos"}, {"rocks"});
  two.set_out_prefix("a2");
  two.set_algorithm(2);
  const Answer a2 = Batch(two, {7, 2});
  ASSERT_EQ(a2.status, trajlib_StatusOk) << a2.error;
  records::TransferBatchReport r1, r2;
  ASSERT_TRUE(r1.ParseFromString(a1.payload));
  ASSERT_TRUE(r2.ParseFromString(a2.payload));
  ASSERT_EQ(r2.rows_size(), 1);
  EXPECT_EQ(r2.rows(0).status(), "done") << r2.rows(0).error();
  EXPECT_GE(r2.rows(0).matches(), r1.rows(0).matches());
  auto file = store_->LoadLibrary("a2-rocks");
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  ASSERT_GT(file->trajectories_size(), 0);
  for (const records::Trajectory& t : file->trajectories()) {
    ASSERT_GT(t.transfers_size(), 0);
    EXPECT_EQ(t.transfers(0).algorithm(), 2u);
  }
}

TEST_F(TransferHandlerTest, BatchRefusalsChangeNothing) {
  ASSERT_TRUE(store_->PutTerrain(dog::TerrainToRecord(rocks_, "rocks2", "test"), false).ok());
  records::Library taken;
  taken.set_robot(records::ROBOT_DOG);
  taken.set_kind("behaviour");
  taken.set_environment_id("rocks2");
  taken.set_state_dim(12);
  taken.set_action_dim(4);
  struct Refusal {
    std::string what;
    records::TransferBatchSpec spec;
    int32_t status;
    std::string says;
  };
  std::vector<Refusal> refusals;
  refusals.push_back({"unknown terrain", Spec({"demos"}, {"rocks", "nowhere"}),
                      trajlib_StatusNotFound, "'nowhere'"});
  refusals.push_back(
      {"unknown source", Spec({"nosuch"}, {"rocks"}), trajlib_StatusNotFound, "'nosuch'"});
  refusals.push_back(
      {"no terrains", Spec({"demos"}, {}), trajlib_StatusInvalidArgument, "no target terrain"});
  refusals.push_back(
      {"no sources", Spec({}, {"rocks"}), trajlib_StatusInvalidArgument, "no source"});
  refusals.push_back({"duplicate terrain", Spec({"demos"}, {"rocks", "rocks2", "rocks"}),
                      trajlib_StatusInvalidArgument, "'rocks' is listed twice"});
  refusals.push_back({"duplicate source", Spec({"demos", "demos"}, {"rocks"}),
                      trajlib_StatusInvalidArgument, "'demos' is listed twice"});
  refusals.push_back(
      {"bad terrain name", Spec({"demos"}, {"bad name"}), trajlib_StatusInvalidArgument, ""});
  {
    records::TransferBatchSpec nan = Spec({"demos"}, {"rocks"});
    nan.mutable_targets(0)->set_search(true);
    nan.mutable_targets(0)->set_has_start(true);
    nan.mutable_targets(0)->set_start_x(std::nan(""));
    refusals.push_back({"bad number", nan, trajlib_StatusInvalidArgument, "not finite"});
    records::TransferBatchSpec off = Spec({"demos"}, {"rocks"});
    off.mutable_targets(0)->set_search(true);
    off.mutable_targets(0)->set_has_start(true);
    off.mutable_targets(0)->set_start_x(50);
    refusals.push_back({"start off the terrain", off, trajlib_StatusInvalidArgument, "'rocks'"});
    records::TransferBatchSpec longer = Spec({"demos"}, {"rocks"});
    longer.set_out_prefix(std::string(56, 'p'));
    longer.mutable_targets(0)->set_search(true);  // p...p-rocks-path: 67 bytes
    refusals.push_back(
        {"name too long", longer, trajlib_StatusInvalidArgument, "longer than a library name"});
    records::TransferBatchSpec no_prefix = Spec({"demos"}, {"rocks"});
    no_prefix.set_out_prefix("");
    refusals.push_back({"no prefix", no_prefix, trajlib_StatusInvalidArgument, "out prefix"});
    records::TransferBatchSpec two = Spec({"demos"}, {"rocks"});
    two.set_algorithm(7);
    refusals.push_back({"algorithm 7", two, trajlib_StatusInvalidArgument, "algorithm 7"});
    records::TransferBatchSpec many = Spec({"demos"}, {});
    for (int i = 0; i < 65; ++i) {
      std::string name = "t";
      name += std::to_string(i);  // GCC 12 warns (restrict) about "t" + std::to_string(i)
      many.add_targets()->set_terrain(name);
    }
    refusals.push_back({"too many", many, trajlib_StatusInvalidArgument, "at most 64"});
  }
  // OUT-TERRAIN exists already (a library "b-rocks2"), without replace.
  taken.set_name("b-rocks2");
  ASSERT_TRUE(store_->CreateLibrary(taken).ok());
  refusals.push_back(
      {"exists", Spec({"demos"}, {"rocks", "rocks2"}), trajlib_StatusAlreadyExists, "'b-rocks2'"});
  uint64_t request = 1;
  for (const Refusal& r : refusals) {
    const Answer a = Batch(r.spec, {3, request++});
    EXPECT_EQ(a.status, r.status) << r.what << ": " << a.error;
    EXPECT_NE(a.error.find(r.says), std::string::npos) << r.what << ": " << a.error;
    EXPECT_TRUE(a.payload.empty()) << r.what;
  }
  // A spec that is not one.
  Sample<trajlib_TransferRequest> req(&trajlib_TransferRequest_desc);
  Sample<trajlib_TransferReply> rep(&trajlib_TransferReply_desc);
  req->client_id = 3;
  req->request_id = request++;
  req->op = trajlib_TransferOpBatch;
  const uint8_t junk[] = {0xff, 0xff, 0xff, 0xff, 0x0f};
  dds::AssignSequence(req->spec, junk, sizeof junk);
  services_->transfer().Handle(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusInvalidArgument) << dds::ViewString(rep->error);
  EXPECT_EQ(store_->ListLibraries()->size(), 2u);  // demos and b-rocks2
  EXPECT_EQ(store_->LoadTransferBasis("default").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(store_->GetLibrary("b-rocks").status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace trajlib::service
