// Tests of storage/sqlite_store.cc on real files, including damaged ones: what only the SQLite
// store has (files, WAL, migrations of old files, backups, triggers that inject failures). The
// contract every backend meets is store_contract_test.cc.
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
using testing_support::SmallBasis;
using testing_support::TestTerrain;

namespace fs = std::filesystem;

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

  fs::path dir_;
  std::string path_;
};

TEST_F(SqliteStoreTest, DescribeNamesThePath) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(store->Describe(), "sqlite:" + path_);
}

TEST_F(SqliteStoreTest, FileIsInWalModeWithCurrentSchemaVersion) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  auto raw = testing_support::RawSqlite(path_);
  EXPECT_EQ(raw->Text("PRAGMA journal_mode"), "wal");
  EXPECT_EQ(raw->Int("PRAGMA user_version"), kSqliteSchemaVersion);
}

TEST_F(SqliteStoreTest, FailedAddTrajectoriesLeavesStoreUnchanged) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {2, 3});
  {
    // The third insert of the next call fails after two rows went in.
    auto raw = testing_support::RawSqlite(path_);
    raw->Exec(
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
    auto raw = testing_support::RawSqlite(path_);
    EXPECT_EQ(raw->Int("SELECT count(*) FROM trajectories"), 2);
    raw->Exec("DROP TRIGGER fail_third");
  }
  // The store is usable again and assigns the ids the failed call did not keep.
  auto v3 = store->AddTrajectories("maze", &ts);
  ASSERT_TRUE(v3.ok()) << v3.status().ToString();
  EXPECT_EQ(*v3, 3u);
  EXPECT_EQ(ts[0].id(), 3u);
  EXPECT_EQ(ts[2].id(), 5u);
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

TEST_F(SqliteStoreTest, NewerSchemaIsRefused) {
  {
    auto store = Open();
    ASSERT_NE(store, nullptr);
    Fill(*store, "maze", {2});
  }
  {
    auto raw = testing_support::RawSqlite(path_);
    raw->Exec("PRAGMA user_version = 99");
  }
  auto store = OpenSqliteStore(path_);
  EXPECT_TRUE(HasError(store.status(), StatusCode::kFailedPrecondition, "schema version 99"));
  EXPECT_TRUE(HasError(store.status(), StatusCode::kFailedPrecondition,
                       "newer than version " + std::to_string(kSqliteSchemaVersion)));
  SqliteOptions read_only;
  read_only.read_only = true;
  EXPECT_EQ(OpenSqliteStore(path_, read_only).status().code(), StatusCode::kFailedPrecondition);
  auto raw = testing_support::RawSqlite(path_);
  EXPECT_EQ(raw->Int("PRAGMA user_version"), 99);
}

// A file of a newer trajlib is refused before anything is written to it: its journal mode
// stays what it was.
TEST_F(SqliteStoreTest, ANewerFileIsRefusedUntouched) {
  {
    auto raw = testing_support::RawSqlite(path_);
    raw->Exec("CREATE TABLE libraries (name TEXT)");
    raw->Exec("PRAGMA user_version = 99");
  }
  EXPECT_EQ(OpenSqliteStore(path_).status().code(), StatusCode::kFailedPrecondition);
  auto raw = testing_support::RawSqlite(path_);
  EXPECT_EQ(raw->Text("PRAGMA journal_mode"), "delete");
}

// Another application's SQLite file (tables, no trajlib schema) is not adopted: trajlib would add
// its tables to it and switch it to WAL.
TEST_F(SqliteStoreTest, AnotherApplicationsDatabaseIsRefused) {
  {
    auto raw = testing_support::RawSqlite(path_);
    raw->Exec("CREATE TABLE customers (id INTEGER PRIMARY KEY, name TEXT)");
    raw->Exec("INSERT INTO customers (name) VALUES ('Ada')");
  }
  auto store = OpenSqliteStore(path_);
  EXPECT_TRUE(HasError(store.status(), StatusCode::kFailedPrecondition, "no trajlib schema"))
      << store.status().ToString();
  auto raw = testing_support::RawSqlite(path_);
  EXPECT_EQ(raw->Int("SELECT count(*) FROM sqlite_master WHERE type = 'table'"), 1);
  EXPECT_EQ(raw->Text("PRAGMA journal_mode"), "delete");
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
  auto raw = testing_support::RawSqlite(path_);
  EXPECT_EQ(raw->Int("PRAGMA user_version"), kSqliteSchemaVersion);
  EXPECT_EQ(raw->Int("SELECT count(*) FROM trajectories"), 1);
  EXPECT_EQ(raw->Int("SELECT count(*) FROM observations"), 0);
  EXPECT_EQ(raw->Int("SELECT count(*) FROM terrains"), 0);
}

TEST_F(SqliteStoreTest, FailedMigrationIsRolledBack) {
  {
    auto store = Open();
    ASSERT_NE(store, nullptr);
  }
  {
    // A version-3 file whose index name clashes with the second statement of step 3.
    auto raw = testing_support::RawSqlite(path_);
    raw->Exec("DROP TABLE work_items");
    raw->Exec("DROP TABLE work_batches");
    raw->Exec("DROP TABLE transfer_bases");
    raw->Exec("DROP TABLE answers");
    raw->Exec("CREATE INDEX answers_by_age ON libraries (name)");
    raw->Exec("PRAGMA user_version = 3");
  }
  auto store = OpenSqliteStore(path_);
  EXPECT_FALSE(store.ok());
  EXPECT_TRUE(HasError(store.status(), store.status().code(), "migrating schema version 3 to 4"))
      << store.status().ToString();
  auto raw = testing_support::RawSqlite(path_);
  EXPECT_EQ(raw->Int("PRAGMA user_version"), 3);
  // The step's first table did not survive either.
  EXPECT_EQ(raw->Int("SELECT count(*) FROM sqlite_master WHERE name = 'answers'"), 0);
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

TEST_F(SqliteStoreTest, FailedReplaceKeepsOldLibrary) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  Fill(*store, "maze", {2, 2});
  {
    auto raw = testing_support::RawSqlite(path_);
    raw->Exec(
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
  auto raw = testing_support::RawSqlite(path_);
  raw->Exec("BEGIN IMMEDIATE");
  EXPECT_EQ(store->CreateLibrary(MazeLibrary("other")).status().code(), StatusCode::kUnavailable);
  std::vector<records::Trajectory> ts = {MazeTrajectory(1)};
  EXPECT_EQ(store->AddTrajectories("maze", &ts).status().code(), StatusCode::kUnavailable);
  // Readers do not wait for the writer.
  EXPECT_TRUE(store->LoadLibrary("maze").ok());
  raw->Exec("COMMIT");
  EXPECT_TRUE(store->AddTrajectories("maze", &ts).ok());
  EXPECT_EQ(ts[0].id(), 2u);
}

// A second Store on the same file reads while the first writes: every load is one whole
// version, in which trajectories and pairs follow from the version number.
TEST_F(SqliteStoreTest, MigratesVersionOneFileKeepingItsLibraries) {
  {
    auto store = Open();
    ASSERT_NE(store, nullptr);
    Fill(*store, "maze", {2, 3});
  }
  {
    // What a version 1 trajlib left: no observations, terrains, answers or transfer bases.
    auto raw = testing_support::RawSqlite(path_);
    raw->Exec("DROP TABLE work_items");
    raw->Exec("DROP TABLE work_batches");
    raw->Exec("DROP TABLE transfer_bases");
    raw->Exec("DROP TABLE answers");
    raw->Exec("DROP TABLE terrains");
    raw->Exec("DROP TABLE observations");
    raw->Exec("PRAGMA user_version = 1");
  }
  auto store = Open();
  ASSERT_NE(store, nullptr);
  {
    auto raw = testing_support::RawSqlite(path_);
    EXPECT_EQ(raw->Int("PRAGMA user_version"), kSqliteSchemaVersion);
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

TEST_F(SqliteStoreTest, MigratesVersionFiveFileAddingSharedWork) {
  {
    auto store = Open();
    ASSERT_NE(store, nullptr);
    Fill(*store, "maze", {2, 3});
  }
  {
    // What a version 5 trajlib left: no work tables.
    auto raw = testing_support::RawSqlite(path_);
    raw->Exec("DROP TABLE work_items");
    raw->Exec("DROP TABLE work_batches");
    raw->Exec("PRAGMA user_version = 5");
  }
  auto store = Open();
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(testing_support::RawSqlite(path_)->Int("PRAGMA user_version"), kSqliteSchemaVersion);
  EXPECT_EQ(store->LoadLibrary("maze")->trajectories_size(), 2);
  WorkBatch batch;
  batch.key = {1, 2};
  batch.kind = "test";
  batch.items = 2;
  ASSERT_TRUE(store->OpenWorkBatch(batch).ok());
  auto item = store->ClaimWork("me", 1000);
  ASSERT_TRUE(item.ok()) << item.status().ToString();
  EXPECT_TRUE(item->has_value());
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
    auto raw = testing_support::RawSqlite(path_);
    raw->Exec("DROP TABLE work_items");
    raw->Exec("DROP TABLE work_batches");
    raw->Exec("DROP TABLE transfer_bases");
    raw->Exec("DROP TABLE terrains");
    raw->Exec("DROP TABLE answers");
    raw->Exec("PRAGMA user_version = 2");
  }
  SqliteOptions read_only;
  read_only.read_only = true;
  EXPECT_TRUE(
      HasError(OpenSqliteStore(path_, read_only).status(), StatusCode::kFailedPrecondition,
               "schema version 2 needs migrating to " + std::to_string(kSqliteSchemaVersion)));
  auto store = Open();
  ASSERT_NE(store, nullptr);
  {
    auto raw = testing_support::RawSqlite(path_);
    EXPECT_EQ(raw->Int("PRAGMA user_version"), kSqliteSchemaVersion);
    EXPECT_EQ(raw->Int("SELECT count(*) FROM sqlite_master WHERE name = 'terrains'"), 1);
    EXPECT_EQ(raw->Int("SELECT count(*) FROM sqlite_master WHERE name = 'answers'"), 1);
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
    auto raw = testing_support::RawSqlite(path_);
    raw->Exec(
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
    auto raw = testing_support::RawSqlite(path_);
    raw->Exec(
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
  auto raw = testing_support::RawSqlite(path_);
  EXPECT_EQ(raw->Int("SELECT count(*) FROM answers"), 1);  // key's only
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
    auto raw = testing_support::RawSqlite(path_);
    raw->Exec("UPDATE answers SET applied_unix_ms = applied_unix_ms - " +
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
    auto raw = testing_support::RawSqlite(path_);
    raw->Exec("UPDATE answers SET record = x'0a0b0c' WHERE request = 2");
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
  auto raw = testing_support::RawSqlite(path);
  const int64_t rowid = raw->Int("SELECT rowid FROM " + table + " WHERE " + where);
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
