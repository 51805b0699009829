// The `trajlib` library commands: ls, show, rm, import, add, export (see library_commands.h).
#include "clients/cli/library_commands.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "clients/cli/library_file.h"
#include "clients/cli/terrain_command.h"
#include "clients/common/client.h"
#include "clients/common/json_output.h"
#include "clients/common/progress.h"
#include "drivers/dog/model.h"
#include "drivers/dog/recording.h"
#include "drivers/maze/layout.h"
#include "idl/dds/service_traits.h"
#include "idl/plural.h"
#include "idl/segment_id.h"

namespace trajlib::cli {
namespace {

using json = nlohmann::json;

/// The program's progress line (on a terminal only): reading and sending large files.
client::Progress& Progress() { return client::Progress::OnStderr(); }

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

/// The arguments of `trajlib add NAME FILE [--origin O] [--note TEXT]`.
struct AddArgs {
  std::string name;
  std::string file;                      ///< maze CSV or protobuf library file
  std::string origin = "demonstration";  ///< demonstration | planner | transfer | import
  std::string note;                      ///< empty: the file's notes, or its name
};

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
    client::PrintJson(arr);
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

/// What `show` reads: the summary, and with --trajectories (or for a behaviour library) the
/// catalog at the same version.
struct ShowRead {
  records::LibrarySummary summary;
  records::TrajectoryCatalog catalog;
  std::map<std::string, int> origins;  ///< trajectories per origin name (--trajectories)
  bool behaviours = false;             ///< a behaviour library: list its steps
};

/// The names of the legs whose flag is set ("FL FR HL HR"; "-" for none), in leg order.
std::vector<std::string> LegNames(const google::protobuf::RepeatedField<bool>& flags) {
  std::vector<std::string> names;
  for (int leg = 0; leg < flags.size() && leg < dog::kNumLegs; ++leg) {
    if (flags.Get(leg)) names.emplace_back(dog::LegName(static_cast<dog::Leg>(leg)));
  }
  return names;
}

std::string JoinLegs(const std::vector<std::string>& names) {
  if (names.empty()) return "-";
  std::string out;
  for (const std::string& n : names) out.append(out.empty() ? "" : " ").append(n);
  return out;
}

/// Seconds from a step's first row to its last.
double StepDuration(const records::BehaviourStep& step) {
  const uint64_t rows = step.end_row() > step.first_row() ? step.end_row() - step.first_row() : 0;
  return rows == 0 ? 0.0 : static_cast<double>(rows - 1) * dog::kRecordingPeriod;
}

/// The demonstrated steps of a behaviour library, as `show` lists them.
json StepsJson(const records::TrajectoryCatalog& catalog) {
  json steps = json::array();
  for (const auto& t : catalog.trajectories()) {
    for (int i = 0; i < t.behaviours_size(); ++i) {
      const records::BehaviourStep& b = t.behaviours(i);
      steps.push_back(
          {{"segment", client::SegmentJson(SegmentId(t.id(), static_cast<uint32_t>(i)))},
           {"recording", b.recording()},
           {"first_row", b.first_row()},
           {"end_row", b.end_row()},
           {"duration_s", StepDuration(b)},
           {"stance", LegNames(b.stance())},
           {"moving", LegNames(b.moving())}});
    }
  }
  return steps;
}

void PrintStepsText(const records::TrajectoryCatalog& catalog) {
  size_t count = 0;
  for (const auto& t : catalog.trajectories()) count += static_cast<size_t>(t.behaviours_size());
  std::printf("steps        %zu demonstrated\n", count);
  if (count == 0) return;
  std::printf("\n%-14s %-24s %-13s %8s  %-12s %s\n", "SEGMENT", "RECORDING", "ROWS", "SECONDS",
              "STANCE", "MOVING");
  for (const auto& t : catalog.trajectories()) {
    for (int i = 0; i < t.behaviours_size(); ++i) {
      const records::BehaviourStep& b = t.behaviours(i);
      const std::string segment = std::to_string(t.id()) + ":" + std::to_string(i);
      const std::string rows = std::to_string(b.first_row()) + "-" + std::to_string(b.end_row());
      std::printf("%-14s %-24s %-13s %8.2f  %-12s %s\n", segment.c_str(),
                  OneLine(b.recording()).c_str(), rows.c_str(), StepDuration(b),
                  JoinLegs(LegNames(b.stance())).c_str(), JoinLegs(LegNames(b.moving())).c_str());
    }
  }
}

void PrintShowJson(const ShowRead& read, bool list_trajectories) {
  const records::LibrarySummary& s = read.summary;
  const auto& lib = s.library();
  std::vector<double> weights(lib.metric().weights().begin(), lib.metric().weights().end());
  json j = SummaryJson(s);
  j["environment_id"] = lib.environment_id();
  j["description"] = lib.description();
  j["created_unix_ms"] = lib.created_unix_ms();
  j["state_dim"] = lib.state_dim();
  j["action_dim"] = lib.action_dim();
  j["metric"] = json{{"weights", weights}, {"group_size", lib.metric().group_size()}};
  j["observations"] = s.observations();
  if (!s.error().empty()) j["error"] = s.error();
  if (list_trajectories) {
    j["origins"] = read.origins;
    json trajectory_list = json::array();
    for (const auto& t : read.catalog.trajectories()) {
      trajectory_list.push_back({{"id", client::IdJson(t.id())},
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
  if (read.behaviours) j["steps"] = StepsJson(read.catalog);
  client::PrintJson(j);
}

void PrintShowText(const ShowRead& read, bool list_trajectories) {
  const records::LibrarySummary& s = read.summary;
  const auto& lib = s.library();
  std::printf(
      "library      %s\nrobot        %s\nkind         %s\nversion      %llu\n"
      "trajectories %llu\npairs        %llu\nstate/action %u/%u\n",
      lib.name().c_str(), RobotName(lib.robot()), lib.kind().c_str(),
      static_cast<unsigned long long>(lib.version()),
      static_cast<unsigned long long>(s.trajectories()), static_cast<unsigned long long>(s.pairs()),
      lib.state_dim(), lib.action_dim());
  std::printf("metric       weights");
  for (double w : lib.metric().weights()) std::printf(" %g", w);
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
  if (!s.error().empty()) std::printf("PROBLEM      %s\n", s.error().c_str());
  if (s.observations() > 0) {
    std::printf("observations %llu (state, action, state change) triplets for model update\n",
                static_cast<unsigned long long>(s.observations()));
  }
  if (read.behaviours) PrintStepsText(read.catalog);
  if (!list_trajectories) return;
  if (read.behaviours) std::printf("\n");
  std::printf("origins     ");
  for (const auto& [o, n] : read.origins) std::printf(" %s %d", o.c_str(), n);
  std::printf("%s\n\n%8s  %-13s %8s  %-23s  %s\n", read.origins.empty() ? " -" : "", "ID", "ORIGIN",
              "PAIRS", "CREATED", "NOTE");
  for (const auto& t : read.catalog.trajectories()) {
    std::printf("%8llu  %-13s %8llu  %-23s  %s\n", static_cast<unsigned long long>(t.id()),
                OriginName(t.origin()), static_cast<unsigned long long>(t.pairs()),
                FormatTime(t.created_unix_ms()).c_str(), OneLine(t.note()).c_str());
  }
}

Status RunShow(client::Client& client, const std::string& name, bool list_trajectories,
               bool as_json) {
  ShowRead read;
  if (!list_trajectories) {
    TRAJLIB_ASSIGN_OR_RETURN(read.summary, client.GetLibrary(name));
    read.behaviours = read.summary.library().kind() == "behaviour";
  }
  if (list_trajectories || read.behaviours) {
    // The summary comes with the list, both at one version.
    TRAJLIB_ASSIGN_OR_RETURN(read.catalog, client.ListTrajectories(name));
    for (const auto& t : read.catalog.trajectories()) ++read.origins[OriginName(t.origin())];
    read.summary = read.catalog.summary();
    read.behaviours = read.summary.library().kind() == "behaviour";
  }
  if (as_json) {
    PrintShowJson(read, list_trajectories);
  } else {
    PrintShowText(read, list_trajectories);
  }
  return Status::Ok();
}

StatusOr<std::vector<records::Trajectory>> ReadTrajectoriesToAdd(const AddArgs& args) {
  std::vector<records::Trajectory> to_add;
  Progress().Tick("reading " + args.file);
  auto f = ReadLibraryFile(args.file);
  Progress().EndTick();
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
    return Status::InvalidArgument(
        args.file + " holds " + Plural(to_add.size(), "trajectory", "trajectories") +
        "; one add takes at most " + std::to_string(kMaxTrajectoriesPerAdd) + ": split the file");
  }
  return to_add;
}

Status RunAdd(client::Client& client, const AddArgs& args,
              const std::vector<records::Trajectory>& trajectories, bool as_json) {
  size_t pairs = 0;
  for (const auto& t : trajectories) {
    pairs += t.state_dim() == 0 ? 0 : static_cast<size_t>(t.states_size()) / t.state_dim();
  }
  Progress().Tick("sending " + Plural(trajectories.size(), "trajectory", "trajectories") + " to '" +
                  args.name + "'");
  auto added = client.AddTrajectories(args.name, trajectories);
  Progress().EndTick();
  if (!added.ok() && added.status().code() == StatusCode::kResourceExhausted) {
    return added.status().WithContext(args.file + " is too large for one add: split the file");
  }
  if (!added.ok()) return added.status();
  if (as_json) {
    client::PrintJson(json{{"name", args.name},
                           {"version", added->version},
                           {"added", added->ids.size()},
                           {"ids", client::IdsJson(added->ids)},
                           {"pairs", pairs}});
  } else {
    std::printf("added %s (%s, %s) to %s: ids %llu-%llu, version %llu\n",
                Plural(added->ids.size(), "trajectory", "trajectories").c_str(),
                Plural(pairs, "pair").c_str(), args.origin.c_str(), args.name.c_str(),
                static_cast<unsigned long long>(added->ids.empty() ? 0 : added->ids.front()),
                static_cast<unsigned long long>(added->ids.empty() ? 0 : added->ids.back()),
                static_cast<unsigned long long>(added->version));
  }
  return Status::Ok();
}

/// The arguments of `trajlib import`, and the file read before connecting.
struct ImportArgs {
  std::string file;
  std::string name;
  std::string robot;  ///< maze | dog
  bool replace = false;
  std::string maze;              ///< layout file stored with a maze library (empty: none)
  records::LibraryFile library;  ///< the file as it is sent, from ReadImport
};

/// Reads args->file into args->library and makes it the library to store: the robot checked
/// and set, the name, the layout of --maze and a description.
Status ReadImport(ImportArgs* args) {
  Progress().Tick("reading " + args->file);
  StatusOr<records::LibraryFile> read = ReadLibraryFile(args->file);
  Progress().EndTick();
  TRAJLIB_ASSIGN_OR_RETURN(records::LibraryFile f, std::move(read));
  const auto r = args->robot == "maze" ? records::ROBOT_MAZE : records::ROBOT_DOG;
  if (f.library().robot() != records::ROBOT_UNSPECIFIED && f.library().robot() != r) {
    return Status::InvalidArgument(args->file + " holds a library of robot " +
                                   RobotName(f.library().robot()) + ", not " + args->robot);
  }
  if (!IsValidUtf8(args->name)) return Status::InvalidArgument("--name is not valid UTF-8");
  f.mutable_library()->set_robot(r);
  f.mutable_library()->set_name(args->name);
  if (!args->maze.empty()) {
    if (r != records::ROBOT_MAZE) {
      return Status::InvalidArgument("--maze is for maze libraries, not --robot " + args->robot);
    }
    TRAJLIB_ASSIGN_OR_RETURN(const maze::Layout layout, maze::LoadLayout(args->maze));
    f.mutable_library()->set_environment_id(layout.name);
    f.mutable_library()->set_environment(maze::LayoutToJson(layout));
  }
  if (f.library().description().empty()) {
    // The file's name, as far as it is text and fits the wire's 256 bytes.
    const std::string base = std::filesystem::path(args->file).filename().string();
    f.mutable_library()->set_description(SanitizedUtf8("imported from " + base, 256));
  }
  args->library = std::move(f);
  return Status::Ok();
}

Status RunImport(client::Client& client, const ImportArgs& args, bool as_json) {
  const records::LibraryFile& f = args.library;
  size_t pairs = 0;
  for (const auto& t : f.trajectories()) {
    pairs += t.state_dim() == 0 ? 0 : static_cast<size_t>(t.states_size()) / t.state_dim();
  }
  Progress().Tick("sending " + Plural(f.trajectories_size(), "trajectory", "trajectories") + " (" +
                  Plural(pairs, "pair") + ") to the server");
  StatusOr<uint64_t> imported = client.ImportLibrary(f, args.replace);
  Progress().EndTick();
  if (!imported.ok() && imported.status().code() == StatusCode::kAlreadyExists) {
    return Status(StatusCode::kAlreadyExists,
                  imported.status().message() + "; add --replace to replace it");
  }
  TRAJLIB_ASSIGN_OR_RETURN(const uint64_t version, std::move(imported));
  if (as_json) {
    client::PrintJson(json{{"name", args.name},
                           {"version", version},
                           {"trajectories", f.trajectories_size()},
                           {"pairs", pairs}});
  } else {
    std::printf("imported %s: %s, %s, version %llu\n", args.name.c_str(),
                Plural(f.trajectories_size(), "trajectory", "trajectories").c_str(),
                Plural(pairs, "pair").c_str(), static_cast<unsigned long long>(version));
  }
  return Status::Ok();
}

Status RunExport(client::Client& client, const std::string& name, const std::string& out,
                 bool as_json) {
  TRAJLIB_ASSIGN_OR_RETURN(const records::LibraryFile f, client.ExportLibrary(name));
  TRAJLIB_RETURN_IF_ERROR(WriteLibraryFile(f, out));
  if (as_json) {
    client::PrintJson(json{{"name", name},
                           {"file", out},
                           {"version", f.library().version()},
                           {"trajectories", f.trajectories_size()}});
  } else {
    std::printf("exported %s (version %llu, %s) to %s\n", name.c_str(),
                static_cast<unsigned long long>(f.library().version()),
                Plural(f.trajectories_size(), "trajectory", "trajectories").c_str(), out.c_str());
  }
  return Status::Ok();
}

Status RunRemove(client::Client& client, const std::string& name, bool as_json) {
  TRAJLIB_RETURN_IF_ERROR(client.DeleteLibrary(name));
  if (as_json) {
    client::PrintJson(json{{"deleted", name}, {"what", "library"}});
  } else {
    std::printf("deleted %s\n", name.c_str());
  }
  return Status::Ok();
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

Command ListCommand(CLI::App& app) {
  Command c;
  c.app = app.add_subcommand(
      "ls", "list the libraries (and, without --json, the terrains: see `terrain ls`)");
  c.run = [](client::Client& client, bool as_json) { return RunList(client, as_json); };
  return c;
}

Command ShowCommand(CLI::App& app) {
  struct Args {
    std::string name;
    bool list_trajectories = false;
  };
  auto args = std::make_shared<Args>();
  Command c;
  c.app = app.add_subcommand("show", "one library in detail");
  c.app->add_option("NAME", args->name, "library")->required();
  c.app->add_flag("--trajectories", args->list_trajectories,
                  "also list every trajectory: id, origin, pairs, when it was created, note");
  c.run = [args](client::Client& client, bool as_json) {
    return RunShow(client, args->name, args->list_trajectories, as_json);
  };
  return c;
}

Command RemoveCommand(CLI::App& app) {
  auto name = std::make_shared<std::string>();
  Command c;
  c.app = app.add_subcommand("rm", "delete a library");
  c.app->add_option("NAME", *name, "library")->required();
  c.run = [name](client::Client& client, bool as_json) {
    return RunRemove(client, *name, as_json);
  };
  return c;
}

Command ImportCommand(CLI::App& app) {
  auto args = std::make_shared<ImportArgs>();
  Command c;
  c.app = app.add_subcommand(
      "import",
      "store a library file (protobuf as `export` writes it, or a maze CSV with the "
      "header trajectory,x,y,dx,dy,fx,fy)");
  c.app->add_option("FILE", args->file, "library file")->required()->check(CLI::ExistingFile);
  c.app->add_option("--name", args->name, "library name")->required();
  c.app->add_option("--robot", args->robot, "maze or dog")
      ->required()
      ->check(CLI::IsMember({"maze", "dog"}));
  c.app->add_flag("--replace", args->replace, "replace a library of that name");
  c.app
      ->add_option("--maze", args->maze,
                   "maze layout to store with a maze library (what growth plans on and render "
                   "draws; a CSV holds none)")
      ->check(CLI::ExistingFile);
  c.prepare = [args] { return ReadImport(args.get()); };
  c.run = [args](client::Client& client, bool as_json) {
    return RunImport(client, *args, as_json);
  };
  return c;
}

Command AddCommand(CLI::App& app) {
  struct State {
    AddArgs args;
    std::vector<records::Trajectory> trajectories;  ///< read by prepare
  };
  auto state = std::make_shared<State>();
  AddArgs& args = state->args;
  Command c;
  c.app = app.add_subcommand(
      "add",
      "add the trajectories of a file to a library that exists (demonstrations: a maze CSV, or "
      "protobuf as `export` writes it); the server keeps serving it and answers from them at "
      "once");
  c.app->add_option("NAME", args.name, "library")->required();
  c.app->add_option("FILE", args.file, "trajectory file")->required()->check(CLI::ExistingFile);
  c.app->add_option("--origin", args.origin, "what the trajectories are")
      ->capture_default_str()
      ->check(CLI::IsMember({"demonstration", "planner", "transfer", "import"}));
  c.app->add_option("--note", args.note,
                    "note stored with every trajectory, e.g. who demonstrated (default: the "
                    "file's notes, or its name)");
  c.prepare = [state] {
    TRAJLIB_ASSIGN_OR_RETURN(state->trajectories, ReadTrajectoriesToAdd(state->args));
    return Status::Ok();
  };
  c.run = [state](client::Client& client, bool as_json) {
    return RunAdd(client, state->args, state->trajectories, as_json);
  };
  return c;
}

Command ExportCommand(CLI::App& app) {
  struct Args {
    std::string name;
    std::string out;
  };
  auto args = std::make_shared<Args>();
  Command c;
  c.app = app.add_subcommand("export", "write a library to a file");
  c.app->add_option("NAME", args->name, "library")->required();
  c.app
      ->add_option("-o,--output", args->out,
                   "file to write: protobuf (what import reads back whole), or with .csv the "
                   "maze CSV (states and actions only)")
      ->required();
  c.run = [args](client::Client& client, bool as_json) {
    return RunExport(client, args->name, args->out, as_json);
  };
  return c;
}

}  // namespace trajlib::cli
