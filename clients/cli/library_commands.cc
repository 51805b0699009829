// The `trajlib` library commands: ls, show, add.
#include "clients/cli/library_commands.h"

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "clients/cli/library_file.h"
#include "clients/cli/terrain_command.h"
#include "clients/common/client.h"
#include "idl/dds/service_traits.h"

namespace trajlib::cli {
namespace {

using json = nlohmann::json;

/// The server's bound on the trajectories of one add, checked before sending.
constexpr size_t kMaxTrajectoriesPerAdd = dds::TrajectoriesBounds::kMaxTrajectories;

/// The note bound of the store (storage/store.h kMaxNoteBytes), checked before sending.
constexpr size_t kMaxNoteBytes = 1024;

/// --origin's names (checked by CLI11 against this list).
records::Origin OriginFromName(const std::string& name) {
  if (name == "planner") return records::ORIGIN_PLANNER;
  if (name == "transfer") return records::ORIGIN_TRANSFER;
  if (name == "import") return records::ORIGIN_IMPORT;
  return records::ORIGIN_DEMONSTRATION;
}

const char* OriginName(records::Origin o) {
  switch (o) {
    case records::ORIGIN_PLANNER:
      return "planner";
    case records::ORIGIN_DEMONSTRATION:
      return "demonstration";
    case records::ORIGIN_TRANSFER:
      return "transfer";
    case records::ORIGIN_IMPORT:
      return "import";
    default:
      return "unspecified";
  }
}

/// `text` for one table row: control characters (a note's line breaks) as spaces.
std::string OneLine(std::string text) {
  for (char& c : text) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = ' ';
  }
  return text;
}

json SummaryJson(const records::LibrarySummary& s) {
  return json{{"name", s.library().name()},       {"robot", RobotName(s.library().robot())},
              {"kind", s.library().kind()},       {"version", s.library().version()},
              {"trajectories", s.trajectories()}, {"pairs", s.pairs()}};
}

std::string FormatTime(int64_t unix_ms) {
  if (unix_ms == 0) return "-";
  const std::time_t t = static_cast<std::time_t>(unix_ms / 1000);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", std::gmtime(&t));
  return buf;
}

}  // namespace

const char* RobotName(records::Robot r) {
  switch (r) {
    case records::ROBOT_MAZE:
      return "maze";
    case records::ROBOT_DOG:
      return "dog";
    default:
      return "unknown";
  }
}

Status RunList(client::Client& client, bool as_json) {
  auto list = client.ListLibraries();
  if (!list.ok()) return list.status();
  if (as_json) {
    json arr = json::array();
    for (const auto& s : *list) {
      json j = SummaryJson(s);
      if (!s.error().empty()) j["error"] = s.error();
      arr.push_back(j);
    }
    std::cout << arr.dump() << "\n";
  } else {
    int width = 32;  // the name column: as wide as the longest name
    for (const auto& s : *list)
      width = std::max(width, static_cast<int>(s.library().name().size()));
    std::printf("%-*s %-6s %-12s %8s %12s %12s\n", width, "NAME", "ROBOT", "KIND", "VERSION",
                "TRAJECTORIES", "PAIRS");
    for (const auto& s : *list) {
      std::printf("%-*s %-6s %-12s %8llu %12llu %12llu\n", width, s.library().name().c_str(),
                  RobotName(s.library().robot()), s.library().kind().c_str(),
                  static_cast<unsigned long long>(s.library().version()),
                  static_cast<unsigned long long>(s.trajectories()),
                  static_cast<unsigned long long>(s.pairs()));
      if (!s.error().empty()) std::printf("  ^ NOT SERVED: %s\n", s.error().c_str());
    }
    if (list->empty()) std::printf("(no libraries)\n");
    auto terrains = client.ListTerrains();
    if (!terrains.ok()) return terrains.status();
    std::printf("\n");
    PrintTerrains(*terrains);
  }
  return Status::Ok();
}

Status RunShow(client::Client& client, const std::string& name, bool list_trajectories,
               bool as_json) {
  // With --trajectories the summary comes with the list, both at one version.
  records::TrajectoryCatalog catalog;
  StatusOr<records::LibrarySummary> s = Status::Internal("not read");
  std::map<std::string, int> origins;
  if (list_trajectories) {
    auto listed = client.ListTrajectories(name);
    if (!listed.ok()) return listed.status();
    catalog = std::move(listed).value();
    for (const auto& t : catalog.trajectories()) ++origins[OriginName(t.origin())];
    s = catalog.summary();
  } else {
    s = client.GetLibrary(name);
  }
  if (!s.ok()) return s.status();
  const auto& lib = s->library();
  std::vector<double> weights(lib.metric().weights().begin(), lib.metric().weights().end());
  if (as_json) {
    json j = SummaryJson(*s);
    j["environment_id"] = lib.environment_id();
    j["description"] = lib.description();
    j["created_unix_ms"] = lib.created_unix_ms();
    j["state_dim"] = lib.state_dim();
    j["action_dim"] = lib.action_dim();
    j["metric"] = json{{"weights", weights}, {"group_size", lib.metric().group_size()}};
    j["observations"] = s->observations();
    if (!s->error().empty()) j["error"] = s->error();
    if (list_trajectories) {
      j["origins"] = origins;
      json trajectory_list = json::array();
      for (const auto& t : catalog.trajectories()) {
        trajectory_list.push_back({{"id", t.id()},
                                   {"origin", OriginName(t.origin())},
                                   {"pairs", t.pairs()},
                                   {"created_unix_ms", t.created_unix_ms()},
                                   {"note", t.note()}});
      }
      j["trajectory_list"] = trajectory_list;
    }
    if (lib.tracking().gains_size() > 0) {
      std::vector<double> gains(lib.tracking().gains().begin(), lib.tracking().gains().end());
      j["tracking"] = json{{"gains", gains}, {"max_action", lib.tracking().max_action()}};
    }
    std::cout << j.dump() << "\n";
  } else {
    std::printf(
        "library      %s\nrobot        %s\nkind         %s\nversion      %llu\n"
        "trajectories %llu\npairs        %llu\nstate/action %u/%u\n",
        lib.name().c_str(), RobotName(lib.robot()), lib.kind().c_str(),
        static_cast<unsigned long long>(lib.version()),
        static_cast<unsigned long long>(s->trajectories()),
        static_cast<unsigned long long>(s->pairs()), lib.state_dim(), lib.action_dim());
    std::printf("metric       weights");
    for (double w : weights) std::printf(" %g", w);
    std::printf(", groups of %u\nenvironment  %s\ncreated      %s\ndescription  %s\n",
                lib.metric().group_size(),
                lib.environment_id().empty() ? "-" : lib.environment_id().c_str(),
                FormatTime(lib.created_unix_ms()).c_str(), lib.description().c_str());
    if (lib.tracking().gains_size() > 0) {
      std::printf("tracking     gains");
      for (double g : lib.tracking().gains()) std::printf(" %g", g);
      std::printf(" (%u x %u), actions within +-%g\n", lib.action_dim(), lib.state_dim(),
                  lib.tracking().max_action());
    }
    if (!s->error().empty()) std::printf("PROBLEM      %s\n", s->error().c_str());
    if (s->observations() > 0) {
      std::printf("observations %llu (state, action, state change) triplets for model update\n",
                  static_cast<unsigned long long>(s->observations()));
    }
    if (list_trajectories) {
      std::printf("origins     ");
      for (const auto& [o, n] : origins) std::printf(" %s %d", o.c_str(), n);
      std::printf("%s\n\n%8s  %-13s %8s  %-23s  %s\n", origins.empty() ? " -" : "", "ID", "ORIGIN",
                  "PAIRS", "CREATED", "NOTE");
      for (const auto& t : catalog.trajectories()) {
        std::printf("%8llu  %-13s %8llu  %-23s  %s\n", static_cast<unsigned long long>(t.id()),
                    OriginName(t.origin()), static_cast<unsigned long long>(t.pairs()),
                    FormatTime(t.created_unix_ms()).c_str(), OneLine(t.note()).c_str());
      }
    }
  }
  return Status::Ok();
}

StatusOr<std::vector<records::Trajectory>> ReadTrajectoriesToAdd(const AddArgs& args) {
  std::vector<records::Trajectory> to_add;
  auto f = ReadLibraryFile(args.file);
  if (!f.ok()) return f.status();
  if (!IsValidUtf8(args.note)) {
    return Status::InvalidArgument("--note is not valid UTF-8");
  }
  if (args.note.size() > kMaxNoteBytes) {
    return Status::InvalidArgument("--note has " + std::to_string(args.note.size()) +
                                   " bytes; at most " + std::to_string(kMaxNoteBytes));
  }
  const std::string base = std::filesystem::path(args.file).filename().string();
  const auto o = OriginFromName(args.origin);
  for (records::Trajectory& t : *f->mutable_trajectories()) {
    t.set_origin(o);
    t.set_id(0);               // the store assigns the ids
    t.set_created_unix_ms(0);  // and stamps them as added now
    if (!args.note.empty()) {
      t.set_note(args.note);
    } else if (t.note().empty()) {
      t.set_note(SanitizedUtf8("from " + base, kMaxNoteBytes));
    }
    to_add.push_back(std::move(t));
  }
  if (to_add.size() > kMaxTrajectoriesPerAdd) {
    return Status::InvalidArgument(args.file + " holds " + std::to_string(to_add.size()) +
                                   " trajectories; one add takes at most " +
                                   std::to_string(kMaxTrajectoriesPerAdd) + ": split the file");
  }
  return to_add;
}

Status RunAdd(client::Client& client, const AddArgs& args,
              const std::vector<records::Trajectory>& trajectories, bool as_json) {
  size_t pairs = 0;
  for (const auto& t : trajectories) {
    pairs += t.state_dim() == 0 ? 0 : static_cast<size_t>(t.states_size()) / t.state_dim();
  }
  auto added = client.AddTrajectories(args.name, trajectories);
  if (!added.ok() && added.status().code() == StatusCode::kResourceExhausted) {
    return added.status().WithContext(args.file + " is too large for one add: split the file");
  }
  if (!added.ok()) return added.status();
  if (as_json) {
    std::cout << json{{"name", args.name},
                      {"version", added->version},
                      {"added", added->ids.size()},
                      {"ids", added->ids},
                      {"pairs", pairs}}
                     .dump()
              << "\n";
  } else {
    std::printf("added %zu trajectories (%zu pairs, %s) to %s: ids %llu-%llu, version %llu\n",
                added->ids.size(), pairs, args.origin.c_str(), args.name.c_str(),
                static_cast<unsigned long long>(added->ids.empty() ? 0 : added->ids.front()),
                static_cast<unsigned long long>(added->ids.empty() ? 0 : added->ids.back()),
                static_cast<unsigned long long>(added->version));
  }
  return Status::Ok();
}

}  // namespace trajlib::cli
