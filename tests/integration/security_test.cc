// Integration tests of a secured deployment (deploy/security/README.md): a real trajlib-server
// with DDS Security on a PKI minted by deploy/security/make-certs, driven by the trajlib CLI as
// participants without credentials, of each role, and of another CA.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/support/server_process.h"

namespace trajlib {
namespace {

using testing::ProgramRun;
using testing::ServerProcess;
using testing::TempDir;

// Mints a PKI into `dir` with deploy/security/make-certs; false when it fails.
bool MakeCerts(const std::string& dir) {
  const std::string cmd =
      testing::SourceDir() + "/deploy/security/make-certs " + dir + " >" + dir + ".log 2>&1";
  return std::system(cmd.c_str()) == 0;
}

class SecurityTest : public ::testing::Test {
 protected:
  // One PKI for the suite: minting takes a moment (ctest runs each test in a process of its
  // own, so another CA's is minted by the test that needs it).
  static void SetUpTestSuite() {
    pki_ = new TempDir();
    ASSERT_TRUE(MakeCerts(pki_->path() + "/pki")) << testing::Slurp(pki_->path() + "/pki.log");
  }
  static void TearDownTestSuite() {
    delete pki_;
    pki_ = nullptr;
  }

  void SetUp() override {
    testing::UseLoopbackProfile();
    domain_ = testing::PrivateDomainId();
    store_ = dir_.path() + "/store.db";
    server_ =
        std::make_unique<ServerProcess>(store_, domain_, dir_.path() + "/server.log",
                                        std::vector<std::string>{"--security", Pki("server")});
    ASSERT_TRUE(server_->Start());
    std::ofstream csv(dir_.path() + "/lib.csv");
    csv << "trajectory,x,y,dx,dy,fx,fy\n"
           "a,0.00,0.00,0.0,0.0,0.001,0.000\n"
           "a,0.01,0.00,0.1,0.0,0.002,0.000\n";
  }
  void TearDown() override {
    if (server_ != nullptr) {
      EXPECT_EQ(server_->Stop(), 0) << testing::Slurp(dir_.path() + "/server.log");
    }
  }

  static std::string Pki(const std::string& role) { return pki_->path() + "/pki/" + role; }
  static std::string OtherPki(const std::string& role) { return pki_->path() + "/other/" + role; }

  // `trajlib` as the participant of security folder `folder` ("": none) with `args`.
  ProgramRun Cli(const std::string& folder, const std::string& args, double timeout_s = 5) {
    std::string flags =
        "--domain " + std::to_string(domain_) + " --timeout " + std::to_string(timeout_s) + " ";
    if (!folder.empty()) flags += "--security " + folder + " ";
    return testing::RunProgram(dir_.path(), "trajlib", flags + args);
  }
  ProgramRun Import(const std::string& folder, const std::string& name, bool replace = false) {
    return Cli(folder, "import " + dir_.path() + "/lib.csv --name " + name + " --robot maze" +
                           (replace ? " --replace" : ""));
  }
  // The names of the libraries in the store, as an admin lists them.
  std::vector<std::string> Libraries() {
    const ProgramRun r = Cli(Pki("admin"), "--json ls");
    EXPECT_EQ(r.code, 0) << r.err;
    std::vector<std::string> names;
    if (r.code != 0) return names;
    for (const auto& l : nlohmann::json::parse(r.out)) names.push_back(l["name"]);
    return names;
  }
  // The server's status row, as an admin asks (null when the call fails).
  nlohmann::json StatusRow() {
    const ProgramRun r = Cli(Pki("admin"), "--json status");
    EXPECT_EQ(r.code, 0) << r.err;
    if (r.code != 0) return nullptr;
    return nlohmann::json::parse(r.out).at(0);
  }
  // Policy queries the server has answered, errors included.
  uint64_t PolicyQueries() {
    const nlohmann::json s = StatusRow();
    return s.is_null() ? 0 : s.at("policy_queries").get<uint64_t>();
  }
  // Requests the server has answered with error `code` ("PERMISSION_DENIED").
  uint64_t Errors(const std::string& code) {
    const nlohmann::json s = StatusRow();
    return s.is_null() ? 0 : s.at("metrics").at("errors").value(code, uint64_t{0});
  }

  static TempDir* pki_;
  TempDir dir_;
  uint32_t domain_ = 0;
  std::string store_;
  std::unique_ptr<ServerProcess> server_;
};

TempDir* SecurityTest::pki_ = nullptr;

TEST_F(SecurityTest, AnUnauthenticatedParticipantIsNeitherAnsweredNorServed) {
  ASSERT_EQ(Import(Pki("operator"), "lib").code, 0);
  // Without credentials: no server is seen (no reply to anything), no request is served.
  ProgramRun r = Cli("", "import " + dir_.path() + "/lib.csv --name intruder --robot maze", 1);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("DEADLINE_EXCEEDED"), std::string::npos) << r.err;
  r = Cli("", "query lib --state 0.01,0,0.1,0", 1);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("DEADLINE_EXCEEDED"), std::string::npos) << r.err;
  r = Cli("", "rm lib", 1);
  EXPECT_EQ(r.code, 1);
  r = Cli("", "--json status", 1);
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(Libraries(), std::vector<std::string>{"lib"});
  EXPECT_EQ(PolicyQueries(), 0u);  // the query never reached the policy service
  // The same query with a robot's credentials is answered (and counted).
  r = Cli(Pki("robot"), "--json query lib --state 0.01,0,0.1,0");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["action"], nlohmann::json({0.002, 0.0}));
  EXPECT_EQ(PolicyQueries(), 1u);
}

TEST_F(SecurityTest, ARobotsUploadOrDeleteIsNotServedAnOperatorsUploadIs) {
  ProgramRun r = Import(Pki("robot"), "robotlib");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("PERMISSION_DENIED"), std::string::npos) << r.err;
  r = Import(Pki("operator"), "lib");
  ASSERT_EQ(r.code, 0) << r.err;
  // A robot reads and queries what an operator uploaded, but adds nothing and deletes nothing.
  r = Cli(Pki("robot"), "--json ls");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out).size(), 1u);
  r = Cli(Pki("robot"), "add lib " + dir_.path() + "/lib.csv");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("PERMISSION_DENIED"), std::string::npos) << r.err;
  r = Cli(Pki("robot"), "rm lib");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("PERMISSION_DENIED"), std::string::npos) << r.err;
  // Delete and replace are an admin's, not an operator's.
  r = Cli(Pki("operator"), "rm lib");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("PERMISSION_DENIED"), std::string::npos) << r.err;
  r = Import(Pki("operator"), "lib", /*replace=*/true);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("PERMISSION_DENIED"), std::string::npos) << r.err;
  // Each of the server's refusals is counted in its metrics, though no handler saw it: the
  // robot's import and delete, the operator's delete and replace (the robot's add never left
  // it: its permissions do not let it write trajectories requests). At least: a client that
  // sent its request again before the refusal came back is refused (and counted) again.
  EXPECT_GE(Errors("PERMISSION_DENIED"), 4u);
  r = Cli(Pki("operator"), "add lib " + dir_.path() + "/lib.csv");
  EXPECT_EQ(r.code, 0) << r.err;
  r = Cli(Pki("admin"), "--json show lib");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["trajectories"], 2);  // the import and the operator's add
  EXPECT_EQ(Libraries(), std::vector<std::string>{"lib"});
  r = Cli(Pki("admin"), "rm lib");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Libraries().empty());
}

// The store service (a backup writes a file on the server's machine) is an admin's alone.
TEST_F(SecurityTest, OnlyAnAdminBacksUpTheStore) {
  ASSERT_EQ(Import(Pki("operator"), "lib").code, 0);
  const std::string copy = dir_.path() + "/copy.db";
  for (const char* role : {"robot", "operator"}) {
    ProgramRun r = Cli(Pki(role), "backup -o " + copy);
    EXPECT_EQ(r.code, 1) << role;
    EXPECT_NE(r.err.find("PERMISSION_DENIED"), std::string::npos) << role << ": " << r.err;
    EXPECT_FALSE(std::filesystem::exists(copy)) << role;
  }
  ProgramRun r = Cli(Pki("admin"), "backup -o " + copy);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(copy));
}

TEST_F(SecurityTest, ACertificateOfAnotherCaIsRefused) {
  // Another PKI's operator: its identity is not the server's identity CA's, so the handshake
  // fails and it never sees the server.
  ASSERT_TRUE(MakeCerts(pki_->path() + "/other"));
  ProgramRun r = Cli(OtherPki("operator"),
                     "import " + dir_.path() + "/lib.csv --name stranger --robot maze", 1.5);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("DEADLINE_EXCEEDED"), std::string::npos) << r.err;
  EXPECT_TRUE(Libraries().empty());
  r = Import(Pki("operator"), "lib");
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST_F(SecurityTest, AFolderThatLacksAFileIsNamed) {
  const std::string broken = dir_.path() + "/broken";
  std::filesystem::copy(Pki("robot"), broken);
  std::filesystem::remove(broken + "/permissions.p7s");
  ProgramRun r = Cli(broken, "ls");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("NOT_FOUND"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("permissions.p7s"), std::string::npos) << r.err;
  r = Cli(Pki("server"), "ls");  // a client never takes the server's folder
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("the server's"), std::string::npos) << r.err;
  r = testing::RunProgram(dir_.path(), "trajlib-server",
                          "--store " + dir_.path() + "/other.db --domain " +
                              std::to_string(domain_) + " --security " + broken);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("permissions.p7s"), std::string::npos) << r.err;
  r = testing::RunProgram(dir_.path(), "trajlib-server",
                          "--store " + dir_.path() + "/other.db --domain " +
                              std::to_string(domain_) + " --security " + Pki("robot"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("not the server's"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace trajlib
