// The Store contract (storage/store.h), run against every backend: SQLite on a real file and
// PostgreSQL in a schema of its own per test (TRAJLIB_TEST_POSTGRESQL names the database;
// deploy/test starts a throw-away cluster for it with deploy/pg-scratch). What only one backend
// has (SQLite's files, migrations of old files, backups) is tested beside it
// (sqlite_store_test.cc).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <iterator>
#include <limits>
#include <memory>
#include <mutex>
#include <ostream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "storage/postgres_store.h"
#include "storage/sqlite_store.h"
#include "tests/bench/pg_scratch.h"
#include "tests/unit/storage/store_test_support.h"

namespace trajlib::storage {
namespace {

using testing_support::AnswerWithVersion;
using testing_support::DogLibrary;
using testing_support::Fill;
using testing_support::Fnv1a64;
using testing_support::HasError;
using testing_support::Hex;
using testing_support::MazeLibrary;
using testing_support::MazeTrajectory;
using testing_support::Observations;
using testing_support::RawAccess;
using testing_support::SmallBasis;
using testing_support::TestTerrain;

namespace fs = std::filesystem;

enum class Backend { kSqlite, kPostgres };

// Test names and failure messages say which backend.
void PrintTo(Backend b, std::ostream* os) {
  *os << (b == Backend::kSqlite ? "Sqlite" : "Postgres");
}

constexpr bool kReadOnly = true;

class StoreContractTest : public testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    // The parameterised name holds '/', which no file or schema name may.
    std::string name = std::to_string(::getpid()) + "_" + info->name();
    std::replace(name.begin(), name.end(), '/', '_');
    dir_ = fs::temp_directory_path() / ("trajlib_store_contract_" + name);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    if (GetParam() == Backend::kSqlite) {
      spec_ = (dir_ / "store.db").string();
      return;
    }
    const char* base = std::getenv("TRAJLIB_TEST_POSTGRESQL");
    if (base == nullptr || *base == '\0') {
      GTEST_SKIP() << "TRAJLIB_TEST_POSTGRESQL is not set (deploy/test starts a cluster and sets "
                      "it; or deploy/pg-scratch start DIR)";
    }
    base_ = base;
    // One schema per test: tests run in parallel on one database.
    schema_ = "t_" + std::to_string(std::hash<std::string>{}(name) % 1000000000000ULL);
    scratch_ = std::make_unique<trajlib::scratch::ScratchSchema>(base_, schema_);
    if (scratch_->url().empty()) FAIL() << scratch_->error();
    // The application name lets a test find this store's connections (and cut them).
    spec_ = scratch_->url() + "&application_name=" + schema_;
  }

  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
    scratch_.reset();  // drops the schema
  }

  std::unique_ptr<Store> Open(bool read_only = false) {
    StatusOr<std::unique_ptr<Store>> store = Status::Internal("no backend");
    if (GetParam() == Backend::kSqlite) {
      SqliteOptions options;
      options.read_only = read_only;
      store = OpenSqliteStore(spec_, options);
    } else {
      PostgresOptions options;
      options.read_only = read_only;
      store = OpenPostgresStore(spec_, options);
    }
    EXPECT_TRUE(store.ok()) << store.status().ToString();
    return store.ok() ? std::move(store).value() : nullptr;
  }

  std::unique_ptr<RawAccess> Raw() {
    return GetParam() == Backend::kSqlite ? testing_support::RawSqlite(spec_)
                                          : testing_support::RawPostgres(spec_);
  }

  fs::path dir_;
  std::string base_;
  std::string schema_;
  std::unique_ptr<trajlib::scratch::ScratchSchema> scratch_;
  std::string spec_;  // the SQLite path or the PostgreSQL URL
};

TEST_P(StoreContractTest, CreateReturnsVersionOneAndGetFindsIt) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  records::Library request = MazeLibrary("maze");
  request.set_version(42);  // ignored
  auto created = store->CreateLibrary(request);
  ASSERT_TRUE(created.ok()) << created.status().ToString();
  EXPECT_EQ(created->version(), 1u);
  EXPECT_GT(created->created_unix_ms(), 1600000000000);
  EXPECT_EQ(created->description(), "test library");

  auto summary = store->GetLibrary("maze");
  ASSERT_TRUE(summary.ok()) << summary.status().ToString();
  EXPECT_EQ(summary->library().SerializeAsString(), created->SerializeAsString());
  EXPECT_EQ(summary->trajectories(), 0u);
  EXPECT_EQ(summary->pairs(), 0u);

  // A given creation time is kept.
  records::Library dated = MazeLibrary("dated");
  dated.set_created_unix_ms(12345);
  auto dated_created = store->CreateLibrary(dated);
  ASSERT_TRUE(dated_created.ok());
  EXPECT_EQ(dated_created->created_unix_ms(), 12345);
}

TEST_P(StoreContractTest, TransferBasesAreVersionedAndSurviveAReopen) {
  {
    auto store = Open();
    ASSERT_NE(store, nullptr);
    EXPECT_EQ(store->LoadTransferBasis("default").status().code(), StatusCode::kNotFound);
    EXPECT_EQ(store->PutTransferBasis(SmallBasis("default")).value(), 1u);
    records::TransferBasis again = SmallBasis("default");
    again.set_training_features(20);
    EXPECT_EQ(store->PutTransferBasis(again).value(), 2u);
    records::TransferBasis bad = SmallBasis("default");
    bad.mutable_basis()->RemoveLast();
    EXPECT_EQ(store->PutTransferBasis(bad).status().code(), StatusCode::kInvalidArgument);
    bad = SmallBasis("default");
    bad.set_mean(1, std::nan(""));
    EXPECT_EQ(store->PutTransferBasis(bad).status().code(), StatusCode::kInvalidArgument);
  }
  auto store = Open();
  ASSERT_NE(store, nullptr);
  const StatusOr<records::TransferBasis> b = store->LoadTransferBasis("default");
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  EXPECT_EQ(b->version(), 2u);  // the refused puts changed nothing
  EXPECT_EQ(b->training_features(), 20u);
  EXPECT_EQ(b->basis_size(), 6);
  EXPECT_GT(b->created_unix_ms(), 0);
  EXPECT_EQ(store->LoadTransferBasis("bad/name").status().code(), StatusCode::kInvalidArgument);
}

TEST_P(StoreContractTest, ADamagedTransferBasisIsDataLossAndCanBeReplaced) {
  {
    auto store = Open();
    ASSERT_NE(store, nullptr);
    ASSERT_TRUE(store->PutTransferBasis(SmallBasis("default")).ok());
  }
  {
    auto raw = Raw();
    raw->Exec("UPDATE transfer_bases SET record = X'0102' WHERE name = 'default'");
  }
  auto store = Open();
  ASSERT_NE(store, nullptr);
  const Status damaged = store->LoadTransferBasis("default").status();
  EXPECT_EQ(damaged.code(), StatusCode::kDataLoss);
  EXPECT_NE(damaged.message().find("transfer basis 'default'"), std::string::npos);
  EXPECT_EQ(store->PutTransferBasis(SmallBasis("default")).value(), 2u);
  EXPECT_TRUE(store->LoadTransferBasis("default").ok());
}

// A damaged or hand-edited schema version below 0 is refused, not migrated from (a migration
// from it would mark the store current over no tables).
TEST_P(StoreContractTest, ANegativeSchemaVersionIsRefused) {
  {
    auto store = Open();
    ASSERT_NE(store, nullptr);
  }
  {
    auto raw = Raw();
    raw->Exec(GetParam() == Backend::kSqlite ? "PRAGMA user_version = -1"
                                             : "UPDATE trajlib_schema SET version = -1");
  }
  const StatusOr<std::unique_ptr<Store>> store =
      GetParam() == Backend::kSqlite ? OpenSqliteStore(spec_) : OpenPostgresStore(spec_, {});
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(store.status().message().find("unknown schema version -1"), std::string::npos)
      << store.status().ToString();
}

TEST_P(StoreContractTest, CreateDuplicateIsAlreadyExists) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->CreateLibrary(MazeLibrary("maze")).ok());
  EXPECT_TRUE(HasError(store->CreateLibrary(MazeLibrary("maze")).status(),
                       StatusCode::kAlreadyExists, "library 'maze' already exists"));
  auto summary = store->GetLibrary("maze");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->library().version(), 1u);
}

TEST_P(StoreContractTest, CreateInvalidIsInvalidArgument) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  EXPECT_TRUE(HasError(store->CreateLibrary(MazeLibrary("no spaces")).status(),
                       StatusCode::kInvalidArgument, "0x20"));
  records::Library library = MazeLibrary("maze");
  library.set_robot(records::ROBOT_UNSPECIFIED);
  EXPECT_TRUE(
      HasError(store->CreateLibrary(library).status(), StatusCode::kInvalidArgument, "robot"));
  library = MazeLibrary("maze");
  library.set_state_dim(0);
  EXPECT_TRUE(HasError(store->CreateLibrary(library).status(), StatusCode::kInvalidArgument,
                       "state_dim is 0"));
  auto list = store->ListLibraries();
  ASSERT_TRUE(list.ok());
  EXPECT_TRUE(list->empty());
}

TEST_P(StoreContractTest, MissingLibraryIsNotFoundEverywhere) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->CreateLibrary(MazeLibrary("other")).ok());
  const std::string missing = "library 'nope' does not exist";
  EXPECT_TRUE(HasError(store->GetLibrary("nope").status(), StatusCode::kNotFound, missing));
  EXPECT_TRUE(HasError(store->LoadLibrary("nope").status(), StatusCode::kNotFound, missing));
  EXPECT_TRUE(HasError(store->DeleteLibrary("nope"), StatusCode::kNotFound, missing));
  std::vector<records::Trajectory> ts = {MazeTrajectory(2)};
  EXPECT_TRUE(
      HasError(store->AddTrajectories("nope", &ts).status(), StatusCode::kNotFound, missing));
  EXPECT_EQ(ts[0].id(), 0u);
  EXPECT_TRUE(HasError(store->UpdateSegments("nope", {{1, 0, 0.5, 0.5}}).status(),
                       StatusCode::kNotFound, missing));
  // The other library is untouched by all of that.
  auto other = store->GetLibrary("other");
  ASSERT_TRUE(other.ok());
  EXPECT_EQ(other->library().version(), 1u);
}

TEST_P(StoreContractTest, InvalidNamesAreInvalidArgument) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  EXPECT_TRUE(HasError(store->GetLibrary("").status(), StatusCode::kInvalidArgument, "empty"));
  EXPECT_TRUE(HasError(store->LoadLibrary(std::string(65, 'a')).status(),
                       StatusCode::kInvalidArgument, "65 bytes"));
  EXPECT_TRUE(HasError(store->DeleteLibrary(".x"), StatusCode::kInvalidArgument, "starts with"));
  std::vector<records::Trajectory> ts = {MazeTrajectory(1)};
  EXPECT_TRUE(
      HasError(store->AddTrajectories("a'b", &ts).status(), StatusCode::kInvalidArgument, "0x27"));
  EXPECT_TRUE(HasError(store->UpdateSegments("-x", {}).status(), StatusCode::kInvalidArgument,
                       "starts with '-'"));
  EXPECT_TRUE(HasError(store->AddTrajectories("maze", nullptr).status(),
                       StatusCode::kInvalidArgument, "null"));
}

TEST_P(StoreContractTest, AddTrajectoriesAssignsIdsAndBumpsVersion) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->CreateLibrary(MazeLibrary("maze")).ok());
  std::vector<records::Trajectory> first = {MazeTrajectory(3, 1), MazeTrajectory(1, 2),
                                            MazeTrajectory(5, 3)};
  first[1].set_created_unix_ms(777);
  auto v2 = store->AddTrajectories("maze", &first);
  ASSERT_TRUE(v2.ok()) << v2.status().ToString();
  EXPECT_EQ(*v2, 2u);
  EXPECT_EQ(first[0].id(), 1u);
  EXPECT_EQ(first[1].id(), 2u);
  EXPECT_EQ(first[2].id(), 3u);
  EXPECT_GT(first[0].created_unix_ms(), 1600000000000);
  EXPECT_EQ(first[1].created_unix_ms(), 777);

  std::vector<records::Trajectory> second = {MazeTrajectory(2, 4), MazeTrajectory(2, 5)};
  auto v3 = store->AddTrajectories("maze", &second);
  ASSERT_TRUE(v3.ok());
  EXPECT_EQ(*v3, 3u);
  EXPECT_EQ(second[0].id(), 4u);
  EXPECT_EQ(second[1].id(), 5u);

  auto summary = store->GetLibrary("maze");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->library().version(), 3u);
  EXPECT_EQ(summary->trajectories(), 5u);
  EXPECT_EQ(summary->pairs(), 3u + 1 + 5 + 2 + 2);

  auto file = store->LoadLibrary("maze");
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  EXPECT_EQ(file->library().version(), 3u);
  ASSERT_EQ(file->trajectories_size(), 5);
  std::vector<records::Trajectory> all = first;
  all.insert(all.end(), second.begin(), second.end());
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(file->trajectories(i).SerializeAsString(), all[i].SerializeAsString()) << i;
  }

  // An empty call is still a mutation.
  std::vector<records::Trajectory> none;
  auto v4 = store->AddTrajectories("maze", &none);
  ASSERT_TRUE(v4.ok());
  EXPECT_EQ(*v4, 4u);
}

TEST_P(StoreContractTest, InvalidTrajectoryRejectsWholeCallNamingPosition) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {2});

  struct Case {
    const char* what;
    records::Trajectory bad;
    const char* message;
  };
  std::vector<Case> cases;
  cases.push_back({"nan", MazeTrajectory(5), "trajectory 1: states[17] is NaN"});
  cases.back().bad.set_states(17, std::numeric_limits<double>::quiet_NaN());
  cases.push_back({"inf", MazeTrajectory(2), "trajectory 1: actions[3] is inf"});
  cases.back().bad.set_actions(3, std::numeric_limits<double>::infinity());
  cases.push_back(
      {"dims", MazeTrajectory(2), "trajectory 1: state_dim is 4 but trajectory has 12"});
  cases.back().bad.set_state_dim(12);
  cases.push_back({"partial", MazeTrajectory(2), "trajectory 1: states has 7 values"});
  cases.back().bad.mutable_states()->RemoveLast();
  cases.push_back({"discount", MazeTrajectory(2), "trajectory 1: discounts[0] is -1"});
  cases.back().bad.add_discounts(-1);
  cases.back().bad.add_discounts(0);
  cases.push_back({"partial discounts", MazeTrajectory(2), "trajectory 1: discounts has 1"});
  cases.back().bad.add_discounts(0);
  cases.push_back({"empty", MazeTrajectory(0), "trajectory 1: trajectory has no segments"});

  for (Case& c : cases) {
    std::vector<records::Trajectory> ts = {MazeTrajectory(3), c.bad, MazeTrajectory(1)};
    EXPECT_TRUE(HasError(store->AddTrajectories("maze", &ts).status(), StatusCode::kInvalidArgument,
                         c.message))
        << c.what;
    for (const records::Trajectory& t : ts) EXPECT_EQ(t.id(), 0u) << c.what;
  }
  auto summary = store->GetLibrary("maze");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->library().version(), 2u);
  EXPECT_EQ(summary->trajectories(), 1u);
  EXPECT_EQ(summary->pairs(), 2u);
  // Ids continue where they were: the rejected calls used none.
  std::vector<records::Trajectory> ok = {MazeTrajectory(1)};
  ASSERT_TRUE(store->AddTrajectories("maze", &ok).ok());
  EXPECT_EQ(ok[0].id(), 2u);
}

TEST_P(StoreContractTest, UpdateSegmentsSetsValuesAndBumpsVersion) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {3, 4});
  auto v = store->UpdateSegments("maze", {{1, 2, 0.5, 1.5}, {2, 0, 0.25, 0}, {1, 0, 3, 4}});
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  EXPECT_EQ(*v, 3u);
  auto file = store->LoadLibrary("maze");
  ASSERT_TRUE(file.ok());
  EXPECT_EQ(file->library().version(), 3u);
  const records::Trajectory& t1 = file->trajectories(0);
  ASSERT_EQ(t1.discounts_size(), 3);
  ASSERT_EQ(t1.penalties_size(), 3);
  EXPECT_EQ(t1.discounts(0), 3);
  EXPECT_EQ(t1.discounts(1), 0);
  EXPECT_EQ(t1.discounts(2), 0.5);
  EXPECT_EQ(t1.penalties(0), 4);
  EXPECT_EQ(t1.penalties(1), 0);
  EXPECT_EQ(t1.penalties(2), 1.5);
  const records::Trajectory& t2 = file->trajectories(1);
  ASSERT_EQ(t2.discounts_size(), 4);
  EXPECT_EQ(t2.discounts(0), 0.25);
  EXPECT_EQ(t2.penalties(0), 0);
  // States are untouched by feedback.
  EXPECT_EQ(t1.states_size(), 12);
  EXPECT_EQ(t1.states(5), 1.25);

  // A later change to the same segment overwrites it; the last change in a call wins.
  ASSERT_TRUE(store->UpdateSegments("maze", {{1, 2, 7, 7}, {1, 2, 8, 9}}).ok());
  file = store->LoadLibrary("maze");
  ASSERT_TRUE(file.ok());
  EXPECT_EQ(file->trajectories(0).discounts(2), 8);
  EXPECT_EQ(file->trajectories(0).penalties(2), 9);
  EXPECT_EQ(file->trajectories(0).discounts(0), 3);
  EXPECT_EQ(file->library().version(), 4u);
}

TEST_P(StoreContractTest, UpdateSegmentsMissingSegmentChangesNothing) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {3, 4});
  EXPECT_TRUE(HasError(store->UpdateSegments("maze", {{1, 0, 1, 1}, {9, 0, 1, 1}}).status(),
                       StatusCode::kNotFound, "library 'maze' trajectory 9 does not exist"));
  EXPECT_TRUE(
      HasError(store->UpdateSegments("maze", {{1, 0, 1, 1}, {2, 4, 1, 1}, {2, 9, 1, 1}}).status(),
               StatusCode::kNotFound, "trajectory 2 has no segment 4 (it has 4)"));
  EXPECT_TRUE(HasError(store->UpdateSegments("maze", {{0, 0, 1, 1}}).status(),
                       StatusCode::kNotFound, "trajectory 0 does not exist"));
  EXPECT_TRUE(HasError(store->UpdateSegments("maze", {{1ull << 40, 0, 1, 1}}).status(),
                       StatusCode::kNotFound, "does not exist"));
  auto file = store->LoadLibrary("maze");
  ASSERT_TRUE(file.ok());
  EXPECT_EQ(file->library().version(), 2u);
  EXPECT_EQ(file->trajectories(0).discounts_size(), 0);
  EXPECT_EQ(file->trajectories(0).penalties_size(), 0);
}

TEST_P(StoreContractTest, UpdateSegmentsRejectsBadValues) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {3});
  EXPECT_TRUE(HasError(store->UpdateSegments("maze", {{1, 0, 0, 0}, {1, 1, -0.5, 0}}).status(),
                       StatusCode::kInvalidArgument,
                       "change 1 (trajectory 1 segment 1): discount is -0.5"));
  EXPECT_TRUE(HasError(
      store->UpdateSegments("maze", {{1, 0, 0, std::numeric_limits<double>::quiet_NaN()}}).status(),
      StatusCode::kInvalidArgument, "penalty is NaN"));
  EXPECT_TRUE(HasError(
      store->UpdateSegments("maze", {{1, 0, std::numeric_limits<double>::infinity(), 0}}).status(),
      StatusCode::kInvalidArgument, "discount is inf"));
  auto summary = store->GetLibrary("maze");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->library().version(), 2u);
}

TEST_P(StoreContractTest, DeleteRemovesLibraryAndTrajectories) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {3, 4});
  Fill(*store, "keep", {1});
  ASSERT_TRUE(store->DeleteLibrary("maze").ok());
  EXPECT_TRUE(store->GetLibrary("maze").status().IsNotFound());
  EXPECT_TRUE(store->LoadLibrary("maze").status().IsNotFound());
  EXPECT_TRUE(store->DeleteLibrary("maze").IsNotFound());
  {
    auto raw = Raw();
    EXPECT_EQ(raw->Int("SELECT count(*) FROM trajectories WHERE library = 'maze'"), 0);
    EXPECT_EQ(raw->Int("SELECT count(*) FROM trajectories WHERE library = 'keep'"), 1);
  }
  // The name is free again, and the new library starts from scratch.
  auto created = store->CreateLibrary(MazeLibrary("maze"));
  ASSERT_TRUE(created.ok());
  EXPECT_EQ(created->version(), 1u);
  std::vector<records::Trajectory> ts = {MazeTrajectory(1)};
  ASSERT_TRUE(store->AddTrajectories("maze", &ts).ok());
  EXPECT_EQ(ts[0].id(), 1u);
}

TEST_P(StoreContractTest, ListIsSortedWithCounts) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "charlie", {1, 1, 1});
  Fill(*store, "alpha", {10, 20});
  Fill(*store, "Bravo", {});
  Fill(*store, "bravo", {5});
  auto list = store->ListLibraries();
  ASSERT_TRUE(list.ok()) << list.status().ToString();
  ASSERT_EQ(list->size(), 4u);
  // Byte order: upper case first.
  EXPECT_EQ((*list)[0].library().name(), "Bravo");
  EXPECT_EQ((*list)[0].trajectories(), 0u);
  EXPECT_EQ((*list)[0].pairs(), 0u);
  EXPECT_EQ((*list)[0].library().version(), 1u);
  EXPECT_EQ((*list)[1].library().name(), "alpha");
  EXPECT_EQ((*list)[1].trajectories(), 2u);
  EXPECT_EQ((*list)[1].pairs(), 30u);
  EXPECT_EQ((*list)[1].library().version(), 2u);
  EXPECT_EQ((*list)[2].library().name(), "bravo");
  EXPECT_EQ((*list)[2].pairs(), 5u);
  EXPECT_EQ((*list)[3].library().name(), "charlie");
  EXPECT_EQ((*list)[3].trajectories(), 3u);
  EXPECT_EQ((*list)[3].pairs(), 3u);
  EXPECT_EQ((*list)[3].library().state_dim(), 4u);
}

TEST_P(StoreContractTest, PersistsAcrossReopen) {
  std::string before;
  {
    auto store = Open();
    ASSERT_NE(store, nullptr);
    Fill(*store, "maze", {3, 4});
    ASSERT_TRUE(store->UpdateSegments("maze", {{2, 1, 0.5, 0.5}}).ok());
    auto file = store->LoadLibrary("maze");
    ASSERT_TRUE(file.ok());
    before = file->SerializeAsString();
  }
  auto store = Open();
  ASSERT_NE(store, nullptr);
  auto file = store->LoadLibrary("maze");
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  EXPECT_EQ(file->library().version(), 3u);
  EXPECT_EQ(file->SerializeAsString(), before);
  std::vector<records::Trajectory> ts = {MazeTrajectory(1)};
  ASSERT_TRUE(store->AddTrajectories("maze", &ts).ok());
  EXPECT_EQ(ts[0].id(), 3u);
}

TEST_P(StoreContractTest, ReadOnlyRefusesMutations) {
  {
    auto store = Open();
    ASSERT_NE(store, nullptr);
    Fill(*store, "maze", {2});
  }
  auto store = Open(kReadOnly);
  ASSERT_NE(store, nullptr);
  auto list = store->ListLibraries();
  ASSERT_TRUE(list.ok()) << list.status().ToString();
  ASSERT_EQ(list->size(), 1u);
  ASSERT_TRUE(store->LoadLibrary("maze").ok());

  const std::string refused = "store opened read-only";
  EXPECT_TRUE(HasError(store->CreateLibrary(MazeLibrary("new")).status(),
                       StatusCode::kFailedPrecondition, refused));
  EXPECT_TRUE(HasError(store->DeleteLibrary("maze"), StatusCode::kFailedPrecondition, refused));
  std::vector<records::Trajectory> ts = {MazeTrajectory(1)};
  EXPECT_TRUE(HasError(store->AddTrajectories("maze", &ts).status(),
                       StatusCode::kFailedPrecondition, refused));
  EXPECT_TRUE(HasError(store->UpdateSegments("maze", {{1, 0, 1, 1}}).status(),
                       StatusCode::kFailedPrecondition, refused));
  records::LibraryFile file;
  *file.mutable_library() = MazeLibrary("maze");
  EXPECT_TRUE(HasError(store->ImportLibrary(file, true).status(), StatusCode::kFailedPrecondition,
                       refused));
  auto summary = store->GetLibrary("maze");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->library().version(), 2u);
  EXPECT_EQ(summary->trajectories(), 1u);
}

TEST_P(StoreContractTest, CorruptTrajectoryIsDataLossAndOtherLibrariesLoad) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "bad", {2, 3, 4});
  Fill(*store, "good", {5});
  {
    auto raw = Raw();
    raw->Exec("UPDATE trajectories SET record = x'00ff' WHERE library = 'bad' AND id = 2");
  }
  EXPECT_TRUE(HasError(store->LoadLibrary("bad").status(), StatusCode::kDataLoss,
                       "library 'bad' trajectory 2: checksum mismatch"));
  EXPECT_TRUE(HasError(store->UpdateSegments("bad", {{2, 0, 1, 1}}).status(), StatusCode::kDataLoss,
                       "library 'bad' trajectory 2: checksum mismatch"));
  // Other trajectories of the library can still take feedback.
  EXPECT_TRUE(store->UpdateSegments("bad", {{3, 0, 1, 1}}).ok());
  auto good = store->LoadLibrary("good");
  ASSERT_TRUE(good.ok()) << good.status().ToString();
  EXPECT_EQ(good->trajectories_size(), 1);
  auto list = store->ListLibraries();
  ASSERT_TRUE(list.ok()) << list.status().ToString();
  EXPECT_EQ(list->size(), 2u);

  // Bytes that match their checksum but are no Trajectory.
  {
    auto raw = Raw();
    raw->Exec("UPDATE trajectories SET checksum = " +
              std::to_string(Fnv1a64(std::string("\x00\xff", 2))) +
              " WHERE library = 'bad' AND id = 2");
  }
  EXPECT_TRUE(HasError(store->LoadLibrary("bad").status(), StatusCode::kDataLoss,
                       "library 'bad' trajectory 2: does not parse"));
  // A well-formed record under the wrong row id is damage too.
  records::Trajectory other = MazeTrajectory(2);
  other.set_id(3);
  const std::string bytes = other.SerializeAsString();
  {
    auto raw = Raw();
    raw->Exec("UPDATE trajectories SET record = x'" + Hex(bytes) + "', checksum = " +
              std::to_string(Fnv1a64(bytes)) + " WHERE library = 'bad' AND id = 2");
  }
  EXPECT_TRUE(HasError(store->LoadLibrary("bad").status(), StatusCode::kDataLoss,
                       "library 'bad' trajectory 2"));
}

TEST_P(StoreContractTest, CorruptLibraryRecordIsDataLossAndReplaceRecovers) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "bad", {2});
  {
    auto raw = Raw();
    raw->Exec("UPDATE libraries SET record = x'0102' WHERE name = 'bad'");
  }
  EXPECT_TRUE(HasError(store->GetLibrary("bad").status(), StatusCode::kDataLoss,
                       "library 'bad': library record checksum mismatch"));
  EXPECT_TRUE(HasError(store->LoadLibrary("bad").status(), StatusCode::kDataLoss, "library 'bad'"));
  Fill(*store, "fine", {1});
  auto list = store->ListLibraries();  // the damaged record is listed with its error
  ASSERT_TRUE(list.ok()) << list.status().ToString();
  ASSERT_EQ(list->size(), 2u);
  EXPECT_EQ((*list)[0].library().name(), "bad");
  EXPECT_NE((*list)[0].error().find("library 'bad': library record checksum mismatch"),
            std::string::npos);
  EXPECT_EQ((*list)[0].trajectories(), 1u);
  EXPECT_EQ((*list)[1].library().name(), "fine");
  EXPECT_TRUE((*list)[1].error().empty());
  std::vector<records::Trajectory> ts = {MazeTrajectory(1)};
  EXPECT_EQ(store->AddTrajectories("bad", &ts).status().code(), StatusCode::kDataLoss);

  records::LibraryFile file;
  *file.mutable_library() = MazeLibrary("bad");
  *file.add_trajectories() = MazeTrajectory(3);
  auto version = store->ImportLibrary(file, /*replace=*/true);
  ASSERT_TRUE(version.ok()) << version.status().ToString();
  EXPECT_EQ(*version, 3u);
  auto loaded = store->LoadLibrary("bad");
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  EXPECT_EQ(loaded->trajectories_size(), 1);
}

TEST_P(StoreContractTest, ImportNewKeepsUniqueIds) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  records::LibraryFile file;
  *file.mutable_library() = MazeLibrary("imported");
  file.mutable_library()->set_version(17);  // ignored
  for (uint64_t id : {10u, 20u, 5u}) {
    records::Trajectory* t = file.add_trajectories();
    *t = MazeTrajectory(static_cast<int>(id), static_cast<double>(id));
    t->set_id(id);
  }
  auto version = store->ImportLibrary(file, /*replace=*/false);
  ASSERT_TRUE(version.ok()) << version.status().ToString();
  EXPECT_EQ(*version, 1u);
  auto loaded = store->LoadLibrary("imported");
  ASSERT_TRUE(loaded.ok());
  EXPECT_EQ(loaded->library().version(), 1u);
  EXPECT_GT(loaded->library().created_unix_ms(), 0);
  ASSERT_EQ(loaded->trajectories_size(), 3);
  EXPECT_EQ(loaded->trajectories(0).id(), 5u);
  EXPECT_EQ(loaded->trajectories(1).id(), 10u);
  EXPECT_EQ(loaded->trajectories(2).id(), 20u);
  EXPECT_EQ(loaded->trajectories(0).states_size(), 5 * 4);
  EXPECT_EQ(loaded->trajectories(2).states(0), 20.0);
  auto summary = store->GetLibrary("imported");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->pairs(), 35u);
  // New trajectories go after the largest imported id.
  std::vector<records::Trajectory> ts = {MazeTrajectory(1)};
  auto v2 = store->AddTrajectories("imported", &ts);
  ASSERT_TRUE(v2.ok());
  EXPECT_EQ(*v2, 2u);
  EXPECT_EQ(ts[0].id(), 21u);
}

TEST_P(StoreContractTest, ImportRenumbersDuplicateOrZeroIds) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  const std::vector<std::vector<uint64_t>> id_sets = {
      {3, 3, 7}, {0, 4, 9}, {1, 0xffffffffull + 1, 2}};
  for (size_t s = 0; s < id_sets.size(); ++s) {
    records::LibraryFile file;
    const std::string name = "lib" + std::to_string(s);
    *file.mutable_library() = MazeLibrary(name);
    for (size_t i = 0; i < id_sets[s].size(); ++i) {
      records::Trajectory* t = file.add_trajectories();
      *t = MazeTrajectory(1, static_cast<double>(i));
      t->set_id(id_sets[s][i]);
    }
    ASSERT_TRUE(store->ImportLibrary(file, false).ok()) << name;
    auto loaded = store->LoadLibrary(name);
    ASSERT_TRUE(loaded.ok()) << name;
    ASSERT_EQ(loaded->trajectories_size(), 3) << name;
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(loaded->trajectories(i).id(), static_cast<uint64_t>(i) + 1) << name;
      // In file order.
      EXPECT_EQ(loaded->trajectories(i).states(0), static_cast<double>(i)) << name;
    }
    std::vector<records::Trajectory> ts = {MazeTrajectory(1)};
    ASSERT_TRUE(store->AddTrajectories(name, &ts).ok());
    EXPECT_EQ(ts[0].id(), 4u) << name;
  }
}

TEST_P(StoreContractTest, ImportExistingNeedsReplace) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {1, 2, 3});
  ASSERT_TRUE(store->UpdateSegments("maze", {{1, 0, 1, 1}}).ok());  // version 3

  records::LibraryFile file;
  *file.mutable_library() = MazeLibrary("maze");
  file.mutable_library()->set_description("replacement");
  *file.add_trajectories() = MazeTrajectory(7, 100);
  EXPECT_TRUE(HasError(store->ImportLibrary(file, false).status(), StatusCode::kAlreadyExists,
                       "library 'maze' already exists"));
  auto summary = store->GetLibrary("maze");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->library().version(), 3u);
  EXPECT_EQ(summary->trajectories(), 3u);

  auto version = store->ImportLibrary(file, true);
  ASSERT_TRUE(version.ok()) << version.status().ToString();
  EXPECT_EQ(*version, 4u);
  auto loaded = store->LoadLibrary("maze");
  ASSERT_TRUE(loaded.ok());
  EXPECT_EQ(loaded->library().version(), 4u);
  EXPECT_EQ(loaded->library().description(), "replacement");
  ASSERT_EQ(loaded->trajectories_size(), 1);
  EXPECT_EQ(loaded->trajectories(0).id(), 1u);
  EXPECT_EQ(loaded->trajectories(0).states(0), 100.0);
  // Replacing with the same contents still counts as a mutation.
  auto again = store->ImportLibrary(*loaded, true);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(*again, 5u);
  // Replace of a missing library creates it.
  *file.mutable_library() = MazeLibrary("fresh");
  auto fresh = store->ImportLibrary(file, true);
  ASSERT_TRUE(fresh.ok());
  EXPECT_EQ(*fresh, 1u);
}

TEST_P(StoreContractTest, ImportInvalidStoresNothing) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {2});
  records::LibraryFile file;
  *file.mutable_library() = MazeLibrary("maze");
  *file.add_trajectories() = MazeTrajectory(2);
  *file.add_trajectories() = MazeTrajectory(2);
  file.mutable_trajectories(1)->set_action_dim(3);
  EXPECT_TRUE(HasError(store->ImportLibrary(file, true).status(), StatusCode::kInvalidArgument,
                       "trajectory 1: action_dim is 2 but trajectory has 3"));
  file.mutable_trajectories(1)->set_action_dim(2);
  file.mutable_library()->set_robot(records::ROBOT_UNSPECIFIED);
  EXPECT_TRUE(
      HasError(store->ImportLibrary(file, true).status(), StatusCode::kInvalidArgument, "robot"));
  file.mutable_library()->set_name("bad name");
  EXPECT_EQ(store->ImportLibrary(file, false).status().code(), StatusCode::kInvalidArgument);
  auto list = store->ListLibraries();
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list->size(), 1u);
  EXPECT_EQ((*list)[0].library().version(), 2u);
  EXPECT_EQ((*list)[0].trajectories(), 1u);
}

TEST_P(StoreContractTest, ReaderOnOtherConnectionSeesWholeVersions) {
  auto writer = Open();
  ASSERT_NE(writer, nullptr);
  ASSERT_TRUE(writer->CreateLibrary(MazeLibrary("maze")).ok());
  auto reader = Open(kReadOnly);
  ASSERT_NE(reader, nullptr);

  constexpr int kRounds = 60;
  constexpr int kPerRound = 2;
  constexpr int kSegments = 3;
  std::atomic<bool> done{false};
  // jthread: a failed ASSERT below returns early, and the writer must still be joined.
  std::jthread write_thread([&] {
    for (int r = 0; r < kRounds; ++r) {
      std::vector<records::Trajectory> ts;
      for (int i = 0; i < kPerRound; ++i) ts.push_back(MazeTrajectory(kSegments, r));
      auto v = writer->AddTrajectories("maze", &ts);
      EXPECT_TRUE(v.ok()) << v.status().ToString();
    }
    done = true;
  });
  int loads = 0;
  uint64_t last_version = 0;
  while (true) {
    const bool finished = done;
    auto file = reader->LoadLibrary("maze");
    ASSERT_TRUE(file.ok()) << file.status().ToString();
    const uint64_t v = file->library().version();
    EXPECT_GE(v, last_version);  // never goes back
    last_version = v;
    ASSERT_EQ(static_cast<uint64_t>(file->trajectories_size()), kPerRound * (v - 1));
    uint64_t pairs = 0;
    for (int i = 0; i < file->trajectories_size(); ++i) {
      EXPECT_EQ(file->trajectories(i).id(), static_cast<uint64_t>(i) + 1);
      pairs += file->trajectories(i).states_size() / 4;
    }
    EXPECT_EQ(pairs, kPerRound * kSegments * (v - 1));
    auto summary = reader->GetLibrary("maze");
    ASSERT_TRUE(summary.ok()) << summary.status().ToString();
    EXPECT_EQ(summary->pairs(), kPerRound * kSegments * (summary->library().version() - 1));
    ++loads;
    if (finished) break;
  }
  write_thread.join();
  EXPECT_EQ(last_version, static_cast<uint64_t>(kRounds) + 1);
  EXPECT_GE(loads, 1);
}

TEST_P(StoreContractTest, ConcurrentCallsOnOneObjectAndTwoWriters) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  auto second = Open();
  ASSERT_NE(second, nullptr);
  ASSERT_TRUE(store->CreateLibrary(MazeLibrary("maze")).ok());
  constexpr int kThreads = 4;
  constexpr int kCalls = 15;
  std::vector<std::jthread> threads;
  for (int t = 0; t < kThreads; ++t) {
    Store* target = t % 2 == 0 ? store.get() : second.get();
    threads.emplace_back([target] {
      for (int c = 0; c < kCalls; ++c) {
        std::vector<records::Trajectory> ts = {MazeTrajectory(1), MazeTrajectory(2)};
        auto v = target->AddTrajectories("maze", &ts);
        EXPECT_TRUE(v.ok()) << v.status().ToString();
        EXPECT_EQ(ts[1].id(), ts[0].id() + 1);
        EXPECT_TRUE(target->ListLibraries().ok());
      }
    });
  }
  for (std::jthread& t : threads) t.join();
  auto file = store->LoadLibrary("maze");
  ASSERT_TRUE(file.ok());
  EXPECT_EQ(file->library().version(), 1u + kThreads * kCalls);
  ASSERT_EQ(file->trajectories_size(), 2 * kThreads * kCalls);
  for (int i = 0; i < file->trajectories_size(); ++i) {
    EXPECT_EQ(file->trajectories(i).id(), static_cast<uint64_t>(i) + 1);
  }
}

// ---- observations (model update, thesis 3.3.2) -------------------------------------------------

TEST_P(StoreContractTest, RecordFeedbackStoresObservationsWithTheDiscountsInOneVersion) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {3});
  Fill(*store, "other", {1});
  EXPECT_EQ(ObservationWidth(MazeLibrary("x")), 10u);
  const std::vector<double> first = Observations(2), second = Observations(3, 7);
  auto v = store->RecordFeedback("maze", {{1, 1, 0.5, 0}}, first);
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  EXPECT_EQ(*v, 3u);  // created 1, trajectories 2, feedback 3
  v = store->RecordFeedback("maze", {}, second);
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  EXPECT_EQ(*v, 4u);
  std::vector<double> all = first;
  all.insert(all.end(), second.begin(), second.end());
  auto loaded = store->LoadObservations("maze");
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  EXPECT_EQ(*loaded, all);
  auto none = store->LoadObservations("other");
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
  auto file = store->LoadLibrary("maze");
  ASSERT_TRUE(file.ok());
  EXPECT_EQ(file->trajectories(0).discounts(1), 0.5);
  auto summary = store->GetLibrary("maze");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->observations(), 5u);
  auto list = store->ListLibraries();
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list->size(), 2u);
  EXPECT_EQ((*list)[0].observations(), 5u);
  EXPECT_EQ((*list)[1].observations(), 0u);

  // They survive closing the store, and reopening read-only reads them.
  store.reset();
  auto reopened = Open(kReadOnly);
  ASSERT_NE(reopened, nullptr);
  loaded = reopened->LoadObservations("maze");
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  EXPECT_EQ(*loaded, all);
  EXPECT_EQ(reopened->RecordFeedback("maze", {}, first).status().code(),
            StatusCode::kFailedPrecondition);
}

TEST_P(StoreContractTest, MalformedObservationsChangeNothing) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {3});
  std::vector<double> partial = Observations(1);
  partial.resize(13, 0.0);
  EXPECT_TRUE(HasError(store->RecordFeedback("maze", {{1, 0, 1, 0}}, partial).status(),
                       StatusCode::kInvalidArgument, "observations hold 13 numbers"));
  std::vector<double> nan = Observations(2);
  nan[14] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(HasError(store->RecordFeedback("maze", {{1, 0, 1, 0}}, nan).status(),
                       StatusCode::kInvalidArgument, "observations[14] is NaN"));
  // A missing segment rejects the observations that came with it: one transaction.
  EXPECT_TRUE(HasError(store->RecordFeedback("maze", {{1, 9, 1, 0}}, Observations(2)).status(),
                       StatusCode::kNotFound, "has no segment 9"));
  EXPECT_TRUE(HasError(store->RecordFeedback("nope", {}, Observations(1)).status(),
                       StatusCode::kNotFound, "library 'nope'"));
  auto summary = store->GetLibrary("maze");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->library().version(), 2u);
  EXPECT_EQ(summary->observations(), 0u);
  auto file = store->LoadLibrary("maze");
  ASSERT_TRUE(file.ok());
  EXPECT_EQ(file->trajectories(0).discounts_size(), 0);
}

TEST_P(StoreContractTest, DeleteAndReplaceDropObservationsAndDamageIsDataLoss) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {2});
  Fill(*store, "kept", {2});
  ASSERT_TRUE(store->RecordFeedback("maze", {}, Observations(2)).ok());
  ASSERT_TRUE(store->RecordFeedback("kept", {}, Observations(1)).ok());
  ASSERT_TRUE(store->RecordFeedback("kept", {}, Observations(1, 3)).ok());
  {
    auto raw = Raw();
    raw->Exec("UPDATE observations SET record = x'00ff' WHERE library = 'kept' AND id = 2");
  }
  EXPECT_TRUE(HasError(store->LoadObservations("kept").status(), StatusCode::kDataLoss,
                       "library 'kept' observation batch 2: checksum mismatch"));
  // Replacing a library replaces what was observed with it.
  auto file = store->LoadLibrary("maze");
  ASSERT_TRUE(file.ok());
  ASSERT_TRUE(store->ImportLibrary(*file, true).ok());
  auto loaded = store->LoadObservations("maze");
  ASSERT_TRUE(loaded.ok());
  EXPECT_TRUE(loaded->empty());
  ASSERT_TRUE(store->RecordFeedback("maze", {}, Observations(1)).ok());
  ASSERT_TRUE(store->DeleteLibrary("maze").ok());
  auto raw = Raw();
  EXPECT_EQ(raw->Int("SELECT count(*) FROM observations WHERE library = 'maze'"), 0);
  EXPECT_EQ(raw->Int("SELECT count(*) FROM observations WHERE library = 'kept'"), 2);
}

TEST_P(StoreContractTest, TerrainPutListLoadDelete) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  const records::Terrain rocks = TestTerrain("rocks");
  auto put = store->PutTerrain(rocks, /*replace=*/false);
  ASSERT_TRUE(put.ok()) << put.status().ToString();
  EXPECT_EQ(put->name(), "rocks");
  EXPECT_EQ(put->x0(), -0.1);
  EXPECT_EQ(put->y0(), 0.25);
  EXPECT_EQ(put->resolution(), 0.005);
  EXPECT_EQ(put->nx(), 6u);
  EXPECT_EQ(put->ny(), 4u);
  EXPECT_EQ(put->min_height(), rocks.heights(0));
  EXPECT_EQ(put->max_height(), rocks.heights(23));
  EXPECT_EQ(put->source(), "generated modular-rocks seed 3");
  EXPECT_EQ(put->description(), "test terrain");
  EXPECT_GT(put->created_unix_ms(), 1600000000000);
  EXPECT_TRUE(put->error().empty());
  records::Terrain flat = TestTerrain("flat", 3, 2, 1.0f);
  flat.set_created_unix_ms(12345);  // a given creation time is kept
  ASSERT_TRUE(store->PutTerrain(flat, false).ok());

  auto list = store->ListTerrains();
  ASSERT_TRUE(list.ok()) << list.status().ToString();
  ASSERT_EQ(list->size(), 2u);
  EXPECT_EQ((*list)[0].name(), "flat");
  EXPECT_EQ((*list)[0].created_unix_ms(), 12345);
  EXPECT_EQ((*list)[0].nx(), 3u);
  EXPECT_EQ((*list)[1].SerializeAsString(), put->SerializeAsString());

  auto loaded = store->LoadTerrain("rocks");
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  records::Terrain expected = rocks;
  expected.set_created_unix_ms(put->created_unix_ms());
  EXPECT_EQ(loaded->SerializeAsString(), expected.SerializeAsString());
  // Terrains and libraries have separate names; libraries are untouched.
  auto libraries = store->ListLibraries();
  ASSERT_TRUE(libraries.ok());
  EXPECT_TRUE(libraries->empty());

  ASSERT_TRUE(store->DeleteTerrain("rocks").ok());
  EXPECT_TRUE(HasError(store->LoadTerrain("rocks").status(), StatusCode::kNotFound,
                       "terrain 'rocks' does not exist"));
  EXPECT_TRUE(HasError(store->DeleteTerrain("rocks"), StatusCode::kNotFound,
                       "terrain 'rocks' does not exist"));
  list = store->ListTerrains();
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list->size(), 1u);
  EXPECT_EQ((*list)[0].name(), "flat");
  EXPECT_TRUE(HasError(store->LoadTerrain("a b").status(), StatusCode::kInvalidArgument,
                       "terrain name 'a b' has byte 0x20"));
  EXPECT_TRUE(
      HasError(store->DeleteTerrain(""), StatusCode::kInvalidArgument, "terrain name is empty"));
}

TEST_P(StoreContractTest, PutExistingTerrainNeedsReplace) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  auto first = store->PutTerrain(TestTerrain("rocks"), false);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  const records::Terrain other = TestTerrain("rocks", 5, 5, 2.0f);
  EXPECT_TRUE(HasError(store->PutTerrain(other, false).status(), StatusCode::kAlreadyExists,
                       "terrain 'rocks' already exists"));
  auto unchanged = store->LoadTerrain("rocks");
  ASSERT_TRUE(unchanged.ok());
  EXPECT_EQ(unchanged->nx(), 6u);
  EXPECT_EQ(unchanged->created_unix_ms(), first->created_unix_ms());

  auto replaced = store->PutTerrain(other, /*replace=*/true);
  ASSERT_TRUE(replaced.ok()) << replaced.status().ToString();
  EXPECT_EQ(replaced->nx(), 5u);
  EXPECT_FLOAT_EQ(replaced->min_height(), 1.98f);
  auto loaded = store->LoadTerrain("rocks");
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  EXPECT_EQ(loaded->heights_size(), 25);
  EXPECT_EQ(loaded->heights(0), other.heights(0));
  auto list = store->ListTerrains();
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list->size(), 1u);
  EXPECT_EQ((*list)[0].SerializeAsString(), replaced->SerializeAsString());
  // replace also creates.
  ASSERT_TRUE(store->PutTerrain(TestTerrain("new"), true).ok());
}

TEST_P(StoreContractTest, InvalidTerrainIsRejectedAndStoreUnchanged) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->PutTerrain(TestTerrain("rocks"), false).ok());
  const std::string before = store->LoadTerrain("rocks")->SerializeAsString();

  records::Terrain nan = TestTerrain("rocks", 6, 4, 5.0f);
  nan.set_heights(13, std::numeric_limits<float>::quiet_NaN());
  EXPECT_TRUE(HasError(store->PutTerrain(nan, true).status(), StatusCode::kInvalidArgument,
                       "terrain 'rocks': heights[13] is not finite"));
  records::Terrain short_heights = TestTerrain("other");
  short_heights.mutable_heights()->RemoveLast();
  EXPECT_TRUE(HasError(store->PutTerrain(short_heights, false).status(),
                       StatusCode::kInvalidArgument, "heights has 23 values but nx * ny is 24"));
  records::Terrain coarse = TestTerrain("other");
  coarse.set_resolution(2);
  EXPECT_TRUE(HasError(store->PutTerrain(coarse, false).status(), StatusCode::kInvalidArgument,
                       "resolution is 2"));
  EXPECT_TRUE(HasError(store->PutTerrain(TestTerrain("-rf"), false).status(),
                       StatusCode::kInvalidArgument, "terrain name '-rf' starts with '-'"));

  auto loaded = store->LoadTerrain("rocks");
  ASSERT_TRUE(loaded.ok());
  EXPECT_EQ(loaded->SerializeAsString(), before);
  auto list = store->ListTerrains();
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->size(), 1u);
  auto raw = Raw();
  EXPECT_EQ(raw->Int("SELECT count(*) FROM terrains"), 1);
}

TEST_P(StoreContractTest, DeleteTerrainRefusedWhileADogLibraryWasPlannedOnIt) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->PutTerrain(TestTerrain("rocks"), false).ok());
  ASSERT_TRUE(store->PutTerrain(TestTerrain("slopes"), false).ok());
  ASSERT_TRUE(store->CreateLibrary(DogLibrary("steps", "rocks")).ok());
  // A maze library's environment_id names a maze layout, even when it is spelled the same.
  records::Library maze = MazeLibrary("maze");
  maze.set_environment_id("slopes");
  ASSERT_TRUE(store->CreateLibrary(maze).ok());

  EXPECT_TRUE(HasError(store->DeleteTerrain("rocks"), StatusCode::kFailedPrecondition,
                       "terrain 'rocks' is the environment of library 'steps'"));
  EXPECT_TRUE(store->LoadTerrain("rocks").ok());
  ASSERT_TRUE(store->DeleteTerrain("slopes").ok());

  // A library record that cannot be read might name the terrain: refuse.
  ASSERT_TRUE(store->DeleteLibrary("steps").ok());
  ASSERT_TRUE(store->CreateLibrary(DogLibrary("damaged", "elsewhere")).ok());
  {
    auto raw = Raw();
    raw->Exec("UPDATE libraries SET record = x'0102' WHERE name = 'damaged'");
  }
  EXPECT_TRUE(HasError(store->DeleteTerrain("rocks"), StatusCode::kDataLoss,
                       "library 'damaged': library record is damaged"));
  EXPECT_TRUE(store->LoadTerrain("rocks").ok());
  ASSERT_TRUE(store->DeleteLibrary("damaged").ok());
  ASSERT_TRUE(store->DeleteTerrain("rocks").ok());
  auto list = store->ListTerrains();
  ASSERT_TRUE(list.ok());
  EXPECT_TRUE(list->empty());
}

TEST_P(StoreContractTest, CorruptTerrainIsDataLossAndListedWithError) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->PutTerrain(TestTerrain("bad"), false).ok());
  ASSERT_TRUE(store->PutTerrain(TestTerrain("good"), false).ok());
  {
    auto raw = Raw();
    raw->Exec("UPDATE terrains SET record = x'00ff' WHERE name = 'bad'");
  }
  EXPECT_TRUE(HasError(store->LoadTerrain("bad").status(), StatusCode::kDataLoss,
                       "terrain 'bad': checksum mismatch"));
  EXPECT_TRUE(store->LoadTerrain("good").ok());
  auto list = store->ListTerrains();
  ASSERT_TRUE(list.ok()) << list.status().ToString();
  ASSERT_EQ(list->size(), 2u);
  EXPECT_EQ((*list)[0].name(), "bad");
  EXPECT_TRUE(HasError(Status(StatusCode::kDataLoss, (*list)[0].error()), StatusCode::kDataLoss,
                       "terrain 'bad': record has 2 bytes"));
  EXPECT_EQ((*list)[0].nx(), 6u);  // the summary itself is intact
  EXPECT_EQ((*list)[0].source(), "generated modular-rocks seed 3");
  EXPECT_EQ((*list)[1].name(), "good");
  EXPECT_TRUE((*list)[1].error().empty());

  // Bytes that match their checksum but are no Terrain.
  {
    auto raw = Raw();
    raw->Exec("UPDATE terrains SET checksum = " +
              std::to_string(Fnv1a64(std::string("\x00\xff", 2))) + " WHERE name = 'bad'");
  }
  EXPECT_TRUE(HasError(store->LoadTerrain("bad").status(), StatusCode::kDataLoss,
                       "terrain 'bad': does not parse"));
  // A well-formed record of another terrain is damage too.
  const std::string bytes = TestTerrain("good").SerializeAsString();
  {
    auto raw = Raw();
    raw->Exec("UPDATE terrains SET record = x'" + Hex(bytes) +
              "', checksum = " + std::to_string(Fnv1a64(bytes)) + " WHERE name = 'bad'");
  }
  EXPECT_TRUE(HasError(store->LoadTerrain("bad").status(), StatusCode::kDataLoss, "terrain 'bad'"));
  // So is one that parses but is no grid.
  records::Terrain no_grid = TestTerrain("bad");
  no_grid.mutable_heights()->RemoveLast();
  const std::string no_grid_bytes = no_grid.SerializeAsString();
  {
    auto raw = Raw();
    raw->Exec("UPDATE terrains SET record = x'" + Hex(no_grid_bytes) +
              "', checksum = " + std::to_string(Fnv1a64(no_grid_bytes)) + " WHERE name = 'bad'");
  }
  EXPECT_TRUE(HasError(store->LoadTerrain("bad").status(), StatusCode::kDataLoss,
                       "terrain 'bad': stored record is invalid: terrain 'bad': heights has 23"));

  // A damaged summary: the listing still shows what the plain columns hold.
  {
    auto raw = Raw();
    raw->Exec("UPDATE terrains SET summary = x'0102' WHERE name = 'good'");
  }
  list = store->ListTerrains();
  ASSERT_TRUE(list.ok()) << list.status().ToString();
  ASSERT_EQ(list->size(), 2u);
  EXPECT_NE((*list)[1].error().find("terrain 'good': summary checksum mismatch"), std::string::npos)
      << (*list)[1].error();
  EXPECT_EQ((*list)[1].name(), "good");
  EXPECT_EQ((*list)[1].nx(), 6u);
  EXPECT_EQ((*list)[1].ny(), 4u);
  EXPECT_FLOAT_EQ((*list)[1].max_height(), 0.21f);
  EXPECT_TRUE((*list)[1].source().empty());

  // Replacing recovers a damaged terrain.
  ASSERT_TRUE(store->PutTerrain(TestTerrain("bad"), true).ok());
  ASSERT_TRUE(store->LoadTerrain("bad").ok());
  list = store->ListTerrains();
  ASSERT_TRUE(list.ok());
  EXPECT_TRUE((*list)[0].error().empty());
}

TEST_P(StoreContractTest, TerrainPersistsAcrossReopenAndReadOnlyStoresCannotChangeIt) {
  std::string before;
  {
    auto store = Open();
    ASSERT_NE(store, nullptr);
    ASSERT_TRUE(store->PutTerrain(TestTerrain("rocks", 40, 30), false).ok());
    auto loaded = store->LoadTerrain("rocks");
    ASSERT_TRUE(loaded.ok());
    before = loaded->SerializeAsString();
  }
  {
    auto store = Open();
    ASSERT_NE(store, nullptr);
    auto loaded = store->LoadTerrain("rocks");
    ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
    EXPECT_EQ(loaded->SerializeAsString(), before);
  }
  auto store = Open(kReadOnly);
  ASSERT_NE(store, nullptr);
  auto list = store->ListTerrains();
  ASSERT_TRUE(list.ok()) << list.status().ToString();
  EXPECT_EQ(list->size(), 1u);
  ASSERT_TRUE(store->LoadTerrain("rocks").ok());
  const std::string refused = "store opened read-only";
  EXPECT_TRUE(HasError(store->PutTerrain(TestTerrain("new"), false).status(),
                       StatusCode::kFailedPrecondition, refused));
  EXPECT_TRUE(HasError(store->DeleteTerrain("rocks"), StatusCode::kFailedPrecondition, refused));
}

TEST_P(StoreContractTest, JournaledMutationsAndTheirAnswerAreDurableTogether) {
  // Keys above 2^63 are stored as negative integers and must come back as they went in.
  const RequestKey key{0xfedcba9876543210u, 0x8000000000000001u};
  {
    auto store = Open();
    ASSERT_NE(store, nullptr);
    auto none = store->FindAnswer(key);
    ASSERT_TRUE(none.ok()) << none.status().ToString();
    EXPECT_FALSE(none->has_value());
    uint64_t version = 0;
    const Status st = store->Journaled(key, [&]() -> StatusOr<records::MutationAnswer> {
      TRAJLIB_RETURN_IF_ERROR(store->CreateLibrary(MazeLibrary("maze")).status());
      std::vector<records::Trajectory> ts = {MazeTrajectory(3, 1), MazeTrajectory(2, 2)};
      TRAJLIB_ASSIGN_OR_RETURN(version, store->AddTrajectories("maze", &ts));
      return AnswerWithVersion(version);
    });
    ASSERT_TRUE(st.ok()) << st.ToString();
    EXPECT_EQ(version, 2u);
  }
  auto store = Open();  // as a restarted server finds it
  ASSERT_NE(store, nullptr);
  auto found = store->FindAnswer(key);
  ASSERT_TRUE(found.ok()) << found.status().ToString();
  ASSERT_TRUE(found->has_value());
  EXPECT_EQ((*found)->SerializeAsString(), AnswerWithVersion(2).SerializeAsString());
  auto summary = store->GetLibrary("maze");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->trajectories(), 2u);
  EXPECT_EQ(summary->library().version(), 2u);
  // Other requests, of this client or another, have no answer.
  for (const RequestKey other :
       {RequestKey{key.client, key.request + 1}, RequestKey{1, key.request}}) {
    auto missing = store->FindAnswer(other);
    ASSERT_TRUE(missing.ok());
    EXPECT_FALSE(missing->has_value());
  }
  // A read-only store (the CLI) reads answers and cannot journal.
  auto reader = Open(kReadOnly);
  ASSERT_NE(reader, nullptr);
  auto read = reader->FindAnswer(key);
  ASSERT_TRUE(read.ok());
  EXPECT_TRUE(read->has_value());
  bool ran = false;
  EXPECT_TRUE(HasError(reader->Journaled({5, 5},
                                         [&]() -> StatusOr<records::MutationAnswer> {
                                           ran = true;
                                           return records::MutationAnswer();
                                         }),
                       StatusCode::kFailedPrecondition, "read-only"));
  EXPECT_FALSE(ran);
}

TEST_P(StoreContractTest, ARetryReachingAnotherConnectionIsAnsweredNotAppliedTwice) {
  // Two servers on one store are two connections: the answer one recorded is the other's too.
  auto first = Open();
  auto second = Open();
  ASSERT_NE(first, nullptr);
  ASSERT_NE(second, nullptr);
  Fill(*first, "maze", {3});
  const RequestKey key{0x1234, 77};
  const auto add_one = [](Store& store) {
    return [&store]() -> StatusOr<records::MutationAnswer> {
      std::vector<records::Trajectory> ts = {MazeTrajectory(2, 5)};
      TRAJLIB_ASSIGN_OR_RETURN(const uint64_t version, store.AddTrajectories("maze", &ts));
      return AnswerWithVersion(version);
    };
  };
  ASSERT_TRUE(first->Journaled(key, add_one(*first)).ok());
  auto found = second->FindAnswer(key);
  ASSERT_TRUE(found.ok()) << found.status().ToString();
  ASSERT_TRUE(found->has_value());
  EXPECT_EQ((*found)->version(), 3u);
  // Applied again through the other connection: refused, and nothing of the body is stored.
  EXPECT_TRUE(HasError(second->Journaled(key, add_one(*second)), StatusCode::kAlreadyExists,
                       "applied already"));
  auto summary = second->GetLibrary("maze");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->trajectories(), 2u);
  EXPECT_EQ(summary->library().version(), 3u);
}

TEST_P(StoreContractTest, OneRequestJournaledOnTwoConnectionsAtOnceIsAppliedOnce) {
  // A client's retry can reach a second server while the first still applies the request.
  auto first = Open();
  auto second = Open();
  ASSERT_NE(first, nullptr);
  ASSERT_NE(second, nullptr);
  Fill(*first, "maze", {3});
  constexpr int kRequests = 20;
  std::atomic<int> applied{0};
  std::atomic<int> refused{0};
  std::atomic<int> other{0};
  auto run = [&](Store* store) {
    for (int r = 0; r < kRequests; ++r) {
      const Status s = store->Journaled(
          {0x99, static_cast<uint64_t>(r)}, [store]() -> StatusOr<records::MutationAnswer> {
            std::vector<records::Trajectory> ts = {MazeTrajectory(1, 9)};
            TRAJLIB_ASSIGN_OR_RETURN(const uint64_t version, store->AddTrajectories("maze", &ts));
            return AnswerWithVersion(version);
          });
      if (s.ok()) {
        ++applied;
      } else if (s.code() == StatusCode::kAlreadyExists) {
        ++refused;
      } else {
        ++other;
        ADD_FAILURE() << s.ToString();
      }
    }
  };
  std::thread a(run, first.get());
  std::thread b(run, second.get());
  a.join();
  b.join();
  EXPECT_EQ(applied.load(), kRequests);
  EXPECT_EQ(refused.load(), kRequests);
  EXPECT_EQ(other.load(), 0);
  auto summary = first->GetLibrary("maze");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->trajectories(), 1u + kRequests);
  EXPECT_EQ(summary->library().version(), 2u + kRequests);
}

TEST_P(StoreContractTest, VerifyNamesEachDamagedRecordAndCountsTheRest) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "good", {2, 3});
  Fill(*store, "bad", {2, 3});
  ASSERT_TRUE(store->PutTerrain(TestTerrain("rocks"), false).ok());
  ASSERT_TRUE(store->PutTerrain(TestTerrain("dented"), false).ok());
  ASSERT_TRUE(store->PutTransferBasis(SmallBasis("default")).ok());
  ASSERT_TRUE(store->RecordFeedback("good", {}, Observations(3)).ok());
  ASSERT_TRUE(
      store
          ->Journaled({1, 1},
                      []() -> StatusOr<records::MutationAnswer> { return AnswerWithVersion(1); })
          .ok());
  auto clean = store->Verify();
  ASSERT_TRUE(clean.ok()) << clean.status().ToString();
  EXPECT_EQ(clean->damage_size(), 0) << clean->DebugString();
  EXPECT_EQ(clean->libraries(), 2u);
  EXPECT_EQ(clean->trajectories(), 4u);
  EXPECT_EQ(clean->terrains(), 2u);
  EXPECT_EQ(clean->observation_batches(), 1u);
  EXPECT_EQ(clean->answers(), 1u);
  EXPECT_EQ(clean->transfer_bases(), 1u);

  auto raw = Raw();
  raw->Exec("UPDATE trajectories SET record = x'00ff' WHERE library = 'bad' AND id = 2");
  raw->Exec("UPDATE terrains SET checksum = checksum + 1 WHERE name = 'dented'");
  auto report = store->Verify();
  ASSERT_TRUE(report.ok()) << report.status().ToString();
  ASSERT_EQ(report->damage_size(), 2) << report->DebugString();
  EXPECT_EQ(report->damage(0).kind(), "trajectory");
  EXPECT_EQ(report->damage(0).library(), "bad");
  EXPECT_EQ(report->damage(0).trajectory(), 2u);
  EXPECT_EQ(report->damage(0).message(), "library 'bad' trajectory 2: checksum mismatch");
  EXPECT_EQ(report->damage(1).kind(), "terrain");
  EXPECT_EQ(report->damage(1).name(), "dented");
  EXPECT_EQ(report->trajectories(), 4u);
  EXPECT_EQ(report->terrains(), 2u);
}

TEST_P(StoreContractTest, ABackupIsASqliteStoreHoldingEveryRecordAsItWas) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {2, 3, 4});
  Fill(*store, "other", {5});
  ASSERT_TRUE(store->RecordFeedback("maze", {{2, 1, 0.5, 0.25}}, Observations(2)).ok());
  ASSERT_TRUE(store->PutTerrain(TestTerrain("rocks"), false).ok());
  ASSERT_TRUE(store->CreateLibrary(DogLibrary("steps", "rocks")).ok());
  ASSERT_TRUE(store->PutTransferBasis(SmallBasis("default")).ok());
  const RequestKey key{0xfedcba9876543210u, 0x8000000000000001u};
  ASSERT_TRUE(
      store
          ->Journaled(key,
                      []() -> StatusOr<records::MutationAnswer> { return AnswerWithVersion(4); })
          .ok());
  const std::string copy = (dir_ / "copy.db").string();
  auto report = store->Backup(copy, false);
  ASSERT_TRUE(report.ok()) << report.status().ToString();
  EXPECT_EQ(report->path(), copy);
  EXPECT_EQ(report->libraries_size(), 3);
  EXPECT_EQ(report->terrains(), 1u);
  EXPECT_GT(report->bytes(), 0u);
  EXPECT_FALSE(fs::exists(copy + "-wal"));
  // A second backup to the same path needs replace, and loses nothing without it.
  EXPECT_EQ(store->Backup(copy, false).status().code(), StatusCode::kAlreadyExists);
  EXPECT_EQ(store->Backup("relative.db", false).status().code(), StatusCode::kInvalidArgument);

  SqliteOptions read_only;
  read_only.read_only = true;
  read_only.create_if_missing = false;
  auto opened = OpenSqliteStore(copy, read_only);
  ASSERT_TRUE(opened.ok()) << opened.status().ToString();
  Store& restored = **opened;
  auto want = store->ListLibraries();
  auto got = restored.ListLibraries();
  ASSERT_TRUE(want.ok() && got.ok());
  ASSERT_EQ(got->size(), want->size());
  for (size_t i = 0; i < want->size(); ++i) {
    EXPECT_EQ((*got)[i].SerializeAsString(), (*want)[i].SerializeAsString()) << i;
    const std::string& name = (*want)[i].library().name();
    auto a = store->LoadLibrary(name);
    auto b = restored.LoadLibrary(name);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(b->SerializeAsString(), a->SerializeAsString()) << name;
  }
  auto observations = restored.LoadObservations("maze");
  ASSERT_TRUE(observations.ok());
  EXPECT_EQ(*observations, Observations(2));
  auto terrain = restored.LoadTerrain("rocks");
  ASSERT_TRUE(terrain.ok());
  EXPECT_EQ(terrain->SerializeAsString(), store->LoadTerrain("rocks")->SerializeAsString());
  auto basis = restored.LoadTransferBasis("default");
  ASSERT_TRUE(basis.ok());
  EXPECT_EQ(basis->SerializeAsString(), store->LoadTransferBasis("default")->SerializeAsString());
  auto answer = restored.FindAnswer(key);
  ASSERT_TRUE(answer.ok());
  ASSERT_TRUE(answer->has_value());
  EXPECT_EQ((*answer)->version(), 4u);
  auto verified = restored.Verify();
  ASSERT_TRUE(verified.ok());
  EXPECT_EQ(verified->damage_size(), 0) << verified->DebugString();
}

// Several servers on one store (PostgreSQL) hear of each other's changes; SQLite, one server's
// file, has no watch.
TEST_P(StoreContractTest, AWatchHearsOfEveryChangeCommittedThroughAnotherStoreObject) {
  auto watched = Open();
  auto other = Open();
  ASSERT_NE(watched, nullptr);
  ASSERT_NE(other, nullptr);
  std::mutex mu;
  std::condition_variable cv;
  std::vector<StoreChange> heard;
  auto watch = watched->Watch([&](const StoreChange& c) {
    std::lock_guard<std::mutex> lock(mu);
    heard.push_back(c);
    cv.notify_all();
  });
  if (GetParam() == Backend::kSqlite) {
    EXPECT_EQ(watch.status().code(), StatusCode::kUnimplemented) << watch.status().ToString();
    return;
  }
  ASSERT_TRUE(watch.ok()) << watch.status().ToString();
  // Its own changes are not reported; a change rolled back is not either.
  Fill(*watched, "own", {2});
  EXPECT_FALSE(other
                   ->Journaled({3, 3},
                               [&]() -> StatusOr<records::MutationAnswer> {
                                 TRAJLIB_RETURN_IF_ERROR(
                                     other->CreateLibrary(MazeLibrary("rolled-back")).status());
                                 return Status::Internal("injected");
                               })
                   .ok());
  Fill(*other, "maze", {2, 3});
  ASSERT_TRUE(other->PutTerrain(TestTerrain("rocks"), false).ok());
  ASSERT_TRUE(other->PutTransferBasis(SmallBasis("default")).ok());
  ASSERT_TRUE(other->DeleteLibrary("maze").ok());
  // Work opened, claimed (not told), handed on (told), opened again (nothing changes: not told).
  WorkBatch work;
  work.key = {0x61, 1};
  work.kind = "grow";
  work.items = 1;
  work.owner = "other";
  ASSERT_TRUE(other->OpenWorkBatch(work).ok());
  auto claim = other->ClaimWork("other", 60'000);
  ASSERT_TRUE(claim.ok() && claim->has_value());
  ASSERT_TRUE(other->RenewWork(**claim, 60'000).ok());
  ASSERT_TRUE(other->RenewWork(**claim, 0).ok());
  ASSERT_TRUE(other->OpenWorkBatch(work).ok());
  using Kind = StoreChange::Kind;
  const std::vector<std::pair<Kind, std::string>> want = {
      {Kind::kLibrary, "maze"},  {Kind::kLibrary, "maze"},
      {Kind::kTerrain, "rocks"}, {Kind::kTransferBasis, "default"},
      {Kind::kLibrary, "maze"},  {Kind::kWork, "grow"},
      {Kind::kWork, "grow"}};
  std::unique_lock<std::mutex> lock(mu);
  ASSERT_TRUE(
      cv.wait_for(lock, std::chrono::seconds(5), [&] { return heard.size() >= want.size(); }))
      << heard.size() << " changes heard";
  lock.unlock();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // nothing more comes
  lock.lock();
  ASSERT_EQ(heard.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(heard[i].kind, want[i].first) << i;
    EXPECT_EQ(heard[i].name, want[i].second) << i;
  }
  lock.unlock();
  // Destroyed: nothing is reported after.
  watch->reset();
  Fill(*other, "later", {1});
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  lock.lock();
  EXPECT_EQ(heard.size(), want.size());
}

// PostgreSQL restarted, or the store's backend terminated: the call that meets the lost
// connection fails (kUnavailable), the next ones connect again and go on; SQLite has no
// connection to lose.
TEST_P(StoreContractTest, ALostConnectionIsMadeAgainByTheNextCall) {
  if (GetParam() == Backend::kSqlite) GTEST_SKIP() << "a file: no connection to lose";
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {2});
  auto raw = Raw();
  const int64_t cut = raw->Int(
      "SELECT count(pg_terminate_backend(pid)) FROM pg_stat_activity WHERE application_name = '" +
      schema_ + "' AND pid <> pg_backend_pid()");
  ASSERT_GE(cut, 1);
  const Status first = store->GetLibrary("maze").status();
  if (!first.ok()) {
    EXPECT_EQ(first.code(), StatusCode::kUnavailable) << first.ToString();
  }
  auto again = store->GetLibrary("maze");
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_EQ(again->trajectories(), 1u);
  // Writes too, with their statements prepared again on the new connection.
  std::vector<records::Trajectory> ts = {MazeTrajectory(3, 7)};
  auto version = store->AddTrajectories("maze", &ts);
  ASSERT_TRUE(version.ok()) << version.status().ToString();
  EXPECT_EQ(*version, 3u);
}

// ---- shared batch work ------------------------------------------------------------------------

WorkBatch Batch(RequestKey key, uint32_t items, const std::string& owner = "server-a") {
  WorkBatch b;
  b.key = key;
  b.kind = "test";
  b.spec = std::string("spec\0bytes", 10);
  b.items = items;
  b.owner = owner;
  return b;
}

TEST_P(StoreContractTest, AClaimOfOneKindTakesThatKindsItemsAlone) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  // The older batch is of the other kind: a claim of any kind would take it first.
  WorkBatch transfer = Batch({0x52, 1}, 2);
  transfer.kind = "transfer-batch";
  WorkBatch grow = Batch({0x52, 2}, 1);
  grow.kind = "grow";
  ASSERT_TRUE(store->OpenWorkBatch(transfer).ok());
  ASSERT_TRUE(store->OpenWorkBatch(grow).ok());
  auto g = store->ClaimWork("server-a", 60'000, {}, "grow");
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  ASSERT_TRUE(g->has_value());
  EXPECT_EQ((*g)->batch.request, 2u);
  auto none = store->ClaimWork("server-a", 60'000, {}, "grow");
  ASSERT_TRUE(none.ok()) << none.status().ToString();
  EXPECT_FALSE(none->has_value());
  EXPECT_FALSE(store->ClaimWork("server-a", 60'000, {}, "other")->has_value());
  for (uint32_t i = 0; i < 2; ++i) {
    auto t = store->ClaimWork("server-a", 60'000);  // any kind
    ASSERT_TRUE(t.ok() && t->has_value());
    EXPECT_EQ((*t)->batch.request, 1u);
    EXPECT_EQ((*t)->index, i);
  }
}

TEST_P(StoreContractTest, AWorkBatchIsOpenedOnceAndEachItemClaimedOnce) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  const RequestKey key{0x51, 7};
  auto opened = store->OpenWorkBatch(Batch(key, 3));
  ASSERT_TRUE(opened.ok()) << opened.status().ToString();
  EXPECT_TRUE(*opened);
  // A retry of its request, perhaps through another server: nothing changes.
  auto again = store->OpenWorkBatch(Batch(key, 5, "server-b"));
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_FALSE(*again);
  std::vector<uint32_t> claimed;
  std::vector<WorkItem> claims;
  for (int i = 0; i < 3; ++i) {
    auto item = store->ClaimWork("server-a", 60'000);
    ASSERT_TRUE(item.ok()) << item.status().ToString();
    ASSERT_TRUE(item->has_value());
    EXPECT_EQ((*item)->batch.client, key.client);
    EXPECT_EQ((*item)->batch.request, key.request);
    EXPECT_EQ((*item)->state, WorkItem::State::kRunning);
    EXPECT_EQ((*item)->attempts, 1u);
    claimed.push_back((*item)->index);
    claims.push_back(**item);
  }
  EXPECT_EQ(claimed, (std::vector<uint32_t>{0, 1, 2}));
  auto none = store->ClaimWork("server-a", 60'000);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());
  ASSERT_TRUE(store->FinishWork(claims[0], WorkItem::State::kDone, "row 0").ok());
  ASSERT_TRUE(store->FinishWork(claims[1], WorkItem::State::kFailed, "why").ok());
  // Finished once: not again, and not as a state that is not final.
  EXPECT_TRUE(HasError(store->FinishWork(claims[0], WorkItem::State::kDone, "x"),
                       StatusCode::kFailedPrecondition, "no longer running"));
  EXPECT_TRUE(HasError(store->FinishWork(claims[2], WorkItem::State::kRunning, ""),
                       StatusCode::kInvalidArgument, "not final"));
  // Only its own claim finishes an item: not another server's name, not another claim's number.
  WorkItem forged = claims[2];
  forged.owner = "server-b";
  EXPECT_TRUE(HasError(store->FinishWork(forged, WorkItem::State::kDone, ""),
                       StatusCode::kFailedPrecondition, "no longer running"));
  forged = claims[2];
  forged.attempts = 2;
  EXPECT_TRUE(HasError(store->RenewWork(forged, 1000).status(), StatusCode::kFailedPrecondition,
                       "no longer running"));
  auto items = store->ListWork(key);
  ASSERT_TRUE(items.ok()) << items.status().ToString();
  ASSERT_EQ(items->size(), 3u);
  EXPECT_EQ((*items)[0].state, WorkItem::State::kDone);
  EXPECT_EQ((*items)[0].result, "row 0");
  EXPECT_EQ((*items)[0].owner, "server-a");
  EXPECT_GE((*items)[0].finished_unix_ms, (*items)[0].started_unix_ms);
  EXPECT_EQ((*items)[1].state, WorkItem::State::kFailed);
  EXPECT_EQ((*items)[1].result, "why");
  EXPECT_EQ((*items)[2].state, WorkItem::State::kRunning);
  auto batch = store->LoadWorkBatch(key);
  ASSERT_TRUE(batch.ok()) << batch.status().ToString();
  EXPECT_EQ(batch->spec, std::string("spec\0bytes", 10));
  EXPECT_EQ(batch->owner, "server-a");
  EXPECT_EQ(batch->items, 3u);
  EXPECT_EQ(batch->counts[static_cast<int>(WorkItem::State::kDone)], 1u);
  EXPECT_EQ(batch->counts[static_cast<int>(WorkItem::State::kFailed)], 1u);
  EXPECT_EQ(batch->counts[static_cast<int>(WorkItem::State::kRunning)], 1u);
  // Another store object (another server) lists it the same.
  auto other = Open();
  ASSERT_NE(other, nullptr);
  auto listed = other->ListWorkBatches();
  ASSERT_TRUE(listed.ok()) << listed.status().ToString();
  ASSERT_EQ(listed->size(), 1u);
  EXPECT_EQ((*listed)[0].kind, "test");
  EXPECT_TRUE((*listed)[0].spec.empty());
  EXPECT_EQ((*listed)[0].counts[static_cast<int>(WorkItem::State::kRunning)], 1u);
  // Refusals.
  EXPECT_TRUE(HasError(store->OpenWorkBatch(Batch({0, 1}, 1)).status(),
                       StatusCode::kInvalidArgument, "key"));
  EXPECT_TRUE(HasError(store->OpenWorkBatch(Batch({1, 1}, 0)).status(),
                       StatusCode::kInvalidArgument, "items"));
  EXPECT_TRUE(HasError(store->OpenWorkBatch(Batch({1, 1}, kMaxWorkItems + 1)).status(),
                       StatusCode::kInvalidArgument, "items"));
  EXPECT_TRUE(HasError(store->LoadWorkBatch({9, 9}).status(), StatusCode::kNotFound, "9:9"));
  EXPECT_TRUE(HasError(store->ListWork({9, 9}).status(), StatusCode::kNotFound, "9:9"));
}

// A server that stops renewing (it died) loses its item once the lease runs out: another
// claims it, and the first can neither renew nor finish it any more.
TEST_P(StoreContractTest, AnItemWhoseLeaseRanOutIsTakenOverAndItsFormerOwnerCannotFinishIt) {
  auto a = Open();
  auto b = Open();
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  const RequestKey key{0x52, 1};
  ASSERT_TRUE(a->OpenWorkBatch(Batch(key, 1)).ok());
  auto first = a->ClaimWork("server-a", 50);
  ASSERT_TRUE(first.ok() && first->has_value()) << first.status().ToString();
  // Renewed while it lasts: still a's.
  auto renewed = a->RenewWork(**first, 50);
  ASSERT_TRUE(renewed.ok()) << renewed.status().ToString();
  EXPECT_FALSE(*renewed);
  auto held = b->ClaimWork("server-b", 60'000);
  ASSERT_TRUE(held.ok());
  EXPECT_FALSE(held->has_value());
  std::this_thread::sleep_for(std::chrono::milliseconds(120));
  auto taken = b->ClaimWork("server-b", 60'000);
  ASSERT_TRUE(taken.ok()) << taken.status().ToString();
  ASSERT_TRUE(taken->has_value());
  EXPECT_EQ((*taken)->index, 0u);
  EXPECT_EQ((*taken)->attempts, 2u);
  EXPECT_TRUE(HasError(a->RenewWork(**first, 50).status(), StatusCode::kFailedPrecondition,
                       "no longer running"));
  // What a's late finish stored with it is rolled back with it.
  Fill(*a, "maze", {2});
  const Status late = a->Journaled({}, [&]() -> StatusOr<records::MutationAnswer> {
    std::vector<records::Trajectory> ts = {MazeTrajectory(3, 1)};
    TRAJLIB_RETURN_IF_ERROR(a->AddTrajectories("maze", &ts).status());
    TRAJLIB_RETURN_IF_ERROR(a->FinishWork(**first, WorkItem::State::kDone, "a"));
    return records::MutationAnswer{};
  });
  EXPECT_EQ(late.code(), StatusCode::kFailedPrecondition) << late.ToString();
  EXPECT_EQ(b->GetLibrary("maze")->trajectories(), 1u);
  ASSERT_TRUE(b->FinishWork(**taken, WorkItem::State::kDone, "b").ok());
  // A restarted server's first act on a store it holds alone: its predecessor's claims end.
  const RequestKey second{0x52, 2};
  ASSERT_TRUE(a->OpenWorkBatch(Batch(second, 1)).ok());
  ASSERT_TRUE(a->ClaimWork("dead", 3'600'000).ok());
  auto blocked = b->ClaimWork("server-b", 60'000);
  ASSERT_TRUE(blocked.ok());
  EXPECT_FALSE(blocked->has_value());
  ASSERT_TRUE(b->ExpireWorkLeases().ok());
  auto again = b->ClaimWork("server-b", 60'000);
  ASSERT_TRUE(again.ok() && again->has_value()) << again.status().ToString();
  EXPECT_EQ((*again)->attempts, 2u);
  // A server that stops hands its item on: renewed with no lease, the next claim takes it.
  ASSERT_TRUE(b->RenewWork(**again, 0).ok());
  auto handed = a->ClaimWork("server-a", 60'000);
  ASSERT_TRUE(handed.ok() && handed->has_value()) << handed.status().ToString();
  EXPECT_EQ((*handed)->attempts, 3u);
  auto items = a->ListWork(key);
  ASSERT_TRUE(items.ok());
  EXPECT_EQ((*items)[0].owner, "server-b");
  EXPECT_EQ((*items)[0].result, "b");
}

// Several servers claiming at once (two store objects, two threads each) take every item
// exactly once between them.
TEST_P(StoreContractTest, ServersClaimingAtOnceTakeEveryItemOnce) {
  auto a = Open();
  auto b = Open();
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  constexpr uint32_t kItems = 60;
  ASSERT_TRUE(a->OpenWorkBatch(Batch({0x53, 1}, kItems / 2)).ok());
  ASSERT_TRUE(b->OpenWorkBatch(Batch({0x53, 2}, kItems / 2)).ok());
  std::mutex mutex;
  std::vector<int> taken(kItems, 0);
  auto run = [&](Store* store, const std::string& owner) {
    for (;;) {
      auto item = store->ClaimWork(owner, 60'000);
      ASSERT_TRUE(item.ok()) << item.status().ToString();
      if (!item->has_value()) return;
      const uint32_t slot = ((*item)->batch.request - 1) * (kItems / 2) + (*item)->index;
      {
        std::lock_guard<std::mutex> lock(mutex);
        ++taken[slot];
      }
      ASSERT_TRUE(store->FinishWork(**item, WorkItem::State::kDone, owner).ok());
    }
  };
  std::thread t1(run, a.get(), "a1"), t2(run, a.get(), "a2"), t3(run, b.get(), "b1"),
      t4(run, b.get(), "b2");
  t1.join();
  t2.join();
  t3.join();
  t4.join();
  for (uint32_t i = 0; i < kItems; ++i) EXPECT_EQ(taken[i], 1) << "item " << i;
  auto listed = a->ListWorkBatches();
  ASSERT_TRUE(listed.ok());
  ASSERT_EQ(listed->size(), 2u);
  // The oldest batch first.
  EXPECT_EQ((*listed)[0].key.request, 1u);
  for (const WorkBatch& w : *listed) {
    EXPECT_EQ(w.counts[static_cast<int>(WorkItem::State::kDone)], kItems / 2);
  }
}

// A cancelled batch has nothing to claim; its pending items are cancelled, the worker of a
// running one hears of it at its renewal, and a running item abandoned by its worker is
// cancelled once its lease has run out.
TEST_P(StoreContractTest, ACancelledBatchHasNothingToClaimAndItsWorkersAreTold) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  const RequestKey key{0x54, 3};
  ASSERT_TRUE(store->OpenWorkBatch(Batch(key, 4)).ok());
  auto kept = store->ClaimWork("server-a", 60'000, key);
  auto abandoned = store->ClaimWork("server-b", 30, key);
  ASSERT_TRUE(kept.ok() && kept->has_value());
  ASSERT_TRUE(abandoned.ok() && abandoned->has_value());
  ASSERT_TRUE(store->CancelWorkBatch(key).ok());
  EXPECT_TRUE(HasError(store->CancelWorkBatch({7, 7}), StatusCode::kNotFound, "7:7"));
  auto renewed = store->RenewWork(**kept, 60'000);
  ASSERT_TRUE(renewed.ok()) << renewed.status().ToString();
  EXPECT_TRUE(*renewed);
  std::this_thread::sleep_for(std::chrono::milliseconds(80));
  auto none = store->ClaimWork("server-c", 60'000);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());
  ASSERT_TRUE(store->FinishWork(**kept, WorkItem::State::kCancelled, "").ok());
  auto batch = store->LoadWorkBatch(key);
  ASSERT_TRUE(batch.ok());
  EXPECT_TRUE(batch->cancelled);
  EXPECT_EQ(batch->counts[static_cast<int>(WorkItem::State::kCancelled)], 4u);
  // Claims of one batch alone leave the others.
  ASSERT_TRUE(store->OpenWorkBatch(Batch({0x54, 4}, 1)).ok());
  auto other = store->ClaimWork("server-a", 60'000, {0x54, 5});
  ASSERT_TRUE(other.ok());
  EXPECT_FALSE(other->has_value());
}

// The work tables belong to the store: a read-only store claims nothing.
TEST_P(StoreContractTest, AReadOnlyStoreOpensAndClaimsNoWork) {
  {
    auto store = Open();
    ASSERT_NE(store, nullptr);
    ASSERT_TRUE(store->OpenWorkBatch(Batch({0x55, 1}, 1)).ok());
  }
  auto reader = Open(kReadOnly);
  ASSERT_NE(reader, nullptr);
  EXPECT_EQ(reader->OpenWorkBatch(Batch({0x55, 2}, 1)).status().code(),
            StatusCode::kFailedPrecondition);
  EXPECT_EQ(reader->ClaimWork("r", 1000).status().code(), StatusCode::kFailedPrecondition);
  auto listed = reader->ListWorkBatches();
  ASSERT_TRUE(listed.ok()) << listed.status().ToString();
  EXPECT_EQ(listed->size(), 1u);
}

INSTANTIATE_TEST_SUITE_P(Backends, StoreContractTest,
                         testing::Values(Backend::kSqlite, Backend::kPostgres),
                         [](const testing::TestParamInfo<Backend>& info) {
                           return info.param == Backend::kSqlite ? "Sqlite" : "Postgres";
                         });

}  // namespace
}  // namespace trajlib::storage
