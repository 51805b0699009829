// `trajlib-dog demo` (see demo_command.h).
#include "clients/dog/demo_command.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include "clients/common/command_line.h"
#include "clients/common/json_output.h"
#include "drivers/dog/heightmap.h"
#include "drivers/dog/io/point_cloud_io.h"
#include "drivers/dog/model.h"
#include "drivers/dog/recording.h"
#include "drivers/dog/recording_csv.h"
#include "drivers/dog/sim/demo_course.h"
#include "drivers/dog/sim/demo_player.h"
#include "drivers/dog/sim/demo_script.h"
#include "drivers/dog/sim/dog_world.h"
#include "drivers/dog/terrain_generators.h"

namespace trajlib::dog {
namespace {

using json = nlohmann::json;

// The terrain of the run, its name for the recording, and the trunk's start on it.
struct Ground {
  Heightmap terrain;
  std::string name;
  double x = 0, y = 0, yaw = 0;
};

StatusOr<Ground> GroundFor(const DemoCommandArgs& a, const sim::DemoScript& script) {
  Ground g;
  bool generated = true;
  if (!a.terrain_file.empty()) {
    TRAJLIB_ASSIGN_OR_RETURN(PointCloudImport imported, ImportPointCloud(a.terrain_file));
    g.terrain = std::move(imported.map);
    g.name = std::filesystem::path(a.terrain_file).stem().string();
    generated = false;
  } else if (!a.terrain_kind.empty()) {
    sim::DemoTerrain t;
    t.kind = a.terrain_kind;
    t.boards = a.boards;
    t.seed = a.terrain_seed.value_or(1);
    t.runout = a.runout;
    t.resolution = TerrainOptions{}.resolution;
    TRAJLIB_ASSIGN_OR_RETURN(g.terrain, sim::DemoCourse(t));
    g.name = sim::DemoCourseName(t);
  } else if (script.terrain.has_value()) {
    StatusOr<Heightmap> course = sim::DemoCourse(*script.terrain);
    if (!course.ok()) return course.status().WithContext("the script's terrain");
    g.terrain = std::move(course).value();
    g.name = sim::DemoCourseName(*script.terrain);
  } else {
    return Status::InvalidArgument(
        "no terrain: give --terrain-file F, --terrain KIND, or a \"terrain\" in the script");
  }
  if (generated) {
    const Eigen::Vector2d s = CourseStart();
    g.x = s.x();
    g.y = s.y();
  } else {
    g.x = g.terrain.x0() + 0.15;
    g.y = 0.5 * (g.terrain.y0() + g.terrain.y_max());
  }
  if (script.start.has_value()) {
    g.x = script.start->x;
    g.y = script.start->y;
    g.yaw = script.start->yaw;
  }
  if (a.start.size() >= 2) {
    g.x = a.start[0];
    g.y = a.start[1];
    g.yaw = a.start.size() == 3 ? a.start[2] : 0.0;
  }
  if (!g.terrain.Contains(g.x, g.y)) {
    return Status::InvalidArgument("the start (" + std::to_string(g.x) + ", " +
                                   std::to_string(g.y) + ") is off the terrain");
  }
  return g;
}

// The recording in the format `trajlib demo add` reads (drivers/dog/recording_csv.h), written
// beside `path` and renamed over it.
Status WriteRecording(const Recording& rec, const std::string& path) {
  const std::string part = path + ".part";
  {
    std::ofstream out(part);
    if (!out) return Status::Io(part + ": cannot write");
    const Status written = WriteRecordingCsv(rec, out);
    out.close();
    if (!written.ok()) {
      std::remove(part.c_str());
      return written.WithContext(part);
    }
    if (!out) {
      std::remove(part.c_str());
      return Status::Io(part + ": write failed");
    }
  }
  std::error_code ec;
  std::filesystem::rename(part, path, ec);
  if (ec) {
    std::remove(part.c_str());
    return Status::Io(path + ": " + ec.message());
  }
  return Status::Ok();
}

void Print(const DemoCommandArgs& a, const sim::DemoScript& script, const Ground& g,
           const sim::DemoRunResult& r, bool written) {
  const Eigen::Vector3d end =
      r.recording.rows.empty() ? Eigen::Vector3d::Zero() : r.recording.rows.back().trunk_position;
  if (a.json) {
    json j{{"completed", r.completed},
           {"fell", r.fell},
           {"report", r.report},
           {"script", script.name},
           {"terrain", g.name},
           {"seed", client::IdJson(a.seed)},
           {"commands", script.commands.size()},
           {"steps", r.steps},
           {"touchdowns", r.touchdowns},
           {"duration_s", r.duration_s},
           {"rows", r.recording.rows.size()},
           {"max_foot_error_m", r.max_foot_error_m},
           {"median_foot_error_m", r.median_foot_error_m},
           {"ik_failures", r.ik_failures},
           {"cpu_s", r.cpu_s},
           {"final_trunk", {end.x(), end.y(), end.z()}},
           {"output", written ? json(a.output) : json(nullptr)}};
    if (r.fell) {
      j["fall_time_s"] = r.fall_time_s;
      j["fall_command"] = r.fall_command;
    }
    client::PrintJson(j);
  } else {
    std::printf(
        "%s: %s; %d steps, %d touchdowns, %.2f s (%zu rows), max foot error %.4f m (median "
        "%.4f), trunk at (%.3f, %.3f, %.3f), %s%s\n",
        script.name.empty() ? a.script_file.c_str() : script.name.c_str(), r.report.c_str(),
        r.steps, r.touchdowns, r.duration_s, r.recording.rows.size(), r.max_foot_error_m,
        r.median_foot_error_m, end.x(), end.y(), end.z(),
        written ? "recorded to " : "nothing recorded", written ? a.output.c_str() : "");
  }
}

}  // namespace

CLI::App* AddDemoCommand(CLI::App& app, DemoCommandArgs* a) {
  CLI::App* demo = app.add_subcommand(
      "demo", "drive a demonstration script through the simulator and record it (100 Hz CSV)");
  demo->add_option("--script", a->script_file, "the joystick script, JSON")->required();
  auto* file =
      demo->add_option("--terrain-file", a->terrain_file, "terrain point cloud (.pcd/.ply)");
  auto* kind = demo->add_option("--terrain", a->terrain_kind,
                                "generate the course instead: flat|modular-rocks|truncated-rocks|"
                                "slopes|gap|barrier (default: the script's terrain)");
  file->excludes(kind);
  demo->add_option("--boards", a->boards, "boards of the generated course")
      ->capture_default_str()
      ->check(CLI::Range(1, 8))
      ->needs(kind);
  demo->add_option("--terrain-seed", a->terrain_seed, "seed of the generated course (default 1)")
      ->needs(kind);
  demo->add_option("--runout", a->runout, "m of flat ground after the generated course")
      ->capture_default_str()
      ->check(client::FiniteNumber())
      ->check(CLI::Range(0.0, 5.0))
      ->needs(kind);
  demo->add_option("--seed", a->seed, "seed of the disturbances (servo and motion-capture noise)");
  demo->add_option("--start", a->start, "trunk start x,y[,yaw] (default: the script's)")
      ->expected(2, 3)
      ->delimiter(',')
      ->check(client::FiniteNumber());
  demo->add_flag("--ideal", a->ideal, "no disturbances at all");
  demo->add_flag("--slip", a->slip, "also seeded foot slips");
  demo->add_flag("--dynamic", a->dynamic,
                 "let the trunk leave the support triangle while a foot is lifted (falling "
                 "forward onto a leg) anywhere in the script; by default only along commands "
                 "marked \"dynamic\": true, and a script that leaves it elsewhere is refused "
                 "before it runs");
  demo->add_option("-o,--output", a->output, "the recording, CSV")->required();
  demo->add_flag("--keep-failed", a->keep_failed, "write the recording also after a fall");
  demo->add_flag("--json", a->json, "print the result as one JSON object");
  return demo;
}

int RunDemoCommand(const DemoCommandArgs& a) {
  const auto Fail = [&a](const Status& s) { return client::ReportError("trajlib-dog", s, a.json); };
  if (const std::string why = client::UnwritableOutput(a.output, "-o"); !why.empty()) {
    return Fail(Status::InvalidArgument(why));
  }
  StatusOr<sim::DemoScript> script = sim::LoadDemoScript(a.script_file);
  if (!script.ok()) return Fail(script.status());
  StatusOr<Ground> ground = GroundFor(a, *script);
  if (!ground.ok()) return Fail(ground.status());
  sim::WorldOptions options;
  options.seed = a.seed;
  options.disturbances.servo_noise = !a.ideal;
  options.disturbances.mocap_noise = !a.ideal;
  options.disturbances.foot_slip = a.slip && !a.ideal;
  StatusOr<sim::DogWorld> world = sim::DogWorld::Create(ground->terrain, options);
  if (!world.ok()) return Fail(world.status());
  world->Reset(ground->x, ground->y, ground->yaw);
  std::fprintf(stderr, "trajlib-dog: seed %llu, terrain %s\n",
               static_cast<unsigned long long>(a.seed), ground->name.c_str());
  sim::DemoRunOptions run;
  run.player.require_static_stability = !a.dynamic;
  StatusOr<sim::DemoRunResult> r = sim::RunDemo(*world, *script, run);
  if (!r.ok()) return Fail(r.status().WithContext(a.script_file));
  r->recording.terrain = ground->name;
  // One line: what made it (a note with a line break could not be written).
  std::string note =
      "trajlib-dog demo " +
      (script->name.empty() ? std::filesystem::path(a.script_file).filename().string()
                            : script->name) +
      " seed " + std::to_string(a.seed);
  for (char& ch : note) {
    if (ch == '\n' || ch == '\r') ch = ' ';
  }
  r->recording.note = note;
  bool written = false;
  if (r->completed || a.keep_failed) {
    const Status s = WriteRecording(r->recording, a.output);
    if (!s.ok()) return Fail(s);
    written = true;
  }
  // A run that fell or stopped is an error (with --json its error document alone); its summary
  // is printed in text only.
  if (!r->completed) {
    if (!a.json) Print(a, *script, *ground, *r, written);
    return Fail(Status::FailedPrecondition(a.script_file + ": " + r->report +
                                           (written ? " (recording kept)" : "")));
  }
  Print(a, *script, *ground, *r, written);
  return 0;
}

}  // namespace trajlib::dog
