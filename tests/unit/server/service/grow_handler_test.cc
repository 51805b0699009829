// Tests of the grow service as shared work (server/service/grow_handler.cc) and of the batch
// workers under it (batch_workers.cc), called directly on a real SQLite store: a growth request
// is one work item planned by a grow worker and answered from its outcome; a copy of it is
// answered alike; a request whose dead server left its item running is planned again by the
// next server and answered once; refusals open nothing, a request of client 0 is planned under a
// key of the server's own; workers claim their kind of work alone, and a halt stops what they hold
// and claims nothing more.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "idl/dds/entity.h"
#include "server/service/batch_workers.h"
#include "server/service/services.h"
#include "storage/clock.h"
#include "storage/sqlite_store.h"
#include "tests/support/maze_libraries.h"
#include "tests/support/server_process.h"

namespace trajlib::service {
namespace {

using dds::Sample;
using State = storage::WorkItem::State;

class GrowHandlerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto s = storage::OpenSqliteStore(dir_.path() + "/store.db");
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    store_ = std::move(s).value();
    records::Library lib = testing::Brio8HolesLibrary("maze");
    lib.set_state_dim(4);
    lib.set_action_dim(2);
    lib.set_environment_id("brio-8-holes");
    ASSERT_TRUE(store_->CreateLibrary(lib).ok());
  }

  void Start(const std::string& owner = "local") {
    HandlerOptions options;
    options.grow.workers = 1;
    options.work.owner = owner;
    services_ = std::make_unique<Services>(store_.get(), &registry_, options);
    ASSERT_EQ(services_->LoadAll(), 1u);
  }

  struct Answer {
    int32_t status = -1;
    std::string error;
    uint32_t added = 0;
    uint32_t tried = 0;
    uint64_t version = 0;
    uint64_t pairs = 0;
  };

  static void Fill(trajlib_GrowRequest* req, storage::RequestKey key, uint32_t extra) {
    req->client_id = key.client;
    req->request_id = key.request;
    dds::CopyString(req->library, "maze");
    req->mode = trajlib_GrowInitial;
    req->extra = extra;
    req->seed = 7;
  }

  Answer Grow(storage::RequestKey key, uint32_t extra = 1) {
    Sample<trajlib_GrowRequest> req(&trajlib_GrowRequest_desc);
    Sample<trajlib_GrowReply> rep(&trajlib_GrowReply_desc);
    Fill(req.get(), key, extra);
    services_->grow().Handle(*req, rep.get());
    return {rep->status,  std::string(dds::ViewString(rep->error)),
            rep->added,   rep->tried,
            rep->version, rep->pairs};
  }

  uint64_t Trajectories() {
    auto lib = store_->GetLibrary("maze");
    EXPECT_TRUE(lib.ok()) << lib.status().ToString();
    return lib.ok() ? lib->trajectories() : 0;
  }

  testing::TempDir dir_;
  std::unique_ptr<storage::Store> store_;
  LibraryRegistry registry_;
  std::unique_ptr<Services> services_;
};

TEST_F(GrowHandlerTest, AGrowthIsOneWorkItemAndItsCopyIsAnsweredAlike) {
  Start();
  const storage::RequestKey key{0x71, 1};
  const Answer first = Grow(key);
  ASSERT_EQ(first.status, trajlib_StatusOk) << first.error;
  ASSERT_GE(first.added, 1u);
  EXPECT_EQ(Trajectories(), first.added);
  auto batches = store_->ListWorkBatches();
  ASSERT_TRUE(batches.ok()) << batches.status().ToString();
  ASSERT_EQ(batches->size(), 1u);
  EXPECT_EQ((*batches)[0].kind, kGrowWorkKind);
  EXPECT_EQ((*batches)[0].owner, "local");
  auto items = store_->ListWork(key);
  ASSERT_TRUE(items.ok()) << items.status().ToString();
  ASSERT_EQ(items->size(), 1u);
  EXPECT_EQ((*items)[0].state, State::kDone);
  EXPECT_EQ((*items)[0].attempts, 1u);
  EXPECT_EQ(services_->grow().workers().options().kind, kGrowWorkKind);
  // A copy of the request (a client's retry): the same answer, nothing planned or added again.
  const Answer again = Grow(key);
  EXPECT_EQ(again.status, trajlib_StatusOk) << again.error;
  EXPECT_EQ(again.added, first.added);
  EXPECT_EQ(again.version, first.version);
  EXPECT_EQ(again.pairs, first.pairs);
  EXPECT_EQ(Trajectories(), first.added);
}

TEST_F(GrowHandlerTest, AGrowthThatAddedNothingIsAnsweredAgainFromItsWork) {
  Start();
  // From a state in a hole alone: nothing to plan from, nothing added, nothing journaled.
  Sample<trajlib_GrowRequest> req(&trajlib_GrowRequest_desc);
  Sample<trajlib_GrowReply> rep(&trajlib_GrowReply_desc);
  Fill(req.get(), {0x75, 4}, 0);
  req->mode = trajlib_GrowFrom;
  const std::vector<double> hole = {0.0315, 0.1865, 0, 0};
  dds::AssignSequence(req->states, hole.data(), static_cast<uint32_t>(hole.size()));
  services_->grow().Handle(*req, rep.get());
  ASSERT_EQ(rep->status, trajlib_StatusOk) << dds::ViewString(rep->error);
  EXPECT_EQ(rep->added, 0u);
  const std::string planner_status(dds::ViewString(rep->planner_status));
  auto journaled = store_->FindAnswer({0x75, 4});
  ASSERT_TRUE(journaled.ok());
  EXPECT_FALSE(journaled->has_value());
  // Its copy joins the finished work and is answered from its outcome, not planned again.
  Sample<trajlib_GrowReply> again(&trajlib_GrowReply_desc);
  services_->grow().Handle(*req, again.get());
  EXPECT_EQ(again->status, trajlib_StatusOk) << dds::ViewString(again->error);
  EXPECT_EQ(again->tried, rep->tried);
  EXPECT_EQ(std::string(dds::ViewString(again->planner_status)), planner_status);
  auto items = store_->ListWork({0x75, 4});
  ASSERT_TRUE(items.ok());
  ASSERT_EQ(items->size(), 1u);
  EXPECT_EQ((*items)[0].attempts, 1u);
  EXPECT_EQ(Trajectories(), 0u);
}

TEST_F(GrowHandlerTest, AGrowthItsDeadServerLeftRunningIsPlannedByTheNextAndAnsweredOnce) {
  // A server opened the request's work, claimed it and died: its lease runs out.
  const storage::RequestKey key{0x72, 9};
  storage::WorkBatch batch;
  batch.key = key;
  batch.kind = kGrowWorkKind;
  batch.owner = "dead";
  batch.items = 1;
  records::GrowSpec spec;
  spec.set_library("maze");
  spec.set_mode(trajlib_GrowInitial);
  spec.set_extra(1);
  spec.set_seed(7);
  batch.spec = spec.SerializeAsString();
  ASSERT_TRUE(store_->OpenWorkBatch(batch).ok());
  auto dead = store_->ClaimWork("dead", 300, {}, kGrowWorkKind);
  ASSERT_TRUE(dead.ok() && dead->has_value());
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  // The next server: the client's copy of the request joins the open work, which this server's
  // worker takes over.
  Start("next");
  const Answer answer = Grow(key);
  ASSERT_EQ(answer.status, trajlib_StatusOk) << answer.error;
  ASSERT_GE(answer.added, 1u);
  EXPECT_EQ(Trajectories(), answer.added);
  auto items = store_->ListWork(key);
  ASSERT_TRUE(items.ok());
  ASSERT_EQ(items->size(), 1u);
  EXPECT_EQ((*items)[0].state, State::kDone);
  EXPECT_EQ((*items)[0].owner, "next");
  EXPECT_EQ((*items)[0].attempts, 2u);
  // The dead server's claim cannot finish it any more.
  EXPECT_EQ(store_->FinishWork(**dead, State::kDone, "").code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(Trajectories(), answer.added);
}

// A request id that names open work of another growth (another library, count or seed) is
// refused: it would answer from work it did not ask for.
TEST_F(GrowHandlerTest, AGrowthWhoseIdNamesOtherWorkIsRefusedAndPlansNothing) {
  Start();
  storage::WorkBatch batch;
  batch.key = {0x76, 1};
  batch.kind = kGrowWorkKind;
  batch.owner = "other";
  batch.items = 1;
  records::GrowSpec spec;
  spec.set_library("maze");
  spec.set_mode(trajlib_GrowInitial);
  spec.set_extra(5);
  spec.set_seed(7);
  batch.spec = spec.SerializeAsString();
  ASSERT_TRUE(store_->OpenWorkBatch(batch).ok());
  const Answer a = Grow({0x76, 1}, /*extra=*/1);
  EXPECT_EQ(a.status, trajlib_StatusFailedPrecondition) << a.error;
  EXPECT_NE(a.error.find("growth request 118:1 names work of another request"), std::string::npos)
      << a.error;
  EXPECT_EQ(Trajectories(), 0u);
  // Work of another kind under a growth's key is refused too, whatever its spec.
  batch.key = {0x76, 2};
  batch.kind = "transfer-batch";
  ASSERT_TRUE(store_->OpenWorkBatch(batch).ok());
  const Answer b = Grow({0x76, 2}, /*extra=*/5);
  EXPECT_EQ(b.status, trajlib_StatusFailedPrecondition) << b.error;
  EXPECT_NE(b.error.find("names work of another kind (transfer-batch)"), std::string::npos)
      << b.error;
}

TEST_F(GrowHandlerTest, RefusalsOpenNoWork) {
  Start();
  Sample<trajlib_GrowRequest> req(&trajlib_GrowRequest_desc);
  Sample<trajlib_GrowReply> rep(&trajlib_GrowReply_desc);
  Fill(req.get(), {0x73, 1}, 1);
  req->mode = 9;
  services_->grow().Handle(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusInvalidArgument);
  req->mode = trajlib_GrowFrom;
  const std::vector<double> five = {0.1, 0.1, 0, 0, 0.1};
  dds::AssignSequence(req->states, five.data(), static_cast<uint32_t>(five.size()));
  services_->grow().Handle(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusInvalidArgument);
  EXPECT_NE(std::string(dds::ViewString(rep->error)).find("5 numbers"), std::string::npos);
  dds::CopyString(req->library, "nope");
  req->mode = trajlib_GrowInitial;
  services_->grow().Handle(*req, rep.get());
  EXPECT_EQ(rep->status, trajlib_StatusNotFound);
  auto batches = store_->ListWorkBatches();
  ASSERT_TRUE(batches.ok());
  EXPECT_TRUE(batches->empty());
  EXPECT_EQ(Trajectories(), 0u);
}

TEST_F(GrowHandlerTest, AGrowthOfClientZeroIsPlannedUnderAKeyOfTheServersOwn) {
  Start();
  const Answer a = Grow({0, 3});
  ASSERT_EQ(a.status, trajlib_StatusOk) << a.error;
  EXPECT_GE(a.added, 1u);
  auto batches = store_->ListWorkBatches();
  ASSERT_TRUE(batches.ok());
  ASSERT_EQ(batches->size(), 1u);
  EXPECT_NE((*batches)[0].key.client, 0u);
  // Its request names nothing to join: a second one is planned again.
  const Answer b = Grow({0, 3});
  ASSERT_EQ(b.status, trajlib_StatusOk) << b.error;
  EXPECT_EQ(Trajectories(), uint64_t{a.added} + b.added);
}

// ---- the batch workers ------------------------------------------------------------------------

TEST_F(GrowHandlerTest, WorkersClaimTheirKindAloneAndAHaltStopsWhatTheyHold) {
  auto open = [&](storage::RequestKey key, const char* kind) {
    storage::WorkBatch b;
    b.key = key;
    b.kind = kind;
    b.owner = "test";
    b.items = 1;
    ASSERT_TRUE(store_->OpenWorkBatch(b).ok());
  };
  open({0x74, 1}, "other");
  open({0x74, 2}, "mine");
  std::atomic<int> ran{0};
  std::atomic<uint64_t> request{0};
  std::atomic<bool> holding{false};
  BatchWorkerOptions options;
  options.kind = "mine";
  options.claims.owner = "w";
  BatchWorkers workers(store_.get(), options, [&](HeldWork& held) {
    request = held.item.batch.request;
    ++ran;
    holding = true;
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (!held.stop && std::chrono::steady_clock::now() < end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    EXPECT_FALSE(held.cancelled);
    EXPECT_FALSE(held.lost);
    workers.HandOn(held);
  });
  const uint64_t ended = workers.ended();
  workers.Wake();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!holding && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(holding);
  EXPECT_EQ(request.load(), 2u);
  EXPECT_TRUE(workers.Holds({0x74, 2}, 0));
  EXPECT_FALSE(workers.Holds({0x74, 1}, 0));
  const auto halted = std::chrono::steady_clock::now();
  workers.Halt();
  workers.WaitEnded(ended, std::chrono::milliseconds(10'000));
  EXPECT_LT(std::chrono::steady_clock::now() - halted, std::chrono::seconds(5));
  EXPECT_EQ(workers.ended(), ended + 1);
  // Handed on: the item waits for the next claim; the other kind's was never claimed.
  auto mine = store_->ListWork({0x74, 2});
  ASSERT_TRUE(mine.ok());
  EXPECT_EQ((*mine)[0].state, State::kRunning);
  EXPECT_LT((*mine)[0].lease_until_unix_ms, storage::NowUnixMs() + 1);
  auto other = store_->ListWork({0x74, 1});
  ASSERT_TRUE(other.ok());
  EXPECT_EQ((*other)[0].state, State::kPending);
  // Halted workers claim nothing more, though the handed-on item is claimable.
  workers.Wake();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(ran.load(), 1);
  workers.Stop();
}

}  // namespace
}  // namespace trajlib::service
