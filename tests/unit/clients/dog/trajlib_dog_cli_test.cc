// Tests of the `trajlib-dog walk` command line: JSON result, steps files, records, errors.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "drivers/dog/recording.h"
#include "drivers/dog/recording_csv.h"
#include "idl/status.h"

namespace {

using trajlib::StatusOr;
using trajlib::dog::ReadRecordingCsv;
using trajlib::dog::Recording;

struct Output {
  int status = -1;
  std::string out;
};

// Runs the trajlib-dog binary with `args`, capturing stdout.
Output RunDog(const std::string& args) {
  std::string cmd(TRAJLIB_BIN_DIR);
  cmd.append("/trajlib-dog ");
  cmd.append(args);
  cmd.append(" 2>/dev/null");
  Output o;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return o;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) o.out.append(buf, n);
  const int rc = pclose(p);
  o.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  return o;
}

std::string Temp(const char* name) {
  std::string path(testing::TempDir());
  path.append("/");
  path.append(name);
  return path;
}

TEST(TrajlibDogCliTest, WalkPrintsTheResultAsJsonAndRecordsTheRun) {
  const std::string rec = Temp("dog_walk_record.csv");
  std::string args("walk --terrain flat --distance 0.1 --seed 4 --json --record ");
  args.append(rec);
  const Output o = RunDog(args);
  ASSERT_EQ(o.status, 0) << o.out;
  const nlohmann::json j = nlohmann::json::parse(o.out);
  EXPECT_TRUE(j.at("reached").get<bool>());
  EXPECT_FALSE(j.at("fell").get<bool>());
  EXPECT_EQ(j.at("end"), "reached");
  EXPECT_EQ(j.at("steps").get<int>(), 4);
  EXPECT_GT(j.at("time_s").get<double>(), 0.5);
  EXPECT_LT(j.at("max_foot_error_m").get<double>(), 0.02);
  std::ifstream in(rec);
  std::string header, line;
  ASSERT_TRUE(std::getline(in, header));
  EXPECT_EQ(header.rfind("t,x,y,z,qw,qx,qy,qz,FL_roll,FL_pitch,FL_knee,FR_roll,", 0), 0u);
  EXPECT_EQ(header.substr(header.size() - 10), "HR_contact");
  int rows = 0, cols = 0;
  while (std::getline(in, line)) {
    ++rows;
    cols = 1;
    for (char c : line) cols += c == ',';
  }
  EXPECT_EQ(cols, 8 + 12 + 4);
  EXPECT_GT(rows, 50);
  // It is a demonstration recording: the reader that `trajlib demo add` uses takes it whole.
  std::ifstream again(rec);
  const StatusOr<Recording> read = ReadRecordingCsv(again, rec);
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_EQ(static_cast<int>(read->rows.size()), rows);
  std::remove(rec.c_str());
}

TEST(TrajlibDogCliTest, WalkFollowsAStepsFile) {
  const std::string steps = Temp("dog_steps.json");
  // Home feet stand at x = +-0.0667, y = +-0.0736 around the trunk at the origin.
  std::ofstream(steps) << R"({"steps": [{"leg": "FL", "x": 0.12, "y": 0.0736},
                                        {"leg": "HR", "x": -0.01, "y": -0.0736}]})";
  std::string args("walk --terrain flat --steps ");
  args.append(steps);
  args.append(" --json --ideal");
  const Output o = RunDog(args);
  ASSERT_EQ(o.status, 0) << o.out;
  const nlohmann::json j = nlohmann::json::parse(o.out);
  EXPECT_TRUE(j.at("reached").get<bool>());
  EXPECT_EQ(j.at("steps").get<int>(), 2);
  std::ofstream(steps) << R"([{"leg": "XX", "x": 0.1, "y": 0.0}])";
  EXPECT_EQ(RunDog(args).status, 1);
  std::remove(steps.c_str());
}

// A steps file the robot cannot follow is refused before the walk, naming the step and why
// (before, a foothold off the terrain or out of reach stood the robot still until the time
// limit and reported "reached": false).
TEST(TrajlibDogCliTest, WalkRefusesABadStepBeforeTheRobotMoves) {
  const std::string steps = Temp("dog_bad_steps.json");
  const std::string args = "walk --terrain flat --steps " + steps + " --json --ideal";
  for (const auto& [file, says] : std::vector<std::pair<std::string, std::string>>{
           {R"([{"leg": "FL", "x": 50, "y": 0.07}])", "steps[0]: (50, 0.07) is off the terrain"},
           {R"([{"leg": "FL", "x": 0.12, "y": 0.07},
                {"leg": "HR", "x": 0.0, "y": -0.07, "z": 0.5}])",
            "steps[1] (HR to 0, -0.07, 0.5): out of reach"},
           {R"([{"leg": "FL", "x": 0.12}])", "steps[0].y is missing"},
           {R"([{"leg": 3, "x": 0.1, "y": 0}])", "steps[0].leg must be a leg name"},
           {R"({"step": []})", "expected an array of steps"},
           {"[{", "not valid JSON"}}) {
    std::ofstream(steps) << file;
    const Output o = RunDog(args);
    EXPECT_EQ(o.status, 1) << file;
    const nlohmann::json j = nlohmann::json::parse(o.out, nullptr, false);
    ASSERT_TRUE(j.is_object()) << o.out;
    EXPECT_EQ(j["error"]["code"], "INVALID_ARGUMENT") << o.out;
    EXPECT_NE(j["error"]["message"].get<std::string>().find(says), std::string::npos) << o.out;
  }
  std::remove(steps.c_str());
}

TEST(TrajlibDogCliTest, AWalkStoppedByTheTimeLimitSaysSo) {
  const Output o = RunDog("walk --terrain flat --distance 0.5 --time-limit 0.5 --json --ideal");
  ASSERT_EQ(o.status, 0) << o.out;
  const nlohmann::json j = nlohmann::json::parse(o.out);
  EXPECT_FALSE(j.at("reached").get<bool>());
  EXPECT_FALSE(j.at("fell").get<bool>());
  EXPECT_EQ(j.at("end"), "time-limit");
  EXPECT_LT(j.at("steps").get<int>(), j.at("planned_steps").get<int>());
}

TEST(TrajlibDogCliTest, BadArgumentsFail) {
  EXPECT_EQ(RunDog("walk --terrain flat").status, 1);
  EXPECT_NE(RunDog("walk --terrain /nonexistent.pcd --distance 0.1").status, 0);
}

}  // namespace
