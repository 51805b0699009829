// exp-demos: the LittleDog demonstrations figure (thesis 4.3). Every shipped joystick script
// (clients/dog/demos/*.json) is driven through the simulator and recorded, uploaded to a
// trajlib-server of its own (a temporary store unless --domain names one) as a behaviour library
// on its course, and played back for seeds 1..N from its start, the robot placed with a seeded
// offset of up to --offset m and --offset-yaw degrees: `trajlib-dog run --mode library`'s loop
// (DogRun) picks the nearest demonstrated step after every step. On the gap and barrier courses
// the planner alone (DogRun in sequential mode on an empty step library) runs the same starts.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "clients/common/client.h"
#include "clients/common/command_line.h"
#include "clients/common/json_output.h"
#include "clients/dog/dog_run.h"
#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/heightmap.h"
#include "drivers/dog/model.h"
#include "drivers/dog/recording.h"
#include "drivers/dog/segmentation.h"
#include "drivers/dog/sim/demo_course.h"
#include "drivers/dog/sim/demo_player.h"
#include "drivers/dog/sim/demo_script.h"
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
  return trajlib::client::ReportError("exp-demos", s, as_json);
}

/// The command line; the initial values are the defaults that --help shows.
struct Options {
  int64_t domain = -1;  ///< DDS domain of a running server; -1 starts our own
  std::string demos = TRAJLIB_SOURCE_DIR "/clients/dog/demos";
  std::string only;  ///< run only scripts whose file name contains this
  int seeds = 10;
  uint64_t record_seed = 1;  ///< world seed of the recording
  double offset_m = 0.02, offset_deg = 5;
  double plan_time = 1.0;  ///< s per planner invocation (baseline, and a library run's fill-ins)
  double time_limit = 300;
  bool baseline = true;
  bool as_json = false;
  bool detail = false;  ///< every run's steps and rejections on stderr
  /// Playback relative to the feet (BehaviourPlaybackParams::align_to_feet, the default).
  bool align = sim::BehaviourPlaybackParams{}.align_to_feet;
};

void AddOptions(CLI::App& app, Options* o) {
  app.add_option("--domain", o->domain, "DDS domain of a running server (default: start one)");
  app.add_option("--demos", o->demos, "folder of the joystick scripts")->capture_default_str();
  app.add_option("--only", o->only, "only the scripts whose file name contains this");
  app.add_option("--seeds", o->seeds, "playback seeds 1..N per demonstration")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  app.add_option("--record-seed", o->record_seed, "world seed of the recordings")
      ->capture_default_str();
  app.add_option("--offset", o->offset_m, "largest start offset, m")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.1));
  app.add_option("--offset-yaw", o->offset_deg, "largest start yaw offset, degrees")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 45.0));
  app.add_option("--plan-time", o->plan_time, "s per planner invocation")
      ->capture_default_str()
      ->check(CLI::Range(0.05, 60.0));
  app.add_option("--time-limit", o->time_limit, "simulated s per run")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 3600.0));
  app.add_flag("!--no-baseline", o->baseline, "skip the planner-only runs on gap and barrier");
  app.add_flag("--json", o->as_json, "print the results as one JSON object");
  app.add_flag("--playback-align{true},!--no-playback-align", o->align,
               "play each step relative to where the feet stand (align_to_feet, the default) or "
               "at the recorded trunk poses (--no-playback-align)");
  app.add_flag("--detail", o->detail,
               "print every run's steps (time, leg, segment, target, landed) and rejections on "
               "stderr");
}

/// A recorded demonstration, uploaded.
struct Demo {
  std::string file;  ///< the script's file name
  std::string name;  ///< the script's name (its file stem when it has none)
  sim::DemoScript script;
  std::string kind;     ///< the course's terrain kind
  std::string terrain;  ///< the course's name in the store
  dog::Heightmap course;
  sim::DemoStart start;
  bool recorded = false;  ///< the script completed without a fall
  bool uploaded = false;  ///< the server took the recording (it checks it: feet on the terrain)
  std::string report;     ///< RunDemo's report
  int touchdowns = 0;     ///< in the recording (RunDemo's count)
  int steps = 0;          ///< the server's segmentation
  std::string library;    ///< its behaviour library
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();  ///< the feet's centroid at the end
};

/// One run's end, and the tally of a demonstration's or a baseline's runs.
struct Tally {
  int seeds = 0, reached = 0, fell = 0;
  std::map<std::string, int> ends;  ///< DogRunResult::end up to its reason ("no-plan") -> runs
  void Add(const dog::DogRunResult& r) {
    ++seeds;
    reached += r.reached ? 1 : 0;
    fell += r.fell ? 1 : 0;
    ++ends[r.end.substr(0, r.end.find(':'))];
  }
  std::string Ends() const {
    std::string s;
    for (const auto& [end, n] : ends) {
      if (!s.empty()) s += ", ";
      s += end + " " + std::to_string(n);
    }
    return s;
  }
};

std::vector<std::string> ScriptFiles(const Options& o) {
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(o.demos, ec)) {
    const std::string name = e.path().filename().string();
    if (e.path().extension() != ".json") continue;
    if (!o.only.empty() && name.find(o.only) == std::string::npos) continue;
    files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

/// Loads `path`, records it on its course with the recording seed, and uploads it (the course
/// imported first). A script that falls is a result (recorded false), not an error.
StatusOr<Demo> RecordAndUpload(trajlib::client::Client& client, const Options& o,
                               const std::string& path, const std::string& tag) {
  Demo d;
  d.file = std::filesystem::path(path).filename().string();
  TRAJLIB_ASSIGN_OR_RETURN(d.script, sim::LoadDemoScript(path));
  d.name = d.script.name.empty() ? std::filesystem::path(path).stem().string() : d.script.name;
  if (!d.script.terrain.has_value()) {
    return Status::InvalidArgument(path + ": the script names no \"terrain\"");
  }
  d.kind = d.script.terrain->kind;
  d.terrain = "demo-" + sim::DemoCourseName(*d.script.terrain);
  TRAJLIB_ASSIGN_OR_RETURN(d.course, sim::DemoCourse(*d.script.terrain));
  d.start = sim::DemoCourseStart(d.script);
  TRAJLIB_RETURN_IF_ERROR(client.ImportTerrain(
      dog::TerrainToRecord(d.course, d.terrain, "exp-demos: " + d.file), /*replace=*/true));

  TRAJLIB_ASSIGN_OR_RETURN(sim::DemoRunResult run,
                           sim::RecordOnCourse(d.script, d.course, o.record_seed));
  d.recorded = run.completed;
  d.report = run.report;
  d.touchdowns = run.touchdowns;
  // Without a recording the baseline still runs on the course, to 0.15 m beyond its last board
  // (as exp-dog-rocks and exp-dog-table31 do).
  if (!d.recorded) {
    d.goal = Eigen::Vector2d(d.script.terrain->boards * dog::TerrainOptions{}.board_size + 0.15,
                             d.start.y);
    return d;
  }

  TRAJLIB_ASSIGN_OR_RETURN(const dog::Segmentation seg, dog::Segment(run.recording, d.name));
  if (seg.steps.empty()) return Status::Internal(d.file + ": no steps");
  const dog::Stance& end = seg.steps.back().end;
  d.goal.setZero();
  for (dog::Leg leg : dog::kAllLegs) d.goal += 0.25 * end.foot_xy(leg);

  d.library = "exp-demos-" + d.name + "-" + tag;
  (void)client.DeleteLibrary(d.library);
  run.recording.terrain = d.terrain;
  StatusOr<trajlib::client::DemonstrationResult> added =
      client.AddDemonstration(d.library, d.terrain, dog::RecordingToRecord(run.recording, d.name),
                              /*whole=*/false);
  // A recording the server refuses is a result (nothing to play back), not the end of the run.
  if (added.status().code() == trajlib::StatusCode::kInvalidArgument ||
      added.status().code() == trajlib::StatusCode::kFailedPrecondition) {
    d.report = "upload refused: " + added.status().ToString();
    return d;
  }
  if (!added.ok()) return added.status();
  d.uploaded = true;
  d.steps = added->added.segments_size();
  return d;
}

/// The start of seed `seed`: the script's, moved by up to offset_m in a uniformly random
/// direction and turned by up to offset_deg (uniform), reproducible from the seed.
sim::DemoStart OffsetStart(const Options& o, const sim::DemoStart& s, uint64_t seed) {
  std::mt19937_64 rng(0x5eed0000ULL + seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double r = o.offset_m * std::sqrt(unit(rng));
  const double a = 2 * std::numbers::pi * unit(rng);
  const double yaw = (2 * unit(rng) - 1) * o.offset_deg * std::numbers::pi / 180;
  return {s.x + r * std::cos(a), s.y + r * std::sin(a), s.yaw + yaw};
}

/// One run from seed `seed`'s start to the demonstration's goal, in `mode` on `library`.
StatusOr<dog::DogRunResult> RunOnce(trajlib::client::Client& client, const Options& o,
                                    const Demo& d, dog::RunMode mode, const std::string& library,
                                    uint64_t seed) {
  sim::WorldOptions wo;
  wo.seed = seed;
  wo.disturbances.servo_noise = true;
  wo.disturbances.mocap_noise = true;
  TRAJLIB_ASSIGN_OR_RETURN(sim::DogWorld world, sim::DogWorld::Create(d.course, wo));
  const sim::DemoStart s = OffsetStart(o, d.start, seed);
  world.Reset(s.x, s.y, s.yaw);
  dog::DogRunOptions ro;
  ro.mode = mode;
  ro.library = library;
  ro.terrain = d.terrain;
  ro.goal = d.goal;
  ro.plan_time_s = o.plan_time;
  ro.time_limit_s = o.time_limit;
  ro.step.reach_drop_rate = 0.1;  // as trajlib-dog run
  ro.playback.align_to_feet = o.align;
  return dog::DogRun(client, world, ro).Run();
}

/// With --detail: what the run did, on stderr.
void PrintDetail(const dog::DogRunResult& r) {
  for (const auto& s : r.trace.steps) {
    const Eigen::Vector3d off = s.landed - s.target;
    std::fprintf(stderr,
                 "    t %7.2f %s %s seg %llu:%u target (%.3f %.3f %.3f) landed %+.3f %+.3f %+.3f\n",
                 s.time, std::string(dog::LegName(s.leg)).c_str(),
                 s.behaviour ? "behaviour" : (s.planned ? "planned" : "library"),
                 static_cast<unsigned long long>(s.segment >> 32),
                 static_cast<unsigned>(s.segment & 0xffffffffu), s.target.x(), s.target.y(),
                 s.target.z(), off.x(), off.y(), off.z());
  }
  for (const std::string& line : r.rejections)
    std::fprintf(stderr, "    rejected: %s\n", line.c_str());
  if (r.trace.end_position) {
    const Eigen::Vector3d& e = *r.trace.end_position;
    std::fprintf(stderr, "    end %s at t %.2f, trunk (%.3f %.3f %.3f)\n", r.end.c_str(),
                 r.execution_time_s, e.x(), e.y(), e.z());
  }
}

/// An empty step library on the demonstration's course, for the planner-only baseline.
StatusOr<std::string> BaselineLibrary(trajlib::client::Client& client, const Demo& d,
                                      const std::string& tag, uint64_t seed) {
  const std::string name = "exp-demos-plan-" + d.name + "-" + std::to_string(seed) + "-" + tag;
  (void)client.DeleteLibrary(name);
  trajlib::records::Library lib;
  lib.set_name(name);
  lib.set_robot(trajlib::records::ROBOT_DOG);
  lib.set_kind("step");
  lib.set_environment_id(d.terrain);
  lib.set_description("exp-demos planner-only baseline");
  TRAJLIB_RETURN_IF_ERROR(client.CreateLibrary(lib).status());
  return name;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "exp-demos: records every shipped LittleDog demonstration, uploads it to a server, plays it "
      "back for seeds 1..N from a start offset by up to 2 cm and 5 degrees, and runs the planner "
      "alone on the gap and barrier courses. Prints per demonstration the steps, touchdowns and "
      "the runs that reached the end and that fell."};
  Options o;
  AddOptions(app, &o);
  if (const auto exit = trajlib::client::ParseCommandLine(app, argc, argv, "exp-demos")) {
    return *exit;
  }
  const std::vector<std::string> files = ScriptFiles(o);
  if (files.empty()) {
    return Fail(Status::NotFound("no scripts (*.json) in " + o.demos +
                                 (o.only.empty() ? "" : " matching '" + o.only + "'")),
                o.as_json);
  }
  trajlib::client::OwnServer own;
  auto client = trajlib::client::ConnectOrStart(o.domain, "exp-demos", &own);
  if (!client.ok()) return Fail(client.status(), o.as_json);
  std::FILE* out = o.as_json ? stderr : stdout;
  const std::string tag = std::to_string(getpid());
  std::fprintf(out,
               "exp-demos: %zu scripts from %s, seeds 1..%d, start offset <= %.3f m and %.1f deg\n",
               files.size(), o.demos.c_str(), o.seeds, o.offset_m, o.offset_deg);
  std::fprintf(out, "%-34s %-22s %5s %10s %6s %7s %4s  %s\n", "demonstration", "course", "steps",
               "touchdowns", "seeds", "reached", "fell", "ends");

  json demos = json::array(), baseline = json::array();
  for (const std::string& path : files) {
    StatusOr<Demo> d = RecordAndUpload(**client, o, path, tag);
    if (!d.ok()) return Fail(d.status(), o.as_json);
    Tally play, plan;
    if (d->uploaded) {
      for (int k = 1; k <= o.seeds; ++k) {
        StatusOr<dog::DogRunResult> r =
            RunOnce(**client, o, *d, dog::RunMode::kLibrary, d->library, k);
        if (!r.ok()) return Fail(r.status().WithContext(d->file), o.as_json);
        play.Add(*r);
        std::fprintf(stderr, "  %s seed %d: %s after %d steps\n", d->name.c_str(), k,
                     r->end.c_str(), r->steps);
        if (o.detail) PrintDetail(*r);
      }
    }
    std::fprintf(out, "%-34s %-22s %5d %10d %6d %7d %4d  %s\n", d->name.c_str(), d->terrain.c_str(),
                 d->steps, d->touchdowns, play.seeds, play.reached, play.fell,
                 d->uploaded   ? play.Ends().c_str()
                 : d->recorded ? d->report.c_str()
                               : ("not recorded: " + d->report).c_str());
    std::fflush(out);
    json row{{"name", d->name},
             {"file", d->file},
             {"terrain", d->terrain},
             {"steps", d->steps},
             {"touchdowns", d->touchdowns},
             {"seeds", play.seeds},
             {"reached", play.reached},
             {"fell", play.fell},
             {"recorded", d->recorded},
             {"uploaded", d->uploaded},
             {"ends", play.ends}};
    if (!d->uploaded) row["report"] = d->report;
    demos.push_back(std::move(row));

    if (!o.baseline || (d->kind != "gap" && d->kind != "barrier")) continue;
    for (int k = 1; k <= o.seeds; ++k) {
      StatusOr<std::string> lib = BaselineLibrary(**client, *d, tag, k);
      if (!lib.ok()) return Fail(lib.status(), o.as_json);
      StatusOr<dog::DogRunResult> r = RunOnce(**client, o, *d, dog::RunMode::kSequential, *lib, k);
      if (!r.ok()) return Fail(r.status().WithContext(d->file + " baseline"), o.as_json);
      plan.Add(*r);
      std::fprintf(stderr, "  planner alone on %s seed %d: %s after %d steps\n", d->terrain.c_str(),
                   k, r->end.c_str(), r->steps);
      if (o.detail) PrintDetail(*r);
      (void)(*client)->DeleteLibrary(*lib);
    }
    std::fprintf(out, "%-34s %-22s %5s %10s %6d %7d %4d  %s\n", "  planner alone",
                 d->terrain.c_str(), "", "", plan.seeds, plan.reached, plan.fell,
                 plan.Ends().c_str());
    std::fflush(out);
    baseline.push_back(json{{"terrain", d->terrain},
                            {"demo", d->name},
                            {"seeds", plan.seeds},
                            {"reached", plan.reached},
                            {"fell", plan.fell},
                            {"ends", plan.ends}});
  }
  if (o.as_json) trajlib::client::PrintJson(json{{"demos", demos}, {"baseline", baseline}});
  return 0;
}
