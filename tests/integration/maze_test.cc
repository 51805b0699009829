// Integration tests of the marble-maze client: the trial loop and trajlib-maze against a real
// trajlib-server process on a temporary store and a private DDS domain.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clients/common/client.h"
#include "clients/maze/maze_run.h"
#include "drivers/maze/layout.h"
#include "drivers/maze/simulator.h"
#include "tests/support/server_process.h"

namespace trajlib {
namespace {

using client::Client;
using client::ClientOptions;
using testing::ServerProcess;
using testing::TempDir;

std::string Brio8() { return testing::SourceDir() + "/drivers/maze/data/brio-8-holes.json"; }

using testing::ProgramRun;
using testing::Slurp;

ProgramRun RunMaze(const std::string& dir, const std::string& args) {
  return testing::RunProgram(dir, "trajlib-maze", args);
}

int Lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

class MazeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::UseLoopbackProfile();
    domain_ = testing::PrivateDomainId();
    log_ = dir_.path() + "/server.log";
    server_ = std::make_unique<ServerProcess>(dir_.path() + "/store.db", domain_, log_);
    ASSERT_TRUE(server_->Start());
    ClientOptions opts;
    opts.domain = domain_;
    auto c = Client::Connect(opts);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    client_ = std::move(c).value();
    auto layout = maze::LoadLayout(Brio8());
    ASSERT_TRUE(layout.ok()) << layout.status().ToString();
    layout_ = *layout;
  }
  void TearDown() override {
    client_.reset();
    if (server_ != nullptr && server_->running()) {
      EXPECT_EQ(server_->Stop(SIGTERM), 0);
    }
    if (HasFailure()) std::printf("---- server log ----\n%s\n", Slurp(log_).c_str());
  }

  TempDir dir_;
  uint32_t domain_ = 0;
  std::string log_;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<Client> client_;
  maze::Layout layout_;
};

// The noiseless simulator is the server's planning model, so following the initial plan from
// the layout's start reaches the goal; the library is created with the layout to plan in.
TEST_F(MazeTest, InProcessRunCreatesTheLibraryGrowsItAndSucceedsWithoutNoise) {
  maze_client::RunOptions options;
  options.library = "brio8";
  options.extra = 1;
  options.seed = 7;
  options.plan_time_s = 5;
  std::vector<std::string> events;
  maze_client::MazeRun run(*client_, layout_, options,
                           [&](const std::string& line) { events.push_back(line); });
  auto prepared = run.Prepare();
  ASSERT_TRUE(prepared.ok()) << prepared.status().ToString();
  EXPECT_TRUE(prepared->created);
  EXPECT_TRUE(prepared->initial_growth);
  EXPECT_GE(prepared->grow.added, 1u);
  EXPECT_GT(prepared->summary.pairs(), 0u);
  EXPECT_EQ(prepared->grow.pairs, prepared->summary.pairs());

  auto info = client_->GetLibrary("brio8");
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->library().robot(), records::ROBOT_MAZE);
  EXPECT_EQ(info->library().kind(), "trajectory");
  EXPECT_EQ(info->library().environment_id(), "brio-8-holes");
  EXPECT_EQ(info->library().environment(), maze::LayoutToJson(layout_));

  maze::SimParams params;  // noise 0
  std::vector<maze_client::StartResult> results;
  for (int i = 0; i < 3; ++i) {
    maze::SimulatorDriver sim(layout_, params, maze_client::StartSeed(options.seed, i));
    auto r = run.RunStart(i, sim);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_EQ(r->index, i);
    EXPECT_GT(r->steps, 0);
    EXPECT_GE(r->library_pairs, prepared->summary.pairs());
    results.push_back(*r);
  }
  EXPECT_TRUE(results[0].success) << maze_client::TrialEndName(results[0].end) << " after "
                                  << results[0].steps << " steps";
  EXPECT_EQ(results[0].end, maze_client::TrialEnd::kGoal);
  EXPECT_NEAR(results[0].final_distance, 0, 0.03);

  // A second run on the same library uses it as it is: no creation, no initial growth.
  maze_client::MazeRun again(*client_, layout_, options);
  auto second = again.Prepare();
  ASSERT_TRUE(second.ok()) << second.status().ToString();
  EXPECT_FALSE(second->created);
  EXPECT_FALSE(second->initial_growth);

  // A library made for another board is refused rather than followed.
  maze::Layout other = layout_;
  other.name = "another-board";
  maze_client::MazeRun wrong(*client_, other, options);
  auto refused = wrong.Prepare();
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(refused.status().message().find("brio-8-holes"), std::string::npos);

  // So is one planned on the board of this name before its file was edited (a hole moved).
  maze::Layout edited = layout_;
  edited.holes[0].center.x() += 0.002;
  maze_client::MazeRun stale(*client_, edited, options);
  auto stale_refused = stale.Prepare();
  ASSERT_FALSE(stale_refused.ok());
  EXPECT_EQ(stale_refused.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(stale_refused.status().message().find("planned on another board named 'brio-8-holes'"),
            std::string::npos)
      << stale_refused.status().ToString();
}

// Model update (thesis 3.3.2) end to end: a trial's observed transitions reach the server with
// its feedback, are stored, survive a server restart, and growth with model update plans on
// them (the first of them is the start at rest under the library's first action, which A*
// tries from the start).
TEST_F(MazeTest, ObservationsArrivePersistAndGrowthPlansOnThem) {
  maze_client::RunOptions options;
  options.library = "observed8";
  options.extra = 0;
  options.seed = 5;
  options.plan_time_s = 5;
  options.growth = false;  // keep the trial short: its feedback is what is tested
  options.model_update = true;
  maze_client::MazeRun run(*client_, layout_, options);
  auto prepared = run.Prepare();
  ASSERT_TRUE(prepared.ok()) << prepared.status().ToString();
  maze::SimParams params;  // noise 0: the planned trajectory is followed to the goal
  maze::SimulatorDriver sim(layout_, params, 1);
  auto r = run.RunStart(0, sim);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_GT(r->steps, 1);
  // Every period is an observed transition but one that ends at the goal or in a hole.
  EXPECT_EQ(r->observed, static_cast<uint32_t>(
                             r->end == maze_client::TrialEnd::kTimeout ? r->steps : r->steps - 1));
  auto info = client_->GetLibrary("observed8");
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->observations(), r->observed);

  // A malformed request is refused with a reason and stores nothing.
  const std::vector<double> partial(13, 0.01);
  auto refused = client_->Feedback("observed8", {}, client::Outcome::kSuccess, partial);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(refused.status().message().find("13 numbers"), std::string::npos)
      << refused.status().ToString();

  // Restart the server on the same store.
  client_.reset();
  ASSERT_EQ(server_->Stop(SIGTERM), 0);
  server_ = std::make_unique<ServerProcess>(dir_.path() + "/store.db", domain_, log_);
  ASSERT_TRUE(server_->Start());
  ClientOptions opts;
  opts.domain = domain_;
  auto c = Client::Connect(opts);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  client_ = std::move(c).value();
  info = client_->GetLibrary("observed8");
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->observations(), r->observed);

  const double start[4] = {layout_.start.x(), layout_.start.y(), 0, 0};
  auto plain = client_->Grow("observed8", client::GrowMode::kFrom, start, 0, 0, 30, false);
  ASSERT_TRUE(plain.ok()) << plain.status().ToString();
  EXPECT_EQ(plain->model_observations, 0u);
  EXPECT_EQ(plain->model_steps, 0u);
  auto updated = client_->Grow("observed8", client::GrowMode::kFrom, start, 0, 0, 30, true);
  ASSERT_TRUE(updated.ok()) << updated.status().ToString();
  EXPECT_EQ(updated->model_observations, r->observed);
  EXPECT_GT(updated->model_steps, 0u);
  EXPECT_EQ(updated->added, 1u) << updated->planner_status;
  auto file = client_->ExportLibrary("observed8");
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  ASSERT_GE(file->trajectories_size(), 1);
  EXPECT_NE(file->trajectories(file->trajectories_size() - 1).note().find("updated model"),
            std::string::npos);
}

TEST_F(MazeTest, ExecutablePrintsOneJsonDocument) {
  const ProgramRun r =
      RunMaze(dir_.path(), "--domain " + std::to_string(domain_) + " --maze " + Brio8() +
                               " --library cli8 --starts 3 --noise 0.005 --seed 3 "
                               "--extra 0 --plan-time 5 --tracking 0.33,0.074 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  nlohmann::json doc;
  ASSERT_NO_THROW(doc = nlohmann::json::parse(r.out)) << r.out;
  ASSERT_TRUE(doc["starts"].is_array());
  ASSERT_EQ(doc["starts"].size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const auto& s = doc["starts"][i];
    EXPECT_EQ(s["index"], i);
    EXPECT_TRUE(s["success"].is_boolean());
    EXPECT_GT(s["steps"].get<int>(), 0);
    EXPECT_GT(s["library_pairs"].get<int>(), 0);
  }
  EXPECT_TRUE(doc["successes_per_10"].is_array());
  EXPECT_TRUE(doc["successes_per_10"].empty());  // no complete block of 10 starts
  EXPECT_EQ(doc["noise"], 0.005);
  EXPECT_EQ(doc["seed"], "3");  // seeds are strings: 64-bit values lose digits as JSON numbers
  EXPECT_EQ(doc["maze"], "brio-8-holes");
  EXPECT_TRUE(doc["library_created"].get<bool>());
  EXPECT_GE(doc["initial_growth"]["added"].get<int>(), 1);

  auto info = client_->GetLibrary("cli8");
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->library().environment_id(), "brio-8-holes");
  EXPECT_EQ(info->pairs(), doc["starts"][2]["library_pairs"].get<uint64_t>());
  // --tracking made a library whose policy pulls each axis towards the answering state.
  const std::vector<double> gains(info->library().tracking().gains().begin(),
                                  info->library().tracking().gains().end());
  EXPECT_EQ(gains, (std::vector<double>{0.33, 0, 0.074, 0, 0, 0.33, 0, 0.074}));
  EXPECT_EQ(info->library().tracking().max_action(), 0.007);
  EXPECT_EQ(doc["tracking_gains"].get<std::vector<double>>(), gains);

  // The library keeps its gains: other ones are refused before any trial, the same ones run.
  const std::string again = "--domain " + std::to_string(domain_) + " --maze " + Brio8() +
                            " --library cli8 --starts 1 --noise 0.005 --seed 4 --extra 0 "
                            "--plan-time 5 --json --tracking ";
  ProgramRun other = RunMaze(dir_.path(), again + "0.5,0.1");
  EXPECT_NE(other.code, 0);
  EXPECT_EQ(Lines(other.err), 1) << other.err;
  EXPECT_NE(other.err.find("exists with tracking 0.33,0.074"), std::string::npos) << other.err;
  // With --json stdout holds the error document alone, no trial's.
  EXPECT_EQ(nlohmann::json::parse(other.out)["error"]["code"], "FAILED_PRECONDITION") << other.out;
  EXPECT_EQ(nlohmann::json::parse(other.out).size(), 1u) << other.out;
  auto unchanged = client_->GetLibrary("cli8");
  ASSERT_TRUE(unchanged.ok()) << unchanged.status().ToString();
  EXPECT_EQ(unchanged->pairs(), info->pairs());
  const ProgramRun same = RunMaze(dir_.path(), again + "0.33,0.074");
  EXPECT_EQ(same.code, 0) << same.err;
}

// Without --tracking a created library gets the default gains and an existing one answers with
// its own; --no-tracking creates the thesis's policy, and is refused on a tracked library.
TEST_F(MazeTest, TrackingDefaultsToTheMeasuredGainsAndNoTrackingGivesTheThesisPolicy) {
  const std::string base = "--domain " + std::to_string(domain_) + " --maze " + Brio8() +
                           " --starts 1 --noise 0.005 --seed 3 --extra 0 --plan-time 5 --json";
  const auto gains_of = [&](const std::string& name) {
    auto info = client_->GetLibrary(name);
    EXPECT_TRUE(info.ok()) << info.status().ToString();
    return info.ok() ? std::vector<double>(info->library().tracking().gains().begin(),
                                           info->library().tracking().gains().end())
                     : std::vector<double>{-1};
  };
  const double kp = trajlib::maze_client::kDefaultTrackingKp;
  const double kd = trajlib::maze_client::kDefaultTrackingKd;

  ProgramRun r = RunMaze(dir_.path(), base + " --library tracked");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(gains_of("tracked"), (std::vector<double>{kp, 0, kd, 0, 0, kp, 0, kd}));

  r = RunMaze(dir_.path(), base + " --library thesis --no-tracking");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(gains_of("thesis").empty());
  // Not given, an existing library's own tracking answers (here none); --no-tracking matches it.
  r = RunMaze(dir_.path(), base + " --library thesis");
  EXPECT_EQ(r.code, 0) << r.err;
  r = RunMaze(dir_.path(), base + " --library thesis --no-tracking");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(gains_of("thesis").empty());
  r = RunMaze(dir_.path(), base + " --library thesis --tracking 0.047,0.028");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("exists without tracking"), std::string::npos) << r.err;

  // Asked for the thesis's policy, a tracked library is refused before any trial.
  const uint64_t pairs = client_->GetLibrary("tracked")->pairs();
  r = RunMaze(dir_.path(), base + " --library tracked --no-tracking");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("exists with tracking 0.047,0.028"), std::string::npos) << r.err;
  EXPECT_EQ(client_->GetLibrary("tracked")->pairs(), pairs);
  r = RunMaze(dir_.path(), base + " --library tracked");
  EXPECT_EQ(r.code, 0) << r.err;

  r = RunMaze(dir_.path(), base + " --library both --no-tracking --tracking 0.1,0.1");
  EXPECT_NE(r.code, 0);
}

// exp-maze-learning on its own server: the server's flags reach it and the JSON records them;
// a flag the server refuses ends the run at once with the server's own message.
TEST(ExpMazeLearningTest, OwnServerTakesItsFlagsAndReportsARefusedOne) {
  testing::UseLoopbackProfile();
  TempDir dir;
  const std::string plot = dir.path() + "/curves.png";
  const std::vector<std::string> flags = {"--hole-cost-speed", "0.15", "--hole-cost-speed-exponent",
                                          "2"};
  std::string args = "--maze " + Brio8() +
                     " --starts 2 --sequences 1 --baseline-starts 0 --seed 3 --json --plot " + plot;
  for (const std::string& f : flags) args += " --server-flag=" + f;
  ProgramRun r = testing::RunProgram(dir.path(), "exp-maze-learning", args);
  ASSERT_EQ(r.code, 0) << r.err;
  nlohmann::json doc;
  ASSERT_NO_THROW(doc = nlohmann::json::parse(r.out)) << r.out;
  EXPECT_EQ(doc["server_flags"].get<std::vector<std::string>>(), flags);
  ASSERT_EQ(doc["sequences"].size(), 1u);
  EXPECT_EQ(doc["sequences"][0]["library_pairs"].size(), 2u);
  EXPECT_GT(doc["sequences"][0]["library_pairs"][0].get<int>(), 0);
  EXPECT_TRUE(std::ifstream(plot).good()) << plot;

  const auto started = std::chrono::steady_clock::now();
  r = testing::RunProgram(dir.path(), "exp-maze-learning",
                          "--maze " + Brio8() +
                              " --starts 1 --sequences 1 --baseline-starts 0 "
                              "--server-flag=--hole-cost-speed-exponent --server-flag=0.5");
  EXPECT_NE(r.code, 0);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("trajlib-server exited"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--hole-cost-speed-exponent"), std::string::npos) << r.err;
  EXPECT_LT(std::chrono::steady_clock::now() - started, std::chrono::seconds(5));
}

// Local mistakes are reported before any server is asked, as one line naming the culprit.
TEST(MazeCliTest, BadInputGivesOneLineErrors) {
  TempDir dir;
  const std::string missing = dir.path() + "/no-such-maze.json";
  ProgramRun r = RunMaze(dir.path(), "--maze " + missing + " --library x");
  EXPECT_NE(r.code, 0);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("trajlib-maze: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(missing), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;

  const std::string bad = dir.path() + "/bad-maze.json";
  {
    std::ofstream f(bad);
    f << "{\"name\": \"broken\", \"board\": {\"width\": \"wide\"}}";
  }
  r = RunMaze(dir.path(), "--maze " + bad + " --library x --json");
  EXPECT_NE(r.code, 0);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(bad), std::string::npos) << r.err;
  // With --json stdout holds the error document alone, and it names the file too.
  ASSERT_EQ(nlohmann::json::parse(r.out).size(), 1u) << r.out;
  EXPECT_EQ(nlohmann::json::parse(r.out)["error"]["code"], "INVALID_ARGUMENT") << r.out;
  EXPECT_NE(nlohmann::json::parse(r.out)["error"]["message"].get<std::string>().find(bad),
            std::string::npos)
      << r.out;

  r = RunMaze(dir.path(), "--maze " + Brio8() + " --library x --driver hardware --rig-latency -1");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("latency"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;

  r = RunMaze(dir.path(), "--maze " + Brio8() + " --library x --noise -1");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("--noise"), std::string::npos) << r.err;

  r = RunMaze(dir.path(), "--maze " + Brio8() + " --library x --tracking -0.3,0.07");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("--tracking"), std::string::npos) << r.err;
  r = RunMaze(dir.path(), "--maze " + Brio8() + " --library x --tracking 0.3");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("--tracking"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace trajlib
