// Integration tests of the LittleDog client (thesis 3.4): a real trajlib-server process on a
// temporary store, terrains uploaded over DDS, and short runs of the robot-side loop in the
// MuJoCo world, in library and sequential mode, and through `trajlib-dog run`; demonstrations
// recorded by `trajlib-dog demo`, uploaded by `trajlib demo add`, listed, exported and imported
// (thesis 4.3).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "clients/common/client.h"
#include "clients/dog/dog_run.h"
#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/body_pose.h"
#include "drivers/dog/io/point_cloud_io.h"
#include "drivers/dog/io/run_trace.h"
#include "drivers/dog/sim/dog_world.h"
#include "drivers/dog/terrain_record.h"
#include "idl/segment_id.h"
#include "tests/support/server_process.h"

namespace trajlib {
namespace {

using client::Client;
using client::ClientOptions;
using testing::ServerProcess;
using testing::TempDir;
namespace sim = dog::sim;

class DogTest : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::UseLoopbackProfile();
    domain_ = testing::PrivateDomainId();
    // Two planner threads: the footstep service's handler pool runs in every test here (the
    // default on a 2-core machine is one).
    server_ = std::make_unique<ServerProcess>(dir_.path() + "/store.db", domain_,
                                              dir_.path() + "/server.log",
                                              std::vector<std::string>{"--planner-threads", "2"});
    ASSERT_TRUE(server_->Start());
    ClientOptions opts;
    opts.domain = domain_;
    auto c = Client::Connect(opts);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    client_ = std::move(c).value();
    // 1.2 m x 0.6 m of flat ground at 1 cm.
    terrain_ = dog::Heightmap(0.0, -0.3, 0.01, 121, 61, 0.0);
    ASSERT_TRUE(client_->ImportTerrain(dog::TerrainToRecord(terrain_, "flat", "test"), false).ok());
    records::Library lib;
    lib.set_name("steps");
    lib.set_robot(records::ROBOT_DOG);
    lib.set_kind("step");
    lib.set_environment_id("flat");
    ASSERT_TRUE(client_->CreateLibrary(lib).ok());
  }
  void TearDown() override {
    client_.reset();
    if (server_ != nullptr && server_->running()) {
      EXPECT_EQ(server_->Stop(SIGTERM), 0);
    }
  }

  StatusOr<dog::DogRunResult> Run(dog::RunMode mode, uint64_t seed, double y = 0,
                                  double push_n = 0) {
    sim::WorldOptions wo;
    wo.seed = seed;
    wo.disturbances.servo_noise = true;
    wo.disturbances.mocap_noise = true;
    if (push_n > 0) {  // shoves on the stance feet, hard enough to topple the robot
      wo.disturbances.foot_slip = true;
      wo.disturbances.slip_rate = 2.0;
      wo.disturbances.slip_push_probability = 1.0;
      wo.disturbances.slip_push_force = push_n;
      wo.disturbances.slip_duration = 0.5;
    }
    StatusOr<sim::DogWorld> world = sim::DogWorld::Create(terrain_, wo);
    if (!world.ok()) return world.status();
    world->Reset(0.2, y, 0.0);
    dog::DogRunOptions o;
    o.mode = mode;
    o.library = "steps";
    o.terrain = "flat";
    o.goal = {0.5, 0.0};
    o.plan_time_s = 2;
    o.bumpers = false;
    o.record_trace = true;
    return dog::DogRun(*client_, *world, o).Run();
  }

  TempDir dir_;
  uint32_t domain_ = 0;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<Client> client_;
  dog::Heightmap terrain_;
};

// The measured point of thesis 3.4.2 in miniature: the first run plans and its plan joins the
// library; a second run from (almost) the same start is served by the library alone.
TEST_F(DogTest, ALibraryRunReusesTheStepsOfAnEarlierRun) {
  auto first = Run(dog::RunMode::kLibrary, 1);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  EXPECT_TRUE(first->reached) << first->end;
  EXPECT_GE(first->planner_invocations, 1);
  EXPECT_GE(first->steps, 6);
  ASSERT_EQ(first->trace.steps.size(), static_cast<size_t>(first->steps));
  EXPECT_TRUE(first->trace.steps.front().planned);
  EXPECT_FALSE(first->trace.body.empty());
  auto summary = client_->GetLibrary("steps");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->trajectories(), static_cast<uint64_t>(first->planner_invocations));

  auto second = Run(dog::RunMode::kLibrary, 2, 0.005);
  ASSERT_TRUE(second.ok()) << second.status().ToString();
  EXPECT_TRUE(second->reached) << second->end;
  // Most of the second run's steps come from the first run's plans. (Not all: the monitor may
  // reject a step on the measured feet, and the plan from there joins the library.)
  const uint64_t earlier = summary->trajectories();
  int reused = 0;
  for (const auto& s : second->trace.steps) {
    if (s.segment != 0 && (s.segment >> 32) <= earlier) ++reused;
  }
  EXPECT_GE(reused, static_cast<int>(0.8 * second->steps)) << reused << " of " << second->steps;
  EXPECT_LE(second->planner_invocations, first->planner_invocations);
}

// A library step the robot fell on is penalised from the stance it was chosen at (as one chosen
// too often, 3.4.2), so the next run does not walk into the same fall.
TEST_F(DogTest, ALibraryStepTheRobotFellOnIsPenalised) {
  auto first = Run(dog::RunMode::kLibrary, 1);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  ASSERT_TRUE(first->reached) << first->end;
  auto before = client_->ExportLibrary("steps");
  ASSERT_TRUE(before.ok()) << before.status().ToString();
  auto penalised = [](const records::LibraryFile& f) {
    int n = 0;
    for (const auto& t : f.trajectories()) {
      for (double p : t.penalties()) n += p > 0 ? 1 : 0;
    }
    return n;
  };
  ASSERT_EQ(penalised(*before), 0);

  auto shoved = Run(dog::RunMode::kLibrary, 5, 0.0, 15.0);
  ASSERT_TRUE(shoved.ok()) << shoved.status().ToString();
  ASSERT_TRUE(shoved->fell) << shoved->end;
  ASSERT_NE(shoved->fall_penalized, 0u) << "fell on a planned step, not a library one";
  auto after = client_->ExportLibrary("steps");
  ASSERT_TRUE(after.ok()) << after.status().ToString();
  EXPECT_EQ(penalised(*after), shoved->penalties + 1);
  double penalty = 0;
  for (const auto& t : after->trajectories()) {
    const int index = static_cast<int>(SegmentIndex(shoved->fall_penalized));
    if (t.id() == SegmentTrajectory(shoved->fall_penalized) && index < t.penalties_size()) {
      penalty = t.penalties(index);
    }
  }
  EXPECT_GT(penalty, 0.0);
}

TEST_F(DogTest, ASequentialRunAddsNothingToTheLibrary) {
  auto r = Run(dog::RunMode::kSequential, 3);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->reached) << r->end;
  EXPECT_GE(r->planner_invocations, 1);
  EXPECT_GT(r->planning_time_s, 0.0);
  auto summary = client_->GetLibrary("steps");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->trajectories(), 0u);
}

// Two robots ask for footstep plans at once: the server plans them on its two planner threads
// (the fixture starts it with --planner-threads 2) and both plans join the library.
TEST_F(DogTest, TwoRobotsPlanAtOnceAndBothPlansJoinTheLibrary) {
  auto stance_at = [](double x, double y) {
    std::vector<double> feet;
    for (const dog::Leg leg : dog::kAllLegs) {
      feet.insert(feet.end(), {x + 0.1 * dog::FrontSign(leg), y + 0.075 * dog::LeftSign(leg),
                               dog::kFootRadius});
    }
    return feet;
  };
  std::vector<StatusOr<client::FootstepResult>> results(2, Status::Internal("not run"));
  std::vector<std::thread> robots;
  for (int k = 0; k < 2; ++k) {
    robots.emplace_back([&, k] {
      ClientOptions opts;
      opts.domain = domain_;
      auto c = Client::Connect(opts);
      if (!c.ok()) {
        results[k] = c.status();
        return;
      }
      client::FootstepQuery q;
      q.start = stance_at(0.2, k == 0 ? -0.05 : 0.05);
      q.goal_x = 0.6;
      q.time_limit_s = 0.5;
      q.add = true;
      results[k] = (*c)->PlanFootsteps("steps", q);
    });
  }
  for (std::thread& t : robots) t.join();
  for (int k = 0; k < 2; ++k) {
    ASSERT_TRUE(results[k].ok()) << "robot " << k << ": " << results[k].status().ToString();
    EXPECT_EQ(results[k]->planner_status, "EXACT_SOLUTION") << "robot " << k;
    EXPECT_GT(results[k]->steps.size(), 0u);
    EXPECT_NE(results[k]->trajectory, 0u);
  }
  EXPECT_NE(results[0]->trajectory, results[1]->trajectory);
  auto summary = client_->GetLibrary("steps");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->trajectories(), 2u);
}

TEST_F(DogTest, TerrainsAndBadPlanningRequestsOverTheWire) {
  auto list = client_->ListTerrains();
  ASSERT_TRUE(list.ok()) << list.status().ToString();
  ASSERT_EQ(list->size(), 1u);
  EXPECT_EQ((*list)[0].name(), "flat");
  auto got = client_->GetTerrain("flat");
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got->nx(), 121u);
  EXPECT_EQ(client_->DeleteTerrain("flat").code(), StatusCode::kFailedPrecondition);

  client::FootstepQuery q;
  q.start.assign(12, 0.0);  // every foot at the origin, in the ground: not a stance
  q.goal_x = 0.5;
  auto bad = client_->PlanFootsteps("steps", q);
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("INVALID_START"), std::string::npos)
      << bad.status().ToString();
  q.start.assign(11, 0.0);
  EXPECT_EQ(client_->PlanFootsteps("steps", q).status().code(), StatusCode::kInvalidArgument);
  // The server keeps serving.
  EXPECT_TRUE(client_->GetStatus().ok());
}

TEST_F(DogTest, TrajlibDogRunCrossesAStoredTerrainAndWritesItsTrace) {
  const std::string pcd = dir_.path() + "/flat.pcd";
  ASSERT_TRUE(dog::SaveHeightmapPcd(terrain_, pcd).ok());
  const std::string trace = dir_.path() + "/run.json";
  // A run refused for a goal off the terrain changes nothing on the server: neither the file's
  // terrain nor the library is stored.
  const testing::ProgramRun off = testing::RunProgram(dir_.path(), "trajlib-dog",
                                                      "run --domain " + std::to_string(domain_) +
                                                          " --terrain flat2 --terrain-file " + pcd +
                                                          " --goal 45,0 --library steps2");
  EXPECT_EQ(off.code, 1);
  EXPECT_NE(off.err.find("--goal 45.000000,0.000000 is off the terrain"), std::string::npos)
      << off.err;
  EXPECT_EQ(client_->GetTerrain("flat2").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(client_->GetLibrary("steps2").status().code(), StatusCode::kNotFound);
  const testing::ProgramRun run = testing::RunProgram(
      dir_.path(), "trajlib-dog",
      "run --domain " + std::to_string(domain_) + " --terrain flat2 --terrain-file " + pcd +
          " --start 0.2,0,0 --goal 0.45,0 --mode library --library steps2 --seed 4 "
          "--no-bumpers --trace " +
          trace + " --json");
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  for (const char* k : {"reached", "fell", "planner_invocations", "planning_time_s",
                        "execution_time_s", "steps", "steps_skipped"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  EXPECT_TRUE(j["reached"].get<bool>()) << run.out;
  auto t = dog::ReadDogRunTrace(trace);
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  EXPECT_EQ(t->library, "steps2");
  EXPECT_EQ(static_cast<int>(t->steps.size()), j["steps"].get<int>());
  // The file's terrain was imported and the library created on it.
  auto lib = client_->GetLibrary("steps2");
  ASSERT_TRUE(lib.ok());
  EXPECT_EQ(lib->library().environment_id(), "flat2");

  // A terrain file that is not the stored terrain is refused.
  dog::Heightmap other = terrain_;
  for (int iy = 20; iy < 40; ++iy) {
    for (int ix = 60; ix < 80; ++ix) other.at(ix, iy) = 0.02;  // a 20 cm block, 2 cm high
  }
  ASSERT_TRUE(dog::SaveHeightmapPcd(other, pcd).ok());
  const testing::ProgramRun refused = testing::RunProgram(
      dir_.path(), "trajlib-dog",
      "run --domain " + std::to_string(domain_) + " --terrain flat2 --terrain-file " + pcd +
          " --goal 0.45,0 --library steps2");
  EXPECT_EQ(refused.code, 1);
  EXPECT_NE(refused.err.find("not the stored terrain"), std::string::npos) << refused.err;
}

TEST_F(DogTest, TrajlibTerrainImportListsAndDeletesTerrains) {
  const std::string pcd = dir_.path() + "/scan.pcd";
  ASSERT_TRUE(dog::SaveHeightmapPcd(terrain_, pcd).ok());
  const std::string dom = " --domain " + std::to_string(domain_);
  testing::ProgramRun r =
      testing::RunProgram(dir_.path(), "trajlib", "terrain import " + pcd + " --name scan" + dom);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("stored terrain 'scan'"), std::string::npos) << r.out;
  r = testing::RunProgram(dir_.path(), "trajlib", "terrain import " + pcd + " --name scan" + dom);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("ALREADY_EXISTS"), std::string::npos) << r.err;
  r = testing::RunProgram(dir_.path(), "trajlib", "terrain ls --json" + dom);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json list = nlohmann::json::parse(r.out);
  ASSERT_EQ(list.size(), 2u);  // flat (the fixture's) and scan
  EXPECT_EQ(list[1]["name"], "scan");
  r = testing::RunProgram(dir_.path(), "trajlib", "ls" + dom);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("steps"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("scan"), std::string::npos) << r.out;
  // A file that is not a point cloud never reaches the store.
  const std::string junk = dir_.path() + "/junk.pcd";
  { std::ofstream(junk) << "not a point cloud\n"; }
  r = testing::RunProgram(dir_.path(), "trajlib", "terrain import " + junk + " --name junk" + dom);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("junk.pcd"), std::string::npos) << r.err;
  r = testing::RunProgram(dir_.path(), "trajlib", "terrain rm scan" + dom);
  EXPECT_EQ(r.code, 0) << r.err;
  r = testing::RunProgram(dir_.path(), "trajlib", "terrain rm flat" + dom);  // "steps" uses it
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("steps"), std::string::npos) << r.err;
  auto left = client_->ListTerrains();
  ASSERT_TRUE(left.ok());
  EXPECT_EQ(left->size(), 1u);
}

// A crawl of four steps on flat ground from the trunk at (x, 0), each foot 3 cm forward, as
// joystick commands (drivers/dog/sim/demo_script.h).
// A joystick script of rounds of four steps (HL, FL, HR, FR, each shift, lift, carry, down,
// wait): in round k every foot goes to its nominal position around trunk x = `x`, advanced by
// advances[k] (m), 3 cm up on the way.
std::string RoundsScript(double x, const std::vector<double>& advances, const std::string& name) {
  std::ostringstream s;
  s.precision(17);
  s << R"({"name": ")" << name << R"(", "commands": [)";
  bool first = true;
  for (double advance : advances) {
    for (dog::Leg leg : {dog::kHL, dog::kFL, dog::kHR, dog::kFR}) {
      const Eigen::Vector3d n = dog::NominalFoot(leg);
      const std::string leg_name(dog::LegName(leg));
      s << (first ? "" : ",") << R"({"cmd": "shift", "away": ")" << leg_name
        << R"(", "duration": 0.8}, {"cmd": "lift", "leg": ")" << leg_name
        << R"(", "height": 0.03, "duration": 0.3}, {"cmd": "foot", "leg": ")" << leg_name
        << R"(", "frame": "terrain", "x": )" << x + n.x() + advance << R"(, "y": )" << n.y()
        << R"(, "z": 0.03, "duration": 0.4}, {"cmd": "down", "leg": ")" << leg_name
        << R"(", "duration": 0.4}, {"cmd": "wait", "duration": 0.2})";
      first = false;
    }
  }
  s << "]}";
  return s.str();
}

std::string FourStepScript(double x) { return RoundsScript(x, {0.03}, "four-steps"); }

// `trajlib-dog demo` records a short crawl on the stored terrain's point cloud; `trajlib demo
// add` uploads it into a new behaviour library, one step per touchdown; `trajlib show` lists the
// steps; export and import carry them whole; a malformed file is refused before sending.
TEST_F(DogTest, ADemonstrationIsRecordedUploadedListedAndRoundTripped) {
  const std::string pcd = dir_.path() + "/flat.pcd";
  ASSERT_TRUE(dog::SaveHeightmapPcd(terrain_, pcd).ok());
  const std::string script = dir_.path() + "/four.json";
  { std::ofstream(script) << FourStepScript(0.15); }
  const std::string csv = dir_.path() + "/four.csv";
  testing::ProgramRun r = testing::RunProgram(dir_.path(), "trajlib-dog",
                                              "demo --terrain-file " + pcd + " --script " + script +
                                                  " --seed 1 --start 0.15,0 -o " + csv + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json demo = nlohmann::json::parse(r.out);
  const int touchdowns = demo.at("touchdowns").get<int>();
  EXPECT_EQ(touchdowns, 4);

  const std::string dom = " --domain " + std::to_string(domain_);
  r = testing::RunProgram(
      dir_.path(), "trajlib",
      "demo add " + csv + " --terrain flat --library demos --note alice --json" + dom);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json added = nlohmann::json::parse(r.out);
  EXPECT_EQ(added.at("steps").get<int>(), touchdowns);
  EXPECT_EQ(added.at("touchdowns").get<int>(), touchdowns);
  EXPECT_TRUE(added.at("created").get<bool>());
  EXPECT_EQ(added.at("rows").get<int>(), demo.at("rows").get<int>());
  ASSERT_EQ(added.at("segments").size(), static_cast<size_t>(touchdowns));
  EXPECT_EQ(added.at("segments")[1].at("step").get<int>(), 1);

  // show lists the steps and their stances: one moving leg each, in the script's order.
  r = testing::RunProgram(dir_.path(), "trajlib", "show demos --json" + dom);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json shown = nlohmann::json::parse(r.out);
  EXPECT_EQ(shown.at("kind"), "behaviour");
  EXPECT_EQ(shown.at("environment_id"), "flat");
  const nlohmann::json& steps = shown.at("steps");
  ASSERT_EQ(steps.size(), static_cast<size_t>(touchdowns));
  const char* order[] = {"HL", "FL", "HR", "FR"};
  for (size_t i = 0; i < steps.size(); ++i) {
    EXPECT_EQ(steps[i].at("moving"), nlohmann::json::array({order[i]})) << steps[i];
    EXPECT_EQ(steps[i].at("stance"), nlohmann::json::array({"FL", "FR", "HL", "HR"})) << steps[i];
    EXPECT_EQ(steps[i].at("recording"), "four.csv");
    EXPECT_EQ(steps[i].at("segment"), added.at("segments")[i]);
  }
  r = testing::RunProgram(dir_.path(), "trajlib", "show demos" + dom);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("steps        4 demonstrated"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("FL FR HL HR  HL"), std::string::npos) << r.out;

  // Export and import: the copy lists the same steps.
  const std::string pb = dir_.path() + "/demos.pb";
  r = testing::RunProgram(dir_.path(), "trajlib", "export demos -o " + pb + dom);
  ASSERT_EQ(r.code, 0) << r.err;
  r = testing::RunProgram(dir_.path(), "trajlib",
                          "import " + pb + " --name demos2 --robot dog" + dom);
  ASSERT_EQ(r.code, 0) << r.err;
  r = testing::RunProgram(dir_.path(), "trajlib", "show demos2 --json" + dom);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json copy = nlohmann::json::parse(r.out);
  EXPECT_EQ(copy.at("kind"), "behaviour");
  EXPECT_EQ(copy.at("steps"), steps);
  auto original = client_->ExportLibrary("demos");
  auto imported = client_->ExportLibrary("demos2");
  ASSERT_TRUE(original.ok() && imported.ok());
  ASSERT_EQ(imported->trajectories_size(), 1);
  EXPECT_EQ(imported->trajectories(0).note(), "alice");
  EXPECT_EQ(imported->trajectories(0).behaviours(2).SerializeAsString(),
            original->trajectories(0).behaviours(2).SerializeAsString());

  // A malformed file is refused before it is sent, naming the line; the library is unchanged.
  std::ifstream in(csv);
  std::ostringstream bad;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) bad << (n == 9 ? line + ",1" : line) << "\n";
  const std::string bad_csv = dir_.path() + "/bad.csv";
  { std::ofstream(bad_csv) << bad.str(); }
  r = testing::RunProgram(dir_.path(), "trajlib",
                          "demo add " + bad_csv + " --terrain flat --library demos" + dom);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("bad.csv: line 9:"), std::string::npos) << r.err;
  auto after = client_->GetLibrary("demos");
  ASSERT_TRUE(after.ok());
  EXPECT_EQ(after->library().version(), 2u);
  EXPECT_EQ(after->trajectories(), 1u);
}

// Playback (thesis 4.3): a two-round crawl recorded by `trajlib-dog demo` and uploaded by
// `trajlib demo add` is played back by `trajlib-dog run --mode library` from a start 1 cm and 3
// degrees off the demonstration's, step by step, to where the demonstration ended, without the
// planner. With a goal beyond that end the planner fills in after the last behaviour: its plan
// joins the behaviour library, which then holds both kinds, and the run reaches the goal.
TEST_F(DogTest, TrajlibDogRunPlaysBackAnUploadedDemonstration) {
  const std::string pcd = dir_.path() + "/flat.pcd";
  ASSERT_TRUE(dog::SaveHeightmapPcd(terrain_, pcd).ok());
  const std::string script = dir_.path() + "/eight.json";
  { std::ofstream(script) << RoundsScript(0.15, {0.03, 0.08}, "eight-steps"); }
  const std::string csv = dir_.path() + "/eight.csv";
  testing::ProgramRun r = testing::RunProgram(dir_.path(), "trajlib-dog",
                                              "demo --terrain-file " + pcd + " --script " + script +
                                                  " --seed 1 --start 0.15,0 -o " + csv + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_EQ(nlohmann::json::parse(r.out).at("touchdowns").get<int>(), 8) << r.out;
  const std::string dom = " --domain " + std::to_string(domain_);
  r = testing::RunProgram(dir_.path(), "trajlib",
                          "demo add " + csv + " --terrain flat --library demos" + dom);
  ASSERT_EQ(r.code, 0) << r.err;

  // Where the demonstration ended: the centroid of its last step's end feet.
  auto exported = client_->ExportLibrary("demos");
  ASSERT_TRUE(exported.ok()) << exported.status().ToString();
  ASSERT_EQ(exported->trajectories_size(), 1);
  auto steps = dog::TrajectoryBehaviours(exported->trajectories(0));
  ASSERT_TRUE(steps.ok()) << steps.status().ToString();
  ASSERT_EQ(steps->size(), 8u);
  const Eigen::Vector3d end = dog::Centroid(steps->back().end);
  // Within 1 cm of it: the last step moves the centroid 1.25 cm, so the run may end one short.
  const auto run = [&](double goal_x, const std::string& trace) {
    char args[256];
    std::snprintf(args, sizeof args,
                  " --terrain flat --start 0.16,0.01,0.05 --goal %.6f,%.6f --goal-radius 0.01 "
                  "--mode library --library demos --seed 2 --no-bumpers --plan-time 2 --json ",
                  goal_x, end.y());
    return testing::RunProgram(dir_.path(), "trajlib-dog",
                               "run" + dom + args + "--trace " + dir_.path() + "/" + trace);
  };
  r = run(end.x(), "play.json");
  ASSERT_EQ(r.code, 0) << r.err;
  nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j.at("reached").get<bool>()) << r.out;
  EXPECT_FALSE(j.at("fell").get<bool>());
  EXPECT_EQ(j.at("planner_invocations").get<int>(), 0) << r.out;
  EXPECT_GE(j.at("steps").get<int>(), 7) << r.out;
  EXPECT_LE(j.at("steps").get<int>(), 8) << r.out;
  EXPECT_EQ(j.at("behaviours").get<int>(), j.at("steps").get<int>()) << r.out;
  auto trace = dog::ReadDogRunTrace(dir_.path() + "/play.json");
  ASSERT_TRUE(trace.ok()) << trace.status().ToString();
  ASSERT_EQ(trace->steps.size(), j.at("steps").get<size_t>());
  const dog::Leg order[] = {dog::kHL, dog::kFL, dog::kHR, dog::kFR};
  for (size_t i = 0; i < trace->steps.size(); ++i) {
    const auto& s = trace->steps[i];
    EXPECT_TRUE(s.behaviour) << i;
    EXPECT_EQ(s.leg, order[i % 4]) << i;
    EXPECT_EQ(s.segment, SegmentId(exported->trajectories(0).id(), static_cast<uint32_t>(i)));
    // Each foot lands near where it landed in the demonstration.
    EXPECT_LT((s.landed - s.target).head<2>().norm(), 0.01) << i;
  }

  // 12 cm beyond the end: the behaviours, then the planner's steps.
  r = run(end.x() + 0.12, "beyond.json");
  ASSERT_EQ(r.code, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j.at("reached").get<bool>()) << r.out;
  EXPECT_GE(j.at("behaviours").get<int>(), 8) << r.out;
  EXPECT_GE(j.at("planner_invocations").get<int>(), 1) << r.out;
  EXPECT_GT(j.at("steps").get<int>(), j.at("behaviours").get<int>()) << r.out;
  auto summary = client_->GetLibrary("demos");
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->library().kind(), "behaviour");
  EXPECT_EQ(summary->trajectories(),
            1u + static_cast<uint64_t>(j.at("planner_invocations").get<int>()));
}

}  // namespace
}  // namespace trajlib
