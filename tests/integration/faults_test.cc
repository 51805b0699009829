// The fault experiments in short runs (exp-faults, as built): the server SIGKILLed during adds,
// imports and growth loses nothing acknowledged and applies nothing twice; robots resume after a
// restart; a full disk refuses an import clearly and the server serves on; on a lossy network
// every call is answered or times out, and no mutation is lost; imports beyond the server's bound
// on requests in flight are refused at once.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "tests/support/dds_env.h"
#include "tests/support/server_process.h"

namespace trajlib {
namespace {

using json = nlohmann::json;

json RunFaults(const testing::TempDir& dir, const std::string& args, int* code) {
  testing::UseLoopbackProfile();
  const testing::ProgramRun r = testing::RunProgram(dir.path(), "exp-faults", args);
  *code = r.code;
  try {
    return json::parse(r.out);
  } catch (const json::exception& e) {
    ADD_FAILURE() << "exp-faults " << args << ": not one JSON document: " << r.out << "\n" << r.err;
    return json();
  }
}

TEST(Faults, KillNineDuringAddsImportsAndGrowthLosesNothing) {
  testing::TempDir dir;
  int code = -1;
  const json doc = RunFaults(dir, "kill9 --rounds 2 --json", &code);
  EXPECT_EQ(code, 0) << doc.dump(1);
  ASSERT_EQ(doc["kinds"].size(), 3u) << doc.dump(1);
  for (const json& kind : doc["kinds"]) {
    EXPECT_EQ(kind["rounds"], 2) << kind.dump(1);
    EXPECT_EQ(kind["ok"], 2) << kind.dump(1);
    EXPECT_EQ(kind["integrity_ok"], 2) << kind.dump(1);
    EXPECT_EQ(kind["lost"], 0) << kind.dump(1);
    EXPECT_EQ(kind["duplicated"], 0) << kind.dump(1);
    EXPECT_EQ(kind["half_applied"], 0) << kind.dump(1);
    // Each round had mutations acknowledged before the kill, so the kill came among them.
    EXPECT_GE(kind["acknowledged"].get<int>(), 2) << kind.dump(1);
  }
}

TEST(Faults, RobotsResumeWithinThreeSecondsOfARestartAndNoAnswerChanges) {
  testing::TempDir dir;
  int code = -1;
  const json doc = RunFaults(dir, "restart --robots 3 --warmup 4 --after 3 --json", &code);
  EXPECT_EQ(code, 0) << doc.dump(1);
  EXPECT_EQ(doc["robots_reported"], 3) << doc.dump(1);
  EXPECT_EQ(doc["changed"], 0) << doc.dump(1);
  EXPECT_GT(doc["answered"].get<int>(), 0);
  for (const json& s : doc["resumed_after_spawn_s"]) EXPECT_LE(s.get<double>(), 3.0) << doc.dump(1);
  EXPECT_LE(doc["resumed_worst_s"].get<double>(), 3.0);
}

TEST(Faults, AFullDiskRefusesTheImportClearlyAndTheServerServesOn) {
  testing::TempDir dir;
  int code = -1;
  const json doc = RunFaults(dir, "diskfull --limit fsize --mib 4 --json", &code);
  EXPECT_EQ(code, 0) << doc.dump(1);
  const std::string error = doc.value("import_error", "");
  EXPECT_EQ(error.rfind("RESOURCE_EXHAUSTED", 0), 0u) << error;
  EXPECT_NE(error.find("disk is full"), std::string::npos) << error;
  EXPECT_FALSE(doc["partial_library"].get<bool>());
  EXPECT_TRUE(doc["served_after"].get<bool>());
  EXPECT_TRUE(doc["small_add_after"].get<bool>()) << doc["small_add_error"];
  EXPECT_TRUE(doc["integrity_ok"].get<bool>());
  EXPECT_EQ(doc["damaged"], 0);
  EXPECT_TRUE(doc["restarted_serves"].get<bool>());
  EXPECT_EQ(doc["exit_code"], 0);
}

TEST(Faults, OnALossyNetworkEveryCallIsAnsweredOrTimesOutAndNoMutationIsLost) {
  testing::TempDir dir;
  int code = -1;
  const json doc = RunFaults(dir, "loss --permille 100 --seconds 6 --json", &code);
  EXPECT_EQ(code, 0) << doc.dump(1);
  for (const char* kind : {"policy", "adds", "imports"}) {
    const json& c = doc[kind];
    EXPECT_GT(c["answered"].get<int>(), 0) << kind << ": " << c.dump();
    EXPECT_EQ(c["other"], 0) << kind << ": " << c.dump();
    EXPECT_EQ(c["sent"].get<int>(), c["answered"].get<int>() + c["timed_out"].get<int>());
  }
  EXPECT_EQ(doc["lost"], 0);
  EXPECT_EQ(doc["duplicated"], 0);
}

// Four clients import 4 MiB libraries without pause into a server that holds at most 6 MiB of
// requests: one is handled at a time, the others are refused at once with RESOURCE_EXHAUSTED
// naming the bound, none ends otherwise, and the robot beside them is answered throughout.
// (Its latency under a flood of 60 MiB imports is the figure of the long run.)
TEST(Faults, ImportsBeyondTheRequestBoundAreRefusedAndTheRobotIsServed) {
  testing::TempDir dir;
  int code = -1;
  const json doc = RunFaults(dir,
                             "flood --senders 4 --mib 4 --minutes 0.15 --quiet 5 --robots 1 "
                             "--server-arg=--max-request-mib=6 --json",
                             &code);
  ASSERT_TRUE(doc.is_object()) << code;
  EXPECT_GT(doc["imports"]["answered"].get<int>(), 0) << doc.dump(1);
  EXPECT_GT(doc["refused"].get<int>(), 0) << doc.dump(1);
  EXPECT_EQ(doc["imports"]["other"], 0) << doc.dump(1);
  EXPECT_EQ(doc["imports"]["timed_out"], 0) << doc.dump(1);
  const std::string refusal = doc.value("first_refusal", "");
  EXPECT_EQ(refusal.rfind("RESOURCE_EXHAUSTED", 0), 0u) << refusal;
  EXPECT_NE(refusal.find("at most 6 MiB"), std::string::npos) << refusal;
  EXPECT_EQ(doc["robots_reported"], 1);
  EXPECT_GT(doc["flood"]["answered"].get<int>(), 0) << doc.dump(1);
}

}  // namespace
}  // namespace trajlib
