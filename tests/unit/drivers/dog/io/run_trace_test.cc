// Run traces of the LittleDog: the JSON round trip, the errors for malformed documents and files.
#include "drivers/dog/io/run_trace.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/support/server_process.h"

namespace trajlib::dog {
namespace {

using json = nlohmann::json;

DogRunTrace Sample() {
  DogRunTrace t;
  // Strings by construction: GCC 12's -Wrestrict misfires on assigning literals to strings.
  t.terrain = std::string("modular-rocks-7");
  t.library = std::string("steps-a");
  t.mode = std::string("library");
  t.seed = 18446744073709551557ull;  // above 2^63: must survive as an unsigned integer
  t.start = {0.15, -0.01, 0.05};
  t.goal = {1.05, 0.02};
  t.goal_radius = 0.08;
  t.body.push_back({0.0, {0.15, -0.01, 0.146}, 0.05});
  t.body.push_back({0.1, {0.152, -0.0105, 0.1455}, 0.051});
  t.steps.push_back({0.05,
                     kHR,
                     {0.07, -0.09, 0.012},
                     {0.071, -0.0895, 0.0118},
                     (2ull << 32) | 3,
                     false,
                     true,
                     false});
  t.steps.push_back({0.6,
                     kFL,
                     {0.30, 0.09, 0.03},
                     {0.2985, 0.0911, 0.0302},
                     (2ull << 32) | 4,
                     true,
                     false,
                     true});
  // A demonstrated step played back.
  t.steps.push_back({2.1,
                     kFR,
                     {0.36, -0.09, 0.04},
                     {0.3612, -0.0893, 0.0398},
                     (3ull << 32) | 1,
                     false,
                     false,
                     false,
                     true});
  t.plan_seconds = {0.75, 0.125};
  t.reached = true;
  t.fell = false;
  t.execution_time_s = 23.5;
  t.end = std::string("no-plan: INFEASIBLE no safe first step");
  t.end_position = Eigen::Vector3d(0.82, 0.031, 0.121);
  return t;
}

void ExpectSame(const DogRunTrace& a, const DogRunTrace& b) {
  EXPECT_EQ(a.terrain, b.terrain);
  EXPECT_EQ(a.library, b.library);
  EXPECT_EQ(a.mode, b.mode);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.start, b.start);
  EXPECT_EQ(a.goal, b.goal);
  EXPECT_EQ(a.goal_radius, b.goal_radius);
  ASSERT_EQ(a.body.size(), b.body.size());
  for (size_t i = 0; i < a.body.size(); ++i) {
    EXPECT_EQ(a.body[i].time, b.body[i].time);
    EXPECT_EQ(a.body[i].position, b.body[i].position);
    EXPECT_EQ(a.body[i].yaw, b.body[i].yaw);
  }
  ASSERT_EQ(a.steps.size(), b.steps.size());
  for (size_t i = 0; i < a.steps.size(); ++i) {
    EXPECT_EQ(a.steps[i].time, b.steps[i].time);
    EXPECT_EQ(a.steps[i].leg, b.steps[i].leg);
    EXPECT_EQ(a.steps[i].target, b.steps[i].target);
    EXPECT_EQ(a.steps[i].landed, b.steps[i].landed);
    EXPECT_EQ(a.steps[i].segment, b.steps[i].segment);
    EXPECT_EQ(a.steps[i].slowed, b.steps[i].slowed);
    EXPECT_EQ(a.steps[i].planned, b.steps[i].planned);
    EXPECT_EQ(a.steps[i].skipped_ahead, b.steps[i].skipped_ahead);
    EXPECT_EQ(a.steps[i].behaviour, b.steps[i].behaviour);
  }
  EXPECT_EQ(a.plan_seconds, b.plan_seconds);
  EXPECT_EQ(a.reached, b.reached);
  EXPECT_EQ(a.fell, b.fell);
  EXPECT_EQ(a.execution_time_s, b.execution_time_s);
  EXPECT_EQ(a.end, b.end);
  EXPECT_EQ(a.end_position, b.end_position);
}

TEST(RunTraceTest, RoundTripKeepsEveryFieldExactly) {
  const DogRunTrace t = Sample();
  auto parsed = ParseDogRunTrace(DogRunTraceToJson(t), "test");
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  ExpectSame(*parsed, t);
  // An empty run (no samples, no steps, no plans) is a valid trace too.
  DogRunTrace empty;
  empty.mode = std::string("sequential");
  auto e = ParseDogRunTrace(DogRunTraceToJson(empty), "test");
  ASSERT_TRUE(e.ok()) << e.status().ToString();
  ExpectSame(*e, empty);
}

TEST(RunTraceTest, FileRoundTrip) {
  trajlib::testing::TempDir dir;
  const std::string path = dir.path() + "/run.json";
  ASSERT_TRUE(WriteDogRunTrace(Sample(), path).ok());
  auto read = ReadDogRunTrace(path);
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  ExpectSame(*read, Sample());
}

// Parses `doc` and expects kInvalidArgument whose message names `field`.
void ExpectRejected(const json& doc, const std::string& field) {
  auto parsed = ParseDogRunTrace(doc.dump(), "run.json");
  ASSERT_FALSE(parsed.ok()) << "accepted: " << doc.dump();
  EXPECT_EQ(parsed.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(parsed.status().message().find("run.json: " + field + " "), std::string::npos)
      << parsed.status().message();
}

TEST(RunTraceTest, TracesWithoutTheirEndStillParse) {
  // Written before the end and the end position were recorded: both are optional.
  json old = json::parse(DogRunTraceToJson(Sample()));
  old.erase("end");
  old.erase("end_position");
  auto parsed = ParseDogRunTrace(old.dump(), "old.json");
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  EXPECT_EQ(parsed->end, "");
  EXPECT_FALSE(parsed->end_position.has_value());
  EXPECT_EQ(parsed->execution_time_s, 23.5);
  // A trace without an end position writes none.
  EXPECT_FALSE(json::parse(DogRunTraceToJson(*parsed)).contains("end_position"));
  // When present they are checked like every other field.
  json doc = json::parse(DogRunTraceToJson(Sample()));
  doc["end"] = 7;
  ExpectRejected(doc, "end");
  doc = json::parse(DogRunTraceToJson(Sample()));
  doc["end_position"] = json::array({0.1, 0.2});
  ExpectRejected(doc, "end_position");
}

TEST(RunTraceTest, OnlyABehaviourStepCarriesItsMark) {
  const json doc = json::parse(DogRunTraceToJson(Sample()));
  EXPECT_FALSE(doc["steps"][0].contains("behaviour"));  // planner steps: as before
  EXPECT_EQ(doc["steps"][2]["behaviour"], true);
  // Absent is false; present, it is checked like every other field.
  json old = doc;
  old["steps"][2].erase("behaviour");
  auto parsed = ParseDogRunTrace(old.dump(), "old.json");
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  EXPECT_FALSE(parsed->steps[2].behaviour);
  json bad = doc;
  bad["steps"][2]["behaviour"] = 1;
  ExpectRejected(bad, "steps[2].behaviour");
}

TEST(RunTraceTest, MissingFieldsAreNamed) {
  const json good = json::parse(DogRunTraceToJson(Sample()));
  for (const char* key : {"terrain", "library", "mode", "seed", "start", "goal", "goal_radius",
                          "body", "steps", "plan_seconds", "reached", "fell", "execution_time_s"}) {
    json doc = good;
    doc.erase(key);
    ExpectRejected(doc, key);
  }
  for (const char* key :
       {"t", "leg", "target", "landed", "segment", "slowed", "planned", "skipped_ahead"}) {
    json doc = good;
    doc["steps"][1].erase(key);
    ExpectRejected(doc, std::string("steps[1].") + key);
  }
  for (const char* key : {"t", "p", "yaw"}) {
    json doc = good;
    doc["body"][0].erase(key);
    ExpectRejected(doc, std::string("body[0].") + key);
  }
}

TEST(RunTraceTest, MistypedAndNonFiniteValuesAreNamed) {
  const json good = json::parse(DogRunTraceToJson(Sample()));
  json doc = good;
  doc["terrain"] = 3;
  ExpectRejected(doc, "terrain");
  doc = good;
  doc["mode"] = "wander";
  ExpectRejected(doc, "mode");
  doc = good;
  doc["seed"] = -1;
  ExpectRejected(doc, "seed");
  doc = good;
  doc["start"] = json::array({0.1, 0.2});
  ExpectRejected(doc, "start");
  doc = good;
  doc["steps"][0]["landed"][2] = "low";
  ExpectRejected(doc, "steps[0].landed[2]");
  doc = good;
  doc["steps"][1]["slowed"] = 1;
  ExpectRejected(doc, "steps[1].slowed");
  doc = good;
  doc["plan_seconds"][1] = nullptr;
  ExpectRejected(doc, "plan_seconds[1]");
  doc = good;
  doc["steps"] = json::object();
  ExpectRejected(doc, "steps");

  // NaN is written as null (JSON has no NaN) and refused where it is read back.
  DogRunTrace t = Sample();
  t.goal_radius = std::numeric_limits<double>::quiet_NaN();
  auto nan = ParseDogRunTrace(DogRunTraceToJson(t), "run.json");
  ASSERT_FALSE(nan.ok());
  EXPECT_NE(nan.status().message().find("goal_radius"), std::string::npos);
  t = Sample();
  t.body[1].position.y() = std::numeric_limits<double>::quiet_NaN();
  nan = ParseDogRunTrace(DogRunTraceToJson(t), "run.json");
  ASSERT_FALSE(nan.ok());
  EXPECT_NE(nan.status().message().find("body[1].p[1]"), std::string::npos)
      << nan.status().message();
  // A number too large for a double is no JSON nlohmann accepts: refused as well.
  std::string text = good.dump();
  const std::string radius = "\"goal_radius\":0.08";
  ASSERT_NE(text.find(radius), std::string::npos) << text;
  text.replace(text.find(radius), radius.size(), "\"goal_radius\":1e999");
  EXPECT_EQ(ParseDogRunTrace(text, "run.json").status().code(), StatusCode::kInvalidArgument);

  EXPECT_EQ(ParseDogRunTrace("{\"terrain\": ", "run.json").status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseDogRunTrace("[1, 2]", "run.json").status().code(), StatusCode::kInvalidArgument);
}

TEST(RunTraceTest, LegOutsideZeroToThreeIsRefused) {
  const json good = json::parse(DogRunTraceToJson(Sample()));
  for (const json& leg : {json(4), json(-1), json(1.5), json("FL")}) {
    json doc = good;
    doc["steps"][1]["leg"] = leg;
    ExpectRejected(doc, "steps[1].leg");
  }
  json doc = good;
  doc["steps"][1]["leg"] = 3;
  auto parsed = ParseDogRunTrace(doc.dump(), "run.json");
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  EXPECT_EQ(parsed->steps[1].leg, kHR);
}

TEST(RunTraceTest, UnreadableAndUnwritableFiles) {
  trajlib::testing::TempDir dir;
  EXPECT_EQ(ReadDogRunTrace(dir.path() + "/none.json").status().code(), StatusCode::kNotFound);
  // A directory exists but cannot be read as a file (the tests may run as root, so a file
  // without read permission would still be readable).
  EXPECT_EQ(ReadDogRunTrace(dir.path()).status().code(), StatusCode::kIo);
  EXPECT_EQ(WriteDogRunTrace(Sample(), dir.path() + "/no/such/run.json").code(), StatusCode::kIo);
  EXPECT_EQ(WriteDogRunTrace(Sample(), dir.path()).code(), StatusCode::kIo);
  // A file that is not a trace names itself.
  const std::string bad = dir.path() + "/bad.json";
  { std::ofstream(bad) << "not json"; }
  auto parsed = ReadDogRunTrace(bad);
  EXPECT_EQ(parsed.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(parsed.status().message().find(bad), std::string::npos);
}

}  // namespace
}  // namespace trajlib::dog
