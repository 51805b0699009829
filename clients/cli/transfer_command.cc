// `trajlib transfer` and `trajlib search` (see transfer_command.h).
#include "clients/cli/transfer_command.h"

#include <CLI/CLI.hpp>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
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
  explicit InterruptWatch(const std::string& what) {
    g_interrupted.store(false, std::memory_order_relaxed);
    previous_ = std::signal(SIGINT, OnInterrupt);
    client::Progress& line = client::Progress::OnStderr();
    line.Show(what);
    watch_.cancel = &g_interrupted;
    if (line.enabled()) {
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
  std::string sources;
  std::string terrain;
  std::string name;
  std::string terrains;  // basis
  bool replace = false;
  int algorithm = 1;
};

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
  int modified = 0, fallbacks = 0;
  for (const records::TransferOrigin& m : r->matches()) {
    modified += m.modified() ? 1 : 0;
    fallbacks += m.fallback() ? 1 : 0;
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
    }
    client::PrintJson(out);
    return Status::Ok();
  }
  if (second) {
    std::printf(
        "transferred %s onto %s as %s with algorithm 2: %s of %s (%d modified, %d by the "
        "variance fallback; %u steps without a match, %u unplaceable) in %.2f s, version "
        "%llu\n",
        a.sources.c_str(), a.terrain.c_str(), r->library().c_str(),
        Plural(r->matches_size(), "match", "matches").c_str(),
        Plural(r->source_steps(), "step").c_str(), modified, fallbacks, r->discarded(),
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
      std::printf(" foot error %.4f clearance %.4f%s%s", m.foot_error(), m.clearance_margin(),
                  m.modified() ? " modified" : "", m.fallback() ? " by clearance" : "");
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
      "library names), or with SRC `basis` fit the PCA basis the transfer compares terrain in");
  c.app->add_option("SRC", a->sources, "source libraries A[,B...], or `basis`")->required();
  c.app->add_option("--terrain", a->terrain, "the target terrain, in the store");
  c.app->add_option("--name", a->name, "the transferred library to store");
  c.app->add_flag("--replace", a->replace, "replace an existing library of that name");
  c.app
      ->add_option("--algorithm", a->algorithm,
                   "1: one match per step (default); 2: every match, passing the foot and "
                   "clearance checks, behaviours modified where needed")
      ->check(CLI::Range(1, 2));
  c.app->add_option("--terrains", a->terrains,
                    "basis: stored terrains A[,B...] to fit on (default: the stored basis, else "
                    "one generated course of every terrain kind)");
  c.prepare = [a]() -> Status {
    if (a->sources == "basis") {
      if (!a->terrain.empty() || !a->name.empty() || a->replace || a->algorithm != 1) {
        return Status::InvalidArgument(
            "transfer basis takes --terrains, not --terrain, --name, "
            "--replace or --algorithm");
      }
      return Status::Ok();
    }
    if (!a->terrains.empty()) {
      return Status::InvalidArgument("--terrains is for `transfer basis`");
    }
    if (a->terrain.empty()) return Status::InvalidArgument("--terrain is required");
    if (a->name.empty()) return Status::InvalidArgument("--name is required");
    return Status::Ok();
  };
  c.run = [a](client::Client& client, bool as_json) {
    return a->sources == "basis" ? RunBasis(client, *a, as_json) : RunTransfer(client, *a, as_json);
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
