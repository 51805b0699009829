// Integration test of the one --json convention of every program people run: each command of
// trajlib, trajlib-maze and trajlib-dog, and each exp-* program that takes --json, run as the
// built program (against a real trajlib-server where the command needs one) on success and on
// a chosen error. Each run must print exactly one JSON document on stdout; an error must be
// {"error": {"code", "message"}} with exit status 1 and the same error as the last stderr line
// "<program>: CODE: message"; 64-bit ids and seeds must be strings. The commands are read from
// the programs' own --help (and the exp-* programs from the build's bin folder), so that a new
// command without a case here fails.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "clients/common/client.h"
#include "tests/support/server_process.h"

namespace trajlib {
namespace {

using nlohmann::json;
using testing::ProgramRun;

/// One run of a command: its program and arguments, the error code it must end with ("" for
/// success), and JSON pointers that must hold id strings in its document.
struct Case {
  std::string command;  ///< "trajlib terrain rm": the program, then the subcommand words
  std::string args;     ///< everything after the program, --json included
  std::string error;    ///< expected error.code, e.g. "NOT_FOUND"; "" for success
  std::vector<std::string> ids = {};
};

std::string ProgramOf(const std::string& command) { return command.substr(0, command.find(' ')); }

/// The words of a "Subcommands:" section of CLI11's --help: the lines indented by two spaces.
std::vector<std::string> SubcommandsInHelp(const std::string& help) {
  std::vector<std::string> names;
  std::istringstream in(help);
  std::string line;
  bool inside = false;
  while (std::getline(in, line)) {
    if (line == "Subcommands:") {
      inside = true;
    } else if (inside && line.size() > 2 && line.compare(0, 2, "  ") == 0 && line[2] != ' ') {
      names.push_back(line.substr(2, line.find(' ', 2) - 2));
    } else if (inside && line.empty()) {
      inside = false;
    }
  }
  return names;
}

/// "program sub sub" for every leaf command of `program` as its --help lists them (the program
/// itself when it has no subcommands); each leaf's own --help must mention --json.
void LeafCommands(const std::string& dir, const std::string& command,
                  std::vector<std::string>* out) {
  const std::string program = ProgramOf(command);
  const std::string words = command.size() > program.size() ? command.substr(program.size()) : "";
  const ProgramRun help = testing::RunProgram(dir, program, words + " --help");
  EXPECT_EQ(help.code, 0) << command << " --help: " << help.err;
  const std::vector<std::string> subs = SubcommandsInHelp(help.out);
  if (subs.empty()) {
    EXPECT_NE(help.out.find("--json"), std::string::npos) << command << " --help:\n" << help.out;
    out->push_back(command);
  }
  for (const std::string& sub : subs) LeafCommands(dir, command + " " + sub, out);
}

/// The exp-* programs of the build whose --help offers --json.
std::vector<std::string> JsonExperiments(const std::string& dir) {
  std::set<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(testing::BinDir())) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("exp-", 0) != 0 || !entry.is_regular_file()) continue;
    if (testing::RunProgram(dir, name, "--help").out.find("--json") != std::string::npos) {
      names.insert(name);
    }
  }
  return {names.begin(), names.end()};
}

bool IsDecimal(const json& v) {
  if (!v.is_string()) return false;
  const std::string s = v.get<std::string>();
  return !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
}

bool EndsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

/// Every id and seed of `doc` is a string (decimal for "id", "ids", "seed", "*_seed"; any
/// string for "*_id", a name), every segment {"id", "trajectory", "step"} agrees with itself,
/// and no number needs more than the 53 bits a double holds exactly.
void ExpectIdsAreStrings(const json& doc, const std::string& where) {
  if (doc.is_number_integer()) {
    const double v = doc.get<double>();
    EXPECT_LE(std::abs(v), 9007199254740992.0) << where << ": " << doc << " loses digits";
  }
  if (doc.is_array()) {
    for (size_t i = 0; i < doc.size(); ++i) {
      ExpectIdsAreStrings(doc[i], where + "/" + std::to_string(i));
    }
  }
  if (!doc.is_object()) return;
  for (const auto& [key, v] : doc.items()) {
    const std::string at = where + "/" + key;
    if (key == "id" || key == "seed" || EndsWith(key, "_seed")) {
      EXPECT_TRUE(IsDecimal(v)) << at << " is " << v << ", not a decimal string";
    } else if (EndsWith(key, "_id")) {
      EXPECT_TRUE(v.is_string()) << at << " is " << v;
    } else if (key == "ids") {
      EXPECT_TRUE(v.is_array()) << at;
      for (const json& id : v) EXPECT_TRUE(IsDecimal(id)) << at << " holds " << id;
    } else if (key == "segment") {
      ASSERT_TRUE(v.is_object() && IsDecimal(v.value("id", json()))) << at << " is " << v;
      const uint64_t id = std::stoull(v["id"].get<std::string>());
      EXPECT_EQ(v.at("trajectory").get<uint64_t>(), id >> 32) << at;
      EXPECT_EQ(v.at("step").get<uint64_t>(), id & 0xffffffffu) << at;
    }
    ExpectIdsAreStrings(v, at);
  }
}

/// The last line of `text` (without its line break).
std::string LastLine(const std::string& text) {
  std::string t = text;
  while (!t.empty() && t.back() == '\n') t.pop_back();
  const size_t nl = t.rfind('\n');
  return nl == std::string::npos ? t : t.substr(nl + 1);
}

/// Runs `c` and checks the convention; returns its document (null when stdout held none).
json RunCase(const std::string& dir, const Case& c) {
  const std::string program = ProgramOf(c.command);
  const ProgramRun r = testing::RunProgram(dir, program, c.args);
  const std::string what = program + " " + c.args;
  json doc;
  try {
    doc = json::parse(r.out);  // exactly one document: trailing text is a parse error
  } catch (const json::exception& e) {
    ADD_FAILURE() << what << ": stdout is not one JSON document (" << e.what() << "):\n"
                  << r.out << "\nstderr:\n"
                  << r.err;
    return json();
  }
  if (c.error.empty()) {
    EXPECT_EQ(r.code, 0) << what << ": " << r.err;
    EXPECT_FALSE(doc.is_object() && doc.contains("error")) << what << ": " << doc;
  } else {
    EXPECT_EQ(r.code, 1) << what;
    if (!doc.is_object() || !doc.contains("error") || !doc["error"].is_object()) {
      ADD_FAILURE() << what << ": no error document: " << doc;
      return doc;
    }
    const std::string code = doc["error"].value("code", "");
    const std::string message = doc["error"].value("message", "");
    EXPECT_EQ(code, c.error) << what << ": " << doc;
    EXPECT_EQ(doc.size(), 1u) << what << ": " << doc;
    EXPECT_FALSE(message.empty()) << what << ": " << doc;
    EXPECT_EQ(LastLine(r.err), program + ": " + code + ": " + message) << what;
  }
  ExpectIdsAreStrings(doc, what + " ");
  for (const std::string& pointer : c.ids) {
    const json::json_pointer p(pointer);
    EXPECT_TRUE(doc.contains(p) && IsDecimal(doc[p])) << what << ": " << pointer << " in " << doc;
  }
  return doc;
}

/// Every command listed has a successful case and an error case among `cases`, and every case
/// names a listed command; `error_only` may lack the success (with the reason it does).
void ExpectEveryCommandCovered(const std::vector<std::string>& listed,
                               const std::vector<Case>& cases,
                               const std::map<std::string, std::string>& error_only = {}) {
  std::set<std::string> ok, failed;
  for (const Case& c : cases) (c.error.empty() ? ok : failed).insert(c.command);
  for (const std::string& command : listed) {
    EXPECT_TRUE(ok.count(command) || error_only.count(command))
        << command << " has no --json success case here";
    EXPECT_TRUE(failed.count(command)) << command << " has no --json error case here";
  }
  const std::set<std::string> known(listed.begin(), listed.end());
  for (const Case& c : cases) {
    EXPECT_TRUE(known.count(c.command)) << c.command << " is not a command of its program";
  }
}

class CliJsonTest : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::UseLoopbackProfile();
    domain_ = testing::PrivateDomainId();
    log_ = dir_.path() + "/server.log";
    server_ = std::make_unique<testing::ServerProcess>(dir_.path() + "/store.db", domain_, log_);
    ASSERT_TRUE(server_->Start());
    client::ClientOptions opts;
    opts.domain = domain_;
    ASSERT_TRUE(client::Client::Connect(opts).ok());  // serving before the first command
  }
  void TearDown() override {
    if (server_->running()) {
      EXPECT_EQ(server_->Stop(SIGTERM), 0);
    }
    if (HasFailure()) std::printf("---- server log ----\n%s\n", testing::Slurp(log_).c_str());
  }

  testing::TempDir dir_;
  uint32_t domain_ = 0;
  std::string log_;
  std::unique_ptr<testing::ServerProcess> server_;
};

const std::string kMaxSeed = "18446744073709551615";  // 2^64 - 1: digits a double cannot hold

std::string Brio8() { return testing::SourceDir() + "/drivers/maze/data/brio-8-holes.json"; }

// trajlib, trajlib-maze and trajlib-dog: every command, in an order that builds what the next
// needs (a terrain, a library, trajectories), each followed by its chosen error.
TEST_F(CliJsonTest, EveryClientCommandPrintsOneDocumentOnSuccessAndOnError) {
  const std::string& d = dir_.path();
  {
    std::ofstream(d + "/lib.csv") << "trajectory,x,y,dx,dy,fx,fy\n"
                                     "a,0.020,0.020,0.10,0.00,0.0035,0.0\n"
                                     "a,0.026,0.020,0.10,0.00,0.0035,0.0\n"
                                     "b,0.100,0.100,0.00,0.00,0.0000,-0.003\n";
    std::ofstream(d + "/demo.csv") << "trajectory,x,y,dx,dy,fx,fy\n"
                                      "d1,0.40,0.40,0.0,0.0,0.004,0.000\n";
    std::ofstream(d + "/bad.csv") << "trajectory,x,y,dx,dy,fx,fy\n1,0,0,0,0,0\n";
    // One step of FL, recorded on flat1's point cloud for `trajlib demo add`.
    std::ofstream(d + "/step.json") << R"({"name": "step", "commands": [
        {"cmd": "shift", "away": "FL", "duration": 0.8},
        {"cmd": "lift", "leg": "FL", "height": 0.03, "duration": 0.3},
        {"cmd": "foot", "leg": "FL", "frame": "body", "x": 0.12, "y": 0.075, "z": -0.105,
         "duration": 0.4},
        {"cmd": "down", "leg": "FL", "duration": 0.4},
        {"cmd": "wait", "duration": 0.2}]})";
    std::ofstream(d + "/wait.json") << R"({"name": "w", "commands": [{"cmd": "wait", )"
                                       R"("duration": 0.1}]})";
    std::ofstream(d + "/badleg.json") << R"({"name": "b", "commands": [{"cmd": "lift", )"
                                         R"("leg": "XX", "height": 0.03, "duration": 0.3}]})";
  }
  const std::string on = "--domain " + std::to_string(domain_) + " --json ";
  // A domain without a server, for "no server": test servers take domains 1..200
  // (PrivateDomainId), experiments' own servers 201..218 (own_server.h), the demo 220, and
  // a participant on the loopback profile is refused beyond 230 (its ports pass 65535).
  const std::string nowhere =
      "--domain " + std::to_string(221 + domain_ % 10) + " --timeout 0.3 --json ";
  const std::vector<Case> cases = {
      {"trajlib terrain generate",
       "terrain generate --kind flat --boards 1 --runout 0.3 --seed " + kMaxSeed + " -o " + d +
           "/flat.pcd --json",
       "",
       {"/seed"}},
      {"trajlib terrain generate", "terrain generate --kind flat -o " + d + "/flat.txt --json",
       "INVALID_ARGUMENT"},
      {"trajlib terrain import", on + "terrain import " + d + "/flat.pcd --name flat1", ""},
      {"trajlib terrain import", on + "terrain import " + d + "/flat.pcd --name flat1",
       "ALREADY_EXISTS"},
      {"trajlib terrain import", on + "terrain import " + d + "/flat.pcd --name flat2", ""},
      {"trajlib terrain ls", on + "terrain ls", ""},
      {"trajlib terrain ls", nowhere + "terrain ls", "DEADLINE_EXCEEDED"},
      {"trajlib terrain rm", on + "terrain rm flat2", ""},
      {"trajlib terrain rm", on + "terrain rm flat2", "NOT_FOUND"},
      {"trajlib-dog demo",
       "demo --terrain-file " + d + "/flat.pcd --script " + d + "/step.json --seed 1 -o " + d +
           "/step.csv --json",
       ""},
      {"trajlib demo add",
       on + "demo add " + d + "/step.csv --terrain flat1 --library walks",
       "",
       {"/trajectory", "/segments/0/id"}},
      {"trajlib demo add", on + "demo add " + d + "/lib.csv --terrain flat1 --library walks",
       "INVALID_ARGUMENT"},
      {"trajlib transfer", on + "transfer basis", ""},
      {"trajlib transfer", on + "transfer walks --terrain flat1 --name walks-all --algorithm 2",
       ""},
      {"trajlib transfer", on + "transfer walks --terrain flat1 --name walks-3 --algorithm 3",
       "INVALID_ARGUMENT"},
      {"trajlib transfer", on + "transfer batch walks --terrains flat1 --prefix wb --no-search",
       ""},
      {"trajlib transfer", on + "transfer batch walks --terrains nosuch", "NOT_FOUND"},
      {"trajlib transfer", on + "transfer batch walks --terrains flat1 --start x=0,0,0",
       "INVALID_ARGUMENT"},
      {"trajlib transfer", on + "transfer jobs", ""},
      {"trajlib transfer", on + "transfer walks --terrain flat1 --name walks-moved", ""},
      {"trajlib transfer", on + "transfer nosuch --terrain flat1 --name moved2", "NOT_FOUND"},
      {"trajlib search", on + "search walks-moved --start 0.15,0,0 --goal 0.3,0 --name walks-path",
       ""},
      {"trajlib search", on + "search walks-moved --start 0.15,0 --goal 0.3,0 --name p2",
       "INVALID_ARGUMENT"},
      {"trajlib import", on + "import " + d + "/lib.csv --name lib --robot maze --maze " + Brio8(),
       ""},
      {"trajlib import", on + "import " + d + "/lib.csv --name lib --robot maze", "ALREADY_EXISTS"},
      {"trajlib import", on + "import " + d + "/bad.csv --name bad --robot maze",
       "INVALID_ARGUMENT"},
      {"trajlib add", on + "add lib " + d + "/demo.csv", "", {"/ids/0"}},
      {"trajlib add", on + "add nosuch " + d + "/demo.csv", "NOT_FOUND"},
      {"trajlib ls", on + "ls", ""},
      {"trajlib ls", nowhere + "ls", "DEADLINE_EXCEEDED"},
      {"trajlib show", on + "show lib --trajectories", "", {"/trajectory_list/0/id"}},
      {"trajlib show", on + "show nosuch", "NOT_FOUND"},
      {"trajlib show", on + "show", "INVALID_ARGUMENT"},  // CLI11: NAME is required
      {"trajlib query", on + "query lib --state 0.021,0.02,0.1,0", "", {"/segment/id"}},
      {"trajlib query", on + "query lib --state 1,x", "INVALID_ARGUMENT"},
      {"trajlib export", on + "export lib -o " + d + "/lib.pb", ""},
      {"trajlib export", on + "export nosuch -o " + d + "/nosuch.pb", "NOT_FOUND"},
      {"trajlib render", on + "render lib -o " + d + "/lib.png", ""},
      {"trajlib render", on + "render -o " + d + "/lib.png", "INVALID_ARGUMENT"},
      {"trajlib status", on + "status", ""},
      {"trajlib status", on + "--timeout 0 status", "INVALID_ARGUMENT"},
      {"trajlib backup", on + "backup -o " + d + "/copy.db", ""},
      {"trajlib backup", on + "backup -o " + d + "/copy.db", "ALREADY_EXISTS"},
      {"trajlib verify", on + "verify", ""},
      {"trajlib verify", "verify --store " + d + "/copy.db --json", ""},
      {"trajlib verify", "verify --store " + d + "/nosuch.db --json", "NOT_FOUND"},
      {"trajlib-maze",
       "--domain " + std::to_string(domain_) + " --maze " + Brio8() +
           " --library maze --starts 1 --extra 0 --max-steps 60 --seed " + kMaxSeed + " --json",
       "",
       {"/seed", "/starts/0/seed"}},
      {"trajlib-maze", "--maze " + Brio8() + " --library maze --starts 0 --json",
       "INVALID_ARGUMENT"},
      {"trajlib-maze", "--maze " + Brio8() + " --json", "INVALID_ARGUMENT"},  // no --library
      {"trajlib-maze", "--maze " + Brio8() + " --library maze --max-steps 2000000000 --json",
       "INVALID_ARGUMENT"},
      {"trajlib-maze", "--maze " + Brio8() + " --library maze --trace " + d + " --json",
       "INVALID_ARGUMENT"},  // a directory
      {"trajlib terrain generate",
       "terrain generate --kind flat --runout 1.1e7 -o " + d + "/long.pcd --json",
       "INVALID_ARGUMENT"},
      {"trajlib-dog walk", "walk --terrain flat --distance 0.1 --physics-resolution 1e12 --json",
       "INVALID_ARGUMENT"},
      {"trajlib-dog walk", "walk --terrain flat --distance 0.1 --record " + d + " --json",
       "INVALID_ARGUMENT"},  // a directory
      {"trajlib-dog walk",
       "walk --terrain flat --distance 0.1 --seed " + kMaxSeed + " --json",
       "",
       {"/seed"}},
      {"trajlib-dog walk", "walk --terrain flat --json", "INVALID_ARGUMENT"},
      {"trajlib-dog demo",
       "demo --terrain flat --boards 1 --script " + d + "/wait.json --seed " + kMaxSeed + " -o " +
           d + "/dog-demo.csv --json",
       ""},
      {"trajlib-dog demo",
       "demo --terrain flat --boards 1 --script " + d + "/badleg.json -o " + d +
           "/dog-bad.csv --json",
       "INVALID_ARGUMENT"},
      {"trajlib-dog run",
       "run --domain " + std::to_string(domain_) +
           " --terrain flat1 --start 0.15,0,0 --goal 0.4,0 --library steps --no-bumpers --seed 7 "
           "--json",
       "",
       {"/seed"}},
      {"trajlib-dog run",
       "run --domain " + std::to_string(domain_) +
           " --terrain nosuch --library steps2 --goal 0.4,0 --json",
       "NOT_FOUND"},
      {"trajlib-dog run", "run --terrain t --library l --goal nan,0 --json", "INVALID_ARGUMENT"},
      {"trajlib terrain rm", on + "terrain rm flat1", "FAILED_PRECONDITION"},  // "steps" uses it
      {"trajlib rm", on + "rm lib", ""},
      {"trajlib rm", on + "rm lib", "NOT_FOUND"},
  };
  std::vector<std::string> listed;
  for (const char* program : {"trajlib", "trajlib-maze", "trajlib-dog"}) {
    LeafCommands(d, program, &listed);
  }
  ExpectEveryCommandCovered(listed, cases);
  std::map<std::string, json> last;  // the last successful document of each command
  for (const Case& c : cases) {
    const json doc = RunCase(d, c);
    if (c.error.empty()) last[c.command] = doc;
  }
  // What the documents say, where the shape is this convention's own.
  EXPECT_EQ(last["trajlib terrain generate"]["seed"], kMaxSeed);
  EXPECT_EQ(last["trajlib-maze"]["seed"], kMaxSeed);
  EXPECT_EQ(last["trajlib-dog walk"]["seed"], kMaxSeed);
  EXPECT_EQ(last["trajlib terrain rm"], json({{"deleted", "flat2"}, {"what", "terrain"}}));
  EXPECT_EQ(last["trajlib rm"], json({{"deleted", "lib"}, {"what", "library"}}));
  EXPECT_EQ(last["trajlib transfer"]["library"], "walks-moved");
  EXPECT_TRUE(last["trajlib search"]["found"].get<bool>()) << last["trajlib search"];
  EXPECT_EQ(last["trajlib query"]["segment"],
            json({{"id", std::to_string(1ull << 32)}, {"trajectory", 1}, {"step", 0}}));
  // The answering server's metrics, as far as the commands before `status` made them: the
  // policy query of `trajlib query`, the errors of the failed commands among them.
  const json& metrics = last["trajlib status"].at(0).at("metrics");
  EXPECT_TRUE(metrics.at("enabled").get<bool>()) << metrics;
  EXPECT_GE(metrics.at("requests").at("policy").get<uint64_t>(), 1u) << metrics;
  EXPECT_GE(metrics.at("requests").at("library").get<uint64_t>(), 1u) << metrics;
  EXPECT_GE(metrics.at("errors").at("NOT_FOUND").get<uint64_t>(), 1u) << metrics;
  EXPECT_GE(metrics.at("errors").at("ALREADY_EXISTS").get<uint64_t>(), 1u) << metrics;
  EXPECT_GE(metrics.at("policy_latency").at("count").get<uint64_t>(), 1u) << metrics;
  EXPECT_GT(metrics.at("store_bytes").get<uint64_t>(), 0u) << metrics;
  EXPECT_GE(metrics.at("libraries_loaded").get<uint64_t>(), 1u) << metrics;
  EXPECT_EQ(metrics.at("libraries_not_served"), 0) << metrics;
  EXPECT_TRUE(metrics.at("planner_queues").is_array()) << metrics;
  // A usage error that names no command is reported the same way.
  const ProgramRun r = testing::RunProgram(d, "trajlib", "--json bogus");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(json::parse(r.out)["error"]["code"], "INVALID_ARGUMENT") << r.out;
  EXPECT_EQ(r.err.rfind("trajlib: INVALID_ARGUMENT: unknown command 'bogus'", 0), 0u) << r.err;
}

// The exp-* programs with --json: errors the same way, seeds as strings. Those that need a
// server start their own.
TEST(CliJsonExperiments, EveryExperimentPrintsOneDocumentOnSuccessAndOnError) {
  testing::UseLoopbackProfile();
  testing::TempDir dir;
  const std::string& d = dir.path();
  std::ofstream(d + "/nameless.json") << "{}\n";
  const std::vector<Case> cases = {
      {"exp-dp-library", "--sweeps 1 --trials 0 --write-library " + d + "/dp.pb --json", ""},
      {"exp-dp-library", "--sweeps 0 --write-library " + d + "/dp.pb --json", "INVALID_ARGUMENT"},
      {"exp-dp-transfer",
       "--train 1 --test 1 --sequence 1 --train-pool 1 --test-pool 1 --train-sweeps 5 "
       "--max-sweeps 20 --first-trial 10 --trial-every 10 --seed " +
           kMaxSeed + " --json",
       "",
       {"/seed"}},
      {"exp-dp-transfer", "--train 0 --json", "INVALID_ARGUMENT"},
      {"exp-maze-compare", "--test 0 --json", "INVALID_ARGUMENT"},
      {"exp-maze-compare", "--bogus --json", "INVALID_ARGUMENT"},  // CLI11's
      {"exp-dog-rocks", "--seeds 1 --boards 1 --json", "", {"/seeds/0/seed"}},
      {"exp-dog-rocks", "--terrain-kind nosuch --json", "INVALID_ARGUMENT"},
      {"exp-dog-table31", "--sets a --boards 1 --picture '' --json", ""},
      {"exp-dog-table31", "--trace-dir /proc/nosuch --json", "IO"},
      {"exp-maze-learning",
       "--maze " + Brio8() + " --starts 1 --sequences 1 --baseline-starts 0 --plot " + d +
           "/learning.png --json",
       "",
       {"/seed"}},
      {"exp-maze-learning", "--maze " + d + "/nameless.json --json", "INVALID_ARGUMENT"},
      {"exp-maze-sweep",
       "--setting speed2 --random 0 --board " + Brio8() + " --starts 1 --window 1 --json",
       "",
       {"/seed"}},
      {"exp-maze-sweep", "--starts 10 --window 20 --json", "INVALID_ARGUMENT"},
      {"exp-dog-barrier",
       "--terrain-seed 7 --seeds 0 --crossing-height 0.15 --front-after 0.09 --front-before 0.05 "
       "--margin 0.02 --approach-stance 0.08 --hover 0.07 --min-clearance 0.002 --hind-after 0.05 "
       "--hind-before 0.08 --front-beyond 0.15 --json",
       ""},
      {"exp-dog-barrier", "--boards 0 --json", "INVALID_ARGUMENT"},
      {"exp-transfer", "--basis --json", ""},
      {"exp-transfer", "--json", "INVALID_ARGUMENT"},
      {"exp-transfer", "--terrain-file no-such-course.pcd --start 0.15,0,0 --goal 2.3,0 --json",
       "NOT_FOUND"},
      {"exp-transfer",
       "--terrain-file no-such-course.pcd --start 0.15,0,0 --goal 2.3,0 --seeds 101 --json",
       "INVALID_ARGUMENT"},
      {"exp-transfer",
       "--modified --only modular-rocks-2b-s1-crawl --json",
       "",
       {"/modified/courses/0/replace_seed"}},
      {"exp-transfer", "--modified --only gap-1b-s1 --json", "INVALID_ARGUMENT"},
      {"exp-transfer", "--cases gap-raised --only gap-1b-s1 --json", ""},
      {"exp-transfer", "--cases nosuch --json", "INVALID_ARGUMENT"},
      {"exp-demos", "--only gap-1b-s1 --seeds 1 --no-baseline --json", ""},
      {"exp-demos", "--only nosuch --json", "NOT_FOUND"},
      {"exp-transfer-batch", "--only gap-1b-s1 --terrains 1 --boards 1 --no-search --json", ""},
      {"exp-transfer-batch", "--terrains 0 --json", "INVALID_ARGUMENT"},
      {"exp-faults", "kill9 --rounds 1 --kinds add --json", "", {"/seed"}},
      {"exp-faults", "kill9 --kinds nosuch --json", "INVALID_ARGUMENT"},
      {"exp-faults", "diskfull --limit fsize --mib 4 --json", ""},
      {"exp-faults", "loss --permille 2000 --json", "INVALID_ARGUMENT"},
      {"exp-faults", "flood --mib 100 --json", "INVALID_ARGUMENT"},
  };
  ExpectEveryCommandCovered(
      JsonExperiments(d), cases,
      {{"exp-maze-compare",
        "a run takes a minute; its document's seed is checked in maze_experiment_compare_tests"}});
  for (const Case& c : cases) RunCase(d, c);
}

}  // namespace
}  // namespace trajlib
