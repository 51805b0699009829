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
#include "tests/experiments/common/own_server.h"
#include "clients/dog/dog_run.h"
#include "clients/dog/dog_run_json.h"
#include "drivers/dog/io/run_trace.h"
#include "drivers/dog/sim/dog_world.h"
#include "drivers/dog/terrain_generators.h"
#include "drivers/dog/terrain_record.h"

namespace {

using json = nlohmann::json;
using trajlib::Status;
using trajlib::StatusOr;
namespace dog = trajlib::dog;
namespace sim = trajlib::dog::sim;

int Fail(const Status& s) {
  std::fprintf(stderr, "exp-dog-table31: %s\n", s.ToString().c_str());
  return 1;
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "exp-dog-table31: thesis table 3.1 in the MuJoCo simulator. For each start set, each "
      "start is crossed sequentially (one footstep plan, replanned when the safety monitor "
      "objects) and with the step library carried over from start to start; prints planner "
      "invocations and execution times per start and summed, and the planning time."};
  int64_t domain = -1;
  uint64_t terrain_seed = 1, seed = 1;
  int boards = 2, repeats = 1;
  double plan_time = 1.0, slip_rate = 0.1;
  bool as_json = false, no_slip = false;
  std::string sets_arg = "abcd", picture = "var/exp-dog-table31-library.png", trace_dir;
  app.add_option("--domain", domain, "DDS domain of a running server (default: start one)");
  app.add_option("--terrain-seed", terrain_seed, "seed of the generated terrains")
      ->capture_default_str();
  app.add_option("--seed", seed, "base seed of the runs' disturbances")->capture_default_str();
  app.add_option("--boards", boards, "terrain boards per course")->capture_default_str();
  app.add_option("--repeats", repeats,
                 "repetitions of every set with other run seeds, each with a fresh library")
      ->capture_default_str()
      ->check(CLI::Range(1, 20));
  app.add_option("--plan-time", plan_time, "s per planner invocation")->capture_default_str();
  app.add_option("--sets", sets_arg, "which start sets to run (letters of a, b, c, d)")
      ->capture_default_str();
  app.add_flag("--no-slip", no_slip, "without seeded foot slips (servo and mocap noise only)");
  app.add_option("--slip-rate", slip_rate,
                 "foot slips per second (a push or a loss of friction on one stance foot)")
      ->capture_default_str();
  app.add_option("--picture", picture,
                 "the final library of the last set on its terrain (fig 3.9); '' for none")
      ->capture_default_str();
  app.add_option(
      "--trace-dir", trace_dir,
      "write every run's trace (steps, segments, body path) to DIR/SET-REP-START-MODE.json, "
      "for `trajlib render --run`");
  app.add_flag("--json", as_json, "print the results as one JSON object");
  CLI11_PARSE(app, argc, argv);
  if (!trace_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(trace_dir, ec);
    if (ec) return Fail(Status::Io("--trace-dir '" + trace_dir + "': " + ec.message()));
  }

  trajlib::client::OwnServer own;
  auto client = trajlib::client::ConnectOrStart(domain, "exp-dog-table31", &own);
  if (!client.ok()) return Fail(client.status());
  trajlib::client::Client& c = **client;

  dog::TerrainOptions topts;
  topts.boards = boards;
  const double course_end = boards * topts.board_size;
  const Eigen::Vector2d goal(course_end + 0.15, 0.0);
  json sets_json = json::array();
  std::FILE* out = as_json ? stderr : stdout;
  std::fprintf(out,
               "exp-dog-table31: terrain seed %llu, run seeds from %llu, %d boards, %.2f s per "
               "plan, foot slips %s/s, goal (%.2f, 0)\n",
               static_cast<unsigned long long>(terrain_seed), static_cast<unsigned long long>(seed),
               boards, plan_time, no_slip ? "0" : std::to_string(slip_rate).substr(0, 4).c_str(),
               goal.x());
  const std::string tag = std::to_string(getpid());
  int set_index = 0;
  for (const StartSet& set : Sets()) {
    ++set_index;
    if (sets_arg.find(set.name) == std::string::npos) continue;
    StatusOr<dog::Heightmap> board = dog::GenerateTerrain(set.kind, terrain_seed, topts);
    if (!board.ok()) return Fail(board.status());
    StatusOr<dog::Heightmap> terrain = dog::AppendRunout(*board, 0.3);
    if (!terrain.ok()) return Fail(terrain.status());
    const std::string terrain_name =
        "t31-" + std::string(dog::TerrainKindName(set.kind)) + "-" + std::to_string(terrain_seed);
    const Status imported = c.ImportTerrain(
        dog::TerrainToRecord(*terrain, terrain_name,
                             "generated " + std::string(dog::TerrainKindName(set.kind)) + " seed " +
                                 std::to_string(terrain_seed)),
        /*replace=*/true);
    if (!imported.ok()) return Fail(imported);
    std::fprintf(out, "\n(%s) %s: %zu starts x %d\n", set.name.c_str(), set.label.c_str(),
                 set.starts.size(), repeats);
    std::fprintf(out,
                 "start   sequential: plans  exec s  end         library: plans  exec s  "
                 "end         skipped slowed penalised\n");
    std::vector<RunRow> rows;
    dog::DogRunResult last_library;
    std::string library;
    for (int rep = 0; rep < repeats; ++rep) {
      // A fresh library per repetition, carried over from start to start within it.
      library = "t31-" + set.name + "-" + std::to_string(rep) + "-" + tag;
      (void)c.DeleteLibrary(library);
      trajlib::records::Library lib;
      lib.set_name(library);
      lib.set_robot(trajlib::records::ROBOT_DOG);
      lib.set_kind("step");
      lib.set_environment_id(terrain_name);
      lib.set_description("exp-dog-table31 set " + set.name);
      if (StatusOr<uint64_t> made = c.CreateLibrary(lib); !made.ok()) return Fail(made.status());
      for (size_t i = 0; i < set.starts.size(); ++i) {
        RunRow row;
        for (dog::RunMode mode : {dog::RunMode::kSequential, dog::RunMode::kLibrary}) {
          sim::WorldOptions wo;
          wo.seed =
              seed + 1000 * static_cast<uint64_t>(rep) + 100 * static_cast<uint64_t>(set_index) + i;
          wo.disturbances.servo_noise = true;
          wo.disturbances.mocap_noise = true;
          wo.disturbances.foot_slip = !no_slip;
          wo.disturbances.slip_rate = slip_rate;
          StatusOr<sim::DogWorld> world = sim::DogWorld::Create(*terrain, wo);
          if (!world.ok()) return Fail(world.status());
          world->Reset(set.starts[i].x, set.starts[i].y, set.starts[i].yaw);
          dog::DogRunOptions o;
          o.mode = mode;
          o.library = library;
          o.terrain = terrain_name;
          o.goal = goal;
          o.plan_time_s = plan_time;
          o.step.reach_drop_rate = 0.1;  // as exp-dog-rocks and trajlib-dog run
          o.record_trace = mode == dog::RunMode::kLibrary || !trace_dir.empty();
          StatusOr<dog::DogRunResult> r = dog::DogRun(c, *world, o).Run();
          if (!r.ok()) return Fail(r.status());
          if (!trace_dir.empty()) {
            const std::string path = trace_dir + "/" + set.name + "-" + std::to_string(rep + 1) +
                                     "-" + std::to_string(i + 1) + "-" + dog::RunModeName(mode) +
                                     ".json";
            if (Status st = dog::WriteDogRunTrace(r->trace, path); !st.ok()) return Fail(st);
          }
          (mode == dog::RunMode::kSequential ? row.sequential : row.library) = *r;
        }
        std::fprintf(out, "%3d.%zu %17d %7.1f  %-11s %14d %7.1f  %-11s %7d %6d %9d\n", rep + 1,
                     i + 1, row.sequential.planner_invocations, row.sequential.execution_time_s,
                     row.sequential.end.substr(0, 11).c_str(), row.library.planner_invocations,
                     row.library.execution_time_s, row.library.end.substr(0, 11).c_str(),
                     row.library.steps_skipped, row.library.slowed, row.library.penalties);
        std::fflush(out);
        last_library = row.library;
        rows.push_back(std::move(row));
      }
    }
    int inv_seq = 0, inv_lib = 0, fell_seq = 0, fell_lib = 0, reached_seq = 0, reached_lib = 0;
    double t_seq = 0, t_lib = 0, plan_seq = 0, plan_lib = 0;
    // Starts where both modes reached the goal (the thesis excluded runs that fell).
    int both = 0, both_inv_seq = 0, both_inv_lib = 0;
    // What bounds the ratios on this set: library runs that needed a plan at their outset (the
    // lookup by global foot positions had no usable stored step there), and the fastest
    // crossing of the set by either mode.
    int lib_plan_at_0 = 0, lib_plan_at_1 = 0, lib_plan_later = 0, lib_no_plan = 0;
    double fastest = std::numeric_limits<double>::infinity();
    double both_t_seq = 0, both_t_lib = 0;
    json starts = json::array();
    for (const RunRow& r : rows) {
      inv_seq += r.sequential.planner_invocations;
      inv_lib += r.library.planner_invocations;
      t_seq += r.sequential.execution_time_s;
      t_lib += r.library.execution_time_s;
      plan_seq += r.sequential.planning_time_s;
      plan_lib += r.library.planning_time_s;
      fell_seq += r.sequential.fell ? 1 : 0;
      fell_lib += r.library.fell ? 1 : 0;
      reached_seq += r.sequential.reached ? 1 : 0;
      reached_lib += r.library.reached ? 1 : 0;
      const int first_plan = FirstPlanStep(r.library);
      if (first_plan < 0) {
        ++lib_no_plan;
      } else if (first_plan == 0) {
        ++lib_plan_at_0;
      } else if (first_plan == 1) {
        ++lib_plan_at_1;
      } else {
        ++lib_plan_later;
      }
      for (const dog::DogRunResult* run : {&r.sequential, &r.library}) {
        if (run->reached) fastest = std::min(fastest, run->execution_time_s);
      }
      if (r.sequential.reached && r.library.reached) {
        ++both;
        both_inv_seq += r.sequential.planner_invocations;
        both_inv_lib += r.library.planner_invocations;
        both_t_seq += r.sequential.execution_time_s;
        both_t_lib += r.library.execution_time_s;
      }
      starts.push_back({{"sequential", dog::DogRunResultJson(r.sequential)},
                        {"library", dog::DogRunResultJson(r.library)}});
    }
    std::fprintf(out, "  sum %17d %7.1f  %d/%zu reached %8d %7.1f  %d/%zu reached\n", inv_seq,
                 t_seq, reached_seq, rows.size(), inv_lib, t_lib, reached_lib, rows.size());
    std::fprintf(out,
                 "  library / sequential: invocations %.2f, execution time %.2f; planning time "
                 "%.1f s sequential, %.1f s library; falls %d / %d\n",
                 inv_seq > 0 ? static_cast<double>(inv_lib) / inv_seq : 0.0,
                 t_seq > 0 ? t_lib / t_seq : 0.0, plan_seq, plan_lib, fell_seq, fell_lib);
    std::fprintf(out,
                 "  library runs' first plan: before step 1: %d, before step 2: %d, later: %d, "
                 "none: %d\n",
                 lib_plan_at_0, lib_plan_at_1, lib_plan_later, lib_no_plan);
    const double ideal_time_ratio = t_seq > 0 && std::isfinite(fastest)
                                        ? fastest * static_cast<double>(rows.size()) / t_seq
                                        : 0.0;
    if (std::isfinite(fastest)) {
      std::fprintf(out,
                   "  fastest crossing %.1f s; were every library run that fast, execution time "
                   "%.2f\n",
                   fastest, ideal_time_ratio);
    }
    std::fprintf(out,
                 "  on the %d starts both modes crossed: invocations %d / %d = %.2f, execution "
                 "time %.1f / %.1f s = %.2f\n",
                 both, both_inv_lib, both_inv_seq,
                 both_inv_seq > 0 ? static_cast<double>(both_inv_lib) / both_inv_seq : 0.0,
                 both_t_lib, both_t_seq, both_t_seq > 0 ? both_t_lib / both_t_seq : 0.0);
    sets_json.push_back({{"set", set.name},
                         {"terrain", set.label},
                         {"terrain_kind", dog::TerrainKindName(set.kind)},
                         {"starts", rows.size()},
                         {"invocations_sequential", inv_seq},
                         {"invocations_library", inv_lib},
                         {"execution_time_sequential_s", t_seq},
                         {"execution_time_library_s", t_lib},
                         {"planning_time_sequential_s", plan_seq},
                         {"planning_time_library_s", plan_lib},
                         {"reached_sequential", reached_seq},
                         {"reached_library", reached_lib},
                         {"fell_sequential", fell_seq},
                         {"fell_library", fell_lib},
                         {"library_first_plan_before_step_1", lib_plan_at_0},
                         {"library_first_plan_before_step_2", lib_plan_at_1},
                         {"library_first_plan_later", lib_plan_later},
                         {"library_no_plan", lib_no_plan},
                         {"fastest_crossing_s", std::isfinite(fastest) ? json(fastest) : json()},
                         {"execution_time_ratio_at_fastest", ideal_time_ratio},
                         {"both_reached", both},
                         {"both_invocations_sequential", both_inv_seq},
                         {"both_invocations_library", both_inv_lib},
                         {"both_execution_time_sequential_s", both_t_seq},
                         {"both_execution_time_library_s", both_t_lib},
                         {"per_start", starts}});

    if (!picture.empty() && set.name == std::string(1, sets_arg.back())) {
      StatusOr<trajlib::records::LibraryFile> file = c.ExportLibrary(library);
      if (!file.ok()) return Fail(file.status());
      const std::filesystem::path p(picture);
      if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
      const std::string title = "table 3.1 (" + set.name + ") " + set.label +
                                ": the library after " + std::to_string(set.starts.size()) +
                                " starts, " + std::to_string(file->trajectories_size()) + " plans";
      const Status drawn =
          trajlib::cli::RenderDogPicture(*terrain, &*file, nullptr, goal, 0.05, title, picture);
      if (!drawn.ok()) return Fail(drawn);
      std::string run_picture = picture;
      const size_t dot = run_picture.rfind('.');
      run_picture.insert(dot == std::string::npos ? run_picture.size() : dot, "-last-run");
      const Status run_drawn = trajlib::cli::RenderDogPicture(
          *terrain, &*file, &last_library.trace, goal, 0.05,
          "table 3.1 (" + set.name + ") last start, library mode: " + last_library.end,
          run_picture);
      if (!run_drawn.ok()) return Fail(run_drawn);
      std::fprintf(out, "  pictures: %s, %s\n", picture.c_str(), run_picture.c_str());
    }
  }
  if (as_json) std::cout << json{{"sets", sets_json}}.dump() << std::endl;
  return 0;
}
