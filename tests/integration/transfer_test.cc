// Integration tests of the transfer service (thesis 4.4): a real trajlib-server process on a
// temporary store, terrains and a demonstrated behaviour library uploaded over DDS; the basis
// fitted and stored, the library transferred onto its own terrain and onto a shifted copy, a
// path searched over the transferred steps, the refusals, and a cancelled transfer, through the
// client and through `trajlib transfer` and `trajlib search`; Algorithm 2 matching a gap step at
// both gaps of a course and storing modified steps; a batch transfer onto several terrains with
// its progress, cancelled half-way, and retried.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "clients/common/client.h"
#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/recording.h"
#include "drivers/dog/segmentation.h"
#include "drivers/dog/terrain_record.h"
#include "idl/dds/entity.h"
#include "idl/dds/participant.h"
#include "idl/dds/payload.h"
#include "idl/dds/qos.h"
#include "idl/dds/services.h"
#include "tests/support/dog_placed_steps.h"
#include "tests/support/dog_recordings.h"
#include "tests/support/dog_terrains.h"
#include "tests/support/server_process.h"

namespace trajlib {
namespace {

using client::Client;
using client::ClientOptions;
using testing::ServerProcess;

constexpr double kShiftX = 0.15;
constexpr double kShiftY = 0.05;

/// `lifts` demonstrated steps (FL, HR, FR, HL, ... lifted and put down) of a dog standing with
/// its trunk at (0.7, 0), as one behaviour trajectory.
records::Trajectory Behaviours(int lifts) {
  std::vector<std::array<bool, dog::kNumLegs>> c;
  testing::Append(&c, 20, testing::kAllDown);
  const dog::Leg order[] = {dog::kFL, dog::kHR, dog::kFR, dog::kHL};
  for (int i = 0; i < lifts; ++i) {
    testing::Append(&c, 20, testing::Lifted(order[i % 4]));
    testing::Append(&c, 20, testing::kAllDown);
  }
  dog::Recording r = testing::StandingRecording(c);
  for (dog::RecordingRow& row : r.rows) row.trunk_position.x() += 0.7;
  const dog::Segmentation seg = dog::Segment(r, "demo.csv").value();
  EXPECT_EQ(seg.steps.size(), static_cast<size_t>(lifts));
  return dog::BehaviourTrajectory(seg.steps, "synthetic", "demo");
}

/// A dog behaviour library on `terrain` holding `trajectory`.
records::LibraryFile BehaviourLibrary(const std::string& name, const std::string& terrain,
                                      const records::Trajectory& trajectory) {
  records::LibraryFile file;
  records::Library* lib = file.mutable_library();
  lib->set_name(name);
  lib->set_robot(records::ROBOT_DOG);
  lib->set_kind(std::string(dog::kBehaviourKind));
  lib->set_environment_id(terrain);
  *file.add_trajectories() = trajectory;
  return file;
}

/// Flat ground `length` m along x from 0 and 0.4 m across, at 5 mm, with 0.2 m deep trenches
/// 8 cm wide across it from each of `trenches` (x, m).
dog::Heightmap TrenchBoard(double length, const std::vector<double>& trenches) {
  dog::Heightmap board(0, -0.2, 0.005, static_cast<int>(std::lround(length / 0.005)) + 1, 81);
  for (double x0 : trenches) testing::AddBlock(&board, x0, -1, x0 + 0.08, 1, -0.2);
  return board;
}

class TransferTest : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::UseLoopbackProfile();
    domain_ = testing::PrivateDomainId();
    server_ = std::make_unique<ServerProcess>(dir_.path() + "/store.db", domain_,
                                              dir_.path() + "/server.log",
                                              std::vector<std::string>{"--planner-threads", "2"});
    ASSERT_TRUE(server_->Start());
    ClientOptions opts;
    opts.domain = domain_;
    auto c = Client::Connect(opts);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    client_ = std::move(c).value();
    rocks_ = testing::RocksCourse(3);
    ASSERT_TRUE(client_->ImportTerrain(dog::TerrainToRecord(rocks_, "rocks", "test"), false).ok());
    const dog::Heightmap moved =
        testing::MovedTerrain(rocks_, 0, Eigen::Vector2d(kShiftX, kShiftY));
    ASSERT_TRUE(client_->ImportTerrain(dog::TerrainToRecord(moved, "moved", "test"), false).ok());
    ASSERT_TRUE(
        client_->ImportLibrary(BehaviourLibrary("demos", "rocks", Behaviours(2)), false).ok());
  }

  void TearDown() override {
    if (HasFailure()) {
      std::printf("---- server log ----\n%s\n",
                  testing::Slurp(dir_.path() + "/server.log").c_str());
    }
  }

  std::string Dom() const { return " --domain " + std::to_string(domain_); }

  size_t Libraries() {
    auto all = client_->ListLibraries();
    EXPECT_TRUE(all.ok()) << all.status().ToString();
    return all.ok() ? all->size() : 0;
  }

  testing::TempDir dir_;
  uint32_t domain_ = 0;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<Client> client_;
  dog::Heightmap rocks_;
};

// The basis: fitted on the server's own terrains when none is stored, then on named terrains,
// stored as "default" with a new version each time; `trajlib transfer basis` prints it.
TEST_F(TransferTest, TheBasisIsFittedAndStored) {
  auto own = client_->FitTransferBasis({});
  ASSERT_TRUE(own.ok()) << own.status().ToString();
  EXPECT_EQ(own->name(), "default");
  EXPECT_EQ(own->version(), 1u);
  EXPECT_EQ(own->terrains_size(), 6);  // one generated course of every kind
  EXPECT_EQ(own->energy_size(), 464);
  ASSERT_GE(own->components(), 1u);
  EXPECT_GE(own->energy(static_cast<int>(own->components()) - 1), 0.95);
  EXPECT_LT(own->energy(static_cast<int>(own->components()) - 2), 0.95);
  EXPECT_GT(own->training_features(), 1000u);

  // Asked again without terrains: the stored one, unchanged.
  auto again = client_->FitTransferBasis({});
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_EQ(again->version(), 1u);
  EXPECT_EQ(again->components(), own->components());

  const testing::ProgramRun r = testing::RunProgram(
      dir_.path(), "trajlib", "transfer basis --terrains rocks,moved --json" + Dom());
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc.at("version"), 2);
  EXPECT_EQ(doc.at("terrains"), nlohmann::json::array({"rocks", "moved"}));
  EXPECT_EQ(doc.at("energy").size(), 464u);
  EXPECT_GE(doc.at("components").get<int>(), 1);

  // An unknown terrain: NOT_FOUND naming it, the stored basis unchanged.
  auto missing = client_->FitTransferBasis({"rocks", "nosuch"});
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
  EXPECT_NE(missing.status().message().find("'nosuch'"), std::string::npos)
      << missing.status().ToString();
  auto kept = client_->FitTransferBasis({});
  ASSERT_TRUE(kept.ok());
  EXPECT_EQ(kept->version(), 2u);
}

// Transfer onto the library's own terrain puts the steps back where they were; onto the
// shifted copy, by the shift. The transferred library is a behaviour library on the target.
TEST_F(TransferTest, ALibraryIsTransferredOntoItsTerrainAndAShiftedCopy) {
  auto same = client_->TransferLibraries({"demos"}, "rocks", "demos-back", false);
  ASSERT_TRUE(same.ok()) << same.status().ToString();
  EXPECT_EQ(same->source_steps(), 2u);
  ASSERT_EQ(same->matches_size(), 2);
  EXPECT_EQ(same->basis_version(), 1u);  // fitted on first need and stored
  const testing::ProgramRun r = testing::RunProgram(
      dir_.path(), "trajlib", "transfer demos --terrain moved --name demos-moved --json" + Dom());
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json moved = nlohmann::json::parse(r.out);
  EXPECT_EQ(moved.at("library"), "demos-moved");
  EXPECT_EQ(moved.at("source_steps"), 2);
  ASSERT_EQ(moved.at("matches").size(), 2u) << moved;
  for (int i = 0; i < 2; ++i) {
    const records::TransferOrigin& back = same->matches(i);
    const nlohmann::json& m = moved.at("matches")[static_cast<size_t>(i)];
    EXPECT_EQ(back.library(), "demos");
    EXPECT_EQ(m.at("source"), "demos");
    EXPECT_EQ(m.at("step"), i);
    EXPECT_EQ(back.step(), static_cast<uint32_t>(i));
    EXPECT_NEAR(m.at("x").get<double>() - back.x(), kShiftX, 0.01) << m;
    EXPECT_NEAR(m.at("y").get<double>() - back.y(), kShiftY, 0.01) << m;
    EXPECT_NEAR(m.at("yaw").get<double>(), back.yaw(), 0.05) << m;
    EXPECT_GE(m.at("error").get<double>(), 0);
  }
  auto summary = client_->GetLibrary("demos-moved");
  ASSERT_TRUE(summary.ok()) << summary.status().ToString();
  EXPECT_EQ(summary->library().kind(), "behaviour");
  EXPECT_EQ(summary->library().environment_id(), "moved");
  EXPECT_EQ(summary->trajectories(), 2u);

  // OUT exists: refused without --replace, replaced with it.
  auto again = client_->TransferLibraries({"demos"}, "rocks", "demos-back", false);
  EXPECT_EQ(again.status().code(), StatusCode::kAlreadyExists) << again.status().ToString();
  auto replaced = client_->TransferLibraries({"demos"}, "rocks", "demos-back", true);
  ASSERT_TRUE(replaced.ok()) << replaced.status().ToString();
  EXPECT_EQ(replaced->matches_size(), 2);
}

// Algorithm 2 (`--algorithm 2`): a step demonstrated before a gap matches at both gaps of a
// two-gap course, where Algorithm 1 keeps one match; a step whose foot stood on a pad is stored
// modified onto flat ground, its joint angles new and its foot on the ground; an algorithm other
// than 0, 1 or 2 is refused.
TEST_F(TransferTest, Algorithm2MatchesAtBothGapsAndStoresModifiedSteps) {
  const dog::Heightmap one_gap = TrenchBoard(1.2, {0.66});
  const dog::Heightmap two_gaps = TrenchBoard(2.0, {0.66, 1.46});
  ASSERT_TRUE(client_->ImportTerrain(dog::TerrainToRecord(one_gap, "one-gap", "test"), false).ok());
  ASSERT_TRUE(
      client_->ImportTerrain(dog::TerrainToRecord(two_gaps, "two-gaps", "test"), false).ok());
  const dog::BehaviourStep gap_step = testing::StandingStep(one_gap, 0.5, 0, 0, dog::kFL);
  ASSERT_TRUE(client_
                  ->ImportLibrary(BehaviourLibrary("gaps", "one-gap",
                                                   dog::BehaviourTrajectory({gap_step}, "", "")),
                                  false)
                  .ok());
  auto first = client_->TransferLibraries({"gaps"}, "two-gaps", "gaps-1", false, {}, 1);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  ASSERT_EQ(first->matches_size(), 1);
  const double x = first->matches(0).x();

  const testing::ProgramRun r = testing::RunProgram(
      dir_.path(), "trajlib",
      "transfer gaps --terrain two-gaps --name gaps-2 --algorithm 2 --json" + Dom());
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json second = nlohmann::json::parse(r.out);
  EXPECT_EQ(second.at("algorithm"), 2);
  EXPECT_EQ(second.at("modified"), 0);
  EXPECT_EQ(second.at("fallbacks"), 0);
  EXPECT_EQ(second.at("chained"), 0);  // one step: no recorded neighbour
  const nlohmann::json& matches = second.at("matches");
  ASSERT_GE(matches.size(), 2u) << second;
  int at_first = 0, at_second = 0;
  for (std::size_t k = 0; k < matches.size(); ++k) {
    const nlohmann::json& m = matches[k];
    EXPECT_EQ(m.at("match"), k) << m;
    EXPECT_EQ(m.at("step"), 0) << m;
    EXPECT_FALSE(m.at("modified").get<bool>()) << m;
    EXPECT_LT(m.at("foot_error").get<double>(), 0.01) << m;
    const double mx = m.at("x").get<double>();
    at_first += std::abs(mx - x) < 0.02 ? 1 : 0;
    at_second += std::abs(mx - x - 0.8) < 0.02 ? 1 : 0;
  }
  EXPECT_GE(at_first, 1) << second;
  EXPECT_GE(at_second, 1) << second;
  auto stored = client_->GetLibrary("gaps-2");
  ASSERT_TRUE(stored.ok()) << stored.status().ToString();
  EXPECT_EQ(stored->trajectories(), matches.size());

  // HR stood on a 2 cm pad; onto flat ground only a modified step matches.
  dog::Heightmap pad = TrenchBoard(0.8, {});
  const Eigen::Vector2d hr =
      testing::StandingStep(pad, 0.4, 0, 0, dog::kFL).start.foot_xy(dog::kHR);
  testing::AddSquare(&pad, hr.x(), hr.y(), 0.04, 0.02);
  ASSERT_TRUE(client_->ImportTerrain(dog::TerrainToRecord(pad, "pad", "test"), false).ok());
  ASSERT_TRUE(
      client_->ImportTerrain(dog::TerrainToRecord(TrenchBoard(0.8, {}), "flat", "test"), false)
          .ok());
  const dog::BehaviourStep pad_step = testing::StandingStep(pad, 0.4, 0, 0, dog::kFL);
  ASSERT_TRUE(
      client_
          ->ImportLibrary(
              BehaviourLibrary("pads", "pad", dog::BehaviourTrajectory({pad_step}, "", "")), false)
          .ok());
  const testing::ProgramRun text =
      testing::RunProgram(dir_.path(), "trajlib",
                          "transfer pads --terrain flat --name pads-flat --algorithm 2" + Dom());
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("with algorithm 2"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find(" modified"), std::string::npos) << text.out;
  auto file = client_->ExportLibrary("pads-flat");
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  ASSERT_GE(file->trajectories_size(), 1);
  for (const records::Trajectory& t : file->trajectories()) {
    ASSERT_EQ(t.transfers_size(), 1);
    EXPECT_EQ(t.transfers(0).algorithm(), 2u);
    EXPECT_TRUE(t.transfers(0).modified());
    EXPECT_GT(t.transfers(0).deltas_size(), 0);
    const auto moved = dog::TrajectoryBehaviours(t);
    ASSERT_TRUE(moved.ok()) << moved.status().ToString();
    const dog::BehaviourStep& m = moved->front();
    ASSERT_EQ(m.rows.size(), pad_step.rows.size());
    for (std::size_t i = 0; i < m.rows.size(); ++i) {
      EXPECT_GT((m.rows[i].q - pad_step.rows[i].q).norm(), 1e-3) << i;
      const Eigen::Vector3d foot = dog::FootCentres(m.rows[i]).segment<3>(3 * dog::kHR);
      EXPECT_NEAR(foot.z(), dog::kFootRadius, 1.5e-3) << i;  // on the flat ground, not 2 cm up
    }
  }

  const size_t before = Libraries();
  auto bad = client_->TransferLibraries({"gaps"}, "two-gaps", "gaps-3", false, {}, 3);
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument) << bad.status().ToString();
  EXPECT_EQ(Libraries(), before);
}

// Refusals name what is wrong and change nothing.
TEST_F(TransferTest, UnknownLibrariesAndTerrainsAreClearErrors) {
  records::Library maze;
  maze.set_name("maze");
  maze.set_robot(records::ROBOT_MAZE);
  ASSERT_TRUE(client_->CreateLibrary(maze).ok());
  const size_t before = Libraries();

  auto no_library = client_->TransferLibraries({"demos", "nosuch"}, "rocks", "out", false);
  EXPECT_EQ(no_library.status().code(), StatusCode::kNotFound);
  EXPECT_NE(no_library.status().message().find("'nosuch'"), std::string::npos)
      << no_library.status().ToString();
  auto no_terrain = client_->TransferLibraries({"demos"}, "nosuch-terrain", "out", false);
  EXPECT_EQ(no_terrain.status().code(), StatusCode::kNotFound);
  EXPECT_NE(no_terrain.status().message().find("'nosuch-terrain'"), std::string::npos)
      << no_terrain.status().ToString();
  auto of_maze = client_->TransferLibraries({"maze"}, "rocks", "out", false);
  EXPECT_EQ(of_maze.status().code(), StatusCode::kFailedPrecondition)
      << of_maze.status().ToString();
  auto bad_list = client_->TransferLibraries({"demos", "demos"}, "rocks", "out", false);
  EXPECT_EQ(bad_list.status().code(), StatusCode::kInvalidArgument) << bad_list.status().ToString();
  client::SearchQuery q;
  q.start_x = 0.7;
  q.goal_x = 0.9;
  auto no_out = client_->SearchTransferred("nosuch", q, "path", {});
  EXPECT_EQ(no_out.status().code(), StatusCode::kNotFound);
  q.start_x = 50;  // off the terrain
  auto off = client_->SearchTransferred("demos", q, "path", {});
  EXPECT_EQ(off.status().code(), StatusCode::kInvalidArgument) << off.status().ToString();
  EXPECT_EQ(Libraries(), before);

  // The CLI says so on stderr, with --json as the error document.
  const testing::ProgramRun r = testing::RunProgram(
      dir_.path(), "trajlib", "transfer demos --terrain nosuch-terrain --name out --json" + Dom());
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(nlohmann::json::parse(r.out).at("error").at("code"), "NOT_FOUND") << r.out;
  EXPECT_NE(r.err.find("nosuch-terrain"), std::string::npos) << r.err;
}

// A search over the transferred steps finds a path to a goal ahead and stores it: the planner's
// filler steps and the path's steps, in order.
TEST_F(TransferTest, ASearchFindsAPathAndStoresIt) {
  ASSERT_TRUE(client_->TransferLibraries({"demos"}, "rocks", "out", false).ok());
  const testing::ProgramRun r =
      testing::RunProgram(dir_.path(), "trajlib",
                          "search out --start 0.7,0,0 --goal 0.85,0 --name path --json" + Dom());
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  ASSERT_TRUE(doc.at("found").get<bool>()) << doc;
  EXPECT_EQ(doc.at("steps").get<int>(),
            doc.at("demonstrated").get<int>() + doc.at("planned").get<int>());
  EXPECT_GT(doc.at("steps").get<int>(), 0) << doc;
  EXPECT_GT(doc.at("cost").get<double>(), 0) << doc;
  EXPECT_GE(doc.at("seconds").get<double>(), 0) << doc;
  auto path = client_->ExportLibrary("path");
  ASSERT_TRUE(path.ok()) << path.status().ToString();
  EXPECT_EQ(path->library().kind(), "behaviour");
  EXPECT_EQ(path->library().environment_id(), "rocks");
  ASSERT_EQ(path->trajectories_size(), doc.at("trajectories").get<int>());
  int demonstrated = 0;
  int planned = 0;
  for (const records::Trajectory& t : path->trajectories()) {
    if (t.behaviours_size() > 0) {
      demonstrated += t.behaviours_size();
    } else {
      planned += t.states_size() / 12;
    }
  }
  EXPECT_EQ(demonstrated, doc.at("demonstrated").get<int>());
  EXPECT_EQ(planned, doc.at("planned").get<int>());

  // The same search again: its gaps are cached on the server, the same path, no new plans.
  client::SearchQuery q;
  q.start_x = 0.7;
  q.goal_x = 0.85;
  q.replace = true;
  auto cached = client_->SearchTransferred("out", q, "path", {});
  ASSERT_TRUE(cached.ok()) << cached.status().ToString();
  EXPECT_TRUE(cached->found());
  EXPECT_EQ(cached->gap_plans(), 0u);
  EXPECT_EQ(cached->steps(), doc.at("steps").get<uint32_t>());
}

// A transfer cancelled while the server works on it stores nothing: neither the library nor
// the basis it would have fitted on first need. Progress is reported meanwhile.
TEST_F(TransferTest, ACancelledTransferLeavesNothingStored) {
  ASSERT_TRUE(
      client_->ImportLibrary(BehaviourLibrary("long", "rocks", Behaviours(60)), false).ok());
  const size_t before = Libraries();
  std::atomic<bool> cancel{true};
  client::TransferWatch watch;
  watch.cancel = &cancel;
  watch.interval = std::chrono::milliseconds(10);
  auto r = client_->TransferLibraries({"long", "demos"}, "moved", "cancelled", false, watch);
  EXPECT_EQ(r.status().code(), StatusCode::kCancelled) << r.status().ToString();
  EXPECT_EQ(client_->GetLibrary("cancelled").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(Libraries(), before);

  // Not cancelled, the same transfer reports its progress and stores the library; the basis
  // was not stored by the cancelled one (this one fits and stores version 1).
  std::vector<client::TransferProgress> seen;
  client::TransferWatch progress;
  progress.interval = std::chrono::milliseconds(20);
  progress.progress = [&](const client::TransferProgress& p) { seen.push_back(p); };
  auto done = client_->TransferLibraries({"long", "demos"}, "moved", "cancelled", false, progress);
  ASSERT_TRUE(done.ok()) << done.status().ToString();
  EXPECT_EQ(done->source_steps(), 62u);
  EXPECT_EQ(done->basis_version(), 1u);
  EXPECT_EQ(Libraries(), before + 1);
  EXPECT_FALSE(seen.empty());
  for (const client::TransferProgress& p : seen) {
    EXPECT_FALSE(p.stage.empty());
    EXPECT_LE(p.done, p.total) << p.stage;
  }
}

// Ctrl-C during `trajlib transfer` cancels the transfer on the server: the command ends with
// CANCELLED and nothing is stored.
TEST_F(TransferTest, CtrlCCancelsTheTransferOfTheCommand) {
  ASSERT_TRUE(
      client_->ImportLibrary(BehaviourLibrary("long", "rocks", Behaviours(60)), false).ok());
  const size_t before = Libraries();
  const std::string log = dir_.path() + "/server.log";
  const std::string out = dir_.path() + "/transfer.out";
  const pid_t pid =
      testing::Spawn({testing::BinDir() + "/trajlib", "transfer", "long,demos", "--terrain",
                      "moved", "--name", "interrupted", "--domain", std::to_string(domain_)},
                     out);
  ASSERT_GT(pid, 0);
  // Once the server has begun the request, the user presses Ctrl-C.
  bool begun = false;
  for (int i = 0; i < 300 && !begun; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    begun = testing::Slurp(log).find("'interrupted') of client") != std::string::npos;
  }
  ASSERT_TRUE(begun) << testing::Slurp(out);
  kill(pid, SIGINT);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << testing::Slurp(out);
  EXPECT_EQ(WEXITSTATUS(status), 1) << testing::Slurp(out);
  EXPECT_NE(testing::Slurp(out).find("trajlib: CANCELLED: "), std::string::npos)
      << testing::Slurp(out);
  EXPECT_EQ(client_->GetLibrary("interrupted").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(Libraries(), before);
}

/// `count` shifted copies of the rocks course, named t0, t1, ... (shifts of a few cm).
std::vector<std::string> ImportShifted(Client& client, const dog::Heightmap& rocks, int count) {
  std::vector<std::string> names;
  for (int i = 0; i < count; ++i) {
    std::string name = "t";
    name += std::to_string(i);
    const dog::Heightmap moved =
        testing::MovedTerrain(rocks, 0, Eigen::Vector2d(0.02 * (i % 4), 0.01 * (i / 4)));
    EXPECT_TRUE(client.ImportTerrain(dog::TerrainToRecord(moved, name, "test"), false).ok());
    names.push_back(name);
  }
  return names;
}

records::TransferBatchSpec BatchSpec(const std::vector<std::string>& sources,
                                     const std::vector<std::string>& terrains, bool search) {
  records::TransferBatchSpec spec;
  for (const std::string& s : sources) spec.add_sources(s);
  for (const std::string& t : terrains) {
    records::TransferBatchTarget* target = spec.add_targets();
    target->set_terrain(t);
    target->set_search(search);
    target->set_has_start(true);
    target->set_start_x(0.7);
    target->set_has_goal(true);
    target->set_goal_x(0.85);
  }
  spec.set_out_prefix("b");
  spec.set_algorithm(1);
  return spec;
}

// A batch over DDS reports its terrains done and steps matched while it runs, stores OUT-TERRAIN
// and OUT-TERRAIN-path for every terrain, lists itself among the finished jobs, and `trajlib
// transfer batch` prints the per-terrain table.
TEST_F(TransferTest, ABatchReportsItsProgressAndStoresEveryTerrain) {
  const std::vector<std::string> terrains = ImportShifted(*client_, rocks_, 3);
  std::vector<client::TransferProgress> seen;
  std::mutex mutex;
  client::TransferWatch watch;
  watch.interval = std::chrono::milliseconds(10);
  watch.progress = [&](const client::TransferProgress& p) {
    std::lock_guard<std::mutex> lock(mutex);
    seen.push_back(p);
  };
  auto r = client_->TransferBatch(BatchSpec({"demos"}, terrains, true), watch);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_FALSE(r->cancelled());
  EXPECT_EQ(r->terrains_done(), 3u);
  ASSERT_EQ(r->rows_size(), 3);
  for (int i = 0; i < 3; ++i) {
    const records::TransferBatchRow& row = r->rows(i);
    EXPECT_EQ(row.terrain(), terrains[static_cast<size_t>(i)]);
    EXPECT_EQ(row.status(), "done") << row.error();
    EXPECT_EQ(row.library(), "b-" + row.terrain());
    EXPECT_EQ(row.matches(), 2u);
    EXPECT_TRUE(row.found());
    EXPECT_EQ(row.path_library(), "b-" + row.terrain() + "-path");
    auto lib = client_->GetLibrary(row.library());
    ASSERT_TRUE(lib.ok()) << lib.status().ToString();
    EXPECT_EQ(lib->library().environment_id(), row.terrain());
    EXPECT_EQ(lib->library().version(), row.version());
    EXPECT_NE(lib->library().description().find("transferred from demos"), std::string::npos);
    EXPECT_TRUE(client_->GetLibrary(row.path_library()).ok());
  }
  // Progress messages came while it ran: the batch stage, terrains done of 3.
  bool batch_stage = false;
  for (const client::TransferProgress& p : seen) {
    if (p.stage != "batch") continue;
    batch_stage = true;
    EXPECT_EQ(p.terrains_total, 3u);
    EXPECT_LE(p.terrains_done, 3u);
  }
  EXPECT_TRUE(batch_stage) << seen.size() << " progress replies";
  // The finished job is listed, with its terrains and steps matched.
  auto jobs = client_->TransferJobs();
  ASSERT_TRUE(jobs.ok()) << jobs.status().ToString();
  bool listed = false;
  for (const records::TransferJobEntry& j : jobs->jobs()) {
    if (j.op() != trajlib_TransferOpBatch) continue;
    listed = true;
    EXPECT_EQ(j.client_id(), client_->client_id());
    EXPECT_EQ(j.status(), "ok");
    EXPECT_EQ(j.terrains_done(), 3u);
    EXPECT_EQ(j.steps_matched(), 6u);
    EXPECT_GE(j.finished_unix_ms(), j.started_unix_ms());
  }
  EXPECT_TRUE(listed);

  // The command: a table row per terrain; with --json the report; `transfer jobs` lists it.
  const testing::ProgramRun table =
      testing::RunProgram(dir_.path(), "trajlib",
                          "transfer batch demos --terrains t0,t1 --prefix c --no-search" + Dom());
  ASSERT_EQ(table.code, 0) << table.err;
  EXPECT_NE(table.out.find("c-t0"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("c-t1"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("2 of 2 terrains stored"), std::string::npos) << table.out;
  const testing::ProgramRun listed_jobs =
      testing::RunProgram(dir_.path(), "trajlib", "transfer jobs --json" + Dom());
  ASSERT_EQ(listed_jobs.code, 0) << listed_jobs.err;
  EXPECT_GE(nlohmann::json::parse(listed_jobs.out).at("jobs").size(), 2u) << listed_jobs.out;
}

// A batch cancelled half-way keeps every finished terrain's library stored and stores nothing
// of the others: no unfinished OUT-TERRAIN exists.
TEST_F(TransferTest, ABatchCancelledHalfWayKeepsTheFinishedTerrainsOnly) {
  ASSERT_TRUE(
      client_->ImportLibrary(BehaviourLibrary("long", "rocks", Behaviours(60)), false).ok());
  ASSERT_TRUE(client_->FitTransferBasis({}).ok());
  const std::vector<std::string> terrains = ImportShifted(*client_, rocks_, 8);
  const size_t before = Libraries();
  std::atomic<bool> cancel{false};
  client::TransferWatch watch;
  watch.interval = std::chrono::milliseconds(10);
  watch.cancel = &cancel;
  watch.progress = [&](const client::TransferProgress& p) {
    if (p.terrains_done >= 1) cancel = true;  // half-way: once the first terrain is stored
  };
  auto r = client_->TransferBatch(BatchSpec({"long", "demos"}, terrains, false), watch);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->cancelled());
  ASSERT_EQ(r->rows_size(), 8);
  size_t done = 0;
  for (const records::TransferBatchRow& row : r->rows()) {
    auto lib = client_->GetLibrary(row.library());
    if (row.status() == "done") {
      ++done;
      ASSERT_TRUE(lib.ok()) << row.library() << ": " << lib.status().ToString();
      EXPECT_EQ(lib->trajectories(), row.matches());
      EXPECT_EQ(lib->library().version(), row.version());
    } else {
      EXPECT_EQ(row.status(), "cancelled") << row.error();
      EXPECT_EQ(lib.status().code(), StatusCode::kNotFound) << row.library();
      EXPECT_EQ(row.version(), 0u);
    }
  }
  EXPECT_GE(done, 1u);
  EXPECT_LT(done, 8u);
  EXPECT_EQ(r->terrains_done(), done);
  EXPECT_EQ(Libraries(), before + done);
}

// kill -9 of the server half-way through a batch: after the restart the client's next copy of
// the request (kBatchResend) joins the batch's work in the store, the terrains the dead server
// held are done again, and every terrain is stored once.
TEST_F(TransferTest, ABatchWhoseServerWasKilledIsFinishedAfterTheRestart) {
  ASSERT_TRUE(
      client_->ImportLibrary(BehaviourLibrary("long", "rocks", Behaviours(60)), false).ok());
  ASSERT_TRUE(client_->FitTransferBasis({}).ok());
  const std::vector<std::string> terrains = ImportShifted(*client_, rocks_, 6);
  std::atomic<bool> half_way{false};
  client::TransferWatch watch;
  watch.interval = std::chrono::milliseconds(10);
  watch.progress = [&](const client::TransferProgress& p) {
    if (p.terrains_done >= 2) half_way = true;
  };
  StatusOr<records::TransferBatchReport> r = Status::Internal("not run");
  std::thread run([&] { r = client_->TransferBatch(BatchSpec({"long"}, terrains, false), watch); });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!half_way && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(half_way.load());
  server_->Stop(SIGKILL);
  ASSERT_TRUE(server_->Start());
  run.join();
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_FALSE(r->cancelled());
  EXPECT_EQ(r->terrains_done(), 6u);
  for (const records::TransferBatchRow& row : r->rows()) {
    EXPECT_EQ(row.status(), "done") << row.terrain() << ": " << row.error();
    auto lib = client_->GetLibrary(row.library());
    ASSERT_TRUE(lib.ok()) << row.library() << ": " << lib.status().ToString();
    EXPECT_EQ(lib->library().version(), 1u) << row.library();  // stored once
    EXPECT_EQ(lib->trajectories(), row.matches());
  }
}

// A batch request retried with the same request id (while it runs, and after it finished) is
// applied once: the terrains' libraries keep version 1 and the retry gets the first answer.
// Raw DDS endpoints, so that the test chooses the request id.
TEST_F(TransferTest, ARetriedBatchIsAppliedOnce) {
  const std::vector<std::string> terrains = ImportShifted(*client_, rocks_, 2);
  auto participant = dds::CreateParticipant(domain_);
  ASSERT_TRUE(participant.ok()) << participant.status().ToString();
  const dds_entity_t p = participant->get();
  dds::QosPtr qos = dds::RequestReplyQos();
  const dds_entity_t request_topic = dds_create_topic(
      p, &trajlib_TransferRequest_desc, dds::TransferService::kRequestTopic, qos.get(), nullptr);
  const dds_entity_t reply_topic = dds_create_topic(
      p, &trajlib_TransferReply_desc, dds::TransferService::kReplyTopic, qos.get(), nullptr);
  ASSERT_GT(request_topic, 0);
  ASSERT_GT(reply_topic, 0);
  const dds_entity_t writer = dds_create_writer(p, request_topic, qos.get(), nullptr);
  const dds_entity_t reader = dds_create_reader(p, reply_topic, qos.get(), nullptr);
  ASSERT_GT(writer, 0);
  ASSERT_GT(reader, 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  dds_publication_matched_status_t pub{};
  while (pub.current_count == 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    ASSERT_EQ(dds_get_publication_matched_status(writer, &pub), 0);
  }
  ASSERT_GT(pub.current_count, 0) << "no server matched the request writer";
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the reply route too

  dds::Sample<trajlib_TransferRequest> req(&trajlib_TransferRequest_desc);
  req->client_id = 0x0123456789abcdefu;
  req->request_id = 41;
  req->op = trajlib_TransferOpBatch;
  ASSERT_TRUE(dds::SetPayload(BatchSpec({"demos"}, terrains, true), &req->spec).ok());
  auto reply_to = [&](trajlib_TransferReply* reply) {
    while (std::chrono::steady_clock::now() < deadline) {
      void* buffers[1] = {reply};
      dds_sample_info_t info;
      if (dds_take(reader, buffers, &info, 1, 1) == 1 && info.valid_data &&
          reply->client_id == req->client_id && reply->request_id == req->request_id) {
        return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  };
  // The request, and its retries while the batch runs.
  ASSERT_EQ(dds_write(writer, req.get()), 0);
  for (int i = 0; i < 3; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    ASSERT_EQ(dds_write(writer, req.get()), 0);
  }
  dds::Sample<trajlib_TransferReply> first(&trajlib_TransferReply_desc);
  ASSERT_TRUE(reply_to(first.get()));
  ASSERT_EQ(first->status, trajlib_StatusOk) << first->error;
  records::TransferBatchReport report;
  ASSERT_TRUE(dds::ParsePayload(first->payload, &report));
  ASSERT_EQ(report.terrains_done(), 2u);
  // Any further replies to the retries in flight are the same answer; drain them.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  for (;;) {
    dds::Sample<trajlib_TransferReply> extra(&trajlib_TransferReply_desc);
    void* buffers[1] = {extra.get()};
    dds_sample_info_t info;
    if (dds_take(reader, buffers, &info, 1, 1) != 1) break;
    if (info.valid_data) {
      EXPECT_EQ(extra->status, trajlib_StatusOk);
    }
  }
  // After it finished: the first answer again, nothing applied again.
  ASSERT_EQ(dds_write(writer, req.get()), 0);
  dds::Sample<trajlib_TransferReply> again(&trajlib_TransferReply_desc);
  ASSERT_TRUE(reply_to(again.get()));
  ASSERT_EQ(again->status, trajlib_StatusOk) << again->error;
  ASSERT_EQ(again->payload._length, first->payload._length);
  EXPECT_EQ(
      std::string(reinterpret_cast<const char*>(again->payload._buffer), again->payload._length),
      std::string(reinterpret_cast<const char*>(first->payload._buffer), first->payload._length));
  for (const std::string& t : terrains) {
    auto lib = client_->GetLibrary("b-" + t);
    ASSERT_TRUE(lib.ok()) << lib.status().ToString();
    EXPECT_EQ(lib->library().version(), 1u);
    auto path = client_->GetLibrary("b-" + t + "-path");
    ASSERT_TRUE(path.ok()) << path.status().ToString();
    EXPECT_EQ(path->library().version(), 1u);
  }
  const std::string log = testing::Slurp(dir_.path() + "/server.log");
  size_t batches = 0;
  for (size_t at = log.find("batch transfer of demos"); at != std::string::npos;
       at = log.find("batch transfer of demos", at + 1)) {
    ++batches;
  }
  EXPECT_EQ(batches, 1u) << log;
  dds_delete(reader);
  dds_delete(writer);
}

}  // namespace
}  // namespace trajlib
