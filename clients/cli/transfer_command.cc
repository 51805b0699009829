// `trajlib transfer` and `trajlib search` (see transfer_command.h).
#include "clients/cli/transfer_command.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "clients/common/client.h"
#include "clients/common/command_line.h"
#include "clients/common/json_output.h"
#include "clients/common/progress.h"
#include "idl/parse_number.h"
#include "idl/plural.h"

namespace trajlib::cli {
namespace {

using json = nlohmann::json;

/// Set by SIGINT while a transfer call runs (InterruptWatch).
std::atomic<bool> g_interrupted{false};

/// The first Ctrl-C cancels on the server; a second one (the server does not answer) ends the
/// program as Ctrl-C otherwise would.
extern "C" void OnInterrupt(int) {
  if (g_interrupted.exchange(true, std::memory_order_relaxed)) {
    std::signal(SIGINT, SIG_DFL);
    std::raise(SIGINT);
  }
}

/// For the length of one call: Ctrl-C asks the server to cancel it instead of killing the
/// program, and the server's progress shows on the terminal's progress line.
class InterruptWatch {
 public:
  /// `draw` (may be empty) turns the server's progress into the line's text instead of
  /// "WHAT: STAGE DONE/TOTAL".
  explicit InterruptWatch(const std::string& what,
                          std::function<std::string(const client::TransferProgress&)> draw = {}) {
    g_interrupted.store(false, std::memory_order_relaxed);
    previous_ = std::signal(SIGINT, OnInterrupt);
    client::Progress& line = client::Progress::OnStderr();
    line.Show(what);
    watch_.cancel = &g_interrupted;
    if (line.enabled() && draw) {
      watch_.progress = [&line, what, draw = std::move(draw)](const client::TransferProgress& p) {
        line.Show(g_interrupted.load(std::memory_order_relaxed) ? what + ": cancelling ..."
                                                                : draw(p));
      };
    } else if (line.enabled()) {
      watch_.progress = [&line, what](const client::TransferProgress& p) {
        // Drawn from the call's watcher thread; the main thread waits meanwhile.
        if (g_interrupted.load(std::memory_order_relaxed)) {
          line.Show(what + ": cancelling ...");
        } else if (p.total > 0) {
          line.Show(what + ": " + p.stage + " " + std::to_string(p.done) + "/" +
                    std::to_string(p.total));
        } else if (!p.stage.empty()) {
          line.Show(what + ": " + p.stage);
        }
      };
    }
  }
  ~InterruptWatch() {
    std::signal(SIGINT, previous_ == SIG_ERR ? SIG_DFL : previous_);
    client::Progress::OnStderr().Clear();
  }
  InterruptWatch(const InterruptWatch&) = delete;
  InterruptWatch& operator=(const InterruptWatch&) = delete;
  const client::TransferWatch& watch() const { return watch_; }

 private:
  client::TransferWatch watch_;
  void (*previous_)(int) = SIG_DFL;
};

std::vector<std::string> SplitNames(const std::string& list) {
  std::vector<std::string> names;
  std::stringstream in(list);
  std::string name;
  while (std::getline(in, name, ',')) names.push_back(name);
  if (!list.empty() && list.back() == ',') names.emplace_back();  // refused as empty
  return names;
}

struct TransferArgs {
  std::vector<std::string> words;  // SRC, or basis | jobs | batch SRC
  std::string sources;
  std::string terrain;
  std::string name;
  std::string terrains;  // basis, batch
  bool replace = false;
  int algorithm = 1;  // single transfer and batch
  // batch
  std::string prefix;
  std::vector<std::string> starts;  // T=x,y,yaw
  std::vector<std::string> goals;   // T=x,y
  bool no_search = false;
  records::TransferBatchSpec spec;  // built by prepare
};

/// "T=a,b,c" with `count` finite numbers: sets `*terrain` and `*numbers`. kInvalidArgument
/// naming `flag` otherwise.
Status ParseTerrainNumbers(const std::string& text, const char* flag, std::size_t count,
                           std::string* terrain, std::vector<double>* numbers) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0) {
    return Status::InvalidArgument(std::string(flag) + " '" + text +
                                   "': want TERRAIN=" + (count == 3 ? "x,y,yaw" : "x,y"));
  }
  *terrain = text.substr(0, eq);
  numbers->clear();
  for (const std::string& n : SplitNames(text.substr(eq + 1))) {
    StatusOr<double> v = ParseFiniteNumber(n);
    if (!v.ok()) return v.status().WithContext(std::string(flag) + " '" + text + "'");
    numbers->push_back(*v);
  }
  if (numbers->size() != count) {
    return Status::InvalidArgument(std::string(flag) + " '" + text + "': want " +
                                   std::to_string(count) + " numbers after '='");
  }
  return Status::Ok();
}

/// The batch's spec from the command line: every --start/--goal names a terrain of --terrains.
Status BuildBatchSpec(TransferArgs* a) {
  records::TransferBatchSpec& spec = a->spec;
  spec.Clear();
  for (const std::string& s : SplitNames(a->sources)) spec.add_sources(s);
  std::map<std::string, records::TransferBatchTarget*> by_name;
  for (const std::string& t : SplitNames(a->terrains)) {
    records::TransferBatchTarget* target = spec.add_targets();
    target->set_terrain(t);
    target->set_search(!a->no_search);
    by_name.emplace(t, target);
  }
  std::string terrain;
  std::vector<double> v;
  for (const std::string& s : a->starts) {
    TRAJLIB_RETURN_IF_ERROR(ParseTerrainNumbers(s, "--start", 3, &terrain, &v));
    auto it = by_name.find(terrain);
    if (it == by_name.end()) {
      return Status::InvalidArgument("--start names '" + terrain + "', not one of --terrains");
    }
    it->second->set_has_start(true);
    it->second->set_start_x(v[0]);
    it->second->set_start_y(v[1]);
    it->second->set_start_yaw(v[2]);
  }
  for (const std::string& s : a->goals) {
    TRAJLIB_RETURN_IF_ERROR(ParseTerrainNumbers(s, "--goal", 2, &terrain, &v));
    auto it = by_name.find(terrain);
    if (it == by_name.end()) {
      return Status::InvalidArgument("--goal names '" + terrain + "', not one of --terrains");
    }
    it->second->set_has_goal(true);
    it->second->set_goal_x(v[0]);
    it->second->set_goal_y(v[1]);
  }
  const std::vector<std::string> sources = SplitNames(a->sources);
  spec.set_out_prefix(a->prefix.empty() && !sources.empty() ? sources[0] : a->prefix);
  spec.set_replace(a->replace);
  spec.set_algorithm(a->algorithm);
  return Status::Ok();
}

std::string Clock(double seconds) {
  const long s = std::lround(std::max(0.0, seconds));
  char text[32];
  if (s >= 3600) {
    std::snprintf(text, sizeof text, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
  } else {
    std::snprintf(text, sizeof text, "%ld:%02ld", s / 60, s % 60);
  }
  return text;
}

Status RunBatch(client::Client& client, const TransferArgs& a, bool as_json) {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = a.spec.targets_size();
  // "[#####.....] 3/20 terrains, 412 steps matched, 0:41 left"
  auto draw = [t0, n](const client::TransferProgress& p) {
    const uint32_t total = p.terrains_total > 0 ? p.terrains_total : static_cast<uint32_t>(n);
    const uint32_t done = std::min(p.terrains_done, total);
    constexpr int kWidth = 20;
    const int filled = total > 0 ? static_cast<int>(kWidth * done / total) : 0;
    std::string bar = "[" + std::string(filled, '#') + std::string(kWidth - filled, '.') + "] ";
    bar += std::to_string(done) + "/" + std::to_string(total) + " terrains, " +
           Plural(p.steps_matched, "step") + " matched";
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (done > 0 && done < total) bar += ", " + Clock(elapsed / done * (total - done)) + " left";
    return bar;
  };
  StatusOr<records::TransferBatchReport> r = Status::Internal("not called");
  {
    InterruptWatch watch("batch transfer of " + a.sources + " onto " + Plural(n, "terrain"), draw);
    r = client.TransferBatch(a.spec, watch.watch());
  }
  TRAJLIB_RETURN_IF_ERROR(r.status());
  if (as_json) {
    json rows = json::array();
    for (const records::TransferBatchRow& row : r->rows()) {
      rows.push_back(json{{"terrain", row.terrain()},
                          {"library", row.library()},
                          {"version", row.version()},
                          {"source_steps", row.source_steps()},
                          {"matches", row.matches()},
                          {"discarded", row.discarded()},
                          {"searched", row.searched()},
                          {"found", row.found()},
                          {"path_library", row.path_library()},
                          {"path_version", row.path_version()},
                          {"demonstrated", row.demonstrated()},
                          {"planned", row.planned()},
                          {"seconds", row.seconds()},
                          {"status", row.status()},
                          {"error", row.error()}});
    }
    client::PrintJson(json{{"rows", rows},
                           {"terrains_done", r->terrains_done()},
                           {"cancelled", r->cancelled()},
                           {"threads", r->threads()},
                           {"seconds", r->seconds()}});
    return Status::Ok();
  }
  std::printf("%-24s %-32s %7s %5s %12s %8s  %s\n", "terrain", "library", "matches", "path",
              "demo/planned", "seconds", "status");
  for (const records::TransferBatchRow& row : r->rows()) {
    const std::string path = !row.searched() ? "-" : row.found() ? "found" : "none";
    const std::string steps =
        row.found() ? std::to_string(row.demonstrated()) + "/" + std::to_string(row.planned())
                    : "-";
    std::string status = row.status();
    if (!row.error().empty()) status += ": " + row.error();
    std::printf("%-24s %-32s %7u %5s %12s %8.2f  %s\n", row.terrain().c_str(),
                row.library().c_str(), row.matches(), path.c_str(), steps.c_str(), row.seconds(),
                status.c_str());
  }
  std::printf("%u of %s stored, %u at once, %.2f s%s\n", r->terrains_done(),
              Plural(r->rows_size(), "terrain").c_str(), r->threads(), r->seconds(),
              r->cancelled() ? "; cancelled: the finished terrains stay stored, the others were "
                               "not begun or stored nothing"
                             : "");
  return Status::Ok();
}

std::string UnixTime(int64_t ms) {
  if (ms <= 0) return "-";
  const std::time_t t = static_cast<std::time_t>(ms / 1000);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

const char* OpName(int op) {
  switch (op) {
    case 1:
      return "basis";
    case 2:
      return "transfer";
    case 3:
      return "search";
    case 4:
      return "batch";
    default:
      return "?";
  }
}

Status RunJobs(client::Client& client, bool as_json) {
  TRAJLIB_ASSIGN_OR_RETURN(const records::TransferJobList list, client.TransferJobs());
  if (as_json) {
    json jobs = json::array();
    for (const records::TransferJobEntry& j : list.jobs()) {
      jobs.push_back(json{{"client", client::IdJson(j.client_id())},
                          {"request", client::IdJson(j.request_id())},
                          {"op", j.kind() == "growth" ? "grow" : OpName(j.op())},
                          {"stage", j.stage()},
                          {"done", j.done()},
                          {"total", j.total()},
                          {"terrains_done", j.terrains_done()},
                          {"terrains_total", j.terrains_total()},
                          {"steps_matched", j.steps_matched()},
                          {"started_unix_ms", j.started_unix_ms()},
                          {"finished_unix_ms", j.finished_unix_ms()},
                          {"status", j.status()},
                          {"cancelled", j.cancelled()}});
      if (!j.server().empty()) {
        json items = json::array();
        for (const records::TransferJobItem& i : j.items()) {
          items.push_back(json{{"index", i.index()},
                               {"terrain", i.terrain()},
                               {"state", i.state()},
                               {"server", i.server()},
                               {"attempts", i.attempts()}});
        }
        jobs.back()["server"] = j.server();
        jobs.back()["items"] = std::move(items);
        if (!j.kind().empty()) jobs.back()["kind"] = j.kind();
        if (!j.library().empty()) jobs.back()["library"] = j.library();
      }
    }
    client::PrintJson(json{{"jobs", jobs}});
    return Status::Ok();
  }
  if (list.jobs().empty()) {
    std::printf("no transfer or growth jobs running or finished lately\n");
    return Status::Ok();
  }
  std::printf("%-16s %-20s %-8s %-10s %-11s %-9s %-8s %-20s %-20s %s\n", "client", "request", "op",
              "stage", "done", "terrains", "matched", "started", "finished", "status");
  for (const records::TransferJobEntry& j : list.jobs()) {
    char client_id[24];
    std::snprintf(client_id, sizeof client_id, "%016llx",
                  static_cast<unsigned long long>(j.client_id()));
    const std::string done = std::to_string(j.done()) + "/" + std::to_string(j.total());
    const std::string terrains = j.terrains_total() > 0 ? std::to_string(j.terrains_done()) + "/" +
                                                              std::to_string(j.terrains_total())
                                                        : "-";
    std::printf("%-16s %-20llu %-8s %-10s %-11s %-9s %-8llu %-20s %-20s %s%s\n", client_id,
                static_cast<unsigned long long>(j.request_id()),
                j.kind() == "growth" ? "grow" : OpName(j.op()), j.stage().c_str(), done.c_str(),
                terrains.c_str(), static_cast<unsigned long long>(j.steps_matched()),
                UnixTime(j.started_unix_ms()).c_str(), UnixTime(j.finished_unix_ms()).c_str(),
                j.status().c_str(), j.cancelled() ? " (cancel received)" : "");
    if (!j.server().empty()) {
      // The batch's work in the store: who opened it, and each terrain's state and server.
      std::printf("  opened by server %s\n", j.server().c_str());
      for (const records::TransferJobItem& i : j.items()) {
        // A growth request's one item: its library.
        const std::string& what = j.kind() == "growth" ? j.library() : i.terrain();
        std::printf(
            "  %3u %-32s %-9s %s%s\n", i.index(), what.c_str(), i.state().c_str(),
            i.server().empty() ? "-" : i.server().c_str(),
            i.attempts() > 1 ? (" (claim " + std::to_string(i.attempts()) + ")").c_str() : "");
      }
    }
  }
  return Status::Ok();
}

Status RunBasis(client::Client& client, const TransferArgs& a, bool as_json) {
  StatusOr<records::TransferBasisReport> r = Status::Internal("not called");
  {
    InterruptWatch watch("fitting the transfer basis");
    r = client.FitTransferBasis(
        a.terrains.empty() ? std::vector<std::string>{} : SplitNames(a.terrains), watch.watch());
  }
  TRAJLIB_RETURN_IF_ERROR(r.status());
  json energy = json::array();
  for (double e : r->energy()) energy.push_back(e);
  json terrains = json::array();
  for (const std::string& t : r->terrains()) terrains.push_back(t);
  if (as_json) {
    client::PrintJson(json{{"name", r->name()},
                           {"version", r->version()},
                           {"components", r->components()},
                           {"energy", energy},
                           {"training_features", r->training_features()},
                           {"terrains", terrains},
                           {"energy_target", r->energy_target()},
                           {"seconds", r->seconds()}});
    return Status::Ok();
  }
  std::printf(
      "basis %s version %llu: %u components keep %.1f %% of the energy (target %.0f %%), "
      "from %s on %s\n",
      r->name().c_str(), static_cast<unsigned long long>(r->version()), r->components(),
      r->components() > 0 && r->components() <= static_cast<uint32_t>(r->energy_size())
          ? 100 * r->energy(static_cast<int>(r->components()) - 1)
          : 0.0,
      100 * r->energy_target(), Plural(r->training_features(), "feature").c_str(),
      Plural(r->terrains_size(), "terrain").c_str());
  std::printf("energy curve (components: cumulative energy):");
  for (int k = 0; k < r->energy_size(); ++k) {
    // The curve's head in full, then every 16th: 464 numbers would bury the answer.
    if (k < 40 || k % 16 == 15 || k + 1 == r->energy_size()) {
      std::printf(" %d:%.4f", k + 1, r->energy(k));
    }
  }
  std::printf("\n");
  return Status::Ok();
}

Status RunTransfer(client::Client& client, const TransferArgs& a, bool as_json) {
  const std::vector<std::string> sources = SplitNames(a.sources);
  StatusOr<records::TransferReport> r = Status::Internal("not called");
  {
    InterruptWatch watch("transferring " + a.sources + " onto " + a.terrain);
    r = client.TransferLibraries(sources, a.terrain, a.name, a.replace, watch.watch(), a.algorithm);
  }
  TRAJLIB_RETURN_IF_ERROR(r.status());
  const bool second = a.algorithm == 2;
  int modified = 0, fallbacks = 0, chained = 0;
  for (const records::TransferOrigin& m : r->matches()) {
    modified += m.modified() ? 1 : 0;
    fallbacks += m.fallback() ? 1 : 0;
    chained += m.chained() ? 1 : 0;
  }
  if (as_json) {
    json matches = json::array();
    for (const records::TransferOrigin& m : r->matches()) {
      json match{{"source", m.library()},
                 {"trajectory", client::IdJson(m.trajectory())},
                 {"step", m.step()},
                 {"x", m.x()},
                 {"y", m.y()},
                 {"yaw", m.yaw()},
                 {"error", m.error()}};
      if (second) {
        json deltas = json::array();
        for (double d : m.deltas()) deltas.push_back(d);
        match["match"] = m.match();
        match["foot_error"] = m.foot_error();
        // +infinity (a planner step, no swept volume) is null in JSON.
        match["clearance_margin"] =
            std::isfinite(m.clearance_margin()) ? json(m.clearance_margin()) : json(nullptr);
        match["modified"] = m.modified();
        match["deltas"] = deltas;
        match["fallback"] = m.fallback();
        match["chained"] = m.chained();
      }
      matches.push_back(std::move(match));
    }
    json out{{"library", r->library()},
             {"source_steps", r->source_steps()},
             {"matches", matches},
             {"discarded", r->discarded()},
             {"unplaceable", r->unplaceable()},
             {"version", r->version()},
             {"seconds", r->seconds()}};
    if (second) {
      out["algorithm"] = 2;
      out["modified"] = modified;
      out["fallbacks"] = fallbacks;
      out["chained"] = chained;
    }
    client::PrintJson(out);
    return Status::Ok();
  }
  if (second) {
    std::printf(
        "transferred %s onto %s as %s with algorithm 2: %s of %s (%d modified, %d by the "
        "variance fallback, %d chained from a neighbour's; %u steps without a match, %u "
        "unplaceable) in %.2f s, version %llu\n",
        a.sources.c_str(), a.terrain.c_str(), r->library().c_str(),
        Plural(r->matches_size(), "match", "matches").c_str(),
        Plural(r->source_steps(), "step").c_str(), modified, fallbacks, chained, r->discarded(),
        r->unplaceable(), r->seconds(), static_cast<unsigned long long>(r->version()));
  } else {
    std::printf(
        "transferred %s onto %s as %s: %d of %s matched (%u discarded, %u unplaceable) in "
        "%.2f s, version %llu\n",
        a.sources.c_str(), a.terrain.c_str(), r->library().c_str(), r->matches_size(),
        Plural(r->source_steps(), "step").c_str(), r->discarded(), r->unplaceable(), r->seconds(),
        static_cast<unsigned long long>(r->version()));
  }
  for (const records::TransferOrigin& m : r->matches()) {
    std::printf("  %s trajectory %llu step %u -> x %.3f y %.3f yaw %.3f error %.3g",
                m.library().c_str(), static_cast<unsigned long long>(m.trajectory()), m.step(),
                m.x(), m.y(), m.yaw(), m.error());
    if (second) {
      std::printf(" foot error %.4f clearance %.4f%s%s%s", m.foot_error(), m.clearance_margin(),
                  m.modified() ? " modified" : "", m.fallback() ? " by clearance" : "",
                  m.chained() ? " chained" : "");
    }
    std::printf("\n");
  }
  return Status::Ok();
}

struct SearchArgs {
  std::string library;
  std::vector<double> start;
  std::vector<double> goal;
  std::string name;
  bool replace = false;
};

Status RunSearch(client::Client& client, const SearchArgs& a, bool as_json) {
  client::SearchQuery q;
  q.start_x = a.start[0];
  q.start_y = a.start[1];
  q.start_yaw = a.start[2];
  q.goal_x = a.goal[0];
  q.goal_y = a.goal[1];
  q.replace = a.replace;
  StatusOr<records::SearchReport> r = Status::Internal("not called");
  {
    InterruptWatch watch("searching " + a.library);
    r = client.SearchTransferred(a.library, q, a.name, watch.watch());
  }
  TRAJLIB_RETURN_IF_ERROR(r.status());
  if (as_json) {
    client::PrintJson(json{{"library", r->library()},
                           {"found", r->found()},
                           {"steps", r->steps()},
                           {"demonstrated", r->demonstrated()},
                           {"planned", r->planned()},
                           {"cost", r->cost()},
                           {"gap_plans", r->gap_plans()},
                           {"trajectories", r->trajectories()},
                           {"version", r->version()},
                           {"seconds", r->seconds()}});
    return Status::Ok();
  }
  if (!r->found()) {
    std::printf("no path over %s found (%s, %.2f s); nothing stored\n", a.library.c_str(),
                Plural(r->gap_plans(), "gap plan").c_str(), r->seconds());
    return Status::Ok();
  }
  std::printf(
      "path stored as %s: %s (%u demonstrated, %u planned), cost %.1f, %s, %.2f s, "
      "version %llu\n",
      r->library().c_str(), Plural(r->steps(), "step").c_str(), r->demonstrated(), r->planned(),
      r->cost(), Plural(r->gap_plans(), "gap plan").c_str(), r->seconds(),
      static_cast<unsigned long long>(r->version()));
  return Status::Ok();
}

}  // namespace

Command TransferCommand(CLI::App& app) {
  auto a = std::make_shared<TransferArgs>();
  Command c;
  c.app = app.add_subcommand(
      "transfer",
      "transfer dog behaviour or step libraries onto a stored terrain (SRC: comma-separated "
      "library names); `transfer basis` fits the PCA basis the transfer compares terrain in; "
      "`transfer batch SRC --terrains T1,T2,...` transfers (and searches) onto many terrains "
      "at once as PREFIX-TERRAIN; `transfer jobs` lists the server's transfer jobs, and the "
      "batches and growth requests of every server of its store");
  c.app
      ->add_option("SRC", a->words,
                   "source libraries A[,B...], or `basis`, `jobs`, or `batch` and the sources")
      ->required()
      ->expected(1, 2);
  c.app->add_option("--terrain", a->terrain, "the target terrain, in the store");
  c.app->add_option("--name", a->name, "the transferred library to store");
  c.app->add_flag("--replace", a->replace,
                  "replace an existing library of that name (batch: of those names)");
  c.app
      ->add_option("--algorithm", a->algorithm,
                   "1: one match per step (default); 2: every match, passing the foot and "
                   "clearance checks, behaviours modified where needed (transfer and batch)")
      ->check(CLI::Range(1, 2));
  c.app->add_option("--terrains", a->terrains,
                    "basis: stored terrains A[,B...] to fit on (default: the stored basis, else "
                    "one generated course of every terrain kind); batch: the target terrains");
  c.app->add_option("--prefix", a->prefix,
                    "batch: OUT of the libraries stored, OUT-TERRAIN and OUT-TERRAIN-path "
                    "(default: the first source)");
  c.app->add_option("--start", a->starts,
                    "batch: T=x,y,yaw, the search's start on terrain T (m, m, rad; default: "
                    "heading +x at T's middle y, 0.15 m inside its low x edge, a generated "
                    "course's start; a stored terrain keeps no start of its own)");
  c.app->add_option("--goal", a->goals,
                    "batch: T=x,y, the search's goal on terrain T (m; default: T's middle y, "
                    "0.15 m inside its high x edge)");
  c.app->add_flag("--no-search", a->no_search, "batch: transfer only, search no path");
  c.prepare = [a]() -> Status {
    const std::string& first = a->words[0];
    const bool batch_options =
        !a->prefix.empty() || !a->starts.empty() || !a->goals.empty() || a->no_search;
    if (first == "batch") {
      if (a->words.size() != 2) {
        return Status::InvalidArgument("transfer batch takes the sources: batch SRC[,SRC...]");
      }
      if (!a->terrain.empty() || !a->name.empty()) {
        return Status::InvalidArgument(
            "transfer batch takes --terrains and --prefix, not "
            "--terrain or --name");
      }
      if (a->terrains.empty()) return Status::InvalidArgument("--terrains is required");
      a->sources = a->words[1];
      return BuildBatchSpec(a.get());
    }
    if (a->words.size() != 1) {
      return Status::InvalidArgument("transfer takes one SRC (two only for `transfer batch`)");
    }
    if (batch_options) {
      return Status::InvalidArgument(
          "--prefix, --start, --goal and --no-search are for `transfer batch`");
    }
    a->sources = first;
    if (first == "jobs") {
      if (!a->terrain.empty() || !a->name.empty() || a->replace || !a->terrains.empty() ||
          a->algorithm != 1) {
        return Status::InvalidArgument("transfer jobs takes no options");
      }
      return Status::Ok();
    }
    if (first == "basis") {
      if (!a->terrain.empty() || !a->name.empty() || a->replace || a->algorithm != 1) {
        return Status::InvalidArgument(
            "transfer basis takes --terrains, not --terrain, --name, "
            "--replace or --algorithm");
      }
      return Status::Ok();
    }
    if (!a->terrains.empty()) {
      return Status::InvalidArgument("--terrains is for `transfer basis` and `transfer batch`");
    }
    if (a->terrain.empty()) return Status::InvalidArgument("--terrain is required");
    if (a->name.empty()) return Status::InvalidArgument("--name is required");
    return Status::Ok();
  };
  c.run = [a](client::Client& client, bool as_json) {
    const std::string& first = a->words[0];
    if (first == "batch") return RunBatch(client, *a, as_json);
    if (first == "jobs") return RunJobs(client, as_json);
    return first == "basis" ? RunBasis(client, *a, as_json) : RunTransfer(client, *a, as_json);
  };
  return c;
}

Command SearchCommand(CLI::App& app) {
  auto a = std::make_shared<SearchArgs>();
  Command c;
  c.app = app.add_subcommand(
      "search",
      "search a transferred library's steps for a path from a standing start to a goal, the "
      "footstep planner filling the gaps, and store the path as a library");
  c.app->add_option("OUT", a->library, "the transferred library")->required();
  c.app->add_option("--start", a->start, "trunk start x,y,yaw (m, m, rad)")
      ->delimiter(',')
      ->expected(3)
      ->required()
      ->check(client::FiniteNumber());
  c.app->add_option("--goal", a->goal, "goal x,y of the feet's centroid (m)")
      ->delimiter(',')
      ->expected(2)
      ->required()
      ->check(client::FiniteNumber());
  c.app->add_option("--name", a->name, "the path library to store")->required();
  c.app->add_flag("--replace", a->replace, "replace an existing library of that name");
  c.run = [a](client::Client& client, bool as_json) { return RunSearch(client, *a, as_json); };
  return c;
}

}  // namespace trajlib::cli
