// Tests of the transfer and transfer control services (server/service/transfer_handler.cc,
// transfer_control_handler.cc), called directly with wire samples on a real SQLite store: a
// cancel that comes first stores nothing, a retried transfer is answered from the journal,
// refusals change nothing, the control service reports and cancels, and a changed terrain drops
// its gap plans.
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace trajlib::service
