// exp-faults: the server under scripted faults, each repeatable from one command:
//   kill9     SIGKILL of the server while adds, imports or growth stream in, round after round
//   loss      packet loss in every participant while robots query and operators upload
//   diskfull  a disk that fills up during an import
//   restart   SIGKILL and restart of the server while N robot processes query it
//   load      N robot processes for minutes, uploads and growth beside them
//   flood     many bulk imports at once beside robot processes: memory bounded, excess refused
// Each prints what it found per round or case and a summary; --json for one document.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clients/common/command_line.h"
#include "clients/common/json_output.h"
#include "tests/experiments/common/own_server.h"
#include "tests/experiments/faults/disk_full.h"
#include "tests/experiments/faults/fleet_load.h"
#include "tests/experiments/faults/flood_run.h"
#include "tests/experiments/faults/kill_rounds.h"
#include "tests/experiments/faults/loss_run.h"
#include "tests/experiments/faults/restart_run.h"
#include "tests/experiments/faults/robot_process.h"
#include "tests/experiments/faults/server_child.h"

namespace {

using json = nlohmann::json;
using trajlib::Status;
using trajlib::StatusOr;
namespace faults = trajlib::faults;

constexpr const char* kProgram = "exp-faults";

int Fail(const Status& s, bool as_json) {
  return trajlib::client::ReportError(kProgram, s, as_json);
}

/// A temporary directory for one run's stores and logs, removed at the end unless --keep.
struct RunDir {
  std::string path;
  bool keep = false;
  ~RunDir() {
    std::error_code ignored;
    if (!path.empty() && !keep) std::filesystem::remove_all(path, ignored);
  }
};

StatusOr<std::string> MakeRunDir(const std::string& what) {
  std::string pattern = "/tmp/exp-faults-" + what + "-XXXXXX";
  if (mkdtemp(pattern.data()) == nullptr) {
    return Status::Unavailable("cannot make a temporary directory " + pattern);
  }
  return pattern;
}

std::string SourceFile(const std::string& relative) {
  return (std::filesystem::read_symlink("/proc/self/exe")
              .parent_path()
              .parent_path()
              .parent_path() /
          relative)
      .string();
}

json CountsJson(const faults::CallCounts& c) {
  return {{"sent", c.sent},
          {"answered", c.answered},
          {"timed_out", c.timed_out},
          {"other", c.other},
          {"first_other", c.first_other},
          {"p50_ms", c.p50_ms},
          {"p99_ms", c.p99_ms},
          {"max_ms", c.max_ms}};
}

struct Common {
  bool as_json = false;
  bool keep = false;
};

int RunKill9(const Common& common, int rounds, const std::vector<std::string>& kinds,
             uint64_t seed) {
  faults::KillOptions options;
  options.rounds = rounds;
  options.seed = seed;
  options.kinds.clear();
  for (const std::string& k : kinds) {
    auto kind = faults::ParseKind(k);
    if (!kind.ok()) return Fail(kind.status(), common.as_json);
    options.kinds.push_back(*kind);
  }
  std::ifstream board(SourceFile("drivers/maze/data/brio-8-holes.json"));
  options.board_json.assign(std::istreambuf_iterator<char>(board), {});
  if (options.board_json.empty()) {
    return Fail(Status::NotFound("drivers/maze/data/brio-8-holes.json of the source tree"),
                common.as_json);
  }
  trajlib::client::UseLoopbackProfileIfUnset();
  trajlib::client::OwnServer domains;
  auto domain = domains.ReserveDomain();
  if (!domain.ok()) return Fail(domain.status(), common.as_json);
  auto dir_path = MakeRunDir("kill9");
  if (!dir_path.ok()) return Fail(dir_path.status(), common.as_json);
  RunDir dir{*dir_path, common.keep};
  faults::ServerChild server(dir.path + "/store.db", *domain, dir.path + "/server.log");
  if (auto started = server.Start(); !started.ok()) return Fail(started.status(), common.as_json);
  std::FILE* out = common.as_json ? stderr : stdout;
  std::fprintf(out, "%s kill9: %d rounds per kind on one store, DDS domain %u, logs in %s\n",
               kProgram, rounds, *domain, dir.path.c_str());
  std::fprintf(out, "%-6s %5s %6s %10s %9s %9s %7s %4s %4s %4s  %s\n", "kind", "round", "acked",
               "unresolved", "killed_s", "restart_s", "integr", "lost", "dup", "half", "note");
  options.on_round = [&](const faults::KillRound& r) {
    std::fprintf(out, "%-6s %5d %6llu %10llu %9.3f %9.3f %7s %4llu %4llu %4llu  %s\n",
                 faults::KindName(r.kind), r.round, static_cast<unsigned long long>(r.acknowledged),
                 static_cast<unsigned long long>(r.unresolved), r.killed_after_s, r.restart_s,
                 r.integrity_ok && r.damaged == 0 ? "ok" : "BAD",
                 static_cast<unsigned long long>(r.lost),
                 static_cast<unsigned long long>(r.duplicated),
                 static_cast<unsigned long long>(r.half_applied), r.note.c_str());
    std::fflush(out);
  };
  auto result = faults::RunKillRounds(server, options);
  if (!result.ok()) {
    dir.keep = true;
    return Fail(result.status().WithContext("logs kept in " + dir.path), common.as_json);
  }
  json kinds_json = json::array();
  int bad_rounds = 0;
  std::fprintf(out, "\n%-6s %6s %6s %6s %8s %5s %5s %5s %12s\n", "kind", "rounds", "ok", "acked",
               "integrity", "lost", "dup", "half", "restart_max_s");
  for (faults::MutationKind kind : options.kinds) {
    int n = 0, ok = 0, integrity = 0;
    uint64_t acked = 0, lost = 0, dup = 0, half = 0;
    std::vector<double> restarts;
    json rows = json::array();
    for (const faults::KillRound& r : *result) {
      if (r.kind != kind) continue;
      ++n;
      ok += r.ok();
      integrity += r.integrity_ok && r.damaged == 0;
      acked += r.acknowledged;
      lost += r.lost;
      dup += r.duplicated;
      half += r.half_applied;
      restarts.push_back(r.restart_s);
      rows.push_back({{"round", r.round},
                      {"acknowledged", r.acknowledged},
                      {"unresolved", r.unresolved},
                      {"killed_after_s", r.killed_after_s},
                      {"integrity_ok", r.integrity_ok},
                      {"damaged", r.damaged},
                      {"restart_s", r.restart_s},
                      {"lost", r.lost},
                      {"duplicated", r.duplicated},
                      {"half_applied", r.half_applied},
                      {"note", r.note}});
    }
    bad_rounds += n - ok;
    std::sort(restarts.begin(), restarts.end());
    const double restart_max = restarts.empty() ? 0 : restarts.back();
    const double restart_median = restarts.empty() ? 0 : restarts[restarts.size() / 2];
    std::fprintf(out, "%-6s %6d %6d %6llu %8d %5llu %5llu %5llu %12.2f\n", faults::KindName(kind),
                 n, ok, static_cast<unsigned long long>(acked), integrity,
                 static_cast<unsigned long long>(lost), static_cast<unsigned long long>(dup),
                 static_cast<unsigned long long>(half), restart_max);
    kinds_json.push_back({{"kind", faults::KindName(kind)},
                          {"rounds", n},
                          {"ok", ok},
                          {"acknowledged", acked},
                          {"integrity_ok", integrity},
                          {"lost", lost},
                          {"duplicated", dup},
                          {"half_applied", half},
                          {"restart_median_s", restart_median},
                          {"restart_max_s", restart_max},
                          {"per_round", rows}});
  }
  if (common.as_json) {
    trajlib::client::PrintJson(
        {{"case", "kill9"}, {"seed", std::to_string(seed)}, {"kinds", kinds_json}});
  }
  return bad_rounds == 0 ? 0 : 2;
}

int RunLossCase(const Common& common, const faults::LossOptions& options) {
  trajlib::client::UseLoopbackProfileIfUnset();
  trajlib::client::OwnServer domains;
  auto domain = domains.ReserveDomain();
  if (!domain.ok()) return Fail(domain.status(), common.as_json);
  auto dir_path = MakeRunDir("loss");
  if (!dir_path.ok()) return Fail(dir_path.status(), common.as_json);
  RunDir dir{*dir_path, common.keep};
  std::FILE* out = common.as_json ? stderr : stdout;
  std::fprintf(out,
               "%s loss: %d per mille of every participant's packets dropped, %.0f s, %d robots "
               "at %.0f Hz (deadline %.0f ms), an operator adding, one importing\n",
               kProgram, options.permille, options.seconds, options.robots, options.policy_hz,
               options.policy_deadline_s * 1e3);
  auto r = faults::RunLoss(dir.path, *domain, options);
  if (!r.ok()) {
    dir.keep = true;
    return Fail(r.status().WithContext("logs kept in " + dir.path), common.as_json);
  }
  std::fprintf(out, "%-8s %7s %8s %9s %6s %8s %8s %8s\n", "calls", "sent", "answered", "timed_out",
               "other", "p50_ms", "p99_ms", "max_ms");
  for (const auto& [name, c] :
       {std::pair<const char*, const faults::CallCounts&>{"policy", r->policy},
        {"adds", r->adds},
        {"imports", r->imports}}) {
    std::fprintf(
        out, "%-8s %7llu %8llu %9llu %6llu %8.2f %8.2f %8.1f  %s\n", name,
        static_cast<unsigned long long>(c.sent), static_cast<unsigned long long>(c.answered),
        static_cast<unsigned long long>(c.timed_out), static_cast<unsigned long long>(c.other),
        c.p50_ms, c.p99_ms, c.max_ms, c.first_other.c_str());
  }
  std::fprintf(out, "mutations lost: %llu, applied twice: %llu\n",
               static_cast<unsigned long long>(r->lost),
               static_cast<unsigned long long>(r->duplicated));
  if (common.as_json) {
    trajlib::client::PrintJson({{"case", "loss"},
                                {"permille", options.permille},
                                {"seconds", options.seconds},
                                {"robots", options.robots},
                                {"policy", CountsJson(r->policy)},
                                {"adds", CountsJson(r->adds)},
                                {"imports", CountsJson(r->imports)},
                                {"lost", r->lost},
                                {"duplicated", r->duplicated}});
  }
  const bool silent = r->policy.other + r->adds.other + r->imports.other > 0;
  return r->lost + r->duplicated == 0 && !silent ? 0 : 2;
}

int RunDiskFullCase(const Common& common, const faults::DiskFullOptions& options) {
  trajlib::client::UseLoopbackProfileIfUnset();
  trajlib::client::OwnServer domains;
  auto domain = domains.ReserveDomain();
  if (!domain.ok()) return Fail(domain.status(), common.as_json);
  auto dir_path = MakeRunDir("diskfull");
  if (!dir_path.ok()) return Fail(dir_path.status(), common.as_json);
  RunDir dir{*dir_path, common.keep};
  auto r = faults::RunDiskFull(dir.path, *domain, options);
  if (!r.ok()) {
    dir.keep = true;
    return Fail(r.status().WithContext("logs kept in " + dir.path), common.as_json);
  }
  std::FILE* out = common.as_json ? stderr : stdout;
  std::fprintf(out, "%s diskfull (%s, %llu bytes): an import of %llu bytes\n", kProgram,
               r->limit.c_str(), static_cast<unsigned long long>(options.bytes),
               static_cast<unsigned long long>(r->import_bytes));
  std::fprintf(out, "  refused with:            %s\n",
               r->import_error.empty() ? "(it was stored)" : r->import_error.c_str());
  std::fprintf(out, "  partial library stored:  %s\n", r->partial_library ? "YES" : "no");
  std::fprintf(out, "  policy served after:     %s\n", r->served_after ? "yes" : "NO");
  std::fprintf(out, "  small add after:         %s\n",
               r->small_add_after ? "stored" : r->small_add_error.c_str());
  std::fprintf(out, "  exit at SIGTERM:         %d\n", r->exit_code);
  std::fprintf(out, "  integrity_check:         %s, %llu damaged records\n",
               r->integrity_ok ? "ok" : "FAILED", static_cast<unsigned long long>(r->damaged));
  std::fprintf(out, "  a new server serves it:  %s\n", r->restarted_serves ? "yes" : "NO");
  if (common.as_json) {
    trajlib::client::PrintJson({{"case", "diskfull"},
                                {"limit", r->limit},
                                {"bytes", options.bytes},
                                {"import_bytes", r->import_bytes},
                                {"import_error", r->import_error},
                                {"partial_library", r->partial_library},
                                {"served_after", r->served_after},
                                {"small_add_after", r->small_add_after},
                                {"small_add_error", r->small_add_error},
                                {"exit_code", r->exit_code},
                                {"integrity_ok", r->integrity_ok},
                                {"damaged", r->damaged},
                                {"restarted_serves", r->restarted_serves}});
  }
  const bool good = !r->import_error.empty() && !r->partial_library && r->served_after &&
                    r->integrity_ok && r->damaged == 0 && r->restarted_serves;
  return good ? 0 : 2;
}

int RunRestartCase(const Common& common, const faults::RestartOptions& options) {
  trajlib::client::UseLoopbackProfileIfUnset();
  trajlib::client::OwnServer domains;
  auto domain = domains.ReserveDomain();
  if (!domain.ok()) return Fail(domain.status(), common.as_json);
  auto dir_path = MakeRunDir("restart");
  if (!dir_path.ok()) return Fail(dir_path.status(), common.as_json);
  RunDir dir{*dir_path, common.keep};
  std::FILE* out = common.as_json ? stderr : stdout;
  std::fprintf(out,
               "%s restart: %d robot processes at %.0f Hz (deadline %.0f ms); SIGKILL after "
               "%.0f s, the server down %.1f s, then started again; logs in %s\n",
               kProgram, options.robots, options.hz, options.policy_deadline_s * 1e3,
               options.warmup_s, options.down_s, dir.path.c_str());
  auto r = faults::RunRestart(dir.path, *domain, options);
  if (!r.ok()) {
    dir.keep = true;
    return Fail(r.status().WithContext("logs kept in " + dir.path), common.as_json);
  }
  std::vector<double> resumed = r->resumed_after_spawn_s;
  std::sort(resumed.begin(), resumed.end());
  const int no_outage = static_cast<int>(
      std::count_if(resumed.begin(), resumed.end(), [](double s) { return s < 0; }));
  const double worst = resumed.empty() ? 0 : resumed.back();
  const double median = resumed.empty() ? 0 : resumed[resumed.size() / 2];
  const double serving = r->serving_at - r->spawned_at;
  std::fprintf(out, "robots reporting:          %d of %d\n", r->robots_reported, r->robots);
  std::fprintf(out, "new server answered after: %.2f s from its spawn\n", serving);
  std::fprintf(out, "robots resumed after:      median %.2f s, worst %.2f s from the spawn%s\n",
               median, worst,
               no_outage > 0 ? (" (" + std::to_string(no_outage) + " saw no outage)").c_str() : "");
  std::fprintf(out,
               "queries:                   %llu answered, %llu failed, %llu answered "
               "differently than before\n",
               static_cast<unsigned long long>(r->answered),
               static_cast<unsigned long long>(r->failed),
               static_cast<unsigned long long>(r->changed));
  if (common.as_json) {
    trajlib::client::PrintJson({{"case", "restart"},
                                {"robots", r->robots},
                                {"robots_reported", r->robots_reported},
                                {"hz", options.hz},
                                {"serving_after_spawn_s", serving},
                                {"resumed_median_s", median},
                                {"resumed_worst_s", worst},
                                {"resumed_after_spawn_s", r->resumed_after_spawn_s},
                                {"answered", r->answered},
                                {"failed", r->failed},
                                {"changed", r->changed}});
  }
  const bool good = r->robots_reported == r->robots && r->changed == 0 && worst <= 3.0;
  return good ? 0 : 2;
}

int RunLoadCase(const Common& common, const faults::LoadOptions& options) {
  trajlib::client::UseLoopbackProfileIfUnset();
  std::ifstream board(SourceFile("drivers/maze/data/brio-8-holes.json"));
  const std::string board_json(std::istreambuf_iterator<char>(board), {});
  if (board_json.empty()) {
    return Fail(Status::NotFound("drivers/maze/data/brio-8-holes.json of the source tree"),
                common.as_json);
  }
  trajlib::client::OwnServer domains;
  auto domain = domains.ReserveDomain();
  if (!domain.ok()) return Fail(domain.status(), common.as_json);
  auto dir_path = MakeRunDir("load");
  if (!dir_path.ok()) return Fail(dir_path.status(), common.as_json);
  RunDir dir{*dir_path, common.keep};
  std::FILE* out = common.as_json ? stderr : stdout;
  std::fprintf(out,
               "%s load: %d robot processes at %.0f Hz (a reply later than %.0f ms is lost) for "
               "%.0f min after a %.0f s warm-up; an operator uploading (a trajectory a second, a "
               "library every 30 s), growth requests one after another; logs in %s\n",
               kProgram, options.robots, options.hz, options.policy_deadline_s * 1e3,
               options.minutes, options.warmup_s, dir.path.c_str());
  auto r = faults::RunLoad(dir.path, *domain, board_json, options);
  if (!r.ok()) {
    dir.keep = true;
    return Fail(r.status().WithContext("logs kept in " + dir.path), common.as_json);
  }
  std::fprintf(out, "%6s %9s %6s %8s %8s %10s %8s %8s %5s\n", "minute", "answered", "lost",
               "p50_ms", "p99_ms", "worst_p99", "max_ms", "rss_mib", "fds");
  json minutes = json::array();
  uint64_t lost = 0;
  double worst_median_p99 = 0;
  for (const faults::LoadMinute& m : r->minutes) {
    std::fprintf(out, "%6d %9llu %6llu %8.3f %8.3f %10.3f %8.1f %8.1f %5llu\n", m.minute,
                 static_cast<unsigned long long>(m.answered),
                 static_cast<unsigned long long>(m.lost), m.p50_ms, m.p99_ms, m.worst_p99_ms,
                 m.max_ms, m.rss_mib, static_cast<unsigned long long>(m.fds));
    lost += m.lost;
    worst_median_p99 = std::max(worst_median_p99, m.p99_ms);
    minutes.push_back({{"minute", m.minute},
                       {"answered", m.answered},
                       {"lost", m.lost},
                       {"p50_ms", m.p50_ms},
                       {"p99_ms", m.p99_ms},
                       {"worst_p99_ms", m.worst_p99_ms},
                       {"max_ms", m.max_ms},
                       {"rss_mib", m.rss_mib},
                       {"fds", m.fds}});
  }
  std::fprintf(out,
               "robots reporting %d of %d; lost %llu; worst minute's p99 (median over robots) "
               "%.3f ms; RSS growth after the first minute %.1f %%; uploads %llu (%llu errors), "
               "growth requests %llu (%llu errors)%s%s\n",
               r->robots_reported, r->robots, static_cast<unsigned long long>(lost),
               worst_median_p99, 100 * r->rss_growth, static_cast<unsigned long long>(r->uploads),
               static_cast<unsigned long long>(r->upload_errors),
               static_cast<unsigned long long>(r->growths),
               static_cast<unsigned long long>(r->growth_errors),
               r->first_error.empty() ? "" : "; first error: ", r->first_error.c_str());
  if (common.as_json) {
    trajlib::client::PrintJson({{"case", "load"},
                                {"server_args", options.server_args},
                                {"robots", r->robots},
                                {"robots_reported", r->robots_reported},
                                {"hz", options.hz},
                                {"minutes", minutes},
                                {"lost", lost},
                                {"worst_p99_ms", worst_median_p99},
                                {"rss_growth", r->rss_growth},
                                {"uploads", r->uploads},
                                {"upload_errors", r->upload_errors},
                                {"growths", r->growths},
                                {"growth_errors", r->growth_errors},
                                {"first_error", r->first_error}});
  }
  const bool good = r->robots_reported == r->robots && lost == 0 && worst_median_p99 < 2.0 &&
                    r->rss_growth < 0.05 && r->upload_errors + r->growth_errors == 0;
  return good ? 0 : 2;
}

json PhaseJson(const faults::FloodPhase& p) {
  return {{"answered", p.answered},
          {"lost", p.lost},
          {"p50_ms", p.p50_ms},
          {"p99_ms", p.p99_ms},
          {"max_ms", p.max_ms}};
}

int RunFloodCase(const Common& common, const faults::FloodOptions& options) {
  trajlib::client::UseLoopbackProfileIfUnset();
  trajlib::client::OwnServer domains;
  auto domain = domains.ReserveDomain();
  if (!domain.ok()) return Fail(domain.status(), common.as_json);
  auto dir_path = MakeRunDir("flood");
  if (!dir_path.ok()) return Fail(dir_path.status(), common.as_json);
  RunDir dir{*dir_path, common.keep};
  std::FILE* out = common.as_json ? stderr : stdout;
  std::string args;
  for (const std::string& a : options.server_args) args += " " + a;
  std::fprintf(out,
               "%s flood: %d clients importing %.1f MiB libraries without pause for %.1f min, "
               "after %.0f s without, beside %d robot processes at %.0f Hz; server options:%s; "
               "logs in %s\n",
               kProgram, options.senders, options.mib, options.minutes, options.quiet_s,
               options.robots, options.hz, args.empty() ? " (defaults)" : args.c_str(),
               dir.path.c_str());
  auto r = faults::RunFlood(dir.path, *domain, options);
  if (!r.ok()) {
    dir.keep = true;
    return Fail(r.status().WithContext("logs kept in " + dir.path), common.as_json);
  }
  for (const auto& [name, p] : {std::pair{"quiet", r->quiet}, std::pair{"flood", r->flood}}) {
    std::fprintf(out,
                 "robots, %-5s: answered %llu, lost %llu, p50 %.3f ms, p99 %.3f ms, max %.1f ms\n",
                 name, static_cast<unsigned long long>(p.answered),
                 static_cast<unsigned long long>(p.lost), p.p50_ms, p.p99_ms, p.max_ms);
  }
  std::fprintf(out,
               "imports of %.1f MiB: applied %llu, refused %llu, timed out %llu, other errors "
               "%llu%s%s\n",
               r->payload_mib, static_cast<unsigned long long>(r->imports.answered),
               static_cast<unsigned long long>(r->refused),
               static_cast<unsigned long long>(r->imports.timed_out),
               static_cast<unsigned long long>(r->imports.other),
               r->imports.first_other.empty() ? "" : "; first: ", r->imports.first_other.c_str());
  if (!r->first_refusal.empty()) std::fprintf(out, "first refusal: %s\n", r->first_refusal.c_str());
  std::fprintf(out,
               "server RSS: at most %.0f MiB after one import; %.0f MiB before the flood, %.0f MiB "
               "at most, %.0f MiB after; CPU %.1f s during the flood\n",
               r->one_import_mib, r->rss_before_mib, r->rss_peak_mib, r->rss_after_mib,
               r->server_cpu_s);
  if (common.as_json) {
    trajlib::client::PrintJson({{"case", "flood"},
                                {"senders", options.senders},
                                {"payload_mib", r->payload_mib},
                                {"server_args", options.server_args},
                                {"robots", options.robots},
                                {"robots_reported", r->robots_reported},
                                {"quiet", PhaseJson(r->quiet)},
                                {"flood", PhaseJson(r->flood)},
                                {"imports", CountsJson(r->imports)},
                                {"refused", r->refused},
                                {"first_refusal", r->first_refusal},
                                {"one_import_mib", r->one_import_mib},
                                {"rss_before_mib", r->rss_before_mib},
                                {"rss_peak_mib", r->rss_peak_mib},
                                {"rss_after_mib", r->rss_after_mib},
                                {"server_cpu_s", r->server_cpu_s}});
  }
  const bool good = r->robots_reported == options.robots && r->quiet.lost + r->flood.lost == 0 &&
                    r->imports.other == 0;
  return good ? 0 : 2;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "exp-faults: trajlib-server under scripted faults, each repeatable from one command. Exit "
      "status 0 when nothing was lost, damaged or silently failed, 2 when something was, 1 when "
      "the experiment itself could not run."};
  app.require_subcommand(1);
  app.fallthrough();  // --json and --keep after the case's name too
  Common common;
  app.add_flag("--json", common.as_json, "one JSON document on stdout (progress on stderr)");
  app.add_flag("--keep", common.keep, "keep the run's stores and server logs in /tmp");

  int rounds = 100;
  std::vector<std::string> kinds = {"add", "import", "grow"};
  uint64_t seed = 1;
  CLI::App* kill9 = app.add_subcommand(
      "kill9",
      "SIGKILL the server at a random moment while one kind of mutation streams in, then check "
      "the store file (integrity_check, checksums), restart the server and compare the store "
      "with what was acknowledged (the call in flight is retried against the new server and "
      "must be applied once)");
  kill9->add_option("--rounds", rounds, "rounds per kind")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  kill9->add_option("--kinds", kinds, "mutation kinds: add, import, grow")
      ->delimiter(',')
      ->capture_default_str();
  kill9->add_option("--seed", seed, "seed of the kill times and the data")->capture_default_str();

  faults::LossOptions loss;
  CLI::App* loss_app = app.add_subcommand(
      "loss",
      "drop a share of every participant's outgoing packets (Cyclone's "
      "Internal/Test/XmitLossiness, server included) while robots query at their rate and "
      "operators add and import; every call must be answered or time out, and no acknowledged "
      "mutation may be lost or applied twice");
  loss_app->add_option("--permille", loss.permille, "packets dropped per thousand")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000));
  loss_app->add_option("--seconds", loss.seconds, "how long")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  loss_app->add_option("--robots", loss.robots, "robot threads")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  loss_app->add_option("--hz", loss.policy_hz, "each robot's query rate")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1000.0));
  loss_app
      ->add_option("--policy-deadline", loss.policy_deadline_s,
                   "a query's deadline, retries included (s)")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 10.0));

  faults::DiskFullOptions disk;
  std::string limit = geteuid() == 0 ? "tmpfs" : "fsize";
  double disk_mib = 16;
  CLI::App* disk_app = app.add_subcommand(
      "diskfull",
      "import a library half again as large as the space left for the store: the import must "
      "be refused with a clear error, nothing of it stored, the server serving on, the store "
      "intact");
  disk_app
      ->add_option("--limit", limit,
                   "tmpfs: the store on a tmpfs of that size (root only); fsize: the server's "
                   "RLIMIT_FSIZE (default: tmpfs as root, else fsize)")
      ->check(CLI::IsMember({"tmpfs", "fsize"}))
      ->capture_default_str();
  disk_app->add_option("--mib", disk_mib, "the space (MiB)")
      ->capture_default_str()
      ->check(CLI::Range(2.0, 40.0));

  faults::RestartOptions restart;
  CLI::App* restart_app = app.add_subcommand(
      "restart",
      "SIGKILL the server while N robot processes (each its own DDS participant) query it, and "
      "start it again on the same store: every robot must resume within 3 s of the new "
      "server's spawn, and no query may be answered differently than before");
  restart_app->add_option("--robots", restart.robots, "robot processes")
      ->capture_default_str()
      ->check(CLI::Range(1, 128));
  restart_app->add_option("--hz", restart.hz, "each robot's query rate")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1000.0));
  restart_app
      ->add_option("--warmup", restart.warmup_s, "seconds from the robots' start to the kill")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 600.0));
  restart_app->add_option("--down", restart.down_s, "seconds the server stays down")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 60.0));
  restart_app->add_option("--after", restart.after_s, "seconds the robots go on after the restart")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 600.0));

  faults::LoadOptions load;
  CLI::App* load_app = app.add_subcommand(
      "load",
      "N robot processes query at their rate for minutes while an operator uploads and growth "
      "requests run: lost replies and latency per minute, the server's RSS and open file "
      "descriptors (targets: 0 lost, p99 < 2 ms, RSS growth < 5 % after the first minute)");
  load_app->add_option("--robots", load.robots, "robot processes")
      ->capture_default_str()
      ->check(CLI::Range(1, 128));
  load_app->add_option("--hz", load.hz, "each robot's query rate")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1000.0));
  load_app->add_option("--minutes", load.minutes, "how long, after the warm-up")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 600.0));
  load_app->add_option("--warmup", load.warmup_s, "seconds for the robots to connect")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 600.0));
  load_app
      ->add_option("--policy-deadline", load.policy_deadline_s,
                   "a query's deadline (s): a later reply counts as lost")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 10.0));
  load_app
      ->add_option("--server-arg", load.server_args,
                   "a trajlib-server option for the run, e.g. --server-arg=--worker-nice=10")
      ->allow_extra_args(false);

  faults::FloodOptions flood;
  CLI::App* flood_app = app.add_subcommand(
      "flood",
      "many clients of one process send bulk library imports at once, without pause, beside "
      "robot processes: the server must hold a bounded amount of request memory, refuse the "
      "excess with RESOURCE_EXHAUSTED and keep the robots answered");
  flood_app->add_option("--senders", flood.senders, "importing clients (one client id each)")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  flood_app->add_option("--mib", flood.mib, "each import's size (MiB)")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 64.0));
  flood_app->add_option("--minutes", flood.minutes, "how long the flood goes on")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 60.0));
  flood_app->add_option("--quiet", flood.quiet_s, "seconds of queries before the flood")
      ->capture_default_str()
      ->check(CLI::Range(5.0, 60.0));
  flood_app->add_option("--robots", flood.robots, "robot processes")
      ->capture_default_str()
      ->check(CLI::Range(1, 128));
  flood_app
      ->add_option("--sender-nice", flood.sender_nice,
                   "the importing threads' nice value (19: they use what the server and the "
                   "robots leave of the CPU, as a client on another host would)")
      ->capture_default_str()
      ->check(CLI::Range(0, 19));
  flood_app
      ->add_option("--server-arg", flood.server_args,
                   "a trajlib-server option for the run, e.g. --server-arg=--max-request-mib=0")
      ->allow_extra_args(false);

  // One robot of the restart and load cases, started by them (not for people).
  uint32_t robot_domain = 0;
  double robot_until = 0, robot_epoch = 0, robot_hz = 100, robot_deadline = 0.05;
  CLI::App* robot_app = app.add_subcommand("robot", "one robot process of the restart case");
  robot_app->group("");  // hidden from --help
  robot_app->add_option("--domain", robot_domain)->required();
  robot_app->add_option("--until", robot_until)->required();  // CLOCK_MONOTONIC s
  robot_app->add_option("--epoch", robot_epoch);
  robot_app->add_option("--hz", robot_hz);
  robot_app->add_option("--policy-deadline", robot_deadline);

  if (const auto exit = trajlib::client::ParseCommandLine(app, argc, argv, kProgram)) return *exit;
  if (*robot_app) {
    trajlib::client::UseLoopbackProfileIfUnset();
    auto report =
        faults::RunRobot(robot_domain, robot_until, robot_hz, robot_deadline, robot_epoch);
    if (!report.ok()) return Fail(report.status(), false);
    std::printf("%s\n", faults::RobotReportJson(*report).c_str());
    return 0;
  }
  if (*restart_app) return RunRestartCase(common, restart);
  if (*load_app) return RunLoadCase(common, load);
  if (*flood_app) return RunFloodCase(common, flood);
  if (*kill9) return RunKill9(common, rounds, kinds, seed);
  if (*loss_app) return RunLossCase(common, loss);
  disk.limit = limit == "tmpfs" ? faults::DiskLimit::kTmpfs : faults::DiskLimit::kFsize;
  disk.bytes = static_cast<uint64_t>(disk_mib * (1 << 20));
  return RunDiskFullCase(common, disk);
}
