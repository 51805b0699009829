// Tests of `trajlib-dog demo` run as the built program: the summary and the recording of a short
// script, a shipped script's recording read back and segmented, and the failures that write
// nothing (an unreachable foot, a fall) unless --keep-failed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "drivers/dog/recording_csv.h"
#include "drivers/dog/segmentation.h"

namespace {

struct Output {
  int status = -1;
  std::string out;
  std::string err;
};

std::string Temp(const char* name) {
  std::string path(testing::TempDir());
  path.append("/");
  path.append(name);
  return path;
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool Exists(const std::string& path) { return std::ifstream(path).good(); }

// Runs the trajlib-dog binary with `args`, capturing stdout and stderr.
Output RunDog(const std::string& args) {
  // One file per process: ctest may run these tests in parallel.
  const std::string err = Temp("dog_demo_stderr_") + std::to_string(getpid()) + ".txt";
  std::string cmd(TRAJLIB_BIN_DIR);
  cmd.append("/trajlib-dog ").append(args).append(" 2>").append(err);
  Output o;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return o;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) o.out.append(buf, n);
  const int rc = pclose(p);
  o.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  o.err = Slurp(err);
  std::remove(err.c_str());
  return o;
}

std::string Script(const char* name, const std::string& commands) {
  const std::string path = Temp(name);
  std::ofstream(path) << R"({"name": "t", "commands": [)" << commands << "]}";
  return path;
}

TEST(TrajlibDogDemoCliTest, RecordsAScriptAndPrintsItsSummary) {
  const std::string script = Script("dog_demo_step.json", R"(
      {"cmd": "shift", "away": "FL", "duration": 0.8},
      {"cmd": "lift", "leg": "FL", "height": 0.03, "duration": 0.3},
      {"cmd": "foot", "leg": "FL", "frame": "body", "x": 0.12, "y": 0.075, "z": -0.105,
       "duration": 0.4},
      {"cmd": "down", "leg": "FL", "duration": 0.4},
      {"cmd": "wait", "duration": 0.2})");
  const std::string csv = Temp("dog_demo.csv");
  std::remove(csv.c_str());
  const Output o = RunDog("demo --terrain flat --boards 1 --script " + script + " --seed 2 -o " +
                          csv + " --json");
  ASSERT_EQ(o.status, 0) << o.err;
  const nlohmann::json j = nlohmann::json::parse(o.out);
  EXPECT_TRUE(j.at("completed").get<bool>());
  EXPECT_FALSE(j.at("fell").get<bool>());
  EXPECT_EQ(j.at("steps").get<int>(), 1);
  EXPECT_EQ(j.at("touchdowns").get<int>(), 1);
  EXPECT_EQ(j.at("rows").get<int>(), 211);  // 2.1 s at 100 Hz, t = 0 included
  EXPECT_NEAR(j.at("duration_s").get<double>(), 2.1, 1e-9);
  EXPECT_LT(j.at("max_foot_error_m").get<double>(), 0.01);
  EXPECT_EQ(j.at("terrain").get<std::string>(), "flat-1b-s1");
  EXPECT_EQ(j.at("output").get<std::string>(), csv);
  std::ifstream in(csv);
  std::string header, line;
  // The comment lines of the recording format (drivers/dog/recording_csv.h), then its header.
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "# terrain: flat-1b-s1");
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "# note: trajlib-dog demo t seed 2");
  ASSERT_TRUE(std::getline(in, header));
  EXPECT_EQ(header.rfind("t,x,y,z,qw,qx,qy,qz,FL_roll,FL_pitch,FL_knee,FR_roll,", 0), 0u);
  EXPECT_NE(header.find(",HR_knee,FL_contact,FR_contact,HL_contact,HR_contact"), std::string::npos);
  int rows = 0;
  while (std::getline(in, line)) {
    ++rows;
    int cols = 1;
    for (char c : line) cols += c == ',';
    ASSERT_EQ(cols, 8 + 12 + 4) << line;
  }
  EXPECT_EQ(rows, 211);
  // The recording reader takes it back whole.
  std::ifstream again(csv);
  const auto read = trajlib::dog::ReadRecordingCsv(again, csv);
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_EQ(read->rows.size(), 211u);
  EXPECT_EQ(read->terrain, "flat-1b-s1");
  std::remove(csv.c_str());
  std::remove(script.c_str());
}

// A shipped demonstration (clients/dog/demos) recorded, read back by the recording reader and
// cut into as many steps as the player reported touchdowns.
TEST(TrajlibDogDemoCliTest, AShippedScriptReadsBackAndSegmentsIntoItsTouchdowns) {
  const std::string script =
      std::string(TRAJLIB_SOURCE_DIR) + "/clients/dog/demos/modular-rocks-2b-s2-crawl.json";
  const std::string csv = Temp("dog_demo_shipped.csv");
  std::remove(csv.c_str());
  const Output o = RunDog("demo --script " + script + " --seed 1 -o " + csv + " --json");
  ASSERT_EQ(o.status, 0) << o.err;
  const nlohmann::json j = nlohmann::json::parse(o.out);
  ASSERT_TRUE(j.at("completed").get<bool>());
  const int touchdowns = j.at("touchdowns").get<int>();
  EXPECT_EQ(touchdowns, 44);
  std::ifstream in(csv);
  const auto read = trajlib::dog::ReadRecordingCsv(in, csv);
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_EQ(read->rows.size(), j.at("rows").get<std::size_t>());
  EXPECT_EQ(read->terrain, "modular-rocks-2b-s2");
  const auto cut = trajlib::dog::Segment(*read, "dog_demo_shipped.csv");
  ASSERT_TRUE(cut.ok()) << cut.status().ToString();
  EXPECT_EQ(cut->touchdowns, touchdowns);
  EXPECT_EQ(static_cast<int>(cut->steps.size()), touchdowns);
  std::remove(csv.c_str());
}

TEST(TrajlibDogDemoCliTest, AnUnreachableFootIsReportedAndNothingIsWritten) {
  const std::string script = Script("dog_demo_far.json", R"(
      {"cmd": "shift", "away": "FL", "duration": 0.8},
      {"cmd": "lift", "leg": "FL", "duration": 0.3},
      {"cmd": "foot", "leg": "FL", "frame": "body", "x": 0.4, "y": 0.075, "z": -0.1,
       "duration": 0.4})");
  const std::string csv = Temp("dog_demo_far.csv");
  std::remove(csv.c_str());
  const Output o =
      RunDog("demo --terrain flat --boards 1 --script " + script + " -o " + csv + " --keep-failed");
  EXPECT_EQ(o.status, 1);
  EXPECT_TRUE(o.out.empty()) << o.out;
  EXPECT_NE(o.err.find("commands[2] (foot FL): foot FL at"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("unreachable"), std::string::npos) << o.err;
  EXPECT_FALSE(Exists(csv));
  std::remove(script.c_str());
}

TEST(TrajlibDogDemoCliTest, AFallIsReportedAndRecordedOnlyWithKeepFailed) {
  // The trunk over FL, FL lifted high: the dog tips over (--dynamic lets the script run).
  const std::string script = Script("dog_demo_tip.json", R"(
      {"cmd": "body", "dx": 0.04, "dy": 0.04, "duration": 0.5},
      {"cmd": "lift", "leg": "FL", "height": 0.08, "duration": 0.2},
      {"cmd": "wait", "duration": 2})");
  const std::string csv = Temp("dog_demo_tip.csv");
  std::remove(csv.c_str());
  const std::string args = "demo --terrain flat --boards 1 --script " + script + " -o " + csv;
  // Without --dynamic the static-stability check refuses it before it moves.
  Output o = RunDog(args);
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("commands[1] (lift FL): the trunk is"), std::string::npos) << o.err;
  o = RunDog(args + " --dynamic --json");
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("fell at t = "), std::string::npos) << o.err;
  // With --json a fall is an error document alone, its message the report.
  const nlohmann::json j = nlohmann::json::parse(o.out);
  EXPECT_EQ(j.size(), 1u) << j;
  EXPECT_EQ(j.at("error").at("code"), "FAILED_PRECONDITION") << j;
  EXPECT_NE(j.at("error").at("message").get<std::string>().find("fell at t = "), std::string::npos)
      << j;
  EXPECT_FALSE(Exists(csv));
  o = RunDog(args + " --dynamic --keep-failed");
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("(recording kept)"), std::string::npos) << o.err;
  EXPECT_TRUE(Exists(csv));
  std::remove(csv.c_str());
  std::remove(script.c_str());
}

TEST(TrajlibDogDemoCliTest, BadScriptsAndTerrainsFail) {
  const std::string script = Script("dog_demo_bad.json", R"({"cmd": "lift", "leg": "XX",
      "duration": 0.3})");
  const std::string csv = Temp("dog_demo_bad.csv");
  Output o = RunDog("demo --terrain flat --script " + script + " -o " + csv);
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("commands[0].leg: unknown leg 'XX'"), std::string::npos) << o.err;
  // No terrain anywhere: neither an option nor the script names one.
  const std::string ok = Script("dog_demo_ok.json", R"({"cmd": "wait", "duration": 0.1})");
  o = RunDog("demo --script " + ok + " -o " + csv);
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("no terrain"), std::string::npos) << o.err;
  EXPECT_EQ(RunDog("demo --terrain-file /nonexistent.pcd --script " + ok + " -o " + csv).status, 1);
  EXPECT_EQ(RunDog("demo --terrain flat --script " + ok + " -o /nonexistent/dir/x.csv").status, 1);
  EXPECT_EQ(RunDog("demo --terrain marsh --script " + ok + " -o " + csv).status, 1);
  EXPECT_FALSE(Exists(csv));
  std::remove(script.c_str());
  std::remove(ok.c_str());
}

}  // namespace
