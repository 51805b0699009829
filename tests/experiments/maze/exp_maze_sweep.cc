// exp-maze-sweep: which maze planner settings learn best on boards nobody tuned for. For each
// setting (a trajlib-server preset, optionally with more server flags) it starts a server of its
// own and, on each board (maze A, maze B and generated random mazes), grows a fresh library over
// N starts as trajlib-maze does; it reports per setting and board the successes per 10 over a
// window of starts, the median plan time and the median time to goal of the successful trials.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "clients/common/client.h"
#include "clients/common/command_line.h"
#include "clients/common/json_output.h"
#include "clients/common/progress.h"
#include "clients/maze/maze_run.h"
#include "drivers/maze/layout.h"
#include "drivers/maze/maze_generator.h"
#include "drivers/maze/simulator.h"
#include "idl/plural.h"
#include "tests/experiments/common/own_server.h"

namespace {

using json = nlohmann::json;
using trajlib::Status;
using trajlib::StatusOr;
namespace maze = trajlib::maze;
namespace mc = trajlib::maze_client;

struct Args {
  std::vector<std::string> settings = {"thesis", "speed2"};
  std::vector<std::string> board_files = {"drivers/maze/data/brio-8-holes.json",
                                          "drivers/maze/data/brio-40-holes-thin.json"};
  int random = 10;
  uint64_t random_seed = 1001;
  int starts = 60, window = 31;
  uint64_t seed = 11;
  double noise = mc::kDefaultNoise;
  double board_time_s = 0;  ///< wall-time cap per setting and board; 0: none
  std::string write_boards;
  bool as_json = false, only_random = false;
};

void AddOptions(CLI::App& app, Args* a) {
  app.add_option("--setting", a->settings,
                 "a setting: a trajlib-server --maze-planner preset, optionally followed by more "
                 "server flags and the client's --tracking KP,KD or --no-tracking (default: the "
                 "clients' default tracking), e.g. \"speed2 --heuristic-weight 5 --no-tracking\" "
                 "(repeatable)")
      ->capture_default_str();
  app.add_option("--board", a->board_files, "a maze layout JSON (repeatable)")
      ->capture_default_str();
  app.add_flag("--only-random", a->only_random, "no --board: the generated mazes alone");
  app.add_option("--random", a->random, "generated random mazes (GenerateMaze) besides the boards")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000));
  app.add_option("--random-seed", a->random_seed,
                 "seed of the first random maze; maze k has seed + k")
      ->capture_default_str();
  app.add_option("--starts", a->starts, "starts per board, one growing library")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  app.add_option("--window", a->window, "first start (1-based) of the scored window, to the last")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  app.add_option("--seed", a->seed, "seed of the runs (start i's noise from it)")
      ->capture_default_str();
  app.add_option("--noise", a->noise, "force noise, N per m/s of speed")->capture_default_str();
  app.add_option("--board-time", a->board_time_s,
                 "stop a board after this many seconds of wall time (its window then counts the "
                 "starts made; 0: no limit)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--write-boards", a->write_boards,
                 "write every board's layout JSON to this folder (to rerun one with "
                 "exp-maze-learning --maze)");
  app.add_flag("--json", a->as_json, "print one JSON document");
}

struct Board {
  std::string name;
  maze::Layout layout;
};

StatusOr<std::vector<Board>> LoadBoards(const Args& a) {
  std::vector<Board> boards;
  for (const std::string& f : a.only_random ? std::vector<std::string>{} : a.board_files) {
    TRAJLIB_ASSIGN_OR_RETURN(maze::Layout l, maze::LoadLayout(f));
    boards.push_back({l.name, std::move(l)});
  }
  for (int k = 0; k < a.random; ++k) {
    const uint64_t seed = a.random_seed + static_cast<uint64_t>(k);
    TRAJLIB_ASSIGN_OR_RETURN(maze::Layout l, maze::GenerateMaze(seed));
    boards.push_back({"random-" + std::to_string(seed), std::move(l)});
  }
  if (!a.write_boards.empty()) {
    std::filesystem::create_directories(a.write_boards);
    for (const Board& b : boards) {
      std::ofstream out(a.write_boards + "/" + b.name + ".json");
      out << maze::LayoutToJson(b.layout) << "\n";
      if (!out) return Status::Io("cannot write " + a.write_boards + "/" + b.name + ".json");
    }
  }
  return boards;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// One setting on one board.
struct Cell {
  bool initial_growth = false;  ///< the library's first plan from the start was made
  std::string error;            ///< why the run stopped, when it did
  int window_starts = 0, window_successes = 0;
  std::vector<double> plan_seconds;  ///< per growth request, s per plan
  std::vector<double> goal_seconds;  ///< board time to goal of the window's successes
  double wall_seconds = 0;
};

/// The client's part of a setting: the tracking its libraries are created with.
struct ClientSetting {
  mc::RunOptions tracking;  ///< tracking_kp/kd only
};

/// `what` names the setting and the board on the progress line.
Cell RunBoard(trajlib::client::Client& client, const Board& board, const Args& a,
              const ClientSetting& cs, const std::string& library, const std::string& what) {
  Cell cell;
  const auto started = std::chrono::steady_clock::now();
  (void)client.DeleteLibrary(library);
  trajlib::client::Progress& progress = trajlib::client::Progress::OnStderr();
  mc::RunOptions ro;
  ro.library = library;
  ro.seed = a.seed;
  ro.tracking_kp = cs.tracking.tracking_kp;
  ro.tracking_kd = cs.tracking.tracking_kd;
  ro.progress = &progress;
  mc::MazeRun run(client, board.layout, ro);
  StatusOr<mc::PrepareResult> prepared = run.Prepare();
  if (!prepared.ok()) {
    cell.error = prepared.status().ToString();
    return cell;
  }
  cell.initial_growth = true;
  if (prepared->initial_growth && prepared->grow.tried > 0) {
    cell.plan_seconds.push_back(prepared->grow.planning_s / prepared->grow.tried);
  }
  maze::SimParams params;
  params.noise = a.noise;
  for (int i = 0; i < a.starts; ++i) {
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (a.board_time_s > 0 && elapsed > a.board_time_s) {
      cell.error = "stopped after " + trajlib::Plural(i, "start") + " at the --board-time limit";
      break;
    }
    progress.Show(what + ": start " + std::to_string(i + 1) + "/" + std::to_string(a.starts));
    maze::SimulatorDriver driver(board.layout, params, mc::StartSeed(a.seed, i));
    StatusOr<mc::StartResult> r = run.RunStart(i, driver);
    if (!r.ok()) {
      cell.error = "start " + std::to_string(i + 1) + ": " + r.status().ToString();
      break;
    }
    cell.plan_seconds.insert(cell.plan_seconds.end(), r->plan_seconds.begin(),
                             r->plan_seconds.end());
    if (i + 1 >= a.window) {
      ++cell.window_starts;
      if (r->success) {
        ++cell.window_successes;
        cell.goal_seconds.push_back(r->steps * params.period);
      }
    }
  }
  progress.Clear();
  (void)client.DeleteLibrary(library);
  cell.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return cell;
}

std::vector<std::string> SplitWords(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

json CellJson(const Cell& c) {
  const int window = std::max(c.window_starts, 1);
  return {
      {"initial_growth", c.initial_growth},
      {"error", c.error},
      {"window_starts", c.window_starts},
      {"window_successes", c.window_successes},
      {"successes_per_10", 10.0 * c.window_successes / window},
      {"median_plan_s", Median(c.plan_seconds)},
      {"plans", c.plan_seconds.size()},
      {"median_time_to_goal_s", Median(c.goal_seconds)},
      {"fastest_time_to_goal_s",
       c.goal_seconds.empty() ? 0.0
                              : *std::min_element(c.goal_seconds.begin(), c.goal_seconds.end())},
      {"wall_s", c.wall_seconds}};
}

/// One setting over every board, through a server of its own started with the setting's flags.
StatusOr<json> RunSetting(const std::string& setting, const std::vector<Board>& boards,
                          const Args& a, std::FILE* out) {
  std::vector<std::string> words = SplitWords(setting);
  if (words.empty()) return Status::InvalidArgument("an empty --setting");
  // The client's flags (--tracking KP,KD, --no-tracking) come out; the rest go to the server.
  ClientSetting cs;
  std::vector<std::string> flags = {"--maze-planner", words[0]};
  for (size_t i = 1; i < words.size(); ++i) {
    if (words[i] == "--no-tracking") {
      cs.tracking.tracking_kp = cs.tracking.tracking_kd = 0;
    } else if (words[i] == "--tracking") {
      std::vector<double> kp_kd;
      std::istringstream in(i + 1 < words.size() ? words[++i] : "");
      for (std::string n; std::getline(in, n, ',');) {
        char* end = nullptr;
        kp_kd.push_back(std::strtod(n.c_str(), &end));
        if (end == n.c_str() || *end != '\0') kp_kd.push_back(-1);  // refused below
      }
      TRAJLIB_RETURN_IF_ERROR(mc::SetTracking(kp_kd, &cs.tracking));
    } else {
      flags.push_back(words[i]);
    }
  }
  trajlib::client::OwnServer own;
  TRAJLIB_ASSIGN_OR_RETURN(auto client,
                           trajlib::client::ConnectOrStart(-1, "exp-maze-sweep", &own, flags));
  json cells = json::array();
  double sum10 = 0;
  int grown = 0;
  std::vector<double> all_plans;
  for (size_t k = 0; k < boards.size(); ++k) {
    const Board& b = boards[k];
    const Cell c = RunBoard(*client, b, a, cs, "sweep-" + std::to_string(getpid()),
                            setting + ", board " + std::to_string(k + 1) + "/" +
                                std::to_string(boards.size()) + " " + b.name);
    json j = CellJson(c);
    j["board"] = b.name;
    cells.push_back(j);
    sum10 += j["successes_per_10"].get<double>();
    grown += c.initial_growth ? 1 : 0;
    all_plans.insert(all_plans.end(), c.plan_seconds.begin(), c.plan_seconds.end());
    std::fprintf(out, "%-28s %-24s %5.1f  %8.3f  %7.1f  %s\n", setting.c_str(), b.name.c_str(),
                 j["successes_per_10"].get<double>(), Median(c.plan_seconds),
                 Median(c.goal_seconds), c.error.empty() ? "" : c.error.c_str());
    std::fflush(out);
  }
  const double mean10 = boards.empty() ? 0 : sum10 / static_cast<double>(boards.size());
  std::fprintf(out, "%-28s %-24s %5.2f  %8.3f  (mean over %s; initial growth on %d)\n",
               setting.c_str(), "ALL", mean10, Median(all_plans),
               trajlib::Plural(boards.size(), "board").c_str(), grown);
  return json{{"setting", setting},
              {"tracking", {cs.tracking.tracking_kp, cs.tracking.tracking_kd}},
              {"mean_successes_per_10", mean10},
              {"initial_growth_boards", grown},
              {"median_plan_s", Median(all_plans)},
              {"boards", cells}};
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app{
      "exp-maze-sweep: maze planner settings against boards. For each --setting a trajlib-server "
      "of its own; on each board a fresh library grows over --starts starts (seeded noise, as "
      "trajlib-maze); prints successes per 10 over the window, the median plan time (s per "
      "plan) and the median board time to goal of the window's successes."};
  AddOptions(app, &a);
  if (const auto exit = trajlib::client::ParseCommandLine(app, argc, argv, "exp-maze-sweep")) {
    return *exit;
  }
  // Every error: its line on stderr and, with --json, its document on stdout.
  auto fail = [&a](const Status& s) {
    return trajlib::client::ReportError("exp-maze-sweep", s, a.as_json);
  };
  if (a.window > a.starts) {
    return fail(Status::InvalidArgument("--window is after the last start"));
  }
  StatusOr<std::vector<Board>> boards = LoadBoards(a);
  if (!boards.ok()) return fail(boards.status());
  std::FILE* out = a.as_json ? stderr : stdout;
  std::fprintf(out,
               "exp-maze-sweep: %s, starts 1-%d scored from %d, seed %llu, noise %g\n"
               "%-28s %-24s %5s  %8s  %7s\n",
               trajlib::Plural(boards->size(), "board").c_str(), a.starts, a.window,
               static_cast<unsigned long long>(a.seed), a.noise, "setting", "board", "per10",
               "plan s", "goal s");
  json settings = json::array();
  for (const std::string& s : a.settings) {
    StatusOr<json> r = RunSetting(s, *boards, a, out);
    if (!r.ok()) return fail(r.status().WithContext("setting '" + s + "'"));
    settings.push_back(*r);
  }
  if (a.as_json) {
    trajlib::client::PrintJson(json{{"starts", a.starts},
                                    {"window", a.window},
                                    {"seed", trajlib::client::IdJson(a.seed)},
                                    {"noise", a.noise},
                                    {"settings", settings}},
                               2);
  }
  return 0;
}
