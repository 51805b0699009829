// Tests of the dog's services (server/service/terrain_handler.cc, footstep_handler.cc and the
// repeated-step feedback of feedback_handler.cc), called directly with wire samples on a real
// SQLite store: terrains, footstep planning into a step library, repeated-step penalties, and
// the errors of bad requests (which change nothing).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "drivers/dog/body_pose.h"
#include "drivers/dog/step_record.h"
#include "drivers/dog/terrain_record.h"
#include "idl/dds/entity.h"
#include "idl/dds/payload.h"
#include "server/service/services.h"
#include "storage/sqlite_store.h"
#include "tests/support/server_process.h"

namespace trajlib::service {
namespace {

using dds::Sample;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

class DogHandlersTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto s = storage::OpenSqliteStore(dir_.path() + "/store.db");
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    store_ = std::move(s).value();
    services_ = std::make_unique<Services>(store_.get(), &registry_, HandlerOptions{});
    services_->LoadAll();
    // 1.2 m x 0.6 m of flat ground at 1 cm.
    terrain_ = dog::Heightmap(0.0, -0.3, 0.01, 121, 61, 0.0);
    ASSERT_EQ(TerrainOp(trajlib_TerrainImport, "flat", &terrain_), trajlib_StatusOk);
    ASSERT_EQ(CreateStepLibrary("steps", "flat"), trajlib_StatusOk);
  }

  int32_t TerrainOp(int32_t op, const std::string& name, const dog::Heightmap* map = nullptr,
                    bool replace = false, records::TerrainList* list = nullptr,
                    storage::RequestKey key = {}) {
    Sample<trajlib_TerrainRequest> req(&trajlib_TerrainRequest_desc);
    Sample<trajlib_TerrainReply> rep(&trajlib_TerrainReply_desc);
    req->client_id = key.client;
    req->request_id = key.request;
    req->op = op;
    dds::CopyString(req->name, name);
    req->replace = replace;
    if (map != nullptr) {
      EXPECT_TRUE(dds::SetPayload(dog::TerrainToRecord(*map, name, "test"), &req->payload).ok());
    }
    services_->terrain().Handle(*req, rep.get());
    if (list != nullptr) {
      EXPECT_TRUE(dds::ParsePayload(rep->payload, list));
    }
    last_error_ = std::string(dds::ViewString(rep->error));
    return rep->status;
  }

  int32_t CreateStepLibrary(const std::string& name, const std::string& terrain) {
    Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
    Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
    req->op = trajlib_LibraryCreate;
    dds::CopyString(req->name, name);
    req->robot = trajlib_RobotDog;
    dds::CopyString(req->kind, "step");
    dds::CopyString(req->environment_id, terrain);
    services_->library().Handle(*req, rep.get());
    return rep->status;
  }

  // The home stance with the trunk over (x, y), feet resting on the flat terrain.
  static std::vector<double> Home(double x, double y) {
    std::vector<double> feet;
    for (dog::Leg leg : dog::kAllLegs) {
      const Eigen::Vector3d n = dog::NominalFoot(leg);
      for (double v : {x + n.x(), y + n.y(), dog::kFootRadius}) feet.push_back(v);
    }
    return feet;
  }

  struct Plan {
    int32_t status = -1;
    std::string error;
    std::string planner_status;
    std::vector<double> steps;
    uint64_t trajectory = 0;
    uint64_t version = 0;
  };
  Plan PlanSteps(const std::vector<double>& start, double goal_x, bool add,
                 const std::string& library = "steps", storage::RequestKey key = {},
                 double max_slope = 0, double time_limit_s = 1) {
    Sample<trajlib_FootstepRequest> req(&trajlib_FootstepRequest_desc);
    Sample<trajlib_FootstepReply> rep(&trajlib_FootstepReply_desc);
    req->client_id = key.client;
    req->request_id = key.request;
    dds::CopyString(req->library, library);
    dds::AssignSequence(req->start, start.data(), static_cast<uint32_t>(start.size()));
    req->goal_x = goal_x;
    req->goal_y = 0;
    req->goal_radius = 0.05;
    req->first_leg = 0;
    req->time_limit_s = time_limit_s;
    req->max_slope = max_slope;
    req->add = add;
    services_->footstep().Handle(*req, rep.get());
    Plan p;
    p.status = rep->status;
    p.error = std::string(dds::ViewString(rep->error));
    p.planner_status = std::string(dds::ViewString(rep->planner_status));
    p.steps.assign(rep->steps._buffer, rep->steps._buffer + rep->steps._length);
    p.trajectory = rep->trajectory;
    p.version = rep->version;
    return p;
  }

  // Plans 0.8 m on flat ground with add (the anytime search uses its whole second) and, while
  // it plans, imports `file` over the library "steps". Returns the plan; *status and *version:
  // the import's reply.
  Plan PlanWhileReplacing(const records::LibraryFile& file, int32_t* status, uint64_t* version) {
    Plan plan;
    std::thread planner([&] { plan = PlanSteps(Home(0.2, 0.0), 1.0, /*add=*/true); });
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    Sample<trajlib_LibraryRequest> req(&trajlib_LibraryRequest_desc);
    Sample<trajlib_LibraryReply> rep(&trajlib_LibraryReply_desc);
    req->op = trajlib_LibraryImport;
    dds::CopyString(req->name, "steps");
    req->replace = true;
    EXPECT_TRUE(dds::SetPayload(file, &req->payload).ok());
    services_->library().Handle(*req, rep.get());
    planner.join();
    EXPECT_EQ(rep->status, trajlib_StatusOk) << dds::ViewString(rep->error);
    *status = rep->status;
    *version = rep->version;
    return plan;
  }

  // The server restarts: a new connection to the same store file, an empty registry, new
  // handlers that load the libraries (and an empty reply cache, as a new process has).
  void Restart() {
    services_.reset();
    store_.reset();
    auto s = storage::OpenSqliteStore(dir_.path() + "/store.db");
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    store_ = std::move(s).value();
    restarted_registry_ = std::make_unique<LibraryRegistry>();
    services_ =
        std::make_unique<Services>(store_.get(), restarted_registry_.get(), HandlerOptions{});
    services_->LoadAll();
  }
  LibraryRegistry& registry() { return restarted_registry_ ? *restarted_registry_ : registry_; }

  void Query(const std::vector<double>& state, trajlib_PolicyReply* rep) {
    Sample<trajlib_PolicyRequest> req(&trajlib_PolicyRequest_desc);
    dds::CopyString(req->library, "steps");
    dds::AssignSequence(req->state, state.data(), static_cast<uint32_t>(state.size()));
    services_->policy().Handle(*req, rep);
  }

  trajlib::testing::TempDir dir_;
  std::unique_ptr<storage::Store> store_;
  LibraryRegistry registry_;
  std::unique_ptr<LibraryRegistry> restarted_registry_;  // after Restart
  std::unique_ptr<Services> services_;
  dog::Heightmap terrain_;
  std::string last_error_;
};

TEST_F(DogHandlersTest, TerrainsAreStoredListedAndProtectedWhileALibraryUsesThem) {
  records::TerrainList list;
  ASSERT_EQ(TerrainOp(trajlib_TerrainList, "", nullptr, false, &list), trajlib_StatusOk);
  ASSERT_EQ(list.terrains_size(), 1);
  EXPECT_EQ(list.terrains(0).name(), "flat");
  EXPECT_EQ(list.terrains(0).nx(), 121u);
  EXPECT_EQ(TerrainOp(trajlib_TerrainImport, "flat", &terrain_), trajlib_StatusAlreadyExists);
  EXPECT_EQ(TerrainOp(trajlib_TerrainDelete, "flat"), trajlib_StatusFailedPrecondition);
  EXPECT_NE(last_error_.find("steps"), std::string::npos) << last_error_;
  EXPECT_EQ(TerrainOp(trajlib_TerrainGet, "nope"), trajlib_StatusNotFound);
  EXPECT_EQ(TerrainOp(77, "flat"), trajlib_StatusInvalidArgument);
}

TEST_F(DogHandlersTest, AMalformedTerrainIsRejectedAndNothingIsStored) {
  dog::Heightmap bad = terrain_;
  bad.at(3, 4) = kNaN;
  EXPECT_EQ(TerrainOp(trajlib_TerrainImport, "bad", &bad), trajlib_StatusInvalidArgument);
  Sample<trajlib_TerrainRequest> req(&trajlib_TerrainRequest_desc);
  Sample<trajlib_TerrainReply> rep(&trajlib_TerrainReply_desc);
  req->op = trajlib_TerrainImport;
  dds::CopyString(req->name, "junk");
  const uint8_t junk[] = {0xff, 0xff, 0xff};
  dds::AssignSequence(req->payload, junk, 3);
  services_->terrain().Handle(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusInvalidArgument);
  records::TerrainList list;
  ASSERT_EQ(TerrainOp(trajlib_TerrainList, "", nullptr, false, &list), trajlib_StatusOk);
  EXPECT_EQ(list.terrains_size(), 1);
}

TEST_F(DogHandlersTest, APlanJoinsTheLibraryAndItsFirstStepAnswersTheStart) {
  const std::vector<double> start = Home(0.2, 0.0);
  const Plan p = PlanSteps(start, 0.45, /*add=*/true);
  ASSERT_EQ(p.status, trajlib_StatusOk) << p.error;
  EXPECT_EQ(p.planner_status, "EXACT_SOLUTION");
  ASSERT_GE(p.steps.size(), 8u);
  ASSERT_EQ(p.steps.size() % 4, 0u);
  EXPECT_EQ(p.trajectory, 1u);
  EXPECT_EQ(p.steps[0], 0.0);  // FL first, as asked

  Sample<trajlib_PolicyReply> rep(&trajlib_PolicyReply_desc);
  Query(start, rep.get());
  ASSERT_EQ(rep->status, trajlib_StatusOk);
  EXPECT_EQ(rep->segment, (uint64_t{1} << 32) | 0);
  EXPECT_NEAR(rep->distance, 0.0, 1e-12);
  ASSERT_EQ(rep->action._length, 4u);
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(rep->action._buffer[i], p.steps[i]);

  // Stored: the library reloads from the store with the same step.
  auto file = store_->LoadLibrary("steps");
  ASSERT_TRUE(file.ok());
  ASSERT_EQ(file->trajectories_size(), 1);
  auto stored = dog::TrajectorySteps(file->trajectories(0));
  ASSERT_TRUE(stored.ok()) << stored.status().ToString();
  EXPECT_EQ(stored->steps.size(), p.steps.size() / 4);

  // Without add nothing joins.
  const Plan q = PlanSteps(start, 0.45, /*add=*/false);
  ASSERT_EQ(q.status, trajlib_StatusOk);
  EXPECT_EQ(q.trajectory, 0u);
  EXPECT_EQ(q.version, p.version);
}

// A client that retries a planning request with add after the server applied it and restarted
// (the reply was lost) gets the first plan and its trajectory id; the plan joins once.
TEST_F(DogHandlersTest, ARetriedPlanReachingARestartedServerJoinsTheLibraryOnce) {
  const std::vector<double> start = Home(0.2, 0.0);
  const storage::RequestKey key{0x5eed5eed5eed5eedu, 41};
  const Plan first = PlanSteps(start, 0.45, /*add=*/true, "steps", key);
  ASSERT_EQ(first.status, trajlib_StatusOk) << first.error;
  EXPECT_EQ(first.trajectory, 1u);

  Restart();

  const Plan retried = PlanSteps(start, 0.45, /*add=*/true, "steps", key);
  ASSERT_EQ(retried.status, trajlib_StatusOk) << retried.error;
  EXPECT_EQ(retried.trajectory, first.trajectory);
  EXPECT_EQ(retried.version, first.version);
  EXPECT_EQ(retried.planner_status, first.planner_status);
  EXPECT_EQ(retried.steps, first.steps);
  auto file = store_->LoadLibrary("steps");
  ASSERT_TRUE(file.ok());
  EXPECT_EQ(file->trajectories_size(), 1);
  EXPECT_EQ(registry().Find("steps")->version(), first.version);

  // The client's next request plans again and adds again.
  const Plan next = PlanSteps(start, 0.45, /*add=*/true, "steps", {key.client, key.request + 1});
  ASSERT_EQ(next.status, trajlib_StatusOk) << next.error;
  EXPECT_EQ(next.trajectory, 2u);
  EXPECT_EQ(next.version, first.version + 1);

  // Terrain imports and deletes retried after a restart are answered as the first time
  // (not ALREADY_EXISTS, not NOT_FOUND).
  const storage::RequestKey put{key.client, 50}, del{key.client, 51};
  ASSERT_EQ(TerrainOp(trajlib_TerrainImport, "other", &terrain_, false, nullptr, put),
            trajlib_StatusOk)
      << last_error_;
  ASSERT_EQ(TerrainOp(trajlib_TerrainImport, "gone", &terrain_), trajlib_StatusOk);
  ASSERT_EQ(TerrainOp(trajlib_TerrainDelete, "gone", nullptr, false, nullptr, del),
            trajlib_StatusOk);
  Restart();
  EXPECT_EQ(TerrainOp(trajlib_TerrainImport, "other", &terrain_, false, nullptr, put),
            trajlib_StatusOk)
      << last_error_;
  EXPECT_EQ(TerrainOp(trajlib_TerrainDelete, "gone", nullptr, false, nullptr, del),
            trajlib_StatusOk)
      << last_error_;
  EXPECT_EQ(TerrainOp(trajlib_TerrainImport, "other", &terrain_), trajlib_StatusAlreadyExists);
  EXPECT_EQ(TerrainOp(trajlib_TerrainDelete, "gone"), trajlib_StatusNotFound);
}

// A plan is made outside the mutation lock; when its library is imported again (replaced)
// meanwhile, the plan joins the library the store holds now, and memory holds the same.
TEST_F(DogHandlersTest, APlanAddedWhileItsLibraryIsReplacedJoinsTheLibraryInMemoryToo) {
  auto original = store_->LoadLibrary("steps");
  ASSERT_TRUE(original.ok()) << original.status().ToString();
  const std::vector<double> start = Home(0.2, 0.0);
  int32_t imported = -1;
  uint64_t import_version = 0;
  const Plan plan = PlanWhileReplacing(*original, &imported, &import_version);
  ASSERT_EQ(imported, trajlib_StatusOk);
  ASSERT_EQ(plan.status, trajlib_StatusOk) << plan.error;
  ASSERT_GT(plan.trajectory, 0u);
  EXPECT_GT(plan.version, import_version);  // the plan came after the replacement

  auto stored = store_->LoadLibrary("steps");
  ASSERT_TRUE(stored.ok());
  ASSERT_EQ(stored->trajectories_size(), 1);
  const auto memory = registry_.Find("steps");
  ASSERT_NE(memory, nullptr);
  EXPECT_EQ(memory->version(), stored->library().version());
  EXPECT_EQ(memory->pairs(), static_cast<size_t>(stored->trajectories(0).states_size() / 12));
  Sample<trajlib_PolicyReply> answer(&trajlib_PolicyReply_desc);
  Query(start, answer.get());
  EXPECT_EQ(answer->status, trajlib_StatusOk) << dds::ViewString(answer->error);
  EXPECT_EQ(answer->segment >> 32, plan.trajectory);
}

// A planner is built per terrain and slope limit a request names; the server keeps only the few
// most recently used, so requests that each name another slope cannot fill its memory.
TEST_F(DogHandlersTest, OnlyAFewFootstepPlannersAreKept) {
  const std::vector<double> start = Home(0.2, 0.0);
  for (int i = 0; i < 10; ++i) {
    const Plan p = PlanSteps(start, 0.3, /*add=*/false, "steps", {}, 0.30 + 0.001 * i, 0.05);
    ASSERT_EQ(p.status, trajlib_StatusOk) << p.error;
    EXPECT_LE(services_->footstep().planners(), HandlerOptions{}.footstep.max_footstep_planners);
  }
  EXPECT_EQ(services_->footstep().planners(), HandlerOptions{}.footstep.max_footstep_planners);
  // Replacing the terrain forgets its planners.
  ASSERT_EQ(TerrainOp(trajlib_TerrainImport, "flat", &terrain_, /*replace=*/true), trajlib_StatusOk)
      << last_error_;
  EXPECT_EQ(services_->footstep().planners(), 0u);
}

// When the server stops, a plan in progress ends at once with its anytime answer, not when its
// (here ten-minute) time limit runs out.
TEST_F(DogHandlersTest, StoppingEndsAPlanInProgressWithWhatItHas) {
  const std::vector<double> start = Home(0.2, 0.0);
  Plan plan;
  const auto began = std::chrono::steady_clock::now();
  std::thread planner(
      [&] { plan = PlanSteps(start, 1.0, /*add=*/true, "steps", {}, 0, /*time_limit_s=*/600); });
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  services_->StopPlanning();
  planner.join();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  EXPECT_LT(seconds, 3.0);
  ASSERT_EQ(plan.status, trajlib_StatusOk) << plan.error;
  EXPECT_EQ(plan.planner_status, "EXACT_SOLUTION");
  EXPECT_GT(plan.trajectory, 0u);  // a plan made before the stop is kept, as at a timeout
  // Later plans end at once too.
  const Plan later = PlanSteps(start, 1.0, /*add=*/false, "steps", {}, 0, 600);
  EXPECT_NE(later.planner_status, "EXACT_SOLUTION");
}

// Replaced meanwhile by a library on another terrain, the library does not take a plan made on
// the first terrain: the request fails and the new library stays as it was imported.
TEST_F(DogHandlersTest, APlanForAReplacedTerrainDoesNotJoinTheLibraryThatReplacedIt) {
  ASSERT_EQ(TerrainOp(trajlib_TerrainImport, "other", &terrain_), trajlib_StatusOk);
  auto original = store_->LoadLibrary("steps");
  ASSERT_TRUE(original.ok()) << original.status().ToString();
  records::LibraryFile elsewhere = *original;
  elsewhere.mutable_library()->set_environment_id("other");
  int32_t imported = -1;
  uint64_t import_version = 0;
  const Plan plan = PlanWhileReplacing(elsewhere, &imported, &import_version);
  ASSERT_EQ(imported, trajlib_StatusOk);
  EXPECT_EQ(plan.status, trajlib_StatusFailedPrecondition) << plan.error;
  EXPECT_NE(plan.error.find("replaced"), std::string::npos) << plan.error;
  EXPECT_EQ(plan.trajectory, 0u);
  auto stored = store_->LoadLibrary("steps");
  ASSERT_TRUE(stored.ok());
  EXPECT_EQ(stored->library().environment_id(), "other");
  EXPECT_EQ(stored->trajectories_size(), 0);
  EXPECT_EQ(stored->library().version(), import_version);
  EXPECT_EQ(registry_.Find("steps")->pairs(), 0u);
}

TEST_F(DogHandlersTest, ImpossibleStartsGetAClearErrorAndChangeNothing) {
  std::vector<double> nan = Home(0.2, 0.0);
  nan[4] = kNaN;
  Plan p = PlanSteps(nan, 0.45, true);
  EXPECT_EQ(p.status, trajlib_StatusInvalidArgument);
  EXPECT_NE(p.error.find("start[4]"), std::string::npos) << p.error;

  p = PlanSteps(Home(5.0, 0.0), 5.3, true);  // off the terrain
  EXPECT_EQ(p.status, trajlib_StatusInvalidArgument);
  EXPECT_NE(p.error.find("INVALID_START"), std::string::npos) << p.error;

  std::vector<double> stretched = Home(0.2, 0.0);
  stretched[0] += 0.25;  // FL far ahead of its hip
  p = PlanSteps(stretched, 0.45, true);
  EXPECT_EQ(p.status, trajlib_StatusInvalidArgument);
  EXPECT_NE(p.error.find("FL"), std::string::npos) << p.error;

  std::vector<double> floating = Home(0.2, 0.0);
  floating[2] += 0.1;  // FL in the air
  p = PlanSteps(floating, 0.45, true);
  EXPECT_EQ(p.status, trajlib_StatusInvalidArgument);

  p = PlanSteps(std::vector<double>(11, 0.0), 0.45, true);
  EXPECT_EQ(p.status, trajlib_StatusInvalidArgument);

  p = PlanSteps(Home(0.2, 0.0), 0.45, true, "nope");
  EXPECT_EQ(p.status, trajlib_StatusNotFound);

  auto summary = store_->GetLibrary("steps");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->trajectories(), 0u);
  EXPECT_EQ(summary->library().version(), 1u);
}

TEST_F(DogHandlersTest, PlanningNeedsAStepLibraryOnAStoredTerrain) {
  ASSERT_EQ(CreateStepLibrary("lost", "no-such-terrain"), trajlib_StatusOk);
  Plan p = PlanSteps(Home(0.2, 0.0), 0.45, true, "lost");
  EXPECT_EQ(p.status, trajlib_StatusFailedPrecondition);
  EXPECT_NE(p.error.find("no-such-terrain"), std::string::npos) << p.error;
}

TEST_F(DogHandlersTest, ARepeatedStepIsPenalisedSoThatTheSecondBestAnswersNext) {
  const std::vector<double> start = Home(0.2, 0.0);
  ASSERT_EQ(PlanSteps(start, 0.45, true).status, trajlib_StatusOk);
  ASSERT_EQ(PlanSteps(Home(0.22, 0.01), 0.45, true).status, trajlib_StatusOk);
  Sample<trajlib_PolicyReply> first(&trajlib_PolicyReply_desc);
  Query(start, first.get());
  ASSERT_EQ(first->status, trajlib_StatusOk);
  const uint64_t best = first->segment;

  Sample<trajlib_FeedbackRequest> req(&trajlib_FeedbackRequest_desc);
  Sample<trajlib_FeedbackReply> rep(&trajlib_FeedbackReply_desc);
  dds::CopyString(req->library, "steps");
  req->outcome = trajlib_OutcomeRepeated;
  dds::AssignSequence(req->segments, &best, 1);
  dds::AssignSequence(req->state, start.data(), 12);
  services_->feedback().Handle(*req, rep.get());
  ASSERT_EQ(rep->status, trajlib_StatusOk) << dds::ViewString(rep->error);
  EXPECT_GT(rep->penalty, 0.0);

  Sample<trajlib_PolicyReply> again(&trajlib_PolicyReply_desc);
  Query(start, again.get());
  ASSERT_EQ(again->status, trajlib_StatusOk);
  EXPECT_NE(again->segment, best);
  // The penalty is stored: a new server on the same store answers the same.
  auto file = store_->LoadLibrary("steps");
  ASSERT_TRUE(file.ok());
  double stored = 0;
  for (const auto& t : file->trajectories()) {
    if (t.id() == (best >> 32) && t.penalties_size() > 0) {
      stored = t.penalties(static_cast<int>(best & 0xffffffffu));
    }
  }
  EXPECT_DOUBLE_EQ(stored, rep->penalty);

  // Retried after a restart, the same request (a trajlib client's, with its ids) is answered
  // with the penalty it set and does not raise it again.
  req->client_id = 0x7777;
  req->request_id = 5;
  services_->feedback().Handle(*req, rep.get());
  ASSERT_EQ(rep->status, trajlib_StatusOk) << dds::ViewString(rep->error);
  const double penalty = rep->penalty;
  const uint64_t version = rep->version;
  Restart();
  rep->penalty = 0;
  services_->feedback().Handle(*req, rep.get());
  ASSERT_EQ(rep->status, trajlib_StatusOk) << dds::ViewString(rep->error);
  EXPECT_EQ(rep->penalty, penalty);
  EXPECT_EQ(rep->version, version);
  EXPECT_EQ(registry().Find("steps")->version(), version);
  EXPECT_EQ(registry().Find("steps")->GetSegment(best)->penalty, penalty);
  req->client_id = 0;

  // Two segments or a NaN state: rejected, nothing changes.
  const uint64_t two[] = {best, best + 1};
  dds::AssignSequence(req->segments, two, 2);
  services_->feedback().Handle(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusInvalidArgument);
  std::vector<double> bad = start;
  bad[0] = kNaN;
  dds::AssignSequence(req->segments, &best, 1);
  dds::AssignSequence(req->state, bad.data(), 12);
  services_->feedback().Handle(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusInvalidArgument);
}

// A value-function policy (exp-dp-library) is served, never grown: planned trajectories would mix
// into the DP policy.
TEST_F(DogHandlersTest, AValuePolicyLibraryIsNotGrown) {
  records::LibraryFile file;
  file.mutable_library()->set_name("dp");
  file.mutable_library()->set_robot(records::ROBOT_MAZE);
  file.mutable_library()->set_kind("value-policy");
  std::ifstream layout(trajlib::testing::SourceDir() + "/drivers/maze/data/brio-8-holes.json");
  file.mutable_library()->set_environment(
      std::string(std::istreambuf_iterator<char>(layout), std::istreambuf_iterator<char>()));
  records::Trajectory* t = file.add_trajectories();
  t->set_state_dim(4);
  t->set_action_dim(2);
  for (double v : {0.1, 0.1, 0.0, 0.0}) t->add_states(v);
  for (double v : {0.001, 0.0}) t->add_actions(v);
  const std::string bytes = file.SerializeAsString();
  Sample<trajlib_LibraryRequest> lreq(&trajlib_LibraryRequest_desc);
  Sample<trajlib_LibraryReply> lrep(&trajlib_LibraryReply_desc);
  lreq->op = trajlib_LibraryImport;
  dds::CopyString(lreq->name, "dp");
  lreq->robot = trajlib_RobotMaze;
  dds::AssignSequence(lreq->payload, reinterpret_cast<const uint8_t*>(bytes.data()),
                      static_cast<uint32_t>(bytes.size()));
  services_->library().Handle(*lreq, lrep.get());
  ASSERT_EQ(lrep->status, trajlib_StatusOk) << dds::ViewString(lrep->error);

  Sample<trajlib_GrowRequest> req(&trajlib_GrowRequest_desc);
  Sample<trajlib_GrowReply> rep(&trajlib_GrowReply_desc);
  dds::CopyString(req->library, "dp");
  req->mode = trajlib_GrowInitial;
  services_->grow().Handle(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusFailedPrecondition);
  EXPECT_NE(std::string(dds::ViewString(rep->error)).find("value-function policy"),
            std::string::npos);
}

}  // namespace
}  // namespace trajlib::service
