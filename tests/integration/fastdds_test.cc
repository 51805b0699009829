// The Fast DDS client (clients/fastdds, trajlib-fastdds) against a real trajlib-server on
// Cyclone DDS: a client written from the wire contract alone that joins its reply partition
// gets only its own replies, and the answers Cyclone's client gets. Built only with Fast DDS.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/server_process.h"

namespace trajlib {
namespace {

using testing::ProgramRun;
using testing::ServerProcess;
using testing::TempDir;

constexpr int kQueries = 200;  // per client, at 100 Hz

class FastDdsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    domain_ = testing::PrivateDomainId();
    server_ = std::make_unique<ServerProcess>(dir_.path() + "/store.db", domain_,
                                              dir_.path() + "/server.log");
    ASSERT_TRUE(server_->Start());
    std::ofstream(dir_.path() + "/lib.csv") << "trajectory,x,y,dx,dy,fx,fy\n"
                                               "a,0.00,0.00,0.0,0.0,0.001,0.000\n"
                                               "a,0.01,0.00,0.1,0.0,0.002,0.000\n"
                                               "b,0.10,0.10,0.0,0.0,0.000,-0.003\n";
    const ProgramRun r = testing::RunProgram(
        dir_.path(), "trajlib",
        Domain() + "import " + dir_.path() + "/lib.csv --name csvlib --robot maze");
    ASSERT_EQ(r.code, 0) << r.err;
  }
  void TearDown() override { EXPECT_EQ(server_->Stop(), 0); }

  std::string Domain() const { return "--domain " + std::to_string(domain_) + " "; }

  // Cyclone's client's answer at kState: {"action", "segment": {"id"}, "distance"}.
  nlohmann::json CycloneAnswer() {
    const ProgramRun r = testing::RunProgram(dir_.path(), "trajlib",
                                             Domain() + "--json query csvlib --state " + kState);
    EXPECT_EQ(r.code, 0) << r.err;
    return nlohmann::json::parse(r.out, nullptr, false);
  }

  // Two trajlib-fastdds processes at once, each sending kQueries at 100 Hz and reading replies
  // for 1.5 s more; their JSON documents.
  std::vector<nlohmann::json> RunTwoClients(const std::string& extra) {
    std::vector<ProgramRun> runs(2);
    std::vector<std::thread> threads;
    for (int i = 0; i < 2; ++i) {
      const std::string dir = dir_.path() + "/client" + std::to_string(i);
      std::filesystem::create_directories(dir);
      threads.emplace_back([this, dir, extra, &run = runs[i]] {
        run = testing::RunProgram(dir, "trajlib-fastdds",
                                  Domain() + "--json --library csvlib --state " + kState +
                                      " --count " + std::to_string(kQueries) +
                                      " --rate 100 --linger 1.5 " + extra);
      });
    }
    for (std::thread& t : threads) t.join();
    std::vector<nlohmann::json> docs;
    for (const ProgramRun& r : runs) {
      EXPECT_EQ(r.code, 0) << r.out << r.err;
      docs.push_back(nlohmann::json::parse(r.out, nullptr, false));
    }
    return docs;
  }

  // Every reply of `doc` is `expected`'s answer.
  static void ExpectAnswers(const nlohmann::json& doc, const nlohmann::json& expected) {
    ASSERT_TRUE(doc.contains("replies")) << doc.dump();
    ASSERT_EQ(doc["replies"].size(), static_cast<size_t>(kQueries));
    for (const nlohmann::json& r : doc["replies"]) {
      ASSERT_EQ(r["status"], 0) << r.dump();
      EXPECT_EQ(r["action"], expected["action"]) << r.dump();
      EXPECT_EQ(r["segment"], expected["segment"]["id"]) << r.dump();
      EXPECT_DOUBLE_EQ(r["distance"].get<double>(), expected["distance"].get<double>());
    }
  }

  static constexpr const char* kState = "0.011,0,0.1,0";
  TempDir dir_;
  uint32_t domain_ = 0;
  std::unique_ptr<ServerProcess> server_;
};

TEST_F(FastDdsTest, ClientsInTheirReplyPartitionGetOnlyTheirOwnReplies) {
  const nlohmann::json expected = CycloneAnswer();
  ASSERT_EQ(expected["action"], nlohmann::json({0.002, 0.0})) << expected.dump();
  const std::vector<nlohmann::json> docs = RunTwoClients("");
  ASSERT_EQ(docs.size(), 2u);
  EXPECT_NE(docs[0]["client_id"], docs[1]["client_id"]);
  for (const nlohmann::json& doc : docs) {
    SCOPED_TRACE(doc.value("client_id", "?"));
    ASSERT_TRUE(doc.contains("counts")) << doc.dump();
    EXPECT_TRUE(doc["routed"].get<bool>());
    EXPECT_EQ(doc["counts"]["own"], kQueries);
    EXPECT_EQ(doc["counts"]["foreign"], 0);
    // Each reply through the server's writer in the client's partition.
    EXPECT_EQ(doc["counts"]["via_route"], kQueries);
    ExpectAnswers(doc, expected);
  }
}

// The same two clients without the opt-in: each reader takes the other's replies, so the count
// above would see them.
TEST_F(FastDdsTest, ClientsInTheDefaultPartitionOnlyReceiveEachOthersReplies) {
  const nlohmann::json expected = CycloneAnswer();
  const std::vector<nlohmann::json> docs = RunTwoClients("--no-partition");
  ASSERT_EQ(docs.size(), 2u);
  int foreign = 0;
  for (const nlohmann::json& doc : docs) {
    SCOPED_TRACE(doc.value("client_id", "?"));
    ASSERT_TRUE(doc.contains("counts")) << doc.dump();
    EXPECT_FALSE(doc["routed"].get<bool>());
    EXPECT_EQ(doc["counts"]["own"], kQueries);
    EXPECT_EQ(doc["counts"]["via_route"], 0);
    EXPECT_GT(doc["counts"]["foreign"].get<int>(), 0);
    foreign += doc["counts"]["foreign"].get<int>();
    ExpectAnswers(doc, expected);
  }
  // How many each takes depends on how far apart the two processes started; the one that
  // started first lingers long enough to take all the other's replies, the later one takes
  // those sent while it was there: at least kQueries between them.
  EXPECT_GE(foreign, kQueries);
}

TEST_F(FastDdsTest, UnknownLibraryIsAnErrorReply) {
  const ProgramRun r = testing::RunProgram(dir_.path(), "trajlib-fastdds",
                                           Domain() + "--json --library nothing --state 1,2,3,4");
  EXPECT_EQ(r.code, 1);
  const nlohmann::json doc = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_TRUE(doc.contains("error")) << r.out << r.err;
  EXPECT_EQ(doc["error"]["code"], "NOT_FOUND") << r.out;
  ASSERT_EQ(doc["replies"].size(), 1u);
  EXPECT_EQ(doc["replies"][0]["status"], 2);
}

}  // namespace
}  // namespace trajlib
