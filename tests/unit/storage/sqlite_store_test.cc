// Tests of storage/sqlite_store.cc: the Store contract on real files, including damaged ones.
#include "storage/sqlite_store.h"

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

namespace trajlib::storage {
namespace {

namespace fs = std::filesystem;

testing::AssertionResult HasError(const Status& status, StatusCode code, const std::string& text) {
  if (status.code() != code) {
    return testing::AssertionFailure()
           << "expected " << StatusCodeName(code) << ", got " << status.ToString();
  }
  if (status.message().find(text) == std::string::npos) {
    return testing::AssertionFailure()
           << "message '" << status.message() << "' does not contain '" << text << "'";
  }
  return testing::AssertionSuccess();
}

records::Library MazeLibrary(const std::string& name) {
  records::Library library;
  library.set_name(name);
  library.set_robot(records::ROBOT_MAZE);
  library.set_kind("trajectory");
  library.set_environment_id("maze-7x7");
  library.set_state_dim(4);
  library.set_action_dim(2);
  for (double w : {100.0, 100.0, 10.0, 10.0}) library.mutable_metric()->add_weights(w);
  library.set_description("test library");
  return library;
}

// Values depend on `base` so that trajectories are told apart after a round trip.
records::Trajectory MazeTrajectory(int segments, double base = 0) {
  records::Trajectory t;
  t.set_origin(records::ORIGIN_PLANNER);
  t.set_state_dim(4);
  t.set_action_dim(2);
  for (int i = 0; i < segments * 4; ++i) t.add_states(base + 0.25 * i);
  for (int i = 0; i < segments * 2; ++i) t.add_actions(base - 0.5 * i);
  t.set_note("planner " + std::to_string(base));
  return t;
}

// Direct access to the database file, to damage it or inspect it behind the store's back.
class RawDb {
 public:
  explicit RawDb(const std::string& path) {
    if (sqlite3_open(path.c_str(), &db_) != SQLITE_OK) ADD_FAILURE() << sqlite3_errmsg(db_);
    sqlite3_busy_timeout(db_, 5000);
  }
  RawDb(const RawDb&) = delete;
  RawDb& operator=(const RawDb&) = delete;
  ~RawDb() { sqlite3_close(db_); }

  void Exec(const std::string& sql) {
    char* error = nullptr;
    const int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &error);
    EXPECT_EQ(rc, SQLITE_OK) << sql << ": " << (error != nullptr ? error : "");
    sqlite3_free(error);
  }

  int64_t Int(const std::string& sql) {
    sqlite3_stmt* stmt = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt, nullptr), SQLITE_OK)
        << sqlite3_errmsg(db_);
    int64_t value = -1;
    if (sqlite3_step(stmt) == SQLITE_ROW) value = sqlite3_column_int64(stmt, 0);
    sqlite3_finalize(stmt);
    return value;
  }

  std::string Text(const std::string& sql) {
    sqlite3_stmt* stmt = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt, nullptr), SQLITE_OK)
        << sqlite3_errmsg(db_);
    std::string value;
    if (sqlite3_step(stmt) == SQLITE_ROW) {
      value = reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0));
    }
    sqlite3_finalize(stmt);
    return value;
  }

 private:
  sqlite3* db_ = nullptr;
};

// The checksum the store documents: 64-bit FNV-1a.
int64_t Fnv1a64(const std::string& bytes) {
  uint64_t h = 0xcbf29ce484222325u;
  for (char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3u;
  }
  return static_cast<int64_t>(h);
}

std::string Hex(const std::string& bytes) {
  constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  for (char c : bytes) {
    out += kDigits[static_cast<unsigned char>(c) >> 4];
    out += kDigits[static_cast<unsigned char>(c) & 0xf];
  }
  return out;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

class SqliteStoreTest : public testing::Test {
 protected:
  void SetUp() override {
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("trajlib_storage_" + std::to_string(::getpid()) + "_" +
                                        info->test_suite_name() + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    path_ = (dir_ / "store.db").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::unique_ptr<Store> Open(SqliteOptions options = {}) {
    auto store = OpenSqliteStore(path_, options);
    EXPECT_TRUE(store.ok()) << store.status().ToString();
    return store.ok() ? std::move(store).value() : nullptr;
  }

  // A library `name` holding trajectories of the given segment counts.
  void Fill(Store& store, const std::string& name, const std::vector<int>& segments) {
    ASSERT_TRUE(store.CreateLibrary(MazeLibrary(name)).ok());
    std::vector<records::Trajectory> ts;
    for (size_t i = 0; i < segments.size(); ++i) ts.push_back(MazeTrajectory(segments[i], i));
    if (!ts.empty()) {
      ASSERT_TRUE(store.AddTrajectories(name, &ts).ok());
    }
  }

  fs::path dir_;
  std::string path_;
};

TEST_F(SqliteStoreTest, CreateReturnsVersionOneAndGetFindsIt) {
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

// A transfer basis of 3-sample features with 2 components.
records::TransferBasis SmallBasis(const std::string& name) {
  records::TransferBasis b;
  b.set_name(name);
  b.set_feature_size(3);
  for (double v : {0.1, 0.2, 0.3}) b.add_mean(v);
  b.set_components(2);
  for (double v : {1.0, 0.0, 0.0, 0.0, 1.0, 0.0}) b.add_basis(v);
  for (double v : {0.7, 0.95, 1.0}) b.add_energy(v);
  b.set_training_features(10);
  b.add_terrains("rocks-1");
  return b;
}

TEST_F(SqliteStoreTest, TransferBasesAreVersionedAndSurviveAReopen) {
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

TEST_F(SqliteStoreTest, ADamagedTransferBasisIsDataLossAndCanBeReplaced) {
  {
    auto store = Open();
    ASSERT_NE(store, nullptr);
    ASSERT_TRUE(store->PutTransferBasis(SmallBasis("default")).ok());
  }
  {
    RawDb raw(path_);
    raw.Exec("UPDATE transfer_bases SET record = X'0102' WHERE name = 'default'");
  }
  auto store = Open();
  ASSERT_NE(store, nullptr);
  const Status damaged = store->LoadTransferBasis("default").status();
  EXPECT_EQ(damaged.code(), StatusCode::kDataLoss);
  EXPECT_NE(damaged.message().find("transfer basis 'default'"), std::string::npos);
  EXPECT_EQ(store->PutTransferBasis(SmallBasis("default")).value(), 2u);
  EXPECT_TRUE(store->LoadTransferBasis("default").ok());
}

TEST_F(SqliteStoreTest, DescribeNamesThePath) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(store->Describe(), "sqlite:" + path_);
}

TEST_F(SqliteStoreTest, FileIsInWalModeWithCurrentSchemaVersion) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  RawDb raw(path_);
  EXPECT_EQ(raw.Text("PRAGMA journal_mode"), "wal");
  EXPECT_EQ(raw.Int("PRAGMA user_version"), kSqliteSchemaVersion);
}

TEST_F(SqliteStoreTest, CreateDuplicateIsAlreadyExists) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->CreateLibrary(MazeLibrary("maze")).ok());
  EXPECT_TRUE(HasError(store->CreateLibrary(MazeLibrary("maze")).status(),
                       StatusCode::kAlreadyExists, "library 'maze' already exists"));
  auto summary = store->GetLibrary("maze");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->library().version(), 1u);
}

TEST_F(SqliteStoreTest, CreateInvalidIsInvalidArgument) {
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

TEST_F(SqliteStoreTest, MissingLibraryIsNotFoundEverywhere) {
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

TEST_F(SqliteStoreTest, InvalidNamesAreInvalidArgument) {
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

TEST_F(SqliteStoreTest, AddTrajectoriesAssignsIdsAndBumpsVersion) {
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

TEST_F(SqliteStoreTest, InvalidTrajectoryRejectsWholeCallNamingPosition) {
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

TEST_F(SqliteStoreTest, FailedAddTrajectoriesLeavesStoreUnchanged) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {2, 3});
  {
    // The third insert of the next call fails after two rows went in.
    RawDb raw(path_);
    raw.Exec(
        "CREATE TRIGGER fail_third BEFORE INSERT ON trajectories WHEN NEW.id = 5 "
        "BEGIN SELECT RAISE(ABORT, 'injected failure'); END");
  }
  std::vector<records::Trajectory> ts = {MazeTrajectory(1), MazeTrajectory(1), MazeTrajectory(1)};
  auto failed = store->AddTrajectories("maze", &ts);
  EXPECT_TRUE(HasError(failed.status(), StatusCode::kInternal, "injected failure"));
  for (const records::Trajectory& t : ts) EXPECT_EQ(t.id(), 0u);
  auto summary = store->GetLibrary("maze");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->library().version(), 2u);
  EXPECT_EQ(summary->trajectories(), 2u);
  EXPECT_EQ(summary->pairs(), 5u);
  {
    RawDb raw(path_);
    EXPECT_EQ(raw.Int("SELECT count(*) FROM trajectories"), 2);
    raw.Exec("DROP TRIGGER fail_third");
  }
  // The store is usable again and assigns the ids the failed call did not keep.
  auto v3 = store->AddTrajectories("maze", &ts);
  ASSERT_TRUE(v3.ok()) << v3.status().ToString();
  EXPECT_EQ(*v3, 3u);
  EXPECT_EQ(ts[0].id(), 3u);
  EXPECT_EQ(ts[2].id(), 5u);
}

TEST_F(SqliteStoreTest, UpdateSegmentsSetsValuesAndBumpsVersion) {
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

TEST_F(SqliteStoreTest, UpdateSegmentsMissingSegmentChangesNothing) {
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

TEST_F(SqliteStoreTest, UpdateSegmentsRejectsBadValues) {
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

TEST_F(SqliteStoreTest, DeleteRemovesLibraryAndTrajectories) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {3, 4});
  Fill(*store, "keep", {1});
  ASSERT_TRUE(store->DeleteLibrary("maze").ok());
  EXPECT_TRUE(store->GetLibrary("maze").status().IsNotFound());
  EXPECT_TRUE(store->LoadLibrary("maze").status().IsNotFound());
  EXPECT_TRUE(store->DeleteLibrary("maze").IsNotFound());
  {
    RawDb raw(path_);
    EXPECT_EQ(raw.Int("SELECT count(*) FROM trajectories WHERE library = 'maze'"), 0);
    EXPECT_EQ(raw.Int("SELECT count(*) FROM trajectories WHERE library = 'keep'"), 1);
  }
  // The name is free again, and the new library starts from scratch.
  auto created = store->CreateLibrary(MazeLibrary("maze"));
  ASSERT_TRUE(created.ok());
  EXPECT_EQ(created->version(), 1u);
  std::vector<records::Trajectory> ts = {MazeTrajectory(1)};
  ASSERT_TRUE(store->AddTrajectories("maze", &ts).ok());
  EXPECT_EQ(ts[0].id(), 1u);
}

TEST_F(SqliteStoreTest, ListIsSortedWithCounts) {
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

TEST_F(SqliteStoreTest, PersistsAcrossReopen) {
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

TEST_F(SqliteStoreTest, MissingFileWithoutCreateIsNotFound) {
  SqliteOptions options;
  options.create_if_missing = false;
  EXPECT_TRUE(HasError(OpenSqliteStore(path_, options).status(), StatusCode::kNotFound, path_));
  options.create_if_missing = true;
  options.read_only = true;
  EXPECT_TRUE(HasError(OpenSqliteStore(path_, options).status(), StatusCode::kNotFound, path_));
  EXPECT_FALSE(fs::exists(path_));
}

TEST_F(SqliteStoreTest, CreatesParentDirectories) {
  const std::string nested = (dir_ / "a" / "b" / "store.db").string();
  auto store = OpenSqliteStore(nested);
  ASSERT_TRUE(store.ok()) << store.status().ToString();
  EXPECT_TRUE(fs::exists(nested));
  EXPECT_TRUE((*store)->CreateLibrary(MazeLibrary("maze")).ok());
}

TEST_F(SqliteStoreTest, UnopenablePathIsIo) {
  // A directory where the file should be.
  fs::create_directories(path_);
  EXPECT_EQ(OpenSqliteStore(path_).status().code(), StatusCode::kIo);
}

TEST_F(SqliteStoreTest, ReadOnlyRefusesMutations) {
  {
    auto store = Open();
    ASSERT_NE(store, nullptr);
    Fill(*store, "maze", {2});
  }
  SqliteOptions options;
  options.read_only = true;
  auto store = Open(options);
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

TEST_F(SqliteStoreTest, NewerSchemaIsRefused) {
  {
    auto store = Open();
    ASSERT_NE(store, nullptr);
    Fill(*store, "maze", {2});
  }
  {
    RawDb raw(path_);
    raw.Exec("PRAGMA user_version = 99");
  }
  auto store = OpenSqliteStore(path_);
  EXPECT_TRUE(HasError(store.status(), StatusCode::kFailedPrecondition, "schema version 99"));
  EXPECT_TRUE(HasError(store.status(), StatusCode::kFailedPrecondition,
                       "newer than version " + std::to_string(kSqliteSchemaVersion)));
  SqliteOptions read_only;
  read_only.read_only = true;
  EXPECT_EQ(OpenSqliteStore(path_, read_only).status().code(), StatusCode::kFailedPrecondition);
  RawDb raw(path_);
  EXPECT_EQ(raw.Int("PRAGMA user_version"), 99);
}

// A file of a newer trajlib is refused before anything is written to it: its journal mode
// stays what it was.
TEST_F(SqliteStoreTest, ANewerFileIsRefusedUntouched) {
  {
    RawDb raw(path_);
    raw.Exec("CREATE TABLE libraries (name TEXT)");
    raw.Exec("PRAGMA user_version = 99");
  }
  EXPECT_EQ(OpenSqliteStore(path_).status().code(), StatusCode::kFailedPrecondition);
  RawDb raw(path_);
  EXPECT_EQ(raw.Text("PRAGMA journal_mode"), "delete");
}

// Another application's SQLite file (tables, no trajlib schema) is not adopted: trajlib would add
// its tables to it and switch it to WAL.
TEST_F(SqliteStoreTest, AnotherApplicationsDatabaseIsRefused) {
  {
    RawDb raw(path_);
    raw.Exec("CREATE TABLE customers (id INTEGER PRIMARY KEY, name TEXT)");
    raw.Exec("INSERT INTO customers (name) VALUES ('Ada')");
  }
  auto store = OpenSqliteStore(path_);
  EXPECT_TRUE(HasError(store.status(), StatusCode::kFailedPrecondition, "no trajlib schema"))
      << store.status().ToString();
  RawDb raw(path_);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM sqlite_master WHERE type = 'table'"), 1);
  EXPECT_EQ(raw.Text("PRAGMA journal_mode"), "delete");
}

TEST_F(SqliteStoreTest, MigratesEmptyDatabase) {
  { std::ofstream(path_, std::ios::binary); }  // an empty file is an empty database
  SqliteOptions read_only;
  read_only.read_only = true;
  EXPECT_TRUE(
      HasError(OpenSqliteStore(path_, read_only).status(), StatusCode::kFailedPrecondition,
               "schema version 0 needs migrating to " + std::to_string(kSqliteSchemaVersion)));
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {1});
  RawDb raw(path_);
  EXPECT_EQ(raw.Int("PRAGMA user_version"), kSqliteSchemaVersion);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM trajectories"), 1);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM observations"), 0);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM terrains"), 0);
}

TEST_F(SqliteStoreTest, FailedMigrationIsRolledBack) {
  {
    auto store = Open();
    ASSERT_NE(store, nullptr);
  }
  {
    // A version-3 file whose index name clashes with the second statement of step 3.
    RawDb raw(path_);
    raw.Exec("DROP TABLE transfer_bases");
    raw.Exec("DROP TABLE answers");
    raw.Exec("CREATE INDEX answers_by_age ON libraries (name)");
    raw.Exec("PRAGMA user_version = 3");
  }
  auto store = OpenSqliteStore(path_);
  EXPECT_FALSE(store.ok());
  EXPECT_TRUE(HasError(store.status(), store.status().code(), "migrating schema version 3 to 4"))
      << store.status().ToString();
  RawDb raw(path_);
  EXPECT_EQ(raw.Int("PRAGMA user_version"), 3);
  // The step's first table did not survive either.
  EXPECT_EQ(raw.Int("SELECT count(*) FROM sqlite_master WHERE name = 'answers'"), 0);
}

TEST_F(SqliteStoreTest, NonDatabaseFileIsIo) {
  std::mt19937 rng(20080501);
  std::string junk(8192, '\0');
  for (char& c : junk) c = static_cast<char>(rng());
  {
    std::ofstream out(path_, std::ios::binary);
    out << junk;
  }
  auto store = OpenSqliteStore(path_);
  EXPECT_TRUE(HasError(store.status(), StatusCode::kIo, path_));
  EXPECT_TRUE(HasError(store.status(), StatusCode::kIo, "not a database"));
  SqliteOptions read_only;
  read_only.read_only = true;
  EXPECT_EQ(OpenSqliteStore(path_, read_only).status().code(), StatusCode::kIo);
  EXPECT_EQ(ReadFile(path_), junk);  // and it was left alone

  {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out << "not a database, just text\n";
  }
  EXPECT_EQ(OpenSqliteStore(path_).status().code(), StatusCode::kIo);
}

TEST_F(SqliteStoreTest, DamagedPagesAreDataLossAtOpen) {
  {
    auto store = Open();
    ASSERT_NE(store, nullptr);
    Fill(*store, "maze", std::vector<int>(40, 50));
  }
  // Closing the last connection checkpointed the WAL into the file.
  ASSERT_FALSE(fs::exists(path_ + "-wal") && fs::file_size(path_ + "-wal") > 0);
  std::string bytes = ReadFile(path_);
  const size_t page = 4096;
  ASSERT_GT(bytes.size(), 4 * page);
  for (size_t i = page; i < bytes.size(); ++i) bytes[i] = static_cast<char>(0xab);
  {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out << bytes;
  }
  EXPECT_EQ(OpenSqliteStore(path_).status().code(), StatusCode::kDataLoss)
      << OpenSqliteStore(path_).status().ToString();
}

TEST_F(SqliteStoreTest, CorruptTrajectoryIsDataLossAndOtherLibrariesLoad) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "bad", {2, 3, 4});
  Fill(*store, "good", {5});
  {
    RawDb raw(path_);
    raw.Exec("UPDATE trajectories SET record = x'00ff' WHERE library = 'bad' AND id = 2");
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
    RawDb raw(path_);
    raw.Exec("UPDATE trajectories SET checksum = " +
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
    RawDb raw(path_);
    raw.Exec("UPDATE trajectories SET record = x'" + Hex(bytes) + "', checksum = " +
             std::to_string(Fnv1a64(bytes)) + " WHERE library = 'bad' AND id = 2");
  }
  EXPECT_TRUE(HasError(store->LoadLibrary("bad").status(), StatusCode::kDataLoss,
                       "library 'bad' trajectory 2"));
}

TEST_F(SqliteStoreTest, CorruptLibraryRecordIsDataLossAndReplaceRecovers) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "bad", {2});
  {
    RawDb raw(path_);
    raw.Exec("UPDATE libraries SET record = x'0102' WHERE name = 'bad'");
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

TEST_F(SqliteStoreTest, ImportNewKeepsUniqueIds) {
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

TEST_F(SqliteStoreTest, ImportRenumbersDuplicateOrZeroIds) {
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

TEST_F(SqliteStoreTest, ImportExistingNeedsReplace) {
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

TEST_F(SqliteStoreTest, ImportInvalidStoresNothing) {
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

TEST_F(SqliteStoreTest, FailedReplaceKeepsOldLibrary) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {2, 2});
  {
    RawDb raw(path_);
    raw.Exec(
        "CREATE TRIGGER fail_second BEFORE INSERT ON trajectories WHEN NEW.id = 2 "
        "BEGIN SELECT RAISE(ABORT, 'injected failure'); END");
  }
  records::LibraryFile file;
  *file.mutable_library() = MazeLibrary("maze");
  for (int i = 0; i < 3; ++i) *file.add_trajectories() = MazeTrajectory(9);
  EXPECT_FALSE(store->ImportLibrary(file, true).ok());
  auto loaded = store->LoadLibrary("maze");
  ASSERT_TRUE(loaded.ok());
  EXPECT_EQ(loaded->library().version(), 2u);
  ASSERT_EQ(loaded->trajectories_size(), 2);
  EXPECT_EQ(loaded->trajectories(0).states_size(), 8);
}

TEST_F(SqliteStoreTest, WriteLockHeldElsewhereIsUnavailable) {
  SqliteOptions options;
  options.busy_timeout_ms = 50;
  auto store = Open(options);
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {2});
  RawDb raw(path_);
  raw.Exec("BEGIN IMMEDIATE");
  EXPECT_EQ(store->CreateLibrary(MazeLibrary("other")).status().code(), StatusCode::kUnavailable);
  std::vector<records::Trajectory> ts = {MazeTrajectory(1)};
  EXPECT_EQ(store->AddTrajectories("maze", &ts).status().code(), StatusCode::kUnavailable);
  // Readers do not wait for the writer.
  EXPECT_TRUE(store->LoadLibrary("maze").ok());
  raw.Exec("COMMIT");
  EXPECT_TRUE(store->AddTrajectories("maze", &ts).ok());
  EXPECT_EQ(ts[0].id(), 2u);
}

// A second Store on the same file reads while the first writes: every load is one whole
// version, in which trajectories and pairs follow from the version number.
TEST_F(SqliteStoreTest, ReaderOnOtherConnectionSeesWholeVersions) {
  auto writer = Open();
  ASSERT_NE(writer, nullptr);
  ASSERT_TRUE(writer->CreateLibrary(MazeLibrary("maze")).ok());
  SqliteOptions read_only;
  read_only.read_only = true;
  auto reader = Open(read_only);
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

TEST_F(SqliteStoreTest, ConcurrentCallsOnOneObjectAndTwoWriters) {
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

// `n` maze transitions (10 numbers each), told apart by `base`.
std::vector<double> Observations(int n, double base = 0) {
  std::vector<double> o;
  for (int i = 0; i < n * 10; ++i) o.push_back(base + 0.001 * i);
  return o;
}

TEST_F(SqliteStoreTest, RecordFeedbackStoresObservationsWithTheDiscountsInOneVersion) {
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
  SqliteOptions read_only;
  read_only.read_only = true;
  auto reopened = Open(read_only);
  ASSERT_NE(reopened, nullptr);
  loaded = reopened->LoadObservations("maze");
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  EXPECT_EQ(*loaded, all);
  EXPECT_EQ(reopened->RecordFeedback("maze", {}, first).status().code(),
            StatusCode::kFailedPrecondition);
}

TEST_F(SqliteStoreTest, MalformedObservationsChangeNothing) {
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

TEST_F(SqliteStoreTest, MigratesVersionOneFileKeepingItsLibraries) {
  {
    auto store = Open();
    ASSERT_NE(store, nullptr);
    Fill(*store, "maze", {2, 3});
  }
  {
    // What a version 1 trajlib left: no observations, terrains, answers or transfer bases.
    RawDb raw(path_);
    raw.Exec("DROP TABLE transfer_bases");
    raw.Exec("DROP TABLE answers");
    raw.Exec("DROP TABLE terrains");
    raw.Exec("DROP TABLE observations");
    raw.Exec("PRAGMA user_version = 1");
  }
  auto store = Open();
  ASSERT_NE(store, nullptr);
  {
    RawDb raw(path_);
    EXPECT_EQ(raw.Int("PRAGMA user_version"), kSqliteSchemaVersion);
  }
  auto file = store->LoadLibrary("maze");
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  EXPECT_EQ(file->trajectories_size(), 2);
  auto none = store->LoadObservations("maze");
  ASSERT_TRUE(none.ok()) << none.status().ToString();
  EXPECT_TRUE(none->empty());
  ASSERT_TRUE(store->RecordFeedback("maze", {}, Observations(4)).ok());
  auto loaded = store->LoadObservations("maze");
  ASSERT_TRUE(loaded.ok());
  EXPECT_EQ(loaded->size(), 40u);
}

TEST_F(SqliteStoreTest, DeleteAndReplaceDropObservationsAndDamageIsDataLoss) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {2});
  Fill(*store, "kept", {2});
  ASSERT_TRUE(store->RecordFeedback("maze", {}, Observations(2)).ok());
  ASSERT_TRUE(store->RecordFeedback("kept", {}, Observations(1)).ok());
  ASSERT_TRUE(store->RecordFeedback("kept", {}, Observations(1, 3)).ok());
  {
    RawDb raw(path_);
    raw.Exec("UPDATE observations SET record = x'00ff' WHERE library = 'kept' AND id = 2");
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
  RawDb raw(path_);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM observations WHERE library = 'maze'"), 0);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM observations WHERE library = 'kept'"), 2);
}

// A small terrain whose heights depend on `base`, so that terrains are told apart.
records::Terrain TestTerrain(const std::string& name, uint32_t nx = 6, uint32_t ny = 4,
                             float base = 0) {
  records::Terrain t;
  t.set_name(name);
  t.set_x0(-0.1);
  t.set_y0(0.25);
  t.set_resolution(0.005);
  t.set_nx(nx);
  t.set_ny(ny);
  for (uint32_t i = 0; i < nx * ny; ++i)
    t.add_heights(base + 0.01f * static_cast<float>(i) - 0.02f);
  t.set_source("generated modular-rocks seed 3");
  t.set_description("test terrain");
  return t;
}

records::Library DogLibrary(const std::string& name, const std::string& terrain) {
  records::Library library;
  library.set_name(name);
  library.set_robot(records::ROBOT_DOG);
  library.set_kind("step");
  library.set_environment_id(terrain);
  library.set_state_dim(12);
  library.set_action_dim(12);
  return library;
}

TEST_F(SqliteStoreTest, TerrainPutListLoadDelete) {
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

TEST_F(SqliteStoreTest, PutExistingTerrainNeedsReplace) {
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

TEST_F(SqliteStoreTest, InvalidTerrainIsRejectedAndStoreUnchanged) {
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
  RawDb raw(path_);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM terrains"), 1);
}

TEST_F(SqliteStoreTest, DeleteTerrainRefusedWhileADogLibraryWasPlannedOnIt) {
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
    RawDb raw(path_);
    raw.Exec("UPDATE libraries SET record = x'0102' WHERE name = 'damaged'");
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

TEST_F(SqliteStoreTest, CorruptTerrainIsDataLossAndListedWithError) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->PutTerrain(TestTerrain("bad"), false).ok());
  ASSERT_TRUE(store->PutTerrain(TestTerrain("good"), false).ok());
  {
    RawDb raw(path_);
    raw.Exec("UPDATE terrains SET record = x'00ff' WHERE name = 'bad'");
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
    RawDb raw(path_);
    raw.Exec("UPDATE terrains SET checksum = " +
             std::to_string(Fnv1a64(std::string("\x00\xff", 2))) + " WHERE name = 'bad'");
  }
  EXPECT_TRUE(HasError(store->LoadTerrain("bad").status(), StatusCode::kDataLoss,
                       "terrain 'bad': does not parse"));
  // A well-formed record of another terrain is damage too.
  const std::string bytes = TestTerrain("good").SerializeAsString();
  {
    RawDb raw(path_);
    raw.Exec("UPDATE terrains SET record = x'" + Hex(bytes) +
             "', checksum = " + std::to_string(Fnv1a64(bytes)) + " WHERE name = 'bad'");
  }
  EXPECT_TRUE(HasError(store->LoadTerrain("bad").status(), StatusCode::kDataLoss, "terrain 'bad'"));
  // So is one that parses but is no grid.
  records::Terrain no_grid = TestTerrain("bad");
  no_grid.mutable_heights()->RemoveLast();
  const std::string no_grid_bytes = no_grid.SerializeAsString();
  {
    RawDb raw(path_);
    raw.Exec("UPDATE terrains SET record = x'" + Hex(no_grid_bytes) +
             "', checksum = " + std::to_string(Fnv1a64(no_grid_bytes)) + " WHERE name = 'bad'");
  }
  EXPECT_TRUE(HasError(store->LoadTerrain("bad").status(), StatusCode::kDataLoss,
                       "terrain 'bad': stored record is invalid: terrain 'bad': heights has 23"));

  // A damaged summary: the listing still shows what the plain columns hold.
  {
    RawDb raw(path_);
    raw.Exec("UPDATE terrains SET summary = x'0102' WHERE name = 'good'");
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

TEST_F(SqliteStoreTest, TerrainPersistsAcrossReopenAndReadOnlyStoresCannotChangeIt) {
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
  SqliteOptions options;
  options.read_only = true;
  auto store = Open(options);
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

TEST_F(SqliteStoreTest, MigratesVersionTwoFileAddingTerrains) {
  {
    auto store = Open();
    ASSERT_NE(store, nullptr);
    Fill(*store, "maze", {2, 3});
    ASSERT_TRUE(store->RecordFeedback("maze", {}, Observations(2)).ok());
  }
  {
    // What a version 2 trajlib left: no terrains table.
    RawDb raw(path_);
    raw.Exec("DROP TABLE transfer_bases");
    raw.Exec("DROP TABLE terrains");
    raw.Exec("DROP TABLE answers");
    raw.Exec("PRAGMA user_version = 2");
  }
  SqliteOptions read_only;
  read_only.read_only = true;
  EXPECT_TRUE(
      HasError(OpenSqliteStore(path_, read_only).status(), StatusCode::kFailedPrecondition,
               "schema version 2 needs migrating to " + std::to_string(kSqliteSchemaVersion)));
  auto store = Open();
  ASSERT_NE(store, nullptr);
  {
    RawDb raw(path_);
    EXPECT_EQ(raw.Int("PRAGMA user_version"), kSqliteSchemaVersion);
    EXPECT_EQ(raw.Int("SELECT count(*) FROM sqlite_master WHERE name = 'terrains'"), 1);
    EXPECT_EQ(raw.Int("SELECT count(*) FROM sqlite_master WHERE name = 'answers'"), 1);
  }
  auto file = store->LoadLibrary("maze");
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  EXPECT_EQ(file->trajectories_size(), 2);
  auto observations = store->LoadObservations("maze");
  ASSERT_TRUE(observations.ok());
  EXPECT_EQ(observations->size(), 20u);
  auto none = store->ListTerrains();
  ASSERT_TRUE(none.ok()) << none.status().ToString();
  EXPECT_TRUE(none->empty());
  ASSERT_TRUE(store->PutTerrain(TestTerrain("rocks"), false).ok());
  EXPECT_TRUE(store->LoadTerrain("rocks").ok());
}

// ---- the request journal ----------------------------------------------------------------------

records::MutationAnswer AnswerWithVersion(uint64_t version) {
  records::MutationAnswer a;
  a.set_version(version);
  a.add_ids(7);
  a.set_planner_status("EXACT_SOLUTION");
  return a;
}

TEST_F(SqliteStoreTest, JournaledMutationsAndTheirAnswerAreDurableTogether) {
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
  SqliteOptions read_only;
  read_only.read_only = true;
  auto reader = Open(read_only);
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

TEST_F(SqliteStoreTest, AFailedJournaledBodyChangesNothing) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {2});
  const RequestKey key{11, 12};
  // The body's mutation succeeded, then the body failed: the mutation is rolled back with it.
  const Status st = store->Journaled(key, [&]() -> StatusOr<records::MutationAnswer> {
    std::vector<records::Trajectory> ts = {MazeTrajectory(4, 3)};
    TRAJLIB_RETURN_IF_ERROR(store->AddTrajectories("maze", &ts).status());
    TRAJLIB_RETURN_IF_ERROR(store->CreateLibrary(MazeLibrary("maze")).status());  // exists
    return records::MutationAnswer();
  });
  EXPECT_TRUE(HasError(st, StatusCode::kAlreadyExists, "maze"));
  auto summary = store->GetLibrary("maze");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->trajectories(), 1u);
  EXPECT_EQ(summary->library().version(), 2u);
  auto found = store->FindAnswer(key);
  ASSERT_TRUE(found.ok());
  EXPECT_FALSE(found->has_value());
  // A mutation that fails inside a body that goes on is undone alone (a savepoint), and what
  // the body did besides is committed with the answer. A trigger aborts the insert of any
  // trajectory of 7 pairs, after the call has inserted the one before it.
  {
    RawDb raw(path_);
    raw.Exec(
        "CREATE TRIGGER abort_seven BEFORE INSERT ON trajectories WHEN NEW.pairs = 7"
        " BEGIN SELECT RAISE(ABORT, 'seven'); END");
  }
  const Status partial = store->Journaled(key, [&]() -> StatusOr<records::MutationAnswer> {
    std::vector<records::Trajectory> aborted = {MazeTrajectory(1, 4), MazeTrajectory(7, 5)};
    EXPECT_FALSE(store->AddTrajectories("maze", &aborted).ok());
    std::vector<records::Trajectory> good = {MazeTrajectory(2, 6)};
    TRAJLIB_ASSIGN_OR_RETURN(const uint64_t version, store->AddTrajectories("maze", &good));
    return AnswerWithVersion(version);
  });
  ASSERT_TRUE(partial.ok()) << partial.ToString();
  auto file = store->LoadLibrary("maze");
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  ASSERT_EQ(file->trajectories_size(), 2);  // the first one and `good`, not the 1-pair one
  EXPECT_EQ(file->trajectories(1).states_size(), 2 * 4);
  EXPECT_EQ(file->library().version(), 3u);
  found = store->FindAnswer(key);
  ASSERT_TRUE(found.ok());
  ASSERT_TRUE(found->has_value());
  EXPECT_EQ((*found)->version(), 3u);
  // The same request cannot be recorded twice (a second server on the store applying it too):
  // the second transaction is rolled back.
  const Status twice = store->Journaled(key, [&]() -> StatusOr<records::MutationAnswer> {
    std::vector<records::Trajectory> more = {MazeTrajectory(3, 7)};
    TRAJLIB_RETURN_IF_ERROR(store->AddTrajectories("maze", &more).status());
    return AnswerWithVersion(99);
  });
  EXPECT_TRUE(HasError(twice, StatusCode::kAlreadyExists, "applied already"));
  summary = store->GetLibrary("maze");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->trajectories(), 2u);
  // When SQLite rolls the whole transaction back (as on a full disk; here a trigger), nothing
  // the body does afterwards is stored on its own, nor is the answer.
  {
    RawDb raw(path_);
    raw.Exec(
        "CREATE TRIGGER rollback_five BEFORE INSERT ON trajectories WHEN NEW.pairs = 5"
        " BEGIN SELECT RAISE(ROLLBACK, 'five'); END");
  }
  const RequestKey lost{11, 13};
  const Status rolled_back = store->Journaled(lost, [&]() -> StatusOr<records::MutationAnswer> {
    std::vector<records::Trajectory> five = {MazeTrajectory(5, 8)};
    EXPECT_FALSE(store->AddTrajectories("maze", &five).ok());
    EXPECT_TRUE(HasError(store->CreateLibrary(MazeLibrary("other")).status(), StatusCode::kIo,
                         "rolled the transaction back"));
    return AnswerWithVersion(1);
  });
  EXPECT_TRUE(HasError(rolled_back, StatusCode::kIo, "rolled the transaction back"));
  EXPECT_EQ(store->GetLibrary("other").status().code(), StatusCode::kNotFound);
  found = store->FindAnswer(lost);
  ASSERT_TRUE(found.ok());
  EXPECT_FALSE(found->has_value());
  // The store goes on: the next call is a transaction of its own again.
  std::vector<records::Trajectory> after = {MazeTrajectory(2, 9)};
  ASSERT_TRUE(store->AddTrajectories("maze", &after).ok());
  // Journaled calls do not nest.
  const Status nested = store->Journaled({1, 1}, [&]() -> StatusOr<records::MutationAnswer> {
    TRAJLIB_RETURN_IF_ERROR(store->Journaled(
        {1, 2}, []() -> StatusOr<records::MutationAnswer> { return records::MutationAnswer(); }));
    return records::MutationAnswer();
  });
  EXPECT_TRUE(HasError(nested, StatusCode::kFailedPrecondition, "do not nest"));
  // Client 0 names no request: the mutation is applied, no answer is kept.
  ASSERT_TRUE(store
                  ->Journaled({0, 99},
                              [&]() -> StatusOr<records::MutationAnswer> {
                                TRAJLIB_RETURN_IF_ERROR(store->DeleteLibrary("maze"));
                                return records::MutationAnswer();
                              })
                  .ok());
  EXPECT_EQ(store->GetLibrary("maze").status().code(), StatusCode::kNotFound);
  RawDb raw(path_);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM answers"), 1);  // key's only
}

TEST_F(SqliteStoreTest, OldAnswersAreForgottenAndADamagedOneIsDataLoss) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  auto journal = [&](RequestKey key) {
    return store->Journaled(
        key, [&]() -> StatusOr<records::MutationAnswer> { return AnswerWithVersion(key.request); });
  };
  ASSERT_TRUE(journal({1, 1}).ok());
  ASSERT_TRUE(journal({1, 2}).ok());
  {
    RawDb raw(path_);
    raw.Exec("UPDATE answers SET applied_unix_ms = applied_unix_ms - " +
             std::to_string(kAnswerRetentionMs + 1000) + " WHERE request = 1");
  }
  auto old = store->FindAnswer({1, 1});
  ASSERT_TRUE(old.ok());
  EXPECT_TRUE(old->has_value());  // forgotten when the next answer is recorded, not before
  ASSERT_TRUE(journal({1, 3}).ok());
  old = store->FindAnswer({1, 1});
  ASSERT_TRUE(old.ok());
  EXPECT_FALSE(old->has_value());
  for (uint64_t request : {2u, 3u}) {
    auto kept = store->FindAnswer({1, request});
    ASSERT_TRUE(kept.ok());
    ASSERT_TRUE(kept->has_value());
    EXPECT_EQ((*kept)->version(), request);
  }
  {
    RawDb raw(path_);
    raw.Exec("UPDATE answers SET record = x'0a0b0c' WHERE request = 2");
  }
  EXPECT_TRUE(HasError(store->FindAnswer({1, 2}).status(), StatusCode::kDataLoss,
                       "answer to request 2 of client 1 is damaged"));
  auto other = store->FindAnswer({1, 3});
  ASSERT_TRUE(other.ok());
  EXPECT_TRUE(other->has_value());
}

// ---- backup and verification -----------------------------------------------------------------

// Flips one byte of a stored record in place with SQLite's incremental blob API, as damage on
// disk would, leaving its checksum as it was.
void FlipRecordByte(const std::string& path, const std::string& table, const std::string& where) {
  RawDb raw(path);
  const int64_t rowid = raw.Int("SELECT rowid FROM " + table + " WHERE " + where);
  ASSERT_GT(rowid, 0) << "no row of " << table << " where " << where;
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  sqlite3_blob* blob = nullptr;
  ASSERT_EQ(sqlite3_blob_open(db, "main", table.c_str(), "record", rowid, 1, &blob), SQLITE_OK)
      << sqlite3_errmsg(db);
  ASSERT_GT(sqlite3_blob_bytes(blob), 4);
  unsigned char byte = 0;
  ASSERT_EQ(sqlite3_blob_read(blob, &byte, 1, 3), SQLITE_OK);
  byte ^= 0x5a;
  ASSERT_EQ(sqlite3_blob_write(blob, &byte, 1, 3), SQLITE_OK);
  sqlite3_blob_close(blob);
  sqlite3_close(db);
}

records::LibraryFile NumberedLibrary(int i) {
  char name[16];
  std::snprintf(name, sizeof name, "lib-%04d", i);
  records::LibraryFile file;
  *file.mutable_library() = MazeLibrary(name);
  // Large enough that a backup takes a while next to the writes.
  for (int t = 0; t < 1 + i % 5; ++t) *file.add_trajectories() = MazeTrajectory(200, i + 0.01 * t);
  return file;
}

TEST_F(SqliteStoreTest, BackupWhileLibrariesAreAddedIsOneCommittedVersion) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  int added = 0;
  for (; added < 40; ++added) ASSERT_TRUE(store->ImportLibrary(NumberedLibrary(added), false).ok());
  std::atomic<bool> stop{false};
  std::atomic<int> count{added};
  std::thread writer([&] {
    for (int i = added; !stop.load(); ++i) {
      if (!store->ImportLibrary(NumberedLibrary(i), false).ok()) return;
      count.store(i + 1);
    }
  });
  std::vector<int> seen;
  for (int b = 0; b < 4; ++b) {
    const std::string copy = (dir_ / ("copy" + std::to_string(b) + ".db")).string();
    const int before = count.load();
    auto report = store->Backup(copy, false);
    const int after = count.load();
    ASSERT_TRUE(report.ok()) << report.status().ToString();
    EXPECT_EQ(report->path(), copy);
    EXPECT_EQ(report->bytes(), fs::file_size(copy));
    EXPECT_EQ(report->schema_version(), kSqliteSchemaVersion);
    // The copy opens as a store, and holds libraries lib-0000 .. lib-(n-1), each whole: the
    // store as one mutation left it, somewhere between the call and its return.
    SqliteOptions read_only;
    read_only.read_only = true;
    read_only.create_if_missing = false;
    auto opened = OpenSqliteStore(copy, read_only);
    ASSERT_TRUE(opened.ok()) << opened.status().ToString();
    auto list = (*opened)->ListLibraries();
    ASSERT_TRUE(list.ok());
    const int n = static_cast<int>(list->size());
    EXPECT_GE(n, before);
    EXPECT_LE(n, after + 1);
    ASSERT_EQ(report->libraries_size(), n);
    for (int i = 0; i < n; ++i) {
      const records::LibraryFile expected = NumberedLibrary(i);
      EXPECT_EQ((*list)[i].library().name(), expected.library().name());
      EXPECT_EQ((*list)[i].trajectories(), static_cast<uint64_t>(expected.trajectories_size()));
      EXPECT_EQ(report->libraries(i).library().name(), expected.library().name());
      EXPECT_EQ(report->libraries(i).trajectories(), (*list)[i].trajectories());
    }
    auto verified = (*opened)->Verify();
    ASSERT_TRUE(verified.ok());
    EXPECT_EQ(verified->damage_size(), 0);
    EXPECT_EQ(verified->libraries(), static_cast<uint64_t>(n));
    seen.push_back(n);
  }
  stop.store(true);
  writer.join();
  // The writes went on while the copies were taken.
  EXPECT_GT(count.load(), added);
  EXPECT_GT(seen.back(), seen.front());
}

TEST_F(SqliteStoreTest, BackupRefusesBadPathsAndLosesNothing) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {2, 3});
  const std::string existing = (dir_ / "existing.db").string();
  { std::ofstream(existing) << "keep me"; }
  EXPECT_TRUE(HasError(store->Backup(existing, false).status(), StatusCode::kAlreadyExists,
                       "exists already"));
  EXPECT_EQ(ReadFile(existing), "keep me");
  EXPECT_TRUE(HasError(store->Backup("relative/copy.db", false).status(),
                       StatusCode::kInvalidArgument, "is not absolute"));
  EXPECT_TRUE(
      HasError(store->Backup((dir_ / "no-such-folder" / "copy.db").string(), false).status(),
               StatusCode::kIo, "does not exist"));
  // A folder no process may create files in (root included).
  EXPECT_TRUE(HasError(store->Backup("/proc/self/copy.db", false).status(), StatusCode::kIo,
                       "cannot write backup '/proc/self/copy.db'"));
  for (const std::string& own : {path_, path_ + "-wal", (dir_ / "." / "store.db").string()}) {
    EXPECT_TRUE(HasError(store->Backup(own, true).status(), StatusCode::kInvalidArgument,
                         "the store's own"))
        << own;
  }
  EXPECT_TRUE(HasError(store->Backup(dir_.string(), true).status(), StatusCode::kInvalidArgument,
                       "is a folder"));
  // Nothing was left beside the targets, and the store is as it was.
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(dir_)) files.push_back(entry.path().filename());
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files,
            (std::vector<std::string>{"existing.db", "store.db", "store.db-shm", "store.db-wal"}));
  auto loaded = store->LoadLibrary("maze");
  ASSERT_TRUE(loaded.ok());
  EXPECT_EQ(loaded->trajectories_size(), 2);
  // With replace, the existing file becomes the copy.
  auto replaced = store->Backup(existing, true);
  ASSERT_TRUE(replaced.ok()) << replaced.status().ToString();
  ASSERT_EQ(replaced->libraries_size(), 1);
  EXPECT_EQ(replaced->libraries(0).trajectories(), 2u);
  EXPECT_NE(ReadFile(existing), "keep me");
}

TEST_F(SqliteStoreTest, VerifyNamesEachDamagedRecordByLibraryAndTrajectory) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "bad", {2, 3, 4});
  Fill(*store, "good", {5});
  auto clean = store->Verify();
  ASSERT_TRUE(clean.ok()) << clean.status().ToString();
  EXPECT_EQ(clean->damage_size(), 0);
  EXPECT_EQ(clean->libraries(), 2u);
  EXPECT_EQ(clean->trajectories(), 4u);
  EXPECT_EQ(clean->store(), store->Describe());

  // Damage a copy, as an operator checks a backup.
  const std::string copy = (dir_ / "copy.db").string();
  ASSERT_TRUE(store->Backup(copy, false).ok());
  FlipRecordByte(copy, "trajectories", "library = 'bad' AND id = 2");
  FlipRecordByte(copy, "libraries", "name = 'good'");
  SqliteOptions read_only;
  read_only.read_only = true;
  read_only.create_if_missing = false;
  auto damaged = OpenSqliteStore(copy, read_only);
  ASSERT_TRUE(damaged.ok()) << damaged.status().ToString();
  auto report = (*damaged)->Verify();
  ASSERT_TRUE(report.ok()) << report.status().ToString();
  ASSERT_EQ(report->damage_size(), 2);
  EXPECT_EQ(report->damage(0).kind(), "library");
  EXPECT_EQ(report->damage(0).library(), "good");
  EXPECT_EQ(report->damage(0).message(), "library 'good': library record checksum mismatch");
  EXPECT_EQ(report->damage(1).kind(), "trajectory");
  EXPECT_EQ(report->damage(1).library(), "bad");
  EXPECT_EQ(report->damage(1).trajectory(), 2u);
  EXPECT_EQ(report->damage(1).message(), "library 'bad' trajectory 2: checksum mismatch");
  EXPECT_EQ(report->trajectories(), 4u);
  // The store it was copied from is untouched.
  auto still = store->Verify();
  ASSERT_TRUE(still.ok());
  EXPECT_EQ(still->damage_size(), 0);
}

}  // namespace
}  // namespace trajlib::storage
