// `trajlib status` and `trajlib query` (see server_commands.h).
#include "clients/cli/server_commands.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "clients/cli/library_file.h"
#include "clients/common/client.h"
#include "clients/common/json_output.h"
#include "idl/plural.h"
#include "idl/segment_id.h"

namespace trajlib::cli {
namespace {

using json = nlohmann::json;

// Numbers by the rules of the maze CSV's fields (ParseNumber), comma-separated.
StatusOr<std::vector<double>> ParseState(const std::string& text) {
  std::vector<double> state;
  size_t begin = 0;
  for (;;) {
    const size_t comma = text.find(',', begin);
    const std::string item =
        text.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin);
    StatusOr<double> v = ParseNumber(item);
    if (!v.ok()) {
      return Status::InvalidArgument("--state: number " + std::to_string(state.size() + 1) + " " +
                                     v.status().message());
    }
    state.push_back(*v);
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  return state;
}

/// True when a client may talk to `servers`: one, or several that all serve one shared store.
bool OneService(const std::vector<client::AnnouncedServer>& servers) {
  return servers.size() == 1 ||
         std::all_of(servers.begin(), servers.end(),
                     [](const client::AnnouncedServer& s) { return s.shared_store; });
}

/// A server's metrics as the "metrics" object of `trajlib --json status`: the record's fields
/// under its names, maps as objects.
json MetricsJson(const records::ServerMetrics& m) {
  json requests = json::object(), errors = json::object(), queues = json::array(),
       not_served = json::array();
  for (const auto& [service, n] : m.requests()) requests[service] = n;
  for (const auto& [code, n] : m.errors()) errors[code] = n;
  for (const records::PlannerQueue& q : m.planner_queues()) {
    queues.push_back({{"service", q.service()},
                      {"length", q.length()},
                      {"max_last_minute", q.max_last_minute()}});
  }
  for (const records::LibraryNotServed& n : m.not_served()) {
    not_served.push_back({{"name", n.name()}, {"reason", n.reason()}});
  }
  const records::PolicyLatency& l = m.policy_latency();
  json j = {{"enabled", m.enabled()},
            {"requests", requests},
            {"errors", errors},
            {"policy_latency",
             {{"count", l.count()},
              {"p50_s", l.p50_s()},
              {"p90_s", l.p90_s()},
              {"p99_s", l.p99_s()},
              {"max_s", l.max_s()},
              {"window_s", l.window_s()}}},
            {"planner_queues", queues},
            {"request_bytes_held", m.request_bytes_held()},
            {"request_bytes_max", m.request_bytes_max()},
            {"requests_over_bound", m.requests_over_bound()},
            {"store_bytes", m.store_bytes()},
            {"libraries_stored", m.libraries_stored()},
            {"libraries_loaded", m.libraries_loaded()},
            {"libraries_not_served", m.libraries_not_served()},
            {"not_served", not_served}};
  if (!m.store_error().empty()) j["store_error"] = m.store_error();
  return j;
}

/// "12.3 us", "4.56 ms": a duration in seconds for a person.
std::string Duration(double s) {
  char buf[32];
  if (s < 1e-3) {
    std::snprintf(buf, sizeof buf, "%.1f us", s * 1e6);
  } else if (s < 1) {
    std::snprintf(buf, sizeof buf, "%.2f ms", s * 1e3);
  } else {
    std::snprintf(buf, sizeof buf, "%.2f s", s);
  }
  return buf;
}

/// The metrics in four lines: requests and errors; the policy time and the planner queues; the
/// requests in flight against the server's bound; the store and its libraries.
void PrintMetrics(const records::ServerMetrics& m) {
  if (!m.enabled()) {
    std::printf("metrics: off (started with --no-metrics)\n");
  } else {
    const std::map<std::string, uint64_t> requests(m.requests().begin(), m.requests().end());
    const std::map<std::string, uint64_t> errors(m.errors().begin(), m.errors().end());
    std::string line = "requests:";
    for (const auto& [service, n] : requests) {
      if (n > 0) line += " " + service + " " + std::to_string(n) + ",";
    }
    if (line.back() == ',') line.pop_back();
    if (line == "requests:") line += " none";
    line += "; errors:";
    for (const auto& [code, n] : errors) line += " " + code + " " + std::to_string(n) + ",";
    if (line.back() == ',') line.pop_back();
    if (errors.empty()) line += " none";
    std::printf("%s\n", line.c_str());
    const records::PolicyLatency& l = m.policy_latency();
    line = "policy time in the server, last " + std::to_string(static_cast<int>(l.window_s())) +
           " s: ";
    if (l.count() == 0) {
      line += "no queries";
    } else {
      line += Plural(l.count(), "query", "queries") + ", p50 " + Duration(l.p50_s()) + ", p90 " +
              Duration(l.p90_s()) + ", p99 " + Duration(l.p99_s()) + ", max " + Duration(l.max_s());
    }
    line += "; planner queues:";
    for (const records::PlannerQueue& q : m.planner_queues()) {
      line += " " + q.service() + " " + std::to_string(q.length()) + " (max " +
              std::to_string(q.max_last_minute()) + "),";
    }
    if (line.back() == ',') line.pop_back();
    std::printf("%s\n", line.c_str());
    constexpr double kMiB = 1 << 20;
    std::printf("requests in flight: %.1f MiB of %s (%llu answered RESOURCE_EXHAUSTED over it)\n",
                static_cast<double>(m.request_bytes_held()) / kMiB,
                m.request_bytes_max() == 0
                    ? "no bound"
                    : (std::to_string(m.request_bytes_max() >> 20) + " MiB").c_str(),
                static_cast<unsigned long long>(m.requests_over_bound()));
  }
  if (!m.store_error().empty()) {
    std::printf("store: %s\n", m.store_error().c_str());
    return;
  }
  std::string line = "store " + std::to_string(m.store_bytes()) +
                     " bytes; libraries: " + std::to_string(m.libraries_stored()) + " stored, " +
                     std::to_string(m.libraries_loaded()) + " loaded, " +
                     std::to_string(m.libraries_not_served()) + " not served";
  for (int k = 0; k < m.not_served_size(); ++k) {
    line += (k == 0 ? ": " : "; ") + m.not_served(k).name() + " (" + m.not_served(k).reason() + ")";
  }
  if (static_cast<uint64_t>(m.not_served_size()) < m.libraries_not_served()) line += "; ...";
  std::printf("%s\n", line.c_str());
}

Status RunStatus(client::Client& client, bool as_json) {
  TRAJLIB_ASSIGN_OR_RETURN(std::vector<client::AnnouncedServer> servers, client.ListServers());
  const bool one_service = OneService(servers);
  std::optional<client::ServerStatus> answer;  // from the server that answers the status call
  if (one_service) {
    TRAJLIB_ASSIGN_OR_RETURN(answer, client.GetStatus());
    for (client::AnnouncedServer& s : servers) {
      if (s.id == answer->server_id) s.uptime_s = answer->uptime_s;  // the server's own clock
    }
  }
  if (as_json) {
    json rows = json::array();
    for (const client::AnnouncedServer& s : servers) {
      json row = {{"id", std::to_string(s.id)},
                  {"store", s.store},
                  {"host", s.host},
                  {"pid", s.pid},
                  {"version", s.version},
                  {"uptime_s", s.uptime_s},
                  {"shared_store", s.shared_store},
                  {"starting", s.listening}};
      if (answer && answer->server_id == s.id) {
        row["libraries"] = answer->libraries;
        row["policy_queries"] = answer->policy_queries;
        if (answer->has_metrics) row["metrics"] = MetricsJson(answer->metrics);
      }
      rows.push_back(std::move(row));
    }
    client::PrintJson(rows);
    return Status::Ok();
  }
  if (answer) {
    std::printf("%s on %s\n%s, up %.1f s, %s answered\n", answer->server_version.c_str(),
                answer->store.c_str(), Plural(answer->libraries, "library", "libraries").c_str(),
                answer->uptime_s,
                Plural(answer->policy_queries, "policy query", "policy queries").c_str());
    if (answer->has_metrics) PrintMetrics(answer->metrics);
  }
  size_t store_width = 5, host_width = 4;
  for (const client::AnnouncedServer& s : servers) {
    store_width = std::max(store_width, s.store.size());
    host_width = std::max(host_width, s.host.size());
  }
  const int sw = static_cast<int>(store_width), hw = static_cast<int>(host_width);
  std::printf("%-20s  %-*s  %-*s  %8s  %-14s %10s\n", "SERVER", sw, "STORE", hw, "HOST", "PID",
              "VERSION", "UP (s)");
  for (const client::AnnouncedServer& s : servers) {
    std::printf("%-20llu  %-*s  %-*s  %8d  %-14s %10.1f%s%s\n",
                static_cast<unsigned long long>(s.id), sw, s.store.c_str(), hw, s.host.c_str(),
                s.pid, s.version.c_str(), s.uptime_s, s.shared_store ? "  shared store" : "",
                s.listening ? "  starting" : "");
  }
  if (!one_service) {
    std::printf(
        "%zu servers on this DDS domain, not all for a shared store: clients refuse to work with "
        "them; stop all but one, or give the others another --domain\n",
        servers.size());
  }
  return Status::Ok();
}

/// What a policy answer's distance is measured in, for `library`'s metric (server/core: the sum
/// over groups of ||w_g (a_g - b_g)||, times 1 + the segment's discount, plus its penalty).
std::string DistanceUnit(const records::Library& library) {
  const auto& w = library.metric().weights();
  const uint32_t group = library.metric().group_size();
  const bool all_ones = std::all_of(w.begin(), w.end(), [](double v) { return v == 1; });
  const std::string effect = "; with the segment's discount and penalty";
  if (library.robot() == records::ROBOT_DOG && all_ones && group == 3) {
    return "sum of the four feet's distances, m" + effect;
  }
  char buf[32];
  std::string unit = "weighted state metric, weights";
  for (double v : w) {
    std::snprintf(buf, sizeof buf, " %g", v);
    unit += buf;
  }
  if (w.empty()) unit += " 1";
  if (group != 0 && group < library.state_dim()) {
    unit += ", the sum over groups of " + std::to_string(group);
  }
  if (library.robot() == records::ROBOT_MAZE) {
    unit += " on x y (m) dx dy (m/s)";
    if (w.size() == 4 && w[0] == 100 && w[1] == 100 && w[2] == 10 && w[3] == 10) {
      unit += ": 1 is 1 cm or 10 cm/s";
    }
  }
  return unit + effect;
}

Status RunQuery(client::Client& client, const std::string& name, const std::vector<double>& state,
                bool as_json) {
  TRAJLIB_ASSIGN_OR_RETURN(const client::PolicyResult r, client.Query(name, state));
  if (as_json) {
    client::PrintJson(json{{"action", r.action},
                           {"segment", client::SegmentJson(r.segment)},
                           {"distance", r.distance}});
  } else {
    std::printf("action");
    for (double a : r.action) std::printf(" %g", a);
    // The unit depends on the library's metric: one more (small) call, for a person only.
    StatusOr<records::LibrarySummary> info = client.GetLibrary(name);
    const std::string unit =
        info.ok() ? DistanceUnit(info->library()) : std::string("the library's metric");
    std::printf("\nsegment %llu (trajectory %llu, step %llu), distance %g (%s)\n",
                static_cast<unsigned long long>(r.segment),
                static_cast<unsigned long long>(SegmentTrajectory(r.segment)),
                static_cast<unsigned long long>(SegmentIndex(r.segment)), r.distance, unit.c_str());
  }
  return Status::Ok();
}

}  // namespace

Command StatusCommand(CLI::App& app) {
  Command c;
  c.app = app.add_subcommand("status",
                             "every server on the domain (id, store, host, pid, version, uptime), "
                             "libraries and policy queries, and the answering server's metrics: "
                             "requests per service, errors per code, policy time over the last "
                             "minute, planner queues, store size, libraries not served");
  c.run = [](client::Client& client, bool as_json) { return RunStatus(client, as_json); };
  return c;
}

Command QueryCommand(CLI::App& app) {
  struct Args {
    std::string name;
    std::string state_text;
    std::vector<double> state;  ///< parsed by prepare
  };
  auto args = std::make_shared<Args>();
  Command c;
  c.app = app.add_subcommand("query", "ask a library's policy for the action in a state");
  c.app->add_option("NAME", args->name, "library")->required();
  c.app->add_option("--state", args->state_text, "comma-separated state, e.g. 0.1,0.2,0,0")
      ->required()
      ->allow_extra_args(false);
  c.prepare = [args] {
    TRAJLIB_ASSIGN_OR_RETURN(args->state, ParseState(args->state_text));
    return Status::Ok();
  };
  c.run = [args](client::Client& client, bool as_json) {
    return RunQuery(client, args->name, args->state, as_json);
  };
  return c;
}

}  // namespace trajlib::cli
