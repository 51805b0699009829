// exp-dog-barrier: the barrier demonstration — generate the joystick script that crawls over a
// seeded jersey-barrier course (demo_barrier.h), check it, run it in the MuJoCo world for world
// seeds 1..N and report falls, steps, touchdowns and how close the trunk and legs came to the
// terrain.
#include <CLI/CLI.hpp>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "clients/common/command_line.h"
#include "clients/common/json_output.h"
#include "drivers/dog/kinematics.h"
#include "drivers/dog/recording_check.h"
#include "drivers/dog/sim/demo_player.h"
#include "drivers/dog/sim/demo_script.h"
#include "drivers/dog/sim/dog_world.h"
#include "drivers/dog/terrain_generators.h"
#include "tests/experiments/dog/demo_barrier.h"

namespace {

using json = nlohmann::json;
namespace dog = trajlib::dog;

int Fail(const trajlib::Status& s, bool as_json) {
  return trajlib::client::ReportError("exp-dog-barrier", s, as_json);
}

json ClearanceJson(const dog::Clearance& c) {
  return json{{"trunk_m", c.trunk}, {"trunk_t", c.trunk_t},   {"legs_m", c.legs},
              {"legs_t", c.legs_t}, {"legs_leg", c.legs_leg}, {"feet_m", c.feet},
              {"feet_t", c.feet_t}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "exp-dog-barrier: a joystick script over the generator's jersey barrier (static crawl, feet "
      "lifted over the wall, trunk raised above it, knees kept off its top), checked by the "
      "demonstration player and a link clearance test, then run in the MuJoCo world for world "
      "seeds 1..N (servo and motion-capture noise)."};
  std::uint64_t terrain_seed = 2;
  int boards = 1, seeds = 3;
  double runout = 0.3;
  bool as_json = false;
  std::string script_file, name;
  dog::BarrierScriptParams p;
  app.add_option("--terrain-seed", terrain_seed, "seed of the barrier course")
      ->capture_default_str();
  app.add_option("--boards", boards, "boards of the course")
      ->check(CLI::Range(1, 8))
      ->capture_default_str();
  app.add_option("--runout", runout, "m of flat ground after the course")->capture_default_str();
  app.add_option("--seeds", seeds, "run world seeds 1..N (0: only generate)")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  app.add_option("--stride", p.stride, "m, longest flat step")->capture_default_str();
  app.add_flag("--even-strides", p.even_strides,
               "split each crawl into equal steps (no step of millimetres at its end)");
  app.add_option("--approach-stance", p.approach_stance, "m")->capture_default_str();
  app.add_option("--approach-hl-ahead", p.approach_hl_ahead,
                 "m, HL's last approach foothold ahead of HR's")
      ->capture_default_str();
  app.add_option("--front-before", p.front_before, "m")->capture_default_str();
  app.add_option("--front-after", p.front_after, "m")->capture_default_str();
  app.add_option("--hind-before", p.hind_before, "m")->capture_default_str();
  app.add_option("--front-beyond", p.front_beyond, "m")->capture_default_str();
  app.add_option("--hind-after", p.hind_after, "m")->capture_default_str();
  app.add_option("--top-back", p.top_back, "m, HR's foothold on the top this far before its x")
      ->capture_default_str();
  app.add_flag("--hind-on-top", p.hind_on_top,
               "HR stands on the wall's top while HL crosses, then steps down beyond it");
  app.add_option("--clearance", p.clearance, "m")->capture_default_str();
  app.add_option("--high-step", p.high_step, "m")->capture_default_str();
  app.add_option("--low-lift", p.low_lift, "m")->capture_default_str();
  app.add_option("--carry-y", p.carry_y, "m")->capture_default_str();
  app.add_option("--top-half", p.top_half, "m")->capture_default_str();
  app.add_option("--hover", p.hover, "m")->capture_default_str();
  app.add_option("--crossing-height", p.crossing_height, "m")->capture_default_str();
  app.add_option("--raise-within", p.raise_within, "m")->capture_default_str();
  app.add_option("--front-pitch", p.front_pitch, "rad, + nose down")->capture_default_str();
  app.add_option("--hind-pitch", p.hind_pitch, "rad, + nose down")->capture_default_str();
  app.add_option("--front-lunges", p.front_lunges,
                 "m, forward trunk lunges onto the landing foot tried for a front step over the "
                 "wall (0: static; > 0: the foot's last move and its down are dynamic)")
      ->capture_default_str();
  app.add_option("--lunge-time", p.lunge_time, "s")->capture_default_str();
  app.add_option("--lunge-down-time", p.lunge_down_time, "s")->capture_default_str();
  app.add_option("--margin", p.margin, "m")->capture_default_str();
  app.add_option("--side-shifts", p.side_shifts,
                 "m, lateral trunk shifts away from the carried leg tried for a step over the wall")
      ->capture_default_str();
  app.add_option("--end-front-x", p.end_front_x, "m")->capture_default_str();
  app.add_option("--min-clearance", p.min_clearance, "m")->capture_default_str();
  app.add_option("--min-trunk-clearance", p.min_trunk_clearance,
                 "m, the least commanded clearance of the trunk box alone")
      ->capture_default_str();
  app.add_option("--reach-margin", p.reach_margin, "m")->capture_default_str();
  app.add_option("--shift-time", p.shift_time, "s")->capture_default_str();
  app.add_option("--lift-time", p.lift_time, "s")->capture_default_str();
  app.add_option("--down-time", p.down_time, "s")->capture_default_str();
  app.add_option("--carry-speed", p.carry_speed, "m/s")->capture_default_str();
  app.add_option("--write-script", script_file, "write the script (trajlib-dog demo --script)");
  app.add_option("--name", name, "the script's name (default barrier-Bb-sK-cross)");
  app.add_flag("--json", as_json, "print the results as one JSON object");
  if (const auto exit = trajlib::client::ParseCommandLine(app, argc, argv, "exp-dog-barrier")) {
    return *exit;
  }

  dog::TerrainOptions topt;
  topt.boards = boards;
  trajlib::StatusOr<dog::Heightmap> course =
      dog::GenerateTerrain(dog::TerrainKind::kBarrier, terrain_seed, topt);
  if (!course.ok()) return Fail(course.status(), as_json);
  trajlib::StatusOr<dog::Heightmap> terrain = dog::AppendRunout(*course, runout);
  if (!terrain.ok()) return Fail(terrain.status(), as_json);
  trajlib::StatusOr<dog::BarrierShape> barrier = dog::FindBarrier(*terrain);
  if (!barrier.ok()) return Fail(barrier.status(), as_json);
  const Eigen::Vector2d start = dog::CourseStart(topt);
  // The start the script binds to: the world's, settled as RunDemo settles it (world seed 1).
  Eigen::Isometry3d trunk = Eigen::Isometry3d::Identity();
  dog::Vector12d feet;
  {
    dog::sim::WorldOptions options;
    options.seed = 1;
    options.disturbances.servo_noise = true;
    options.disturbances.mocap_noise = true;
    trajlib::StatusOr<dog::sim::DogWorld> world = dog::sim::DogWorld::Create(*terrain, options);
    if (!world.ok()) return Fail(world.status(), as_json);
    world->Reset(start.x(), start.y(), 0.0);
    while (world->time() < dog::sim::DemoRunOptions{}.settle_time - 1e-9) world->Step();
    trunk = world->Trunk().pose;
    feet = world->FootPositions();
  }
  int refused = 0;
  std::string why;
  dog::sim::DemoScript script =
      dog::BarrierScript(*terrain, *barrier, trunk, feet, p, &refused, &why);
  if (name.empty()) {
    name = "barrier-" + std::to_string(boards) + "b-s" + std::to_string(terrain_seed) + "-cross";
  }
  script.name = name;
  char note[400];
  std::snprintf(note, sizeof note,
                "generated by exp-dog-barrier --terrain-seed %llu (barrier %.1f cm tall, top at x "
                "= %.3f m): a static crawl towards and over it, each foot carried %.1f cm over the "
                "wall, the trunk %.3f m high near it%s; what it achieves in the world: "
                "clients/dog/demos/README.md",
                static_cast<unsigned long long>(terrain_seed), 100 * barrier->height, barrier->x,
                100 * p.clearance, p.crossing_height,
                p.hind_on_top ? ", HR standing on the wall's top while HL crosses" : "");
  script.note = note;
  script.terrain = dog::sim::DemoTerrain{"barrier", boards, terrain_seed, runout, topt.resolution};
  script.start = dog::sim::DemoStart{start.x(), start.y(), 0.0};
  std::fprintf(
      stderr,
      "exp-dog-barrier: course seed %llu: barrier %.4f m tall, top x %.3f, base %.3f-%.3f; "
      "script %zu commands, %d step(s) refused%s%s\n",
      static_cast<unsigned long long>(terrain_seed), barrier->height, barrier->x, barrier->x_begin,
      barrier->x_end, script.commands.size(), refused, why.empty() ? "" : ": ", why.c_str());
  trajlib::StatusOr<dog::sim::DemoPlayer> player =
      dog::sim::DemoPlayer::Create(script, *terrain, trunk, feet);
  json out{{"terrain_seed", std::to_string(terrain_seed)},
           {"barrier_height_m", barrier->height},
           {"barrier_x_m", barrier->x},
           {"commands", script.commands.size()},
           {"refused_steps", refused}};
  if (player.ok()) {
    const dog::Clearance c = dog::CommandedClearance(*player, *terrain, 0, player->duration());
    out["commanded_clearance"] = ClearanceJson(c);
    out["duration_s"] = player->duration();
    std::fprintf(
        stderr,
        "exp-dog-barrier: commanded: %.1f s; clearance trunk %.4f m (t %.2f), legs %.4f "
        "m (%s, t %.2f, %s), carried feet %.4f m (t %.2f)\n",
        player->duration(), c.trunk, c.trunk_t, c.legs, c.legs_leg.c_str(), c.legs_t,
        c.legs_command >= 0 ? dog::sim::DescribeCommand(script, c.legs_command).c_str() : "-",
        c.feet, c.feet_t);
  } else {
    std::fprintf(stderr, "exp-dog-barrier: the player refuses the script: %s\n",
                 player.status().message().c_str());
    out["refused"] = player.status().message();
  }
  if (!script_file.empty()) {
    std::ofstream f(script_file);
    f << dog::sim::DemoScriptToJson(script);
    if (!f) return Fail(trajlib::Status::Io(script_file + ": cannot write"), as_json);
  }
  // A script the player refuses is no result: the error, after the script was written (to look at).
  if (!player.ok()) {
    return Fail(trajlib::Status::FailedPrecondition("the player refuses the script: " +
                                                    player.status().message()),
                as_json);
  }
  json runs = json::array();
  int completed = 0;
  for (int seed = 1; seed <= seeds && player.ok(); ++seed) {
    dog::sim::WorldOptions options;
    options.seed = static_cast<std::uint64_t>(seed);
    options.disturbances.servo_noise = true;
    options.disturbances.mocap_noise = true;
    trajlib::StatusOr<dog::sim::DogWorld> world = dog::sim::DogWorld::Create(*terrain, options);
    if (!world.ok()) return Fail(world.status(), as_json);
    world->Reset(start.x(), start.y(), 0.0);
    trajlib::StatusOr<dog::sim::DemoRunResult> r = dog::sim::RunDemo(*world, script);
    if (!r.ok()) return Fail(r.status(), as_json);
    const dog::Clearance c = dog::RecordedClearance(r->recording, *terrain);
    const Eigen::Vector3d end = r->recording.rows.empty() ? Eigen::Vector3d::Zero()
                                                          : r->recording.rows.back().trunk_position;
    // The upload's check (trajlib demo add): every foot in contact on the terrain.
    const trajlib::Status on_terrain = dog::CheckOnTerrain(
        r->recording, *terrain, dog::kOnTerrainTolerance, dog::kOnTerrainRmsTolerance);
    if (r->completed && r->steps == r->touchdowns && on_terrain.ok()) ++completed;
    std::fprintf(stderr,
                 "exp-dog-barrier: seed %d: %s; %d steps, %d touchdowns, trunk at x %.3f; "
                 "recorded clearance trunk %.4f m (t %.2f), legs %.4f m (%s, t %.2f), lifted feet "
                 "%.4f m (t %.2f); foot error median %.4f max %.4f m; %d IK failures; cpu %.1f s; "
                 "feet on the terrain: %s\n",
                 seed, r->report.c_str(), r->steps, r->touchdowns, end.x(), c.trunk, c.trunk_t,
                 c.legs, c.legs_leg.c_str(), c.legs_t, c.feet, c.feet_t, r->median_foot_error_m,
                 r->max_foot_error_m, r->ik_failures, r->cpu_s,
                 on_terrain.ok() ? "ok" : on_terrain.message().c_str());
    runs.push_back({{"seed", std::to_string(seed)},
                    {"completed", r->completed},
                    {"fell", r->fell},
                    {"report", r->report},
                    {"steps", r->steps},
                    {"touchdowns", r->touchdowns},
                    {"final_trunk_x", end.x()},
                    {"recorded_clearance", ClearanceJson(c)},
                    {"median_foot_error_m", r->median_foot_error_m},
                    {"max_foot_error_m", r->max_foot_error_m},
                    {"ik_failures", r->ik_failures},
                    {"on_terrain", on_terrain.ok() ? "ok" : on_terrain.message()}});
  }
  out["runs"] = runs;
  out["completed"] = completed;
  out["seeds"] = seeds;
  if (as_json) {
    trajlib::client::PrintJson(out);
  } else {
    std::printf(
        "barrier %.1f cm: %d/%d world seeds completed with steps == touchdowns and every contact "
        "foot on the terrain\n",
        100 * barrier->height, completed, seeds);
  }
  return 0;
}
