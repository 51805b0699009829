// exp-dog-rocks: the figure "modular rocks with a given footstep sequence" — per seed,
// plan a crossing with the footstep planner, fix the plan, execute it in the MuJoCo world.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clients/common/command_line.h"
#include "clients/common/json_output.h"
#include "drivers/dog/io/point_cloud_io.h"
#include "drivers/dog/sim/demo_script.h"
#include "tests/experiments/dog/demo_crawl.h"
#include "tests/experiments/dog/rocks_crossing.h"

namespace {

using json = nlohmann::json;
namespace dog = trajlib::dog;

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

int Fail(const trajlib::Status& s, bool as_json) {
  return trajlib::client::ReportError("exp-dog-rocks", s, as_json);
}

// The steps file of `trajlib-dog walk --steps` (clients/dog/README.md), with z so that the
// targets are exactly the planned foot centres.
json StepsJson(const std::vector<trajlib::dog::sim::Footstep>& steps) {
  json list = json::array();
  for (const auto& s : steps) {
    list.push_back({{"leg", std::string(dog::LegName(s.leg))},
                    {"x", s.target.x()},
                    {"y", s.target.y()},
                    {"z", s.target.z()}});
  }
  return json{{"steps", list}};
}

// `v` as the shortest decimal that reads back to it (for the script's note).
std::string Num(double v) {
  char buf[32] = "";
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

constexpr double kRockMaxSlope = 0.35;  // rad, 20°
double options_default_slope() { return dog::FootholdCostParams{}.max_slope; }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "exp-dog-rocks: the LittleDog rocks-crossing figure. For seeds 1..N: generate "
      "the seeded course, plan a footstep sequence across it with the ARA* footstep planner "
      "(server/dog) from the standing stance at the course start to a goal beyond the last "
      "board, and execute that fixed ('given') sequence in the MuJoCo world with the "
      "disturbances trajlib-dog walk uses (servo and motion-capture noise, seeded)."};
  int seeds = 10, boards = 2;
  bool as_json = false, bumpers = false;
  std::string kind_name = "modular-rocks", steps_file, terrain_file, script_file;
  std::uint64_t write_seed = 1;
  std::uint64_t expansions = 20000;
  app.add_option("--seeds", seeds, "run seeds 1..N")->check(CLI::Range(1, 1000));
  app.add_option("--boards", boards, "boards of 0.6 m in the course")->check(CLI::Range(1, 8));
  app.add_option("--terrain-kind", kind_name,
                 "flat|modular-rocks|truncated-rocks|slopes|gap|barrier");
  app.add_option("--expansions", expansions, "planner budget per seed (ARA* expansions)");
  // On rocks the planner's default 30° lets feet stand on rock flanks of 28°, from which stance
  // feet slid off when the load shifted; 20° is the default there (chosen by this experiment;
  // see tests/experiments/RESULTS.md). Other kinds keep the planner's default (ramps up
  // to 25°).
  double max_slope = -1, slope_weight = 1.0;
  app.add_option("--max-slope", max_slope,
                 "planner: steepest foothold (rad; default 0.35 on rocks, else the planner's)");
  app.add_option("--slope-weight", slope_weight, "planner: weight of the slope cost");
  double support_weight = dog::FootstepPlannerParams{}.support_weight;
  app.add_option("--support-weight", support_weight,
                 "planner: cost per cm of next in-circle below the preferred 4.5 cm")
      ->capture_default_str();
  // The executor settings that crossed most: a bounded reach drop and the bumpers (see
  // tests/experiments/RESULTS.md).
  double drop_rate = 0.1;
  app.add_option("--reach-drop-rate", drop_rate,
                 "executor: StepParams::reach_drop_rate (m/s; inf = unbounded)");
  bumpers = true;
  app.add_flag("!--no-bumpers", bumpers, "no appendix E virtual bumpers during execution");
  app.add_flag("--bumpers", bumpers, "appendix E virtual bumpers during execution (default)");
  app.add_option("--write-steps", steps_file,
                 "write the planned sequence of --write-seed as a trajlib-dog walk steps file");
  app.add_option("--write-terrain", terrain_file,
                 "write the course of --write-seed as PCD (for trajlib-dog walk --terrain)");
  app.add_option("--write-script", script_file,
                 "write the planned footholds of --write-seed as a trajlib-dog demo script "
                 "(shift, lift, carry, down per step), its course named by kind, boards and seed");
  app.add_option("--write-seed", write_seed, "the seed --write-steps/--write-terrain write");
  dog::CrawlScriptParams script_params;
  app.add_option("--script-clearance", script_params.clearance,
                 "the written script's swing: the carried foot centre above the highest terrain "
                 "within a foot radius of its straight way (m)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.1));
  std::string script_label = "crawl";
  app.add_option("--script-label", script_label,
                 "the last part of the written script's name (KIND-Bb-sSEED-LABEL)")
      ->capture_default_str();
  std::vector<double> start_pose, goal_xy;
  app.add_option("--start", start_pose,
                 "start trunk pose x,y,yaw (m, m, rad; default: the course start facing +x)")
      ->delimiter(',')
      ->expected(3);
  app.add_option("--goal", goal_xy,
                 "goal centre of the feet x,y (m; default: 0.15 m beyond the last board, y = 0)")
      ->delimiter(',')
      ->expected(2);
  double physics_resolution = trajlib::dog::sim::MjcfOptions{}.hfield_resolution;
  app.add_option("--physics-resolution", physics_resolution,
                 "spacing of MuJoCo's heightfield, m (0: the course's own 5 mm)")
      ->capture_default_str();
  app.add_flag("--json", as_json, "print the results as one JSON object");
  if (const auto exit = trajlib::client::ParseCommandLine(app, argc, argv, "exp-dog-rocks")) {
    return *exit;
  }

  trajlib::StatusOr<dog::TerrainKind> kind = dog::ParseTerrainKind(kind_name);
  if (!kind.ok()) return Fail(kind.status(), as_json);
  dog::CrossingOptions options;
  options.physics_resolution = physics_resolution;
  options.kind = *kind;
  options.terrain.boards = boards;
  options.limits.max_expansions = expansions;
  options.walk.bumpers = bumpers;
  options.walk.step.reach_drop_rate = drop_rate;
  const bool rocks =
      *kind == dog::TerrainKind::kModularRocks || *kind == dog::TerrainKind::kTruncatedRocks;
  if (max_slope <= 0) max_slope = rocks ? kRockMaxSlope : options_default_slope();
  options.planner.foothold.max_slope = max_slope;
  options.planner.foothold.slope_weight = slope_weight;
  options.planner.support_weight = support_weight;
  if (start_pose.size() == 3) {
    options.start = dog::CrossingStartPose{start_pose[0], start_pose[1], start_pose[2]};
  }
  if (goal_xy.size() == 2) options.goal = Eigen::Vector2d(goal_xy[0], goal_xy[1]);
  const dog::CrossingStartPose start = dog::CrossingStart(options);
  const Eigen::Vector2d goal = dog::CrossingGoal(options);

  std::fprintf(stderr,
               "exp-dog-rocks: %s, %d board(s) + %.2f m flat run-out, start (%.3f, %.3f) yaw "
               "%.3f rad, goal (%.3f, %.3f) m, max foothold slope %.3f rad, bumpers %s; the "
               "sequence is the planner's output, fixed before execution\n",
               kind_name.c_str(), boards, options.runout, start.x, start.y, start.yaw, goal.x(),
               goal.y(), max_slope, bumpers ? "on" : "off");
  json rows = json::array();
  std::vector<double> all_errors;
  int crossed = 0, fell = 0;
  double sim_total = 0, cpu_total = 0, setup_total = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    trajlib::StatusOr<dog::CrossingResult> r = dog::RunCrossing(seed, options);
    if (!r.ok()) return Fail(r.status(), as_json);
    const dog::sim::WalkResult& w = r->walk;
    const double sim_s = w.time_s + options.walk.settle_time;
    const double rtf = dog::sim::RealtimeFactor(sim_s, w.cpu_s);
    const double stepping_rtf = dog::sim::RealtimeFactor(sim_s, w.cpu_s - w.setup_cpu_s);
    if (r->crossed()) ++crossed;
    if (w.fell) ++fell;
    if (r->executed) {
      sim_total += sim_s;
      cpu_total += w.cpu_s;
      setup_total += w.setup_cpu_s;
    }
    all_errors.insert(all_errors.end(), w.foot_errors_m.begin(), w.foot_errors_m.end());
    std::fprintf(stderr,
                 "exp-dog-rocks: seed %d: plan %s, %zu steps (%.2f s, eps %.1f); %s after %.1f s "
                 "sim, %d/%zu steps, foot error median %.4f max %.4f m, %.0fx real time (%.0fx "
                 "stepping, bumper mesh %.2f s)\n",
                 seed, dog::PlannerStatusName(r->plan.status), r->plan.steps.size(),
                 r->plan.seconds, r->plan.epsilon,
                 !r->executed ? "not executed"
                 : w.reached  ? "reached"
                 : w.fell     ? "FELL"
                              : "stopped",
                 w.time_s, w.steps, r->steps.size(), w.median_foot_error_m, w.max_foot_error_m, rtf,
                 stepping_rtf, w.setup_cpu_s);
    rows.push_back({{"seed", trajlib::client::IdJson(static_cast<std::uint64_t>(seed))},
                    {"plan_status", dog::PlannerStatusName(r->plan.status)},
                    {"planned_steps", r->plan.steps.size()},
                    {"plan_s", r->plan.seconds},
                    {"executed", r->executed},
                    {"reached", w.reached},
                    {"fell", w.fell},
                    {"steps_done", w.steps},
                    {"sim_time_s", w.time_s},
                    {"median_foot_error_m", w.median_foot_error_m},
                    {"max_foot_error_m", w.max_foot_error_m},
                    {"realtime_factor", rtf},
                    {"stepping_realtime_factor", stepping_rtf},
                    {"setup_cpu_s", w.setup_cpu_s}});
    if (static_cast<std::uint64_t>(seed) == write_seed) {
      if (!steps_file.empty()) {
        std::ofstream out(steps_file);
        out << StepsJson(r->steps).dump(1) << '\n';
        if (!out) return Fail(trajlib::Status::Io(steps_file + ": cannot write"), as_json);
      }
      if (!script_file.empty() && !r->plan.stances.empty()) {
        // The trunk as the world stands it at the start: over the feet at the home height.
        const dog::Vector12d& feet = r->plan.stances.front().feet;
        Eigen::Isometry3d trunk = Eigen::Isometry3d::Identity();
        trunk.linear() = Eigen::AngleAxisd(start.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        for (dog::Leg leg : dog::kAllLegs) trunk.translation() += 0.25 * feet.segment<3>(3 * leg);
        trunk.translation().z() += dog::kHomeTrunkHeight - dog::kFootRadius;
        int refused = 0;
        dog::sim::DemoScript script =
            dog::CrawlScript(r->course, trunk, feet, r->steps, script_params, &refused);
        if (refused > 0) {
          std::fprintf(stderr, "exp-dog-rocks: %d step(s) of the script stay unreachable\n",
                       refused);
        }
        script.name = kind_name + "-" + std::to_string(boards) + "b-s" + std::to_string(seed) +
                      "-" + script_label;
        std::string where;
        if (expansions != dog::CrossingOptions::DefaultLimits().max_expansions) {
          where += " --expansions " + std::to_string(expansions);
        }
        if (options.start.has_value()) {
          where += " --start " + Num(start.x) + "," + Num(start.y) + "," + Num(start.yaw);
        }
        if (options.goal.has_value()) where += " --goal " + Num(goal.x()) + "," + Num(goal.y());
        if (script_params.clearance != dog::CrawlScriptParams{}.clearance) {
          where += " --script-clearance " + Num(script_params.clearance);
        }
        script.note = "generated by exp-dog-rocks --boards " + std::to_string(boards) +
                      " --terrain-kind " + kind_name + " --write-seed " + std::to_string(seed) +
                      where +
                      ": the footstep planner's footholds, each reached by shift, lift, carry, "
                      "down";
        script.terrain = dog::sim::DemoTerrain{kind_name, boards, static_cast<std::uint64_t>(seed),
                                               options.runout, options.terrain.resolution};
        script.start = dog::sim::DemoStart{start.x, start.y, start.yaw};
        std::ofstream out(script_file);
        out << dog::sim::DemoScriptToJson(script);
        if (!out) return Fail(trajlib::Status::Io(script_file + ": cannot write"), as_json);
      }
      if (!terrain_file.empty()) {
        const trajlib::Status s = dog::SaveHeightmapPcd(r->course, terrain_file);
        if (!s.ok()) return Fail(s, as_json);
      }
    }
  }
  const double median_all = Median(all_errors);
  const double max_all =
      all_errors.empty() ? 0.0 : *std::max_element(all_errors.begin(), all_errors.end());
  const double rtf_all = dog::sim::RealtimeFactor(sim_total, cpu_total);
  const double stepping_all = dog::sim::RealtimeFactor(sim_total, cpu_total - setup_total);
  if (as_json) {
    json j{{"terrain_kind", kind_name},
           {"boards", boards},
           {"runout_m", options.runout},
           {"start", {{"x", start.x}, {"y", start.y}, {"yaw", start.yaw}}},
           {"goal", {{"x", goal.x()}, {"y", goal.y()}}},
           {"sequence", "footstep planner output, fixed before execution"},
           {"disturbances", "servo noise 0.005 rad, mocap noise 0.5 mm / 2 mrad, seeded"},
           {"bumpers", bumpers},
           {"max_slope_rad", max_slope},
           {"seeds", rows},
           {"crossed", crossed},
           {"fell", fell},
           {"runs", seeds},
           {"median_foot_error_m", median_all},
           {"max_foot_error_m", max_all},
           {"realtime_factor", rtf_all},
           {"stepping_realtime_factor", stepping_all}};
    trajlib::client::PrintJson(j);
  } else {
    std::printf("given sequence = footstep planner output, fixed before execution\n");
    std::printf("%4s %-20s %6s %7s %5s %8s %10s %10s %7s\n", "seed", "plan", "steps", "reached",
                "fell", "sim_s", "med_err_m", "max_err_m", "rtf");
    for (const json& row : rows) {
      std::printf("%4s %-20s %6d %7s %5s %8.1f %10.4f %10.4f %7.0f\n",
                  row["seed"].get<std::string>().c_str(),
                  row["plan_status"].get<std::string>().c_str(), row["planned_steps"].get<int>(),
                  row["reached"].get<bool>() ? "yes" : "no", row["fell"].get<bool>() ? "yes" : "no",
                  row["sim_time_s"].get<double>(), row["median_foot_error_m"].get<double>(),
                  row["max_foot_error_m"].get<double>(), row["realtime_factor"].get<double>());
    }
    std::printf(
        "crossed without falling: %d/%d (fell %d); foot error over all steps: median %.4f m, "
        "max %.4f m; %.0fx real time (%.0fx stepping, without building the bumpers' terrain "
        "mesh)\n",
        crossed, seeds, fell, median_all, max_all, rtf_all, stepping_all);
  }
  return 0;
}
