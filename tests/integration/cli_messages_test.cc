// Integration tests of what the programs tell a person: the progress line on a terminal (and
// nothing of it elsewhere), counted nouns, the flags named in messages, the query's unit, a
// library's labels and notes through a CSV export, and which server answers are warnings.
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "clients/common/client.h"
#include "tests/support/dog_behaviours.h"
#include "tests/support/server_process.h"

namespace trajlib {
namespace {

using testing::ProgramRun;
using testing::RunProgram;
using testing::ServerProcess;
using testing::TempDir;

/// What a program wrote to a pseudo-terminal (stdout and stderr both), and its exit code.
struct TerminalRun {
  int code = -1;
  std::string screen;
};

/// Runs BinDir()/program with `args` on a pseudo-terminal, as a person at a terminal would.
TerminalRun RunOnTerminal(const std::string& program, const std::vector<std::string>& args) {
  TerminalRun run;
  int master = -1;
  const std::string path = testing::BinDir() + "/" + program;
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(path.c_str()));
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = forkpty(&master, nullptr, nullptr, nullptr);
  if (pid < 0) return run;
  if (pid == 0) {
    execv(path.c_str(), argv.data());
    _exit(127);
  }
  char buf[4096];
  for (;;) {
    pollfd p{master, POLLIN, 0};
    if (poll(&p, 1, 60000) <= 0) break;
    const ssize_t n = read(master, buf, sizeof buf);
    if (n <= 0) break;  // EIO once the child is gone
    run.screen.append(buf, static_cast<size_t>(n));
  }
  close(master);
  int status = 0;
  waitpid(pid, &status, 0);
  run.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

// With no server up, a person at a terminal sees at once what the program waits for, updated
// in place; the line is gone before the error line. Not on a terminal, only the error line.
TEST(NoServerTest, ATerminalSeesTheWaitAndAPipeOnlyTheError) {
  testing::UseLoopbackProfile();
  const std::string domain = std::to_string(testing::PrivateDomainId());  // no server on it
  const std::string waiting =
      "waiting for a trajlib server on DDS domain " + domain + " (up to 1.5 s) ... ";
  const std::string maze = testing::SourceDir() + "/drivers/maze/data/brio-8-holes.json";
  const std::pair<std::string, std::vector<std::string>> programs[] = {
      {"trajlib", {"--domain", domain, "--timeout", "1.5", "status"}},
      {"trajlib-maze",
       {"--domain", domain, "--timeout", "1.5", "--maze", maze, "--library", "x", "--starts", "1"}},
      {"trajlib-dog",
       {"run", "--domain", domain, "--timeout", "1.5", "--terrain", "t", "--library", "l", "--goal",
        "1,0"}},
  };
  for (const auto& [program, args] : programs) {
    const TerminalRun t = RunOnTerminal(program, args);
    EXPECT_EQ(t.code, 1) << program << ": " << t.screen;
    EXPECT_NE(t.screen.find("\r" + waiting + "0 s\033[K"), std::string::npos)
        << program << ": " << t.screen;
    EXPECT_NE(t.screen.find("\r" + waiting + "1 s\033[K"), std::string::npos)
        << program << ": " << t.screen;
    // Erased, then the one error line.
    EXPECT_NE(t.screen.find("\r\033[K" + program + ": DEADLINE_EXCEEDED"), std::string::npos)
        << program << ": " << t.screen;

    TempDir dir;
    std::string joined;
    for (const std::string& a : args) joined += a + " ";
    const ProgramRun p = RunProgram(dir.path(), program, joined);
    EXPECT_EQ(p.code, 1) << program;
    EXPECT_EQ(p.err.find("waiting"), std::string::npos) << program << ": " << p.err;
    EXPECT_EQ(p.err.find('\r'), std::string::npos) << program << ": " << p.err;
    EXPECT_EQ(std::count(p.err.begin(), p.err.end(), '\n'), 1) << program << ": " << p.err;
  }
}

class MessagesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::UseLoopbackProfile();
    domain_ = testing::PrivateDomainId();
    log_ = dir_.path() + "/server.log";
    server_ = std::make_unique<ServerProcess>(dir_.path() + "/store.db", domain_, log_);
    ASSERT_TRUE(server_->Start());
  }
  void TearDown() override {
    if (server_ != nullptr && server_->running()) {
      EXPECT_EQ(server_->Stop(SIGTERM), 0);
    }
    if (HasFailure()) std::printf("---- server log ----\n%s\n", testing::Slurp(log_).c_str());
  }
  ProgramRun Cli(const std::string& args) {
    return RunProgram(dir_.path(), "trajlib", "--domain " + std::to_string(domain_) + " " + args);
  }
  std::string File(const std::string& name, const std::string& text) {
    const std::string path = dir_.path() + "/" + name;
    std::ofstream(path) << text;
    return path;
  }

  TempDir dir_;
  uint32_t domain_ = 0;
  std::string log_;
  std::unique_ptr<ServerProcess> server_;
};

// `export -o FILE.csv` keeps each trajectory's name and note; importing the export gives them
// back, and the messages count in the singular where there is one.
TEST_F(MessagesTest, ACsvExportKeepsNamesAndNotes) {
  const std::string runs = File("runs.csv",
                                "trajectory,x,y,dx,dy,fx,fy\n"
                                "run1,0.02,0.02,0.1,0,0.0035,0\n"
                                "run1,0.026,0.02,0.1,0,0.0035,0\n");
  ProgramRun r = Cli("import " + runs + " --name a --robot maze");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("imported a: 1 trajectory, 2 pairs, version 1"), std::string::npos) << r.out;
  const std::string demo = File("demo.csv",
                                "trajectory,x,y,dx,dy,fx,fy\n"
                                "d1,0.1,0.1,0,0,0.001,0\n");
  r = Cli("add a " + demo + " --note \"alice, run 3\"");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("added 1 trajectory (1 pair, demonstration) to a"), std::string::npos)
      << r.out;

  r = Cli("export a -o " + dir_.path() + "/a.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("(version 2, 2 trajectories)"), std::string::npos) << r.out;
  const std::string csv = testing::Slurp(dir_.path() + "/a.csv");
  EXPECT_NE(csv.find("# note: runs.csv, trajectory run1\nrun1,0.02,0.02,0.1,0,0.0035,0\n"),
            std::string::npos)
      << csv;
  EXPECT_NE(csv.find("# note: alice, run 3\nd1,0.1,0.1,0,0,0.001,0\n"), std::string::npos) << csv;

  r = Cli("import " + dir_.path() + "/a.csv --name b --robot maze");
  ASSERT_EQ(r.code, 0) << r.err;
  r = Cli("--json show b --trajectories");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto b = nlohmann::json::parse(r.out);
  ASSERT_EQ(b["trajectory_list"].size(), 2u) << r.out;
  EXPECT_EQ(b["trajectory_list"][0]["note"], "runs.csv, trajectory run1");
  EXPECT_EQ(b["trajectory_list"][1]["note"], "alice, run 3");
  // Exported again: the same file, names and notes and numbers.
  r = Cli("export b -o " + dir_.path() + "/b.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(testing::Slurp(dir_.path() + "/b.csv"), csv);
}

// Messages name the flags the programs have; the query names its distance's unit.
TEST_F(MessagesTest, MessagesNameRealFlagsAndUnits) {
  const std::string runs = File("runs.csv",
                                "trajectory,x,y,dx,dy,fx,fy\n"
                                "run1,0.02,0.02,0.1,0,0.0035,0\n");
  ASSERT_EQ(Cli("import " + runs + " --name a --robot maze").code, 0);
  ProgramRun r = Cli("import " + runs + " --name a --robot maze");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("ALREADY_EXISTS: library 'a' already exists; add --replace to replace it"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("import with replace"), std::string::npos) << r.err;
  EXPECT_EQ(Cli("import " + runs + " --name a --robot maze --replace").code, 0);

  r = Cli("query a --state 0.03,0.02,0.1,0");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("distance 1 (weighted state metric, weights 100 100 10 10 on x y (m) dx "
                       "dy (m/s): 1 is 1 cm or 10 cm/s; with the segment's discount and "
                       "penalty)"),
            std::string::npos)
      << r.out;
  r = Cli("status");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("\n1 library, up "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(", 1 policy query answered"), std::string::npos) << r.out;

  // A dog library is drawn from files: render says how, with the dog's flags.
  records::LibraryFile dog;
  dog.mutable_library()->set_name("steps");
  dog.mutable_library()->set_robot(records::ROBOT_DOG);
  dog.mutable_library()->set_environment_id("rocks1");
  records::Trajectory* t = dog.add_trajectories();
  t->set_state_dim(12);
  t->set_action_dim(4);
  for (int i = 0; i < 12; ++i) t->add_states(0.01 * i);
  for (double v : {0.0, 0.3, 0.07, 0.0}) t->add_actions(v);
  client::ClientOptions o;
  o.domain = domain_;
  auto c = client::Client::Connect(o);
  ASSERT_TRUE(c.ok());
  ASSERT_TRUE((*c)->ImportLibrary(dog, false).ok());
  r = Cli("render steps -o " + dir_.path() + "/x.png");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("is a dog step library (terrain 'rocks1')"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--terrain-file TERRAIN.pcd --library-file steps.pb"), std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("--maze"), std::string::npos) << r.err;
  // A behaviour library too, named as what it is.
  records::LibraryFile demos = testing::EmptyBehaviourLibrary("demos", "flat");
  ASSERT_EQ(
      testing::AddDemonstration(&demos, testing::CrawlRecording(0, 0, 1e-4, 0, 2), "c.csv").size(),
      2u);
  ASSERT_TRUE((*c)->ImportLibrary(demos, false).ok());
  r = Cli("render demos -o " + dir_.path() + "/x.png");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("is a dog behaviour library (terrain 'flat')"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--terrain-file TERRAIN.pcd --library-file demos.pb"), std::string::npos)
      << r.err;
  // And a maze library file given as a dog's library file: render NAME.
  ASSERT_EQ(Cli("export a -o " + dir_.path() + "/a.pb").code, 0);
  ASSERT_EQ(
      RunProgram(dir_.path(), "trajlib",
                 "terrain generate --kind flat --boards 1 --seed 1 -o " + dir_.path() + "/flat.pcd")
          .code,
      0);
  r = Cli("render --terrain-file " + dir_.path() + "/flat.pcd --library-file " + dir_.path() +
          "/a.pb -o " + dir_.path() + "/y.png");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("not a dog step library: draw it with `trajlib render NAME"),
            std::string::npos)
      << r.err;
}

// A robot client's get-or-create asks for its library first: "not found" is an answer, not a
// warning in the server's log. Real errors stay warnings.
TEST_F(MessagesTest, ANotFoundGetIsNoServerWarning) {
  ProgramRun r = Cli("show nosuch-get");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("NOT_FOUND"), std::string::npos) << r.err;
  r = Cli("rm nosuch-rm");
  EXPECT_EQ(r.code, 1);
  r = Cli("terrain rm nosuch-terrain");
  EXPECT_EQ(r.code, 1);
  // The server logs as it handles; its log is complete once it stopped.
  ASSERT_EQ(server_->Stop(SIGTERM), 0);
  const std::string log = testing::Slurp(log_);
  std::istringstream lines(log);
  bool get_warned = false, get_logged = false, rm_warned = false, terrain_warned = false;
  for (std::string line; std::getline(lines, line);) {
    if (line.find("nosuch-get") != std::string::npos) {
      get_warned = get_warned || line.find("warn") != std::string::npos;
      get_logged = get_logged || line.find(" debug ") != std::string::npos;
    }
    rm_warned = rm_warned || (line.find("nosuch-rm") != std::string::npos &&
                              line.find("warn") != std::string::npos);
    terrain_warned = terrain_warned || (line.find("nosuch-terrain") != std::string::npos &&
                                        line.find("warn") != std::string::npos);
  }
  EXPECT_FALSE(get_warned) << log;
  EXPECT_TRUE(get_logged) << log;  // the test server logs at debug
  EXPECT_TRUE(rm_warned) << log;
  EXPECT_TRUE(terrain_warned) << log;
}

}  // namespace
}  // namespace trajlib
