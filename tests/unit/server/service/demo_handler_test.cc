// Tests of LibraryAddDemonstration (server/service/demo_handler.cc), called through the library
// handler with wire samples on a real SQLite store: steps stored as many as the touchdowns, the
// behaviour library created and appended to, the policy query answering from the steps, export
// and import of a behaviour library, and the refusals, which store nothing.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/recording.h"
#include "drivers/dog/terrain_record.h"
#include "idl/dds/entity.h"
#include "idl/dds/payload.h"
#include "idl/segment_id.h"
#include "server/service/services.h"
#include "storage/sqlite_store.h"
#include "tests/support/dog_recordings.h"
#include "tests/support/server_process.h"

namespace trajlib::service {
namespace {

using dds::Sample;
using trajlib::testing::Append;
using trajlib::testing::kAllDown;
using trajlib::testing::Lifted;

/// Standing, FL stepping, standing, FR stepping, standing: two touchdowns.
dog::Recording TwoSteps() {
  std::vector<std::array<bool, dog::kNumLegs>> c;
  Append(&c, 30, kAllDown);
  Append(&c, 40, Lifted(dog::kFL));
  Append(&c, 30, kAllDown);
  Append(&c, 40, Lifted(dog::kFR));
  Append(&c, 30, kAllDown);
  return trajlib::testing::StandingRecording(c);
}

class DemoHandlerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto s = storage::OpenSqliteStore(dir_.path() + "/store.db");
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    store_ = std::move(s).value();
    services_ = std::make_unique<Services>(store_.get(), &registry_, HandlerOptions{});
    services_->LoadAll();
    // 1 m x 1 m of flat ground at height 0, around the synthetic recordings' dog.
    PutTerrain("flat", dog::Heightmap(-0.5, -0.5, 0.01, 101, 101, 0.0));
    PutTerrain("raised", dog::Heightmap(-0.5, -0.5, 0.01, 101, 101, 0.05));
  }

  void PutTerrain(const std::string& name, const dog::Heightmap& map) {
    ASSERT_TRUE(store_->PutTerrain(dog::TerrainToRecord(map, name, "test"), false).ok());
  }

  struct Added {
    int32_t status = -1;
    std::string error;
    uint64_t version = 0;
    records::DemonstrationAdded added;
  };
  Added Add(const std::string& library, const std::string& terrain,
            const records::Recording& record, bool whole = false, storage::RequestKey key = {}) {
    Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
    Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
    req->client_id = key.client;
    req->request_id = key.request;
    req->op = trajlib_LibraryAddDemonstration;
    dds::CopyString(req->name, library);
    dds::CopyString(req->environment_id, terrain);
    req->whole = whole;
    EXPECT_TRUE(dds::SetPayload(record, &req->payload).ok());
    services_->library().Handle(*req, rep.get());
    Added a;
    a.status = rep->status;
    a.error = std::string(dds::ViewString(rep->error));
    a.version = rep->version;
    if (a.status == trajlib_StatusOk) {
      EXPECT_TRUE(dds::ParsePayload(rep->payload, &a.added));
    }
    return a;
  }
  Added Add(const std::string& library, const std::string& terrain, const dog::Recording& r,
            bool whole = false, storage::RequestKey key = {}) {
    return Add(library, terrain, dog::RecordingToRecord(r, "demo.csv"), whole, key);
  }

  /// Import (of *file) or export (into *file).
  int32_t LibraryOp(int32_t op, const std::string& name, records::LibraryFile* file,
                    bool replace = false) {
    Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
    Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
    req->op = op;
    dds::CopyString(req->name, name);
    req->replace = replace;
    if (op == trajlib_LibraryImport) {
      EXPECT_TRUE(dds::SetPayload(*file, &req->payload).ok());
    }
    services_->library().Handle(*req, rep.get());
    last_error_ = std::string(dds::ViewString(rep->error));
    if (op == trajlib_LibraryExport) {
      EXPECT_TRUE(dds::ParsePayload(rep->payload, file));
    }
    return rep->status;
  }

  records::TrajectoryCatalog Catalog(const std::string& name) {
    Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
    Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
    req->op = trajlib_LibraryTrajectories;
    dds::CopyString(req->name, name);
    services_->library().Handle(*req, rep.get());
    EXPECT_EQ(rep->status, trajlib_StatusOk) << dds::ViewString(rep->error);
    records::TrajectoryCatalog catalog;
    EXPECT_TRUE(dds::ParsePayload(rep->payload, &catalog));
    return catalog;
  }

  /// The segment the policy answers `state` with.
  uint64_t Query(const std::string& library, const std::vector<double>& state) {
    Sample<trajlib_PolicyRequest> req(&trajlib_PolicyRequest_desc);
    Sample<trajlib_PolicyReply> rep(&trajlib_PolicyReply_desc);
    dds::CopyString(req->library, library);
    dds::AssignSequence(req->state, state.data(), static_cast<uint32_t>(state.size()));
    services_->policy().Handle(*req, rep.get());
    EXPECT_EQ(rep->status, trajlib_StatusOk) << dds::ViewString(rep->error);
    return rep->segment;
  }

  /// Everything the store holds of its libraries, to compare before and after a refusal.
  std::string StoreLibraries() {
    auto list = store_->ListLibraries();
    EXPECT_TRUE(list.ok());
    std::string all;
    for (const auto& s : *list) {
      auto file = store_->LoadLibrary(s.library().name());
      EXPECT_TRUE(file.ok());
      all += file->SerializeAsString();
    }
    return all;
  }

  trajlib::testing::TempDir dir_;
  std::unique_ptr<storage::Store> store_;
  LibraryRegistry registry_;
  std::unique_ptr<Services> services_;
  std::string last_error_;
};

TEST_F(DemoHandlerTest, StoresOneStepPerTouchdownInANewBehaviourLibrary) {
  const dog::Recording r = TwoSteps();
  const Added a = Add("demos", "flat", r);
  ASSERT_EQ(a.status, trajlib_StatusOk) << a.error;
  EXPECT_TRUE(a.added.created());
  EXPECT_EQ(a.added.touchdowns(), 2u);
  ASSERT_EQ(a.added.segments_size(), 2);
  EXPECT_EQ(a.added.rows(), r.rows.size());
  EXPECT_EQ(a.version, 2u);  // created (1), steps added (2)
  EXPECT_EQ(a.added.segments(0), SegmentId(a.added.trajectory(), 0));
  EXPECT_EQ(a.added.segments(1), SegmentId(a.added.trajectory(), 1));

  auto file = store_->LoadLibrary("demos");
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  const records::Library& lib = file->library();
  EXPECT_EQ(lib.kind(), "behaviour");
  EXPECT_EQ(lib.robot(), records::ROBOT_DOG);
  EXPECT_EQ(lib.environment_id(), "flat");
  EXPECT_EQ(lib.state_dim(), 12u);
  EXPECT_EQ(lib.action_dim(), 4u);
  ASSERT_EQ(file->trajectories_size(), 1);
  const records::Trajectory& t = file->trajectories(0);
  EXPECT_EQ(t.origin(), records::ORIGIN_DEMONSTRATION);
  EXPECT_EQ(t.label(), "demo.csv");
  auto steps = dog::TrajectoryBehaviours(t);
  ASSERT_TRUE(steps.ok()) << steps.status().ToString();
  ASSERT_EQ(steps->size(), 2u);
  // Standing from row 0; FL lands at row 70, FR at row 140 (debounced at the first contact).
  EXPECT_EQ((*steps)[0].first_row, 0u);
  EXPECT_EQ((*steps)[0].end_row, 71u);
  EXPECT_EQ((*steps)[1].first_row, 70u);
  EXPECT_EQ((*steps)[1].end_row, 141u);
  EXPECT_TRUE((*steps)[0].moving[dog::kFL]);
  EXPECT_FALSE((*steps)[0].moving[dog::kFR]);
  EXPECT_TRUE((*steps)[1].moving[dog::kFR]);
  EXPECT_EQ((*steps)[1].terrain, "flat");
  EXPECT_EQ((*steps)[1].start.feet, dog::FootCentres(r.rows[70]));
  EXPECT_EQ((*steps)[1].rows.front().t, r.rows[70].t);

  // The policy query answers from the steps: the start of each is its own segment.
  for (int i = 0; i < 2; ++i) {
    const dog::Vector12d& s = (*steps)[static_cast<size_t>(i)].start.feet;
    EXPECT_EQ(Query("demos", std::vector<double>(s.data(), s.data() + 12)), a.added.segments(i));
  }

  // The catalog lists the steps without their rows.
  const records::TrajectoryCatalog catalog = Catalog("demos");
  ASSERT_EQ(catalog.trajectories_size(), 1);
  ASSERT_EQ(catalog.trajectories(0).behaviours_size(), 2);
  EXPECT_EQ(catalog.trajectories(0).behaviours(1).first_row(), 70u);
  EXPECT_EQ(catalog.trajectories(0).behaviours(1).moving(dog::kFR), true);
  EXPECT_EQ(catalog.trajectories(0).behaviours(1).rows().t_size(), 0);
}

TEST_F(DemoHandlerTest, ASecondDemonstrationJoinsTheLibraryAndWholeKeepsOneBehaviour) {
  ASSERT_EQ(Add("demos", "flat", TwoSteps()).status, trajlib_StatusOk);
  const Added whole = Add("demos", "flat", TwoSteps(), /*whole=*/true);
  ASSERT_EQ(whole.status, trajlib_StatusOk) << whole.error;
  EXPECT_FALSE(whole.added.created());
  EXPECT_EQ(whole.added.segments_size(), 1);
  EXPECT_EQ(whole.version, 3u);
  auto file = store_->LoadLibrary("demos");
  ASSERT_TRUE(file.ok());
  ASSERT_EQ(file->trajectories_size(), 2);
  auto steps = dog::TrajectoryBehaviours(file->trajectories(1));
  ASSERT_TRUE(steps.ok()) << steps.status().ToString();
  ASSERT_EQ(steps->size(), 1u);
  EXPECT_EQ((*steps)[0].rows.size(), TwoSteps().rows.size());
}

TEST_F(DemoHandlerTest, ARetryIsAppliedOnce) {
  const storage::RequestKey key{7, 11};
  const Added first = Add("demos", "flat", TwoSteps(), false, key);
  ASSERT_EQ(first.status, trajlib_StatusOk) << first.error;
  const Added retry = Add("demos", "flat", TwoSteps(), false, key);
  ASSERT_EQ(retry.status, trajlib_StatusOk) << retry.error;
  EXPECT_EQ(retry.version, first.version);
  EXPECT_EQ(retry.added.SerializeAsString(), first.added.SerializeAsString());
  auto file = store_->LoadLibrary("demos");
  ASSERT_TRUE(file.ok());
  EXPECT_EQ(file->trajectories_size(), 1);
}

TEST_F(DemoHandlerTest, RefusalsStoreNothing) {
  ASSERT_EQ(Add("demos", "flat", TwoSteps()).status, trajlib_StatusOk);
  records::LibraryFile steps;
  steps.mutable_library()->set_name("steps");
  steps.mutable_library()->set_robot(records::ROBOT_DOG);
  steps.mutable_library()->set_kind("step");
  steps.mutable_library()->set_environment_id("flat");
  ASSERT_EQ(LibraryOp(trajlib_LibraryImport, "steps", &steps), trajlib_StatusOk) << last_error_;
  const std::string before = StoreLibraries();

  // A NaN in a row: named by its row.
  dog::Recording nan = TwoSteps();
  nan.rows[17].q[4] = std::numeric_limits<double>::quiet_NaN();
  Added a = Add("demos", "flat", nan);
  EXPECT_EQ(a.status, trajlib_StatusInvalidArgument);
  EXPECT_NE(a.error.find("recording 'demo.csv': row 17 (t 0.17 s)"), std::string::npos) << a.error;
  // Time not increasing.
  dog::Recording back = TwoSteps();
  back.rows[50].t = back.rows[49].t;
  a = Add("demos", "flat", back);
  EXPECT_EQ(a.status, trajlib_StatusInvalidArgument);
  EXPECT_NE(a.error.find("row 50"), std::string::npos) << a.error;
  // Columns of unequal length (a wrong column count).
  records::Recording cut = dog::RecordingToRecord(TwoSteps(), "demo.csv");
  cut.mutable_rows()->mutable_joint_angles()->RemoveLast();
  a = Add("demos", "flat", cut);
  EXPECT_EQ(a.status, trajlib_StatusInvalidArgument);
  EXPECT_NE(a.error.find("the row columns disagree"), std::string::npos) << a.error;
  // No touchdown at all.
  std::vector<std::array<bool, dog::kNumLegs>> standing;
  Append(&standing, 100, kAllDown);
  a = Add("demos", "flat", trajlib::testing::StandingRecording(standing));
  EXPECT_EQ(a.status, trajlib_StatusInvalidArgument);
  EXPECT_NE(a.error.find("no foot lifts and lands again"), std::string::npos) << a.error;
  // Feet 5 cm below the terrain they are said to stand on.
  a = Add("other", "raised", TwoSteps());
  EXPECT_EQ(a.status, trajlib_StatusInvalidArgument);
  EXPECT_NE(a.error.find("on terrain 'raised'"), std::string::npos) << a.error;
  EXPECT_NE(a.error.find("below the terrain"), std::string::npos) << a.error;
  // A terrain the store does not have; a library of another kind; of another terrain.
  a = Add("other", "moon", TwoSteps());
  EXPECT_EQ(a.status, trajlib_StatusFailedPrecondition);
  EXPECT_NE(a.error.find("terrain 'moon' is not in the store"), std::string::npos) << a.error;
  a = Add("steps", "flat", TwoSteps());
  EXPECT_EQ(a.status, trajlib_StatusFailedPrecondition);
  EXPECT_NE(a.error.find("is a dog 'step' library"), std::string::npos) << a.error;
  PutTerrain("flat2", dog::Heightmap(-0.5, -0.5, 0.01, 101, 101, 0.0));
  a = Add("demos", "flat2", TwoSteps());
  EXPECT_EQ(a.status, trajlib_StatusFailedPrecondition);
  EXPECT_NE(a.error.find("holds behaviours on terrain 'flat', not 'flat2'"), std::string::npos)
      << a.error;
  // Not a recording; a bad library name.
  Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
  Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
  req->op = trajlib_LibraryAddDemonstration;
  dds::CopyString(req->name, "demos");
  dds::CopyString(req->environment_id, "flat");
  const unsigned char junk[] = {0xff, 0xff, 0xff};
  dds::AssignSequence(req->payload, junk, 3);
  services_->library().Handle(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusInvalidArgument);
  EXPECT_EQ(Add("-bad", "flat", TwoSteps()).status, trajlib_StatusInvalidArgument);

  EXPECT_EQ(StoreLibraries(), before);
  auto list = store_->ListLibraries();
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->size(), 2u);  // "other" was never created
}

TEST_F(DemoHandlerTest, ExportAndImportCarryTheSteps) {
  ASSERT_EQ(Add("demos", "flat", TwoSteps()).status, trajlib_StatusOk);
  records::LibraryFile exported;
  ASSERT_EQ(LibraryOp(trajlib_LibraryExport, "demos", &exported), trajlib_StatusOk) << last_error_;
  ASSERT_EQ(exported.trajectories_size(), 1);
  ASSERT_EQ(exported.trajectories(0).behaviours_size(), 2);
  ASSERT_EQ(LibraryOp(trajlib_LibraryImport, "copy", &exported), trajlib_StatusOk) << last_error_;
  auto copy = store_->LoadLibrary("copy");
  auto original = store_->LoadLibrary("demos");
  ASSERT_TRUE(copy.ok() && original.ok());
  EXPECT_EQ(copy->library().kind(), "behaviour");
  EXPECT_EQ(copy->library().environment_id(), "flat");
  ASSERT_EQ(copy->trajectories_size(), 1);
  EXPECT_EQ(copy->trajectories(0).behaviours(1).SerializeAsString(),
            original->trajectories(0).behaviours(1).SerializeAsString());
  EXPECT_EQ(copy->trajectories(0).states_size(), original->trajectories(0).states_size());

  // An imported file whose step does not match its segment is refused whole.
  records::LibraryFile bad = exported;
  bad.mutable_trajectories(0)->set_states(0, 0.5);
  EXPECT_EQ(LibraryOp(trajlib_LibraryImport, "bad", &bad), trajlib_StatusInvalidArgument);
  EXPECT_NE(last_error_.find("segment 0: its state is not its step's start_feet"),
            std::string::npos)
      << last_error_;
  bad = exported;
  bad.mutable_trajectories(0)->mutable_behaviours(1)->mutable_rows()->set_t(3, 99.0);
  EXPECT_EQ(LibraryOp(trajlib_LibraryImport, "bad", &bad), trajlib_StatusInvalidArgument);
  EXPECT_FALSE(store_->GetLibrary("bad").ok());
}

}  // namespace
}  // namespace trajlib::service
