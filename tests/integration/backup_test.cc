// Integration tests of backup and verification: a real trajlib-server writing a copy of its
// store while another client adds libraries, a second server serving the copy, and the trajlib
// CLI checking copies damaged with SQLite's own API.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "clients/common/client.h"
#include "tests/bench/uniform_maze.h"
#include "tests/support/server_process.h"

namespace trajlib {
namespace {

using client::Client;
using client::ClientOptions;
using nlohmann::json;
using testing::ServerProcess;
using testing::TempDir;

std::string LoadName(int i) {
  char name[16];
  std::snprintf(name, sizeof name, "load-%04d", i);
  return name;
}

// The libraries the adder imports, one mutation each: load-i holds 1 + i % 4 trajectories.
int LoadTrajectories(int i) { return 1 + i % 4; }

// Flips one byte of a stored record in place (SQLite's incremental blob API), as damage on disk
// would, leaving its checksum as it was.
void FlipRecordByte(const std::string& path, const std::string& table, const std::string& where) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  const std::string sql = "SELECT rowid FROM " + table + " WHERE " + where;
  ASSERT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW) << sql;
  const sqlite3_int64 rowid = sqlite3_column_int64(stmt, 0);
  sqlite3_finalize(stmt);
  sqlite3_blob* blob = nullptr;
  ASSERT_EQ(sqlite3_blob_open(db, "main", table.c_str(), "record", rowid, 1, &blob), SQLITE_OK)
      << sqlite3_errmsg(db);
  unsigned char byte = 0;
  ASSERT_EQ(sqlite3_blob_read(blob, &byte, 1, 5), SQLITE_OK);
  byte ^= 0x21;
  ASSERT_EQ(sqlite3_blob_write(blob, &byte, 1, 5), SQLITE_OK);
  sqlite3_blob_close(blob);
  sqlite3_close(db);
}

class BackupTest : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::UseLoopbackProfile();
    domain_ = testing::PrivateDomainId();
    store_ = dir_.path() + "/store.db";
    log_ = dir_.path() + "/server.log";
    server_ = std::make_unique<ServerProcess>(store_, domain_, log_);
    ASSERT_TRUE(server_->Start());
    client_ = Connect();
    ASSERT_NE(client_, nullptr);
  }
  void TearDown() override {
    client_.reset();
    if (server_ != nullptr && server_->running()) {
      EXPECT_EQ(server_->Stop(SIGTERM), 0);
    }
    if (HasFailure()) std::printf("---- server log ----\n%s\n", testing::Slurp(log_).c_str());
  }
  std::unique_ptr<Client> Connect() {
    ClientOptions opts;
    opts.domain = domain_;
    auto c = Client::Connect(opts);
    EXPECT_TRUE(c.ok()) << c.status().ToString();
    return c.ok() ? std::move(c).value() : nullptr;
  }
  // Stops the server and serves `store` in its place, on the same domain.
  void ServeInstead(const std::string& store) {
    client_.reset();
    ASSERT_EQ(server_->Stop(SIGTERM), 0);
    server_ = std::make_unique<ServerProcess>(store, domain_, log_);
    ASSERT_TRUE(server_->Start());
    client_ = Connect();
    ASSERT_NE(client_, nullptr);
  }
  testing::ProgramRun Cli(const std::string& args) {
    return testing::RunProgram(dir_.path(), "trajlib",
                               "--domain " + std::to_string(domain_) + " " + args);
  }

  TempDir dir_;
  uint32_t domain_ = 0;
  std::string store_, log_;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<Client> client_;
};

// Done when: a backup under load gives a copy that opens and serves the same libraries at one
// version.
TEST_F(BackupTest, ABackupWhileLibrariesAreAddedServesOneCommittedVersion) {
  // Some megabytes, so that each copy takes a while next to the imports.
  for (int i = 0; i < 12; ++i) {
    ASSERT_TRUE(
        client_
            ->ImportLibrary(
                bench::SeededUniformMazeLibrary("seed-" + std::to_string(i), 40, 100, i), false)
            .ok());
  }
  std::atomic<bool> stop{false};
  std::atomic<int> added{0};
  std::thread adder([&] {
    std::unique_ptr<Client> other = Connect();  // a client of its own, as another user's
    if (other == nullptr) return;
    for (int i = 0; !stop.load(); ++i) {
      const Status st = other
                            ->ImportLibrary(bench::SeededUniformMazeLibrary(
                                                LoadName(i), LoadTrajectories(i), 50, 1000 + i),
                                            false)
                            .status();
      if (!st.ok()) {
        ADD_FAILURE() << st.ToString();
        return;
      }
      added.store(i + 1);
    }
  });
  while (added.load() < 3) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::vector<records::BackupReport> reports;
  for (int b = 0; b < 3; ++b) {
    const int before = added.load();
    auto report = client_->Backup(dir_.path() + "/copy" + std::to_string(b) + ".db", false);
    const int after = added.load();
    ASSERT_TRUE(report.ok()) << report.status().ToString();
    // The copy holds every seed library and load-0000 .. load-(n-1), each whole and at the
    // version its one mutation left: one committed version of the store, taken between the
    // request and its reply, while the imports went on.
    int loads = 0, seeds = 0;
    for (const records::LibrarySummary& s : report->libraries()) {
      EXPECT_TRUE(s.error().empty()) << s.error();
      EXPECT_EQ(s.library().version(), 1u) << s.library().name();
      if (s.library().name().rfind("seed-", 0) == 0) {
        ++seeds;
        EXPECT_EQ(s.trajectories(), 40u);
        continue;
      }
      ASSERT_EQ(s.library().name(), LoadName(loads)) << "not a prefix of the imports";
      EXPECT_EQ(s.trajectories(), static_cast<uint64_t>(LoadTrajectories(loads)));
      EXPECT_EQ(s.pairs(), 50u * LoadTrajectories(loads));
      ++loads;
    }
    EXPECT_EQ(seeds, 12);
    EXPECT_GE(loads, before);
    EXPECT_LE(loads, after + 1);
    reports.push_back(*std::move(report));
  }
  const int before_stop = added.load();
  stop.store(true);
  adder.join();
  EXPECT_GT(before_stop, 3) << "the imports did not go on during the backups";

  // The server that serves the copy serves exactly the libraries the report names.
  const records::BackupReport& last = reports.back();
  ServeInstead(last.path());
  auto served = client_->ListLibraries();
  ASSERT_TRUE(served.ok()) << served.status().ToString();
  ASSERT_EQ(served->size(), static_cast<size_t>(last.libraries_size()));
  for (int i = 0; i < last.libraries_size(); ++i) {
    EXPECT_EQ((*served)[i].library().name(), last.libraries(i).library().name());
    EXPECT_EQ((*served)[i].library().version(), last.libraries(i).library().version());
    EXPECT_EQ((*served)[i].trajectories(), last.libraries(i).trajectories());
    EXPECT_EQ((*served)[i].pairs(), last.libraries(i).pairs());
  }
  const std::vector<double> state = {0.1, 0.1, 0, 0};
  auto answer = client_->Query("seed-3", state);
  ASSERT_TRUE(answer.ok()) << answer.status().ToString();
  auto verified = client_->Verify();
  ASSERT_TRUE(verified.ok()) << verified.status().ToString();
  EXPECT_EQ(verified->damage_size(), 0);
  EXPECT_EQ(verified->libraries(), static_cast<uint64_t>(last.libraries_size()));
}

TEST_F(BackupTest, VerifyNamesTheDamagedLibraryAndTrajectoryOfACopy) {
  ASSERT_TRUE(
      client_->ImportLibrary(bench::SeededUniformMazeLibrary("good", 3, 10, 1), false).ok());
  ASSERT_TRUE(
      client_->ImportLibrary(bench::SeededUniformMazeLibrary("hurt", 3, 10, 2), false).ok());
  const testing::ProgramRun clean = Cli("verify --json");
  ASSERT_EQ(clean.code, 0) << clean.err;
  const json doc = json::parse(clean.out);
  EXPECT_EQ(doc["libraries"], 2);
  EXPECT_EQ(doc["trajectories"], 6);
  EXPECT_EQ(doc["damage"], json::array());

  const std::string copy = dir_.path() + "/copy.db";
  const testing::ProgramRun backup = Cli("backup -o " + copy + " --json");
  ASSERT_EQ(backup.code, 0) << backup.err;
  EXPECT_EQ(json::parse(backup.out)["path"], copy);
  FlipRecordByte(copy, "trajectories", "library = 'hurt' AND id = 2");

  // Without a server, then through a server serving the damaged copy.
  const testing::ProgramRun offline =
      testing::RunProgram(dir_.path(), "trajlib", "verify --store " + copy);
  EXPECT_EQ(offline.code, 1);
  EXPECT_EQ(offline.out, "");
  EXPECT_NE(offline.err.find("trajlib: DATA_LOSS: sqlite:" + copy +
                             ": 1 damaged record: library 'hurt' trajectory 2: checksum mismatch"),
            std::string::npos)
      << offline.err;
  ServeInstead(copy);
  const testing::ProgramRun served = Cli("verify --json");
  EXPECT_EQ(served.code, 1);
  const json error = json::parse(served.out)["error"];
  EXPECT_EQ(error["code"], "DATA_LOSS");
  EXPECT_NE(error["message"].get<std::string>().find("library 'hurt' trajectory 2"),
            std::string::npos)
      << error;
  // The rest of the copy serves on.
  const std::vector<double> state = {0.1, 0.1, 0, 0};
  EXPECT_TRUE(client_->Query("good", state).ok());
}

TEST_F(BackupTest, BadBackupPathsAreClearErrorsAndLoseNothing) {
  ASSERT_TRUE(
      client_->ImportLibrary(bench::SeededUniformMazeLibrary("kept", 2, 10, 1), false).ok());
  const std::string existing = dir_.path() + "/existing.db";
  { std::ofstream(existing) << "an earlier backup"; }
  struct Case {
    std::string args;
    std::string error;
  };
  const std::vector<Case> cases = {
      {"backup -o " + existing,
       "trajlib: ALREADY_EXISTS: backup file '" + existing + "' exists already"},
      {"backup -o relative.db",
       "trajlib: INVALID_ARGUMENT: -o 'relative.db' is not absolute: the server writes it on its "
       "own host"},
      {"backup -o " + dir_.path() + "/no-such-folder/copy.db",
       "trajlib: IO: cannot write backup '" + dir_.path() + "/no-such-folder/copy.db': folder '" +
           dir_.path() + "/no-such-folder' does not exist"},
      {"backup -o /proc/self/copy.db", "trajlib: IO: cannot write backup '/proc/self/copy.db'"},
      {"backup -o " + store_ + " --force",
       "trajlib: INVALID_ARGUMENT: backup path '" + store_ + "' is the store's own file"},
  };
  for (const Case& c : cases) {
    const testing::ProgramRun r = Cli(c.args);
    EXPECT_EQ(r.code, 1) << c.args;
    EXPECT_EQ(r.out, "") << c.args;
    EXPECT_EQ(r.err.rfind(c.error, 0), 0u) << c.args << ": " << r.err;
  }
  EXPECT_EQ(testing::Slurp(existing), "an earlier backup");
  for (const auto& entry : std::filesystem::directory_iterator(dir_.path())) {
    EXPECT_EQ(entry.path().filename().string().find(".partial"), std::string::npos) << entry.path();
  }
  auto kept = client_->GetLibrary("kept");
  ASSERT_TRUE(kept.ok()) << kept.status().ToString();
  EXPECT_EQ(kept->trajectories(), 2u);
  // --force replaces the existing file with a copy.
  const testing::ProgramRun forced = Cli("backup -o " + existing + " --force");
  EXPECT_EQ(forced.code, 0) << forced.err;
  EXPECT_EQ(forced.out.rfind(existing + ": ", 0), 0u) << forced.out;
  EXPECT_NE(forced.out.find("  kept version 1, 2 trajectories"), std::string::npos) << forced.out;
}

}  // namespace
}  // namespace trajlib
