// exp-dog-table31: thesis table 3.1 in the simulator. On four start sets (modular rocks with 5
// similar starts, truncated rocks with 3, slopes with 4, modular rocks with 5 starts far apart)
// the LittleDog crosses the terrain from each start twice through a trajlib-server (its own on
// a temporary store unless --domain names one): sequentially (one plan, replanned when the
// safety monitor objects) and with the step library (carried over from start to start), and
// the planner invocations and execution times are compared.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "clients/cli/dog_render.h"
#include "clients/common/client.h"
#include "clients/common/command_line.h"
#include "clients/common/json_output.h"
#include "clients/dog/dog_run.h"
#include "clients/dog/dog_run_json.h"
#include "drivers/dog/io/run_trace.h"
#include "drivers/dog/sim/dog_world.h"
#include "drivers/dog/terrain_generators.h"
#include "drivers/dog/terrain_record.h"
#include "tests/experiments/common/own_server.h"

namespace {

using json = nlohmann::json;
using trajlib::Status;
using trajlib::StatusOr;
namespace dog = trajlib::dog;
namespace sim = trajlib::dog::sim;

int Fail(const Status& s, bool as_json) {
  return trajlib::client::ReportError("exp-dog-table31", s, as_json);
}

struct Start {
  double x, y, yaw;
};

struct StartSet {
  std::string name;  ///< "a".."d" as in the thesis
  dog::TerrainKind kind;
  std::string label;
  std::vector<Start> starts;
};

// The thesis chose starts "to allow for similar paths" (a-c) and, for d, "deliberately chosen
// to be far apart"; these are ours, around the course start (0.15, 0).
std::vector<StartSet> Sets() {
  return {
      {"a",
       dog::TerrainKind::kModularRocks,
       "modular rocks",
       {{0.15, 0.0, 0.0},
        {0.15, 0.03, 0.0},
        {0.15, -0.03, 0.0},
        {0.13, 0.015, 0.05},
        {0.17, -0.015, -0.05}}},
      {"b",
       dog::TerrainKind::kTruncatedRocks,
       "truncated rocks",
       {{0.15, 0.0, 0.0}, {0.15, 0.03, 0.05}, {0.15, -0.03, -0.05}}},
      {"c",
       dog::TerrainKind::kSlopes,
       "slopes",
       {{0.15, 0.0, 0.0}, {0.15, 0.02, 0.0}, {0.15, -0.02, 0.0}, {0.14, 0.01, 0.05}}},
      {"d",
       dog::TerrainKind::kModularRocks,
       "modular rocks, starts far apart",
       {{0.15, -0.12, 0.15},
        {0.15, 0.12, -0.15},
        {0.15, 0.0, 0.0},
        {0.13, -0.06, 0.1},
        {0.17, 0.08, -0.1}}},
  };
}

struct RunRow {
  dog::DogRunResult sequential;
  dog::DogRunResult library;
};

/// The step before which a run first asked the planner (0: before its first step), or -1.
int FirstPlanStep(const dog::DogRunResult& r) {
  for (size_t i = 0; i < r.trace.steps.size(); ++i) {
    if (r.trace.steps[i].planned) return static_cast<int>(i);
  }
  // A run that planned and then ended before it stepped.
  return r.planner_invocations > 0 ? static_cast<int>(r.trace.steps.size()) : -1;
}

/// The command line; the initial values are the defaults that --help shows.
struct Options {
  int64_t domain = -1;  ///< DDS domain of a running server; -1 starts our own
  uint64_t terrain_seed = 1, seed = 1;
  int boards = 2, repeats = 1;
  double plan_time = 1.0, slip_rate = 0.1;  ///< s per planner invocation; slips per s
  bool as_json = false, no_slip = false;
  /// Letters of the start sets to run; they run in Sets() order, the last letter names the set
  /// whose library --picture draws.
  std::string sets = "abcd";
  std::string picture = "var/exp-dog-table31-library.png";  ///< "" for none
  std::string trace_dir;                                    ///< "" for no traces
};

/// Registers every option of exp-dog-table31 on `app`, bound to the fields of `o`.
void AddOptions(CLI::App& app, Options* o) {
  app.add_option("--domain", o->domain, "DDS domain of a running server (default: start one)");
  app.add_option("--terrain-seed", o->terrain_seed, "seed of the generated terrains")
      ->capture_default_str();
  app.add_option("--seed", o->seed, "base seed of the runs' disturbances")->capture_default_str();
  app.add_option("--boards", o->boards, "terrain boards per course")->capture_default_str();
  app.add_option("--repeats", o->repeats,
                 "repetitions of every set with other run seeds, each with a fresh library")
      ->capture_default_str()
      ->check(CLI::Range(1, 20));
  app.add_option("--plan-time", o->plan_time, "s per planner invocation")->capture_default_str();
  app.add_option("--sets", o->sets, "which start sets to run (letters of a, b, c, d)")
      ->capture_default_str();
  app.add_flag("--no-slip", o->no_slip, "without seeded foot slips (servo and mocap noise only)");
  app.add_option("--slip-rate", o->slip_rate,
                 "foot slips per second (a push or a loss of friction on one stance foot)")
      ->capture_default_str();
  app.add_option("--picture", o->picture,
                 "the final library of the last set on its terrain (fig 3.9); '' for none")
      ->capture_default_str();
  app.add_option(
      "--trace-dir", o->trace_dir,
      "write every run's trace (steps, segments, body path) to DIR/SET-REP-START-MODE.json, "
      "for `trajlib render --run`");
  app.add_flag("--json", o->as_json, "print the results as one JSON object");
}

/// What every run of the experiment shares: the options, the server, the course and the output.
struct Experiment {
  const Options& opts;
  trajlib::client::Client& client;
  dog::TerrainOptions topts;  ///< the generator's options, with opts.boards boards
  Eigen::Vector2d goal;       ///< m, 0.15 past the course end, on its centre line
  std::FILE* out;             ///< stdout, or stderr when the JSON goes to stdout
  std::string tag;            ///< makes this process's library names unique on the server
};

/// One set's terrain as imported into the server.
struct SetTerrain {
  dog::Heightmap heightmap;  ///< the generated boards with a 0.3 m runout
  std::string name;          ///< its environment id on the server
};

/// Generates the terrain of `set` and imports it into the server, replacing one of the same name.
StatusOr<SetTerrain> ImportSetTerrain(const Experiment& e, const StartSet& set) {
  TRAJLIB_ASSIGN_OR_RETURN(dog::Heightmap board,
                           dog::GenerateTerrain(set.kind, e.opts.terrain_seed, e.topts));
  SetTerrain t;
  TRAJLIB_ASSIGN_OR_RETURN(t.heightmap, dog::AppendRunout(board, 0.3));
  const std::string kind(dog::TerrainKindName(set.kind));
  const std::string seed = std::to_string(e.opts.terrain_seed);
  t.name = "t31-" + kind + "-" + seed;
  TRAJLIB_RETURN_IF_ERROR(e.client.ImportTerrain(
      dog::TerrainToRecord(t.heightmap, t.name, "generated " + kind + " seed " + seed),
      /*replace=*/true));
  return t;
}

/// Creates an empty step library for repetition `rep` of `set` (deleting any left of that name)
/// and returns its name.
StatusOr<std::string> CreateRepLibrary(const Experiment& e, const StartSet& set, int rep,
                                       const SetTerrain& terrain) {
  const std::string library = "t31-" + set.name + "-" + std::to_string(rep) + "-" + e.tag;
  (void)e.client.DeleteLibrary(library);
  trajlib::records::Library lib;
  lib.set_name(library);
  lib.set_robot(trajlib::records::ROBOT_DOG);
  lib.set_kind("step");
  lib.set_environment_id(terrain.name);
  lib.set_description("exp-dog-table31 set " + set.name);
  TRAJLIB_RETURN_IF_ERROR(e.client.CreateLibrary(lib).status());
  return library;
}

/// Where one run starts and which library it uses.
struct RunSpot {
  const StartSet& set;
  int set_index;  ///< 1-based position of the set in Sets()
  int rep;        ///< 0-based repetition
  size_t start;   ///< 0-based index into set.starts
  const SetTerrain& terrain;
  const std::string& library;
};

/// Crosses the terrain once from `at` in `mode`, writing the trace when --trace-dir asks.
StatusOr<dog::DogRunResult> RunOneMode(const Experiment& e, const RunSpot& at, dog::RunMode mode) {
  const Options& opts = e.opts;
  sim::WorldOptions wo;
  wo.seed = opts.seed + 1000 * static_cast<uint64_t>(at.rep) +
            100 * static_cast<uint64_t>(at.set_index) + at.start;
  wo.disturbances.servo_noise = true;
  wo.disturbances.mocap_noise = true;
  wo.disturbances.foot_slip = !opts.no_slip;
  wo.disturbances.slip_rate = opts.slip_rate;
  StatusOr<sim::DogWorld> world = sim::DogWorld::Create(at.terrain.heightmap, wo);
  if (!world.ok()) return world.status();
  const Start& s = at.set.starts[at.start];
  world->Reset(s.x, s.y, s.yaw);
  dog::DogRunOptions o;
  o.mode = mode;
  o.library = at.library;
  o.terrain = at.terrain.name;
  o.goal = e.goal;
  o.plan_time_s = opts.plan_time;
  o.step.reach_drop_rate = 0.1;  // as exp-dog-rocks and trajlib-dog run
  o.record_trace = mode == dog::RunMode::kLibrary || !opts.trace_dir.empty();
  TRAJLIB_ASSIGN_OR_RETURN(dog::DogRunResult r, dog::DogRun(e.client, *world, o).Run());
  if (!opts.trace_dir.empty()) {
    const std::string path = opts.trace_dir + "/" + at.set.name + "-" + std::to_string(at.rep + 1) +
                             "-" + std::to_string(at.start + 1) + "-" + dog::RunModeName(mode) +
                             ".json";
    TRAJLIB_RETURN_IF_ERROR(dog::WriteDogRunTrace(r.trace, path));
  }
  return r;
}

/// Runs one start sequentially, then with the library.
StatusOr<RunRow> RunStart(const Experiment& e, const RunSpot& at) {
  RunRow row;
  TRAJLIB_ASSIGN_OR_RETURN(row.sequential, RunOneMode(e, at, dog::RunMode::kSequential));
  TRAJLIB_ASSIGN_OR_RETURN(row.library, RunOneMode(e, at, dog::RunMode::kLibrary));
  return row;
}

/// Prints the table line of start `start` (0-based) of repetition `rep` (0-based) and flushes.
void PrintRow(std::FILE* out, int rep, size_t start, const RunRow& row) {
  std::fprintf(out, "%3d.%zu %17d %7.1f  %-11s %14d %7.1f  %-11s %7d %6d %9d\n", rep + 1, start + 1,
               row.sequential.planner_invocations, row.sequential.execution_time_s,
               row.sequential.end.substr(0, 11).c_str(), row.library.planner_invocations,
               row.library.execution_time_s, row.library.end.substr(0, 11).c_str(),
               row.library.steps_skipped, row.library.slowed, row.library.penalties);
  std::fflush(out);
}

/// One set's figures, summed over all its rows (starts x repetitions).
struct SetSummary {
  size_t starts = 0;  ///< rows summed
  int inv_seq = 0, inv_lib = 0, fell_seq = 0, fell_lib = 0, reached_seq = 0, reached_lib = 0;
  double t_seq = 0, t_lib = 0, plan_seq = 0, plan_lib = 0;  ///< s, execution and planning
  // Starts where both modes reached the goal (the thesis excluded runs that fell).
  int both = 0, both_inv_seq = 0, both_inv_lib = 0;
  double both_t_seq = 0, both_t_lib = 0;  ///< s
  // What bounds the ratios on this set: library runs that needed a plan at their outset (the
  // lookup by global foot positions had no usable stored step there), and the fastest
  // crossing of the set by either mode.
  int lib_plan_at_0 = 0, lib_plan_at_1 = 0, lib_plan_later = 0, lib_no_plan = 0;
  double fastest = std::numeric_limits<double>::infinity();  ///< s; infinite if none reached
  /// Library / sequential execution time were every run as fast as `fastest`; 0 if undefined.
  double ideal_time_ratio = 0;
};

/// Counts when the library run of `r` first planned into `s`.
void CountFirstPlan(const RunRow& r, SetSummary* s) {
  const int first_plan = FirstPlanStep(r.library);
  if (first_plan < 0) {
    ++s->lib_no_plan;
  } else if (first_plan == 0) {
    ++s->lib_plan_at_0;
  } else if (first_plan == 1) {
    ++s->lib_plan_at_1;
  } else {
    ++s->lib_plan_later;
  }
}

/// Sums `rows` into one summary.
SetSummary Summarize(const std::vector<RunRow>& rows) {
  SetSummary s;
  s.starts = rows.size();
  for (const RunRow& r : rows) {
    s.inv_seq += r.sequential.planner_invocations;
    s.inv_lib += r.library.planner_invocations;
    s.t_seq += r.sequential.execution_time_s;
    s.t_lib += r.library.execution_time_s;
    s.plan_seq += r.sequential.planning_time_s;
    s.plan_lib += r.library.planning_time_s;
    s.fell_seq += r.sequential.fell ? 1 : 0;
    s.fell_lib += r.library.fell ? 1 : 0;
    s.reached_seq += r.sequential.reached ? 1 : 0;
    s.reached_lib += r.library.reached ? 1 : 0;
    CountFirstPlan(r, &s);
    for (const dog::DogRunResult* run : {&r.sequential, &r.library}) {
      if (run->reached) s.fastest = std::min(s.fastest, run->execution_time_s);
    }
    if (r.sequential.reached && r.library.reached) {
      ++s.both;
      s.both_inv_seq += r.sequential.planner_invocations;
      s.both_inv_lib += r.library.planner_invocations;
      s.both_t_seq += r.sequential.execution_time_s;
      s.both_t_lib += r.library.execution_time_s;
    }
  }
  s.ideal_time_ratio = s.t_seq > 0 && std::isfinite(s.fastest)
                           ? s.fastest * static_cast<double>(rows.size()) / s.t_seq
                           : 0.0;
  return s;
}

/// Prints the summary lines of one set under its table.
void PrintSummary(std::FILE* out, const SetSummary& s) {
  std::fprintf(out, "  sum %17d %7.1f  %d/%zu reached %8d %7.1f  %d/%zu reached\n", s.inv_seq,
               s.t_seq, s.reached_seq, s.starts, s.inv_lib, s.t_lib, s.reached_lib, s.starts);
  std::fprintf(out,
               "  library / sequential: invocations %.2f, execution time %.2f; planning time "
               "%.1f s sequential, %.1f s library; falls %d / %d\n",
               s.inv_seq > 0 ? static_cast<double>(s.inv_lib) / s.inv_seq : 0.0,
               s.t_seq > 0 ? s.t_lib / s.t_seq : 0.0, s.plan_seq, s.plan_lib, s.fell_seq,
               s.fell_lib);
  std::fprintf(out,
               "  library runs' first plan: before step 1: %d, before step 2: %d, later: %d, "
               "none: %d\n",
               s.lib_plan_at_0, s.lib_plan_at_1, s.lib_plan_later, s.lib_no_plan);
  if (std::isfinite(s.fastest)) {
    std::fprintf(out,
                 "  fastest crossing %.1f s; were every library run that fast, execution time "
                 "%.2f\n",
                 s.fastest, s.ideal_time_ratio);
  }
  std::fprintf(out,
               "  on the %d starts both modes crossed: invocations %d / %d = %.2f, execution "
               "time %.1f / %.1f s = %.2f\n",
               s.both, s.both_inv_lib, s.both_inv_seq,
               s.both_inv_seq > 0 ? static_cast<double>(s.both_inv_lib) / s.both_inv_seq : 0.0,
               s.both_t_lib, s.both_t_seq, s.both_t_seq > 0 ? s.both_t_lib / s.both_t_seq : 0.0);
}

/// The JSON object of one set: its summary and every row's two runs under "per_start".
json SummaryJson(const StartSet& set, const SetSummary& s, const std::vector<RunRow>& rows) {
  json starts = json::array();
  for (const RunRow& r : rows) {
    starts.push_back({{"sequential", dog::DogRunResultJson(r.sequential)},
                      {"library", dog::DogRunResultJson(r.library)}});
  }
  return {{"set", set.name},
          {"terrain", set.label},
          {"terrain_kind", dog::TerrainKindName(set.kind)},
          {"starts", s.starts},
          {"invocations_sequential", s.inv_seq},
          {"invocations_library", s.inv_lib},
          {"execution_time_sequential_s", s.t_seq},
          {"execution_time_library_s", s.t_lib},
          {"planning_time_sequential_s", s.plan_seq},
          {"planning_time_library_s", s.plan_lib},
          {"reached_sequential", s.reached_seq},
          {"reached_library", s.reached_lib},
          {"fell_sequential", s.fell_seq},
          {"fell_library", s.fell_lib},
          {"library_first_plan_before_step_1", s.lib_plan_at_0},
          {"library_first_plan_before_step_2", s.lib_plan_at_1},
          {"library_first_plan_later", s.lib_plan_later},
          {"library_no_plan", s.lib_no_plan},
          {"fastest_crossing_s", std::isfinite(s.fastest) ? json(s.fastest) : json()},
          {"execution_time_ratio_at_fastest", s.ideal_time_ratio},
          {"both_reached", s.both},
          {"both_invocations_sequential", s.both_inv_seq},
          {"both_invocations_library", s.both_inv_lib},
          {"both_execution_time_sequential_s", s.both_t_seq},
          {"both_execution_time_library_s", s.both_t_lib},
          {"per_start", starts}};
}

/// Draws `library` on the set's terrain to --picture, and the last library run over it to the
/// same name with "-last-run" before the extension; prints both paths.
Status DrawPictures(const Experiment& e, const StartSet& set, const SetTerrain& terrain,
                    const std::string& library, const dog::DogRunResult& last_library) {
  const std::string& picture = e.opts.picture;
  TRAJLIB_ASSIGN_OR_RETURN(trajlib::records::LibraryFile file, e.client.ExportLibrary(library));
  const std::filesystem::path p(picture);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
  const std::string title = "table 3.1 (" + set.name + ") " + set.label + ": the library after " +
                            std::to_string(set.starts.size()) + " starts, " +
                            std::to_string(file.trajectories_size()) + " plans";
  TRAJLIB_RETURN_IF_ERROR(trajlib::cli::RenderDogPicture(terrain.heightmap, &file, nullptr, e.goal,
                                                         0.05, title, picture));
  std::string run_picture = picture;
  const size_t dot = run_picture.rfind('.');
  run_picture.insert(dot == std::string::npos ? run_picture.size() : dot, "-last-run");
  TRAJLIB_RETURN_IF_ERROR(trajlib::cli::RenderDogPicture(
      terrain.heightmap, &file, &last_library.trace, e.goal, 0.05,
      "table 3.1 (" + set.name + ") last start, library mode: " + last_library.end, run_picture));
  std::fprintf(e.out, "  pictures: %s, %s\n", picture.c_str(), run_picture.c_str());
  return Status::Ok();
}

/// Runs every start of `set` (the `set_index`-th of Sets(), 1-based) in both modes, --repeats
/// times, printing its table and summary; returns its JSON object.
StatusOr<json> RunSet(const Experiment& e, const StartSet& set, int set_index) {
  TRAJLIB_ASSIGN_OR_RETURN(const SetTerrain terrain, ImportSetTerrain(e, set));
  std::fprintf(e.out, "\n(%s) %s: %zu starts x %d\n", set.name.c_str(), set.label.c_str(),
               set.starts.size(), e.opts.repeats);
  std::fprintf(e.out,
               "start   sequential: plans  exec s  end         library: plans  exec s  "
               "end         skipped slowed penalised\n");
  std::vector<RunRow> rows;
  dog::DogRunResult last_library;
  std::string library;
  for (int rep = 0; rep < e.opts.repeats; ++rep) {
    // A fresh library per repetition, carried over from start to start within it.
    TRAJLIB_ASSIGN_OR_RETURN(library, CreateRepLibrary(e, set, rep, terrain));
    for (size_t i = 0; i < set.starts.size(); ++i) {
      const RunSpot at{set, set_index, rep, i, terrain, library};
      TRAJLIB_ASSIGN_OR_RETURN(RunRow row, RunStart(e, at));
      PrintRow(e.out, rep, i, row);
      last_library = row.library;
      rows.push_back(std::move(row));
    }
  }
  const SetSummary summary = Summarize(rows);
  PrintSummary(e.out, summary);
  json set_json = SummaryJson(set, summary, rows);
  if (!e.opts.picture.empty() && set.name == std::string(1, e.opts.sets.back())) {
    TRAJLIB_RETURN_IF_ERROR(DrawPictures(e, set, terrain, library, last_library));
  }
  return set_json;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "exp-dog-table31: thesis table 3.1 in the MuJoCo simulator. For each start set, each "
      "start is crossed sequentially (one footstep plan, replanned when the safety monitor "
      "objects) and with the step library carried over from start to start; prints planner "
      "invocations and execution times per start and summed, and the planning time."};
  Options opts;
  AddOptions(app, &opts);
  if (const auto exit = trajlib::client::ParseCommandLine(app, argc, argv, "exp-dog-table31")) {
    return *exit;
  }
  if (!opts.trace_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(opts.trace_dir, ec);
    if (ec) {
      return Fail(Status::Io("--trace-dir '" + opts.trace_dir + "': " + ec.message()),
                  opts.as_json);
    }
  }

  trajlib::client::OwnServer own;
  auto client = trajlib::client::ConnectOrStart(opts.domain, "exp-dog-table31", &own);
  if (!client.ok()) return Fail(client.status(), opts.as_json);
  Experiment e{opts, **client, {}, {}, opts.as_json ? stderr : stdout, std::to_string(getpid())};
  e.topts.boards = opts.boards;
  e.goal = Eigen::Vector2d(opts.boards * e.topts.board_size + 0.15, 0.0);
  std::fprintf(e.out,
               "exp-dog-table31: terrain seed %llu, run seeds from %llu, %d boards, %.2f s per "
               "plan, foot slips %s/s, goal (%.2f, 0)\n",
               static_cast<unsigned long long>(opts.terrain_seed),
               static_cast<unsigned long long>(opts.seed), opts.boards, opts.plan_time,
               opts.no_slip ? "0" : std::to_string(opts.slip_rate).substr(0, 4).c_str(),
               e.goal.x());
  json sets_json = json::array();
  int set_index = 0;
  for (const StartSet& set : Sets()) {
    ++set_index;
    if (opts.sets.find(set.name) == std::string::npos) continue;
    StatusOr<json> set_json = RunSet(e, set, set_index);
    if (!set_json.ok()) return Fail(set_json.status(), opts.as_json);
    sets_json.push_back(*std::move(set_json));
  }
  if (opts.as_json) trajlib::client::PrintJson(json{{"sets", sets_json}});
  return 0;
}
