// exp-transfer: figures of library transfer (thesis 4.4, Algorithm 1). `--basis` reports the
// default PCA basis's energy curve (fig 4.5); `--self-match` transfers every shipped
// demonstration back onto its own source terrain and counts the steps that match within 2 cm and
// 5° of where they were recorded and the spurious ones matched elsewhere (fig 4.9);
// `--write-sources DIR` writes each source terrain as PCD so that others can modify one and
// transfer onto it; `--terrain-file F.pcd --start x,y,yaw --goal x,y` transfers the demonstrations
// onto that terrain and searches it, accounting for every gap plan (transfer_course.h), and with
// `--seeds N` plays the searched path in MuJoCo for seeds 1..N on a server of its own, beside
// the sequential planner from the same start (transfer_run.h); `--modified` replaces the last
// part of each rocks source course by new rocks and counts the matches on the unchanged and the
// replaced part (fig 4.10, transfer_modified.h). `--algorithm 2` transfers with Algorithm 2
// (thesis 4.5: every match, modified where needed; `--no-modify` without modification) in
// --self-match, --speed and --terrain-file; `--cases all|NAME,...` runs the thesis's Algorithm 2
// cases (figs 4.15–4.23, transfer_cases.h) with both algorithms, and with `--seeds N` their MuJoCo
// runs. The transfer and the search run in process (the transfer library and gap filler the
// server runs, without DDS).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "clients/common/command_line.h"
#include "clients/common/json_output.h"
#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/heightmap.h"
#include "drivers/dog/io/point_cloud_io.h"
#include "drivers/dog/segmentation.h"
#include "drivers/dog/sim/demo_course.h"
#include "drivers/dog/sim/demo_player.h"
#include "drivers/dog/sim/demo_script.h"
#include "drivers/dog/sim/dog_world.h"
#include "drivers/dog/terrain_generators.h"
#include "server/dog/transfer/default_basis.h"
#include "server/dog/transfer/library_transfer.h"
#include "server/dog/transfer/local_frame.h"
#include "tests/experiments/dog/transfer_cases.h"
#include "tests/experiments/dog/transfer_course.h"
#include "tests/experiments/dog/transfer_demos.h"
#include "tests/experiments/dog/transfer_modified.h"
#include "tests/experiments/dog/transfer_run.h"

namespace {

using json = nlohmann::json;
using trajlib::Status;
using trajlib::StatusOr;
namespace dog = trajlib::dog;
namespace sim = trajlib::dog::sim;
namespace transfer = trajlib::dog::transfer;

int Fail(const Status& s, bool as_json) {
  return trajlib::client::ReportError("exp-transfer", s, as_json);
}

struct Options {
  std::string demos = TRAJLIB_SOURCE_DIR "/clients/dog/demos";
  std::string only;
  bool basis = false, self_match = false, as_json = false, verbose = false;
  int speed_boards =
      0;  ///< --speed: transfer every demonstration onto a course of this many boards
  std::string write_sources;
  std::string terrain_file;  ///< --terrain-file: transfer onto it and search (transfer_course.h)
  std::vector<double> start, goal;
  trajlib::experiments::CourseSearchOptions course;
  trajlib::experiments::CourseRunOptions run;  ///< --seeds N > 0: the MuJoCo runs
  bool modified = false;                       ///< --modified: fig 4.10 (transfer_modified.h)
  trajlib::experiments::ModifiedOptions modify;
  double position_m = 0.02, yaw_deg = 5;  ///< "matched back" tolerance
  transfer::MatchParams match;
  int algorithm = 1;              ///< --algorithm
  bool modify_behaviours = true;  ///< Algorithm 2 modifies behaviours (--no-modify: not)
  bool chain = true;              ///< Algorithm 2's chained placement (--no-chain: not)
  bool tie_by_feature = false;    ///< Algorithm 2's feature tie-break (--feature-ties)
  std::string cases;              ///< --cases: "all" or names (transfer_cases.h)
  double goal_beyond = 0.25;
};

/// The Algorithm 2 flags every run takes (--no-chain, --feature-ties); modification is set
/// where it applies (--cases runs both with and without it).
void SetAlgorithm2Flags(const Options& o, transfer::Algorithm2Params* p) {
  p->chain = o.chain;
  p->tie_by_feature = o.tie_by_feature;
}

/// Algorithm 1's or 2's options as the flags give them.
transfer::TransferOptions TransferOptionsOf(const Options& o) {
  transfer::TransferOptions t;
  t.match = o.match;
  t.algorithm = o.algorithm;
  t.algorithm2.sampling = o.match;
  t.algorithm2.modify = o.modify_behaviours;
  SetAlgorithm2Flags(o, &t.algorithm2);
  return t;
}

using trajlib::experiments::RecordDemos;
using trajlib::experiments::Source;

json BasisJson(const transfer::PcaBasis& basis, const std::vector<transfer::BasisTerrain>& ts) {
  json curve = json::array();
  for (Eigen::Index k = 0; k < std::min<Eigen::Index>(64, basis.energy_curve().size()); ++k) {
    curve.push_back(basis.energy_curve()[k]);
  }
  json names = json::array();
  for (const auto& t : ts) names.push_back(t.name);
  int at90 = 0, at99 = 0;
  for (Eigen::Index k = basis.energy_curve().size(); k-- > 0;) {
    if (basis.energy_curve()[k] >= 0.90) at90 = static_cast<int>(k) + 1;
    if (basis.energy_curve()[k] >= 0.99) at99 = static_cast<int>(k) + 1;
  }
  return json{{"terrains", names},
              {"training_features", basis.training_features()},
              {"components_95", basis.components()},
              {"components_90", at90},
              {"components_99", at99},
              {"energy_curve_first_64", curve}};
}

/// --terrain-file: every recorded demonstration transferred onto the file's terrain and searched.
Status RunCourse(Options o, const dog::Heightmap& terrain, const std::vector<Source>& sources,
                 const transfer::PcaBasis& basis, std::FILE* out, json* result) {
  std::vector<transfer::TransferSource> srcs;
  for (const Source& s : sources) {
    for (size_t i = 0; i < s.demos.size(); ++i) {
      srcs.push_back({s.demos[i], s.name, &s.terrain, &s.libraries[i]});
    }
  }
  if (o.start.size() == 3) {
    o.course.start_x = o.start[0];
    o.course.start_y = o.start[1];
    o.course.start_yaw = o.start[2];
  }
  if (o.goal.size() == 2) {
    o.course.goal_x = o.goal[0];
    o.course.goal_y = o.goal[1];
  }
  o.course.match = o.match;
  o.course.algorithm = o.algorithm;
  o.course.algorithm2.modify = o.modify_behaviours;
  SetAlgorithm2Flags(o, &o.course.algorithm2);
  o.course.verbose = o.verbose;
  std::vector<trajlib::records::Trajectory> path;
  TRAJLIB_ASSIGN_OR_RETURN(
      const json r, trajlib::experiments::SearchOnCourse(srcs, terrain, basis, o.course, &path));
  std::fprintf(out, "%s\n", r.dump(2).c_str());
  for (const auto& [k, v] : r.items()) (*result)[k] = v;
  if (o.run.seeds <= 0) return Status::Ok();
  o.run.start_x = o.course.start_x;
  o.run.start_y = o.course.start_y;
  o.run.start_yaw = o.course.start_yaw;
  o.run.goal_x = o.course.goal_x;
  o.run.goal_y = o.course.goal_y;
  TRAJLIB_ASSIGN_OR_RETURN(const json runs,
                           trajlib::experiments::RunOnCourse(terrain, path, o.run));
  std::fprintf(out, "%s\n", runs.dump(2).c_str());
  (*result)["runs"] = runs.contains("runs") ? runs["runs"] : json::array();
  if (runs.contains("library")) {
    json tally = runs["library"];
    tally.erase("runs");
    (*result)["library_runs"] = tally;
  }
  if (runs.contains("sequential")) (*result)["sequential"] = runs["sequential"];
  return Status::Ok();
}

/// --cases: each case on the first recorded source course of its kind, from its demonstrations.
Status RunCases(const Options& o, const std::vector<trajlib::experiments::TransferCase>& cases,
                const std::vector<Source>& sources, const transfer::PcaBasis& basis, std::FILE* out,
                json* result) {
  trajlib::experiments::CaseOptions opts;
  if (o.start.size() == 3) {
    opts.course.start_x = o.start[0];
    opts.course.start_y = o.start[1];
    opts.course.start_yaw = o.start[2];
  }
  opts.course.search = o.course.search;
  SetAlgorithm2Flags(o, &opts.course.algorithm2);
  opts.course.gap_time_s = o.course.gap_time_s;
  opts.course.gap_improve_s = o.course.gap_improve_s;
  opts.course.threads = o.course.threads;
  opts.course.filter = o.course.filter;
  opts.course.verbose = o.verbose;
  opts.course.match = o.match;
  opts.goal_beyond = o.goal_beyond;
  opts.run = o.run;
  json done = json::array();
  for (const auto& c : cases) {
    const Source* source = nullptr;
    for (const Source& s : sources) {
      if (source == nullptr && s.name.rfind(c.source + "-", 0) == 0) source = &s;
    }
    if (source == nullptr) {
      return Status::InvalidArgument("--cases: case '" + c.name + "' needs a " + c.source +
                                     " demonstration (see --only)");
    }
    std::vector<transfer::TransferSource> srcs;
    for (size_t i = 0; i < source->demos.size(); ++i) {
      srcs.push_back({source->demos[i], source->name, &source->terrain, &source->libraries[i]});
    }
    TRAJLIB_ASSIGN_OR_RETURN(json r, trajlib::experiments::RunTransferCase(c, srcs, source->terrain,
                                                                           basis, opts, stderr));
    r["source_course"] = source->name;
    r["demos"] = source->demos;
    std::fprintf(out, "%s\n", r.dump().c_str());
    done.push_back(std::move(r));
  }
  (*result)["cases"] = done;
  return Status::Ok();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "exp-transfer: figures of library transfer (thesis 4.4): the default PCA basis's energy "
      "curve (--basis), shipped demonstrations matched back onto their own terrains "
      "(--self-match), source terrains as PCD (--write-sources DIR)."};
  Options o;
  app.add_flag("--basis", o.basis, "report the default basis's energy curve");
  app.add_option(
         "--speed", o.speed_boards,
         "transfer every shipped demonstration onto a new modular-rocks course of this many "
         "boards (4: 2.4 m x 0.6 m) and time it")
      ->check(CLI::Range(1, 8));
  app.add_flag("--self-match", o.self_match,
               "transfer every shipped demonstration back onto its own source terrain");
  app.add_option("--write-sources", o.write_sources, "write every source terrain as DIR/NAME.pcd");
  app.add_flag("--modified", o.modified,
               "fig 4.10: each rocks source course with its part after --replace-after replaced "
               "by new rocks, its demonstrations transferred onto it");
  app.add_option("--replace-after", o.modify.replace_after, "m: where the new rocks begin")
      ->capture_default_str();
  app.add_option("--replace-seed", o.modify.replace_seed, "seed of the new rocks")
      ->capture_default_str();
  app.add_option("--demos", o.demos, "folder of the joystick scripts")->capture_default_str();
  app.add_option("--only", o.only, "only the scripts whose file name contains this");
  app.add_option("--position-step", o.match.position_step, "m between sampled target origins")
      ->capture_default_str();
  app.add_option("--max-error", o.match.max_error,
                 "squared PCA error above which a step is "
                 "discarded, m^2")
      ->capture_default_str();
  app.add_option("--terrain-file", o.terrain_file,
                 "transfer the demonstrations onto this terrain (PCD) and search it from --start "
                 "to --goal");
  app.add_option("--start", o.start, "search start x,y,yaw (m, m, rad)")
      ->delimiter(',')
      ->expected(3)
      ->check(trajlib::client::FiniteNumber());
  app.add_option("--goal", o.goal, "search goal x,y of the feet's centroid (m)")
      ->delimiter(',')
      ->expected(2)
      ->check(trajlib::client::FiniteNumber());
  app.add_option("--gap-time", o.course.gap_time_s, "time limit of one gap plan (s)")
      ->capture_default_str();
  app.add_option("--gap-improve", o.course.gap_improve_s,
                 "how long a gap plan improves its first plan (s)")
      ->capture_default_str();
  app.add_option("--heuristic-move", o.course.search.heuristic_move,
                 "the heuristic's centroid move per step (m; 0: the demonstrated steps' median)")
      ->capture_default_str();
  app.add_option("--neighbours", o.course.search.neighbours, "graph edges per node")
      ->capture_default_str();
  app.add_option("--stance-tolerance", o.course.search.stance_tolerance,
                 "a gap plan lands the feet within this of the next step's start (m, summed)")
      ->capture_default_str();
  app.add_option("--heuristic-weight", o.course.search.heuristic_weight,
                 "the search's heuristic weight (1: A*)")
      ->capture_default_str();
  app.add_option("--batch-gaps", o.course.search.batch_gaps, "gaps planned together")
      ->capture_default_str();
  app.add_flag("!--keep-unusable", o.course.filter,
               "keep steps whose start or end stance the planner refuses");
  app.add_option("--threads", o.course.threads, "gap-planning threads (0: the machine's cores)")
      ->capture_default_str();
  app.add_option(
         "--seeds", o.run.seeds,
         "with --terrain-file or --cases: play the searched path in MuJoCo for seeds 1..N on a "
         "server of its own, and the sequential planner from the same start (0: none)")
      ->default_val(0)
      ->check(CLI::Range(0, 100));
  app.add_flag("!--no-sequential", o.run.sequential,
               "with --seeds: skip the sequential planner's runs");
  app.add_option("--plan-time", o.run.plan_time_s, "with --seeds: s per planner invocation")
      ->capture_default_str();
  app.add_option("--time-limit", o.run.time_limit_s, "with --seeds: simulated s per run")
      ->capture_default_str();
  app.add_option("--domain", o.run.domain,
                 "with --seeds: DDS domain of a running server (default: start one)");
  app.add_option("--algorithm", o.algorithm,
                 "transfer with Algorithm 1 (one match per step) or 2 (every match, the foot and "
                 "clearance checks, behaviours modified where needed)")
      ->capture_default_str()
      ->check(CLI::Range(1, 2));
  app.add_flag("!--no-modify", o.modify_behaviours, "Algorithm 2 without behaviour modification");
  app.add_flag("!--no-chain", o.chain, "Algorithm 2 without chained placement");
  app.add_flag("--feature-ties", o.tie_by_feature,
               "Algorithm 2's local search breaks foot-error ties first by the whole feature's "
               "error, then by the recorded pose (Algorithm2Params::tie_by_feature)");
  app.add_option("--cases", o.cases,
                 "the thesis's Algorithm 2 cases, `all` or NAME[,NAME...]: gap-rotated, "
                 "barrier-taller, barrier-thinner, barrier-angled, gap-raised, barrier-raised "
                 "(with --seeds N: their MuJoCo runs)");
  app.add_option("--goal-beyond", o.goal_beyond,
                 "--cases: the goal lies this far beyond the gap or barrier (m)")
      ->capture_default_str();
  app.add_flag("--verbose", o.verbose,
               "name every spurious match, or every graph node, source step error, gap plan and "
               "the path, on stderr");
  app.add_flag("--json", o.as_json, "print the results as one JSON object");
  if (const auto exit = trajlib::client::ParseCommandLine(app, argc, argv, "exp-transfer")) {
    return *exit;
  }
  if (!o.basis && !o.self_match && o.write_sources.empty() && o.speed_boards == 0 &&
      o.terrain_file.empty() && !o.modified && o.cases.empty()) {
    return Fail(Status::InvalidArgument("give --basis, --self-match, --modified, --speed BOARDS, "
                                        "--terrain-file F.pcd, --cases or --write-sources DIR"),
                o.as_json);
  }
  std::vector<trajlib::experiments::TransferCase> cases;
  if (!o.cases.empty()) {
    std::set<std::string> asked;
    std::stringstream list(o.cases);
    for (std::string name; std::getline(list, name, ',');) asked.insert(name);
    for (const auto& c : trajlib::experiments::ThesisCases()) {
      if (asked.count("all") > 0 || asked.erase(c.name) > 0) cases.push_back(c);
    }
    asked.erase("all");
    if (!asked.empty()) {
      return Fail(Status::InvalidArgument("--cases: no case '" + *asked.begin() + "'"), o.as_json);
    }
  }
  std::FILE* out = o.as_json ? stderr : stdout;
  json result;
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<transfer::BasisTerrain> training = transfer::DefaultBasisTerrains();
  StatusOr<transfer::PcaBasis> basis = transfer::FitBasis(training);
  if (!basis.ok()) return Fail(basis.status(), o.as_json);
  const double basis_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (o.basis) {
    result["basis"] = BasisJson(*basis, training);
    result["basis"]["seconds"] = basis_s;
    std::fprintf(out, "basis: %d features from %zu terrains, %d components reach 95 %% (%.1f s)\n",
                 basis->training_features(), training.size(), basis->components(), basis_s);
    for (int k : {1, 2, 4, 8, 16, 24, 32, 48, 64}) {
      if (k <= basis->energy_curve().size()) {
        std::fprintf(out, "  %2d components: %.4f\n", k, basis->energy_curve()[k - 1]);
      }
    }
  }
  if (!o.self_match && o.write_sources.empty() && o.speed_boards == 0 && o.terrain_file.empty() &&
      !o.modified && cases.empty()) {
    if (o.as_json) trajlib::client::PrintJson(result);
    return 0;
  }
  // The course first: a bad file is refused before the demonstrations are recorded.
  StatusOr<dog::PointCloudImport> course_file = dog::PointCloudImport{};
  if (!o.terrain_file.empty()) course_file = dog::ImportPointCloud(o.terrain_file);
  if (!course_file.ok()) return Fail(course_file.status(), o.as_json);
  StatusOr<std::vector<Source>> sources = RecordDemos(o.demos, o.only, "exp-transfer");
  if (!sources.ok()) return Fail(sources.status(), o.as_json);
  if (!o.write_sources.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.write_sources, ec);
    json written = json::array();
    for (const Source& s : *sources) {
      const std::string path = o.write_sources + "/" + s.name + ".pcd";
      const Status st = dog::SaveHeightmapPcd(s.terrain, path);
      if (!st.ok()) return Fail(st, o.as_json);
      written.push_back(path);
      std::fprintf(out, "wrote %s\n", path.c_str());
    }
    result["written"] = written;
  }
  if (o.self_match) {
    int total = 0, matched = 0, spurious = 0, discarded = 0;
    double seconds = 0;
    json terrains = json::array();
    for (const Source& s : *sources) {
      std::vector<transfer::TransferSource> srcs;
      for (size_t i = 0; i < s.demos.size(); ++i) {
        srcs.push_back({s.demos[i], s.name, &s.terrain, &s.libraries[i]});
      }
      const auto t1 = std::chrono::steady_clock::now();
      StatusOr<transfer::TransferResult> r =
          transfer::TransferLibraries(srcs, s.terrain, s.name, *basis, TransferOptionsOf(o));
      if (!r.ok()) return Fail(r.status(), o.as_json);
      const double secs =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
      seconds += secs;
      std::map<std::string, size_t> demo_index;
      for (size_t i = 0; i < s.demos.size(); ++i) demo_index[s.demos[i]] = i;
      // Algorithm 2 matches a step several times: it is matched back when one of them is, and
      // every other match counts spurious.
      std::set<std::pair<std::string, uint32_t>> back;
      int m = 0, sp = 0;
      for (const trajlib::records::Trajectory& t : r->trajectories) {
        const trajlib::records::TransferOrigin& origin = t.transfers(0);
        const dog::BehaviourStep& step = s.steps[demo_index.at(origin.library())][origin.step()];
        const transfer::LocalFrame f = transfer::StepFrame(step.start).value();
        const double dp = std::hypot(origin.x() - f.origin.x(), origin.y() - f.origin.y());
        const double dyaw = std::abs(std::remainder(origin.yaw() - f.yaw, 2 * std::numbers::pi)) *
                            180 / std::numbers::pi;
        if (dp <= o.position_m && dyaw <= o.yaw_deg &&
            back.insert({origin.library(), origin.step()}).second) {
          ++m;
        } else {
          ++sp;
          if (o.verbose) {
            std::fprintf(stderr,
                         "  spurious: %s step %u recorded at (%.3f, %.3f, %.1f deg) matched at "
                         "(%.3f, %.3f, %.1f deg), error %.2e m^2\n",
                         origin.library().c_str(), origin.step(), f.origin.x(), f.origin.y(),
                         f.yaw * 180 / std::numbers::pi, origin.x(), origin.y(),
                         origin.yaw() * 180 / std::numbers::pi, origin.error());
          }
        }
      }
      const int n = static_cast<int>(r->source_steps);
      total += n;
      matched += m;
      spurious += sp;
      discarded += static_cast<int>(r->discarded + r->unplaceable);
      std::fprintf(
          out,
          "%-22s %3zu demos %4d steps: %4d matched back, %3d spurious, %3zu discarded (%.2f s)\n",
          s.name.c_str(), s.demos.size(), n, m, sp, r->discarded + r->unplaceable, secs);
      terrains.push_back(json{{"name", s.name},
                              {"demos", s.demos},
                              {"steps", n},
                              {"matched", m},
                              {"spurious", sp},
                              {"discarded", r->discarded + r->unplaceable},
                              {"seconds", secs}});
    }
    const double fraction = total > 0 ? static_cast<double>(matched) / total : 0.0;
    std::fprintf(out,
                 "matched back within %.0f cm and %.0f deg: %d of %d (%.3f), spurious %d, "
                 "discarded %d; transfer %.2f s\n",
                 o.position_m * 100, o.yaw_deg, matched, total, fraction, spurious, discarded,
                 seconds);
    result["matched_fraction"] = fraction;
    result["spurious"] = spurious;
    result["discarded"] = discarded;
    result["source_steps"] = total;
    result["transfer_seconds"] = seconds;
    result["terrains"] = terrains;
  }
  if (o.modified) {
    json courses = json::array();
    int on_replaced = 0, back = 0, unchanged = 0;
    for (const Source& s : *sources) {
      if (s.name.rfind("modular-rocks", 0) != 0) continue;
      trajlib::experiments::ModifiedCourseSource m{s.name, &s.terrain, {}, {}};
      for (size_t i = 0; i < s.demos.size(); ++i) {
        m.libraries.push_back({s.demos[i], s.name, &s.terrain, &s.libraries[i]});
        m.steps.push_back(&s.steps[i]);
      }
      o.modify.match = o.match;
      o.modify.verbose = o.verbose;
      StatusOr<json> c = trajlib::experiments::TransferOntoModified(m, *basis, o.modify, stderr);
      if (!c.ok()) return Fail(c.status(), o.as_json);
      on_replaced += (*c)["matches_on_replaced"].get<int>();
      back += (*c)["unchanged"]["matched_back"].get<int>();
      unchanged += (*c)["unchanged"]["steps"].get<int>();
      std::fprintf(out, "%s\n", c->dump().c_str());
      courses.push_back(std::move(*c));
    }
    if (courses.empty()) {
      return Fail(Status::InvalidArgument("--modified: no modular-rocks source course among the "
                                          "demonstrations"),
                  o.as_json);
    }
    std::fprintf(out, "modified: %d matches on the replaced part; unchanged part %d of %d back\n",
                 on_replaced, back, unchanged);
    result["modified"] = json{{"courses", courses},
                              {"matches_on_replaced", on_replaced},
                              {"unchanged_fraction", unchanged > 0 ? 1.0 * back / unchanged : 0.0}};
  }
  if (o.speed_boards > 0) {
    // A course nobody recorded on: modular rocks, seed 5.
    dog::TerrainOptions topt;
    topt.boards = o.speed_boards;
    StatusOr<dog::Heightmap> course =
        dog::GenerateTerrain(dog::TerrainKind::kModularRocks, 5, topt);
    if (!course.ok()) return Fail(course.status(), o.as_json);
    std::vector<transfer::TransferSource> srcs;
    for (const Source& s : *sources) {
      for (size_t i = 0; i < s.demos.size(); ++i) {
        srcs.push_back({s.demos[i], s.name, &s.terrain, &s.libraries[i]});
      }
    }
    const auto t1 = std::chrono::steady_clock::now();
    const std::clock_t c1 = std::clock();
    StatusOr<transfer::TransferResult> r =
        transfer::TransferLibraries(srcs, *course, "speed", *basis, TransferOptionsOf(o));
    if (!r.ok()) return Fail(r.status(), o.as_json);
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    const double cpu = static_cast<double>(std::clock() - c1) / CLOCKS_PER_SEC;
    std::fprintf(out,
                 "speed: %zu source steps onto a %.1f m x %.1f m course: %zu matched, %zu "
                 "discarded; %.2f s (%.2f s CPU)\n",
                 r->source_steps, course->size_x(), course->size_y(), r->trajectories.size(),
                 r->discarded + r->unplaceable, secs, cpu);
    result["speed"] = json{{"source_steps", r->source_steps},
                           {"course_m", {course->size_x(), course->size_y()}},
                           {"matched", r->trajectories.size()},
                           {"discarded", r->discarded + r->unplaceable},
                           {"seconds", secs},
                           {"cpu_seconds", cpu}};
  }
  if (!o.terrain_file.empty()) {
    const Status st = RunCourse(o, course_file->map, *sources, *basis, out, &result);
    if (!st.ok()) return Fail(st, o.as_json);
  }
  if (!cases.empty()) {
    const Status st = RunCases(o, cases, *sources, *basis, out, &result);
    if (!st.ok()) return Fail(st, o.as_json);
  }
  if (o.as_json) trajlib::client::PrintJson(result);
  return 0;
}
