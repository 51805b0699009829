// exp-transfer-batch: the batch transfer's figure. Records the shipped demonstrations
// (transfer_demos.h), uploads each course's demonstrations as one library to a server of its own
// (or --domain), generates --terrains courses (the generator's kinds in turn, seeds 1, 2, ...),
// and times the same work twice on that server: as one batch (TransferOpBatch, transfer and
// search per terrain) and as separate transfer and search requests one terrain after another.
// Each run has its own copy of every terrain (its own name), so that neither finds the other's
// gap plans cached. Prints the batch's per-terrain table and the ratio, or with --json
// {"terrains", "sources", "steps", "batch": {"seconds", "threads", "rows": [...]}, "sequential":
// {"seconds", "rows": [{"terrain", "matches", "found", "demonstrated", "planned", "seconds"}]},
// "speedup"} (with --batch-only the batch alone, and the terrains each server of a shared store
// did); with its own server also each run's "server_cpu_s" and "cores_busy" (the server's
// CPU seconds over the run's wall seconds), "cores", and "speedup_bound" (cores ÷ the cores one
// terrain after another keeps busy: what no schedule of the same work here can beat).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "clients/common/client.h"
#include "clients/common/command_line.h"
#include "clients/common/json_output.h"
#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/terrain_generators.h"
#include "drivers/dog/terrain_record.h"
#include "server/core/metric.h"
#include "server/service/transfer_batch.h"
#include "tests/bench/bench_support.h"
#include "tests/experiments/common/own_server.h"
#include "tests/experiments/dog/transfer_demos.h"

namespace {

using json = nlohmann::json;
using trajlib::Status;
using trajlib::StatusOr;
namespace dog = trajlib::dog;
namespace records = trajlib::records;
using Clock = std::chrono::steady_clock;

struct Options {
  std::string demos = TRAJLIB_SOURCE_DIR "/clients/dog/demos";
  std::string only;
  int terrains = 20;
  int boards = 2;
  double runout = 0.3;
  int64_t domain = -1;
  std::vector<std::string> server_flags;
  bool no_search = false;
  bool batch_only = false;
  bool as_json = false;
};

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// The generated terrains: the kinds but flat in turn, seeds 1, 2, ... per kind.
StatusOr<std::vector<std::pair<std::string, dog::Heightmap>>> Terrains(const Options& o) {
  const dog::TerrainKind kinds[] = {dog::TerrainKind::kModularRocks,
                                    dog::TerrainKind::kTruncatedRocks, dog::TerrainKind::kSlopes,
                                    dog::TerrainKind::kGap, dog::TerrainKind::kBarrier};
  std::vector<std::pair<std::string, dog::Heightmap>> out;
  dog::TerrainOptions topts;
  topts.boards = o.boards;
  for (int i = 0; i < o.terrains; ++i) {
    const dog::TerrainKind kind = kinds[i % 5];
    const uint64_t seed = static_cast<uint64_t>(i / 5 + 1);
    TRAJLIB_ASSIGN_OR_RETURN(const dog::Heightmap course, dog::GenerateTerrain(kind, seed, topts));
    TRAJLIB_ASSIGN_OR_RETURN(dog::Heightmap map, dog::AppendRunout(course, o.runout));
    out.emplace_back(std::string(dog::TerrainKindName(kind)) + "-s" + std::to_string(seed),
                     std::move(map));
  }
  return out;
}

/// The server's CPU seconds so far when this program started it, else -1.
double ServerCpu(const trajlib::client::OwnServer& own) {
  return own.pid() > 0 ? trajlib::bench::ProcessCpuSeconds(own.pid()) : -1.0;
}

StatusOr<json> Run(const Options& o) {
  TRAJLIB_ASSIGN_OR_RETURN(
      const std::vector<trajlib::experiments::Source> sources,
      trajlib::experiments::RecordDemos(o.demos, o.only, "exp-transfer-batch"));
  if (sources.empty()) return Status::InvalidArgument("no demonstration recorded");
  trajlib::client::OwnServer own;
  TRAJLIB_ASSIGN_OR_RETURN(
      std::unique_ptr<trajlib::client::Client> c,
      trajlib::client::ConnectOrStart(o.domain, "exp-transfer-batch", &own, o.server_flags));
  // The sources: one library per course, on its course.
  std::vector<std::string> libraries;
  std::size_t steps = 0;
  for (const trajlib::experiments::Source& s : sources) {
    TRAJLIB_RETURN_IF_ERROR(
        c->ImportTerrain(dog::TerrainToRecord(s.terrain, s.name, "exp-transfer-batch"), true));
    records::LibraryFile file;
    records::Library* lib = file.mutable_library();
    lib->set_name("src-" + s.name);
    lib->set_robot(records::ROBOT_DOG);
    lib->set_kind(std::string(dog::kBehaviourKind));
    lib->set_environment_id(s.name);
    lib->set_state_dim(trajlib::core::StateDim(records::ROBOT_DOG));
    lib->set_action_dim(trajlib::core::ActionDim(records::ROBOT_DOG));
    *lib->mutable_metric() = trajlib::core::DefaultMetric(records::ROBOT_DOG);
    for (std::size_t k = 0; k < s.libraries.size(); ++k) {
      for (const records::Trajectory& t : s.libraries[k]) {
        records::Trajectory* added = file.add_trajectories();
        *added = t;
        added->set_id(static_cast<uint64_t>(file.trajectories_size()));
      }
      steps += s.steps[k].size();
    }
    TRAJLIB_RETURN_IF_ERROR(c->ImportLibrary(file, true).status());
    libraries.push_back(lib->name());
  }
  TRAJLIB_ASSIGN_OR_RETURN(const auto terrains, Terrains(o));
  for (const auto& [name, map] : terrains) {
    for (const char* run : {"b-", "s-"}) {
      if (o.batch_only && run[0] == 's') continue;
      TRAJLIB_RETURN_IF_ERROR(
          c->ImportTerrain(dog::TerrainToRecord(map, run + name, "exp-transfer-batch"), true));
    }
  }
  // The basis first, so that neither run fits it.
  TRAJLIB_RETURN_IF_ERROR(c->FitTransferBasis({}).status());

  // The batch.
  records::TransferBatchSpec spec;
  for (const std::string& l : libraries) spec.add_sources(l);
  for (const auto& t : terrains) {
    records::TransferBatchTarget* target = spec.add_targets();
    target->set_terrain("b-" + t.first);
    target->set_search(!o.no_search);
  }
  spec.set_out_prefix("x");
  spec.set_replace(true);
  spec.set_algorithm(1);
  std::fprintf(stderr, "exp-transfer-batch: the batch onto %zu terrains ...\n", terrains.size());
  const auto b0 = Clock::now();
  const double b_cpu0 = ServerCpu(own);
  TRAJLIB_ASSIGN_OR_RETURN(const records::TransferBatchReport batch, c->TransferBatch(spec));
  const double batch_s = Since(b0);
  const double batch_cpu = ServerCpu(own) - b_cpu0;
  json batch_rows = json::array();
  for (const records::TransferBatchRow& r : batch.rows()) {
    batch_rows.push_back(json{{"terrain", r.terrain()},
                              {"matches", r.matches()},
                              {"found", r.found()},
                              {"demonstrated", r.demonstrated()},
                              {"planned", r.planned()},
                              {"seconds", r.seconds()},
                              {"status", r.status()},
                              {"error", r.error()}});
  }

  // Which server's batch workers did each terrain (several servers on one shared store): the
  // newest batch in the store's work.
  json servers = json::object();
  uint32_t taken_over = 0;
  TRAJLIB_ASSIGN_OR_RETURN(const records::TransferJobList jobs, c->TransferJobs());
  const records::TransferJobEntry* newest = nullptr;
  for (const records::TransferJobEntry& j : jobs.jobs()) {
    if (j.server().empty()) continue;
    if (newest == nullptr || j.started_unix_ms() > newest->started_unix_ms()) newest = &j;
  }
  if (newest != nullptr) {
    for (const records::TransferJobItem& i : newest->items()) {
      servers[i.server()] = servers.value(i.server(), 0) + 1;
      if (i.attempts() > 1) ++taken_over;
    }
  }
  json out{{"terrains", terrains.size()},
           {"sources", libraries},
           {"steps", steps},
           {"batch",
            {{"seconds", batch_s},
             {"threads", batch.threads()},
             {"rows", batch_rows},
             {"terrains_by_server", servers},
             {"taken_over", taken_over}}}};
  if (o.batch_only) return out;

  // The same work one terrain after another.
  std::fprintf(stderr, "exp-transfer-batch: one terrain after another ...\n");
  json seq_rows = json::array();
  const auto s0 = Clock::now();
  const double s_cpu0 = ServerCpu(own);
  for (std::size_t i = 0; i < terrains.size(); ++i) {
    const std::string terrain = "s-" + terrains[i].first;
    const std::string out = trajlib::service::BatchLibraryName("x", terrain);
    const auto t0 = Clock::now();
    TRAJLIB_ASSIGN_OR_RETURN(const records::TransferReport tr,
                             c->TransferLibraries(libraries, terrain, out, true));
    json row{{"terrain", terrain}, {"matches", tr.matches_size()}};
    if (!o.no_search) {
      const trajlib::service::BatchEnds ends =
          trajlib::service::ResolveBatchEnds(spec.targets(static_cast<int>(i)), terrains[i].second);
      trajlib::client::SearchQuery q;
      q.start_x = ends.start_x;
      q.start_y = ends.start_y;
      q.start_yaw = ends.start_yaw;
      q.goal_x = ends.goal_x;
      q.goal_y = ends.goal_y;
      q.replace = true;
      TRAJLIB_ASSIGN_OR_RETURN(
          const records::SearchReport sr,
          c->SearchTransferred(out, q, trajlib::service::BatchPathName("x", terrain)));
      row["found"] = sr.found();
      row["demonstrated"] = sr.demonstrated();
      row["planned"] = sr.planned();
    }
    row["seconds"] = Since(t0);
    seq_rows.push_back(row);
  }
  const double seq_s = Since(s0);
  const double seq_cpu = ServerCpu(own) - s_cpu0;
  out["sequential"] = {{"seconds", seq_s}, {"rows", seq_rows}};
  out["speedup"] = batch_s > 0 ? seq_s / batch_s : 0.0;
  // What bounds the speed-up: the cores one terrain after another already keeps busy. No
  // schedule of the same work on this machine's cores can be faster than cores / that.
  if (own.pid() > 0 && b_cpu0 >= 0 && s_cpu0 >= 0 && batch_cpu >= 0 && seq_cpu >= 0) {
    const double cores = static_cast<double>(std::max(1u, std::thread::hardware_concurrency()));
    const double seq_busy = seq_s > 0 ? seq_cpu / seq_s : 0.0;
    out["batch"]["server_cpu_s"] = batch_cpu;
    out["batch"]["cores_busy"] = batch_s > 0 ? batch_cpu / batch_s : 0.0;
    out["sequential"]["server_cpu_s"] = seq_cpu;
    out["sequential"]["cores_busy"] = seq_busy;
    out["cores"] = cores;
    out["speedup_bound"] = seq_busy > 0 ? cores / seq_busy : 0.0;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app(
      "batch transfer of the shipped demonstrations onto generated terrains on a server of its "
      "own, timed against the same transfers and searches one terrain after another");
  app.add_option("--demos", o.demos, "folder of demonstration scripts")->capture_default_str();
  app.add_option("--only", o.only, "only the scripts whose file name contains this");
  app.add_option("--terrains", o.terrains, "generated terrains (1..32)")
      ->check(CLI::Range(1, 32))
      ->capture_default_str();
  app.add_option("--boards", o.boards, "boards per terrain (1..8)")
      ->check(CLI::Range(1, 8))
      ->capture_default_str();
  app.add_option("--domain", o.domain, "DDS domain of a running server (default: start one)");
  app.add_option("--server-flag", o.server_flags,
                 "a flag for the server it starts (repeat), e.g. --server-flag=--batch-terrains=1");
  app.add_flag("--no-search", o.no_search, "transfer only");
  app.add_flag("--batch-only", o.batch_only,
               "time the batch alone (no run one terrain after another), e.g. on servers of a "
               "shared store started beside it (tests/experiments/servers/batch-split)");
  app.add_flag("--json", o.as_json, "print one JSON document");
  if (const auto exit = trajlib::client::ParseCommandLine(app, argc, argv, "exp-transfer-batch")) {
    return *exit;
  }
  StatusOr<json> r = Run(o);
  if (!r.ok()) return trajlib::client::ReportError("exp-transfer-batch", r.status(), o.as_json);
  if (o.as_json) {
    trajlib::client::PrintJson(*r);
    return 0;
  }
  std::printf("%-26s %7s %5s %12s %8s %8s  %s\n", "terrain", "matches", "path", "demo/planned",
              "batch s", "alone s", "status");
  const json& rows = (*r)["batch"]["rows"];
  const json alone = o.batch_only ? json::array() : (*r)["sequential"]["rows"];
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const json& row = rows[i];
    const bool found = row["found"].get<bool>();
    const std::string steps = found ? std::to_string(row["demonstrated"].get<int>()) + "/" +
                                          std::to_string(row["planned"].get<int>())
                                    : "-";
    std::printf("%-26s %7d %5s %12s %8.2f %8.2f  %s\n", row["terrain"].get<std::string>().c_str(),
                row["matches"].get<int>(),
                o.no_search ? "-"
                : found     ? "found"
                            : "none",
                steps.c_str(), row["seconds"].get<double>(),
                o.batch_only ? 0.0 : alone[i]["seconds"].get<double>(),
                row["status"].get<std::string>().c_str());
  }
  for (const auto& [server, count] : (*r)["batch"]["terrains_by_server"].items()) {
    std::printf("server %s: %d terrains\n", server.c_str(), count.get<int>());
  }
  if (o.batch_only) {
    std::printf("batch %.2f s\n", (*r)["batch"]["seconds"].get<double>());
    return 0;
  }
  std::printf("batch %.2f s (%d at once), one after another %.2f s: %.2fx\n",
              (*r)["batch"]["seconds"].get<double>(), (*r)["batch"]["threads"].get<int>(),
              (*r)["sequential"]["seconds"].get<double>(), (*r)["speedup"].get<double>());
  if (r->contains("speedup_bound")) {
    std::printf(
        "server cores busy: batch %.2f, one after another %.2f of %.0f: no schedule of this work "
        "beats %.2fx here\n",
        (*r)["batch"]["cores_busy"].get<double>(), (*r)["sequential"]["cores_busy"].get<double>(),
        (*r)["cores"].get<double>(), (*r)["speedup_bound"].get<double>());
  }
  return 0;
}
