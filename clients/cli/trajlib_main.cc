// trajlib: the command line to a trajlib server (status, libraries, import/export, queries).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "clients/cli/dog_render_command.h"
#include "clients/cli/library_commands.h"
#include "clients/cli/library_file.h"
#include "clients/cli/picture.h"
#include "clients/cli/render.h"
#include "clients/cli/terrain_command.h"
#include "clients/cli/transfer_plot.h"
#include "clients/common/client.h"
#include "clients/common/command_line.h"
#include "idl/dds/participant.h"
#include "idl/segment_id.h"

namespace {

using json = nlohmann::json;
using trajlib::Status;
using trajlib::StatusOr;
using trajlib::client::Client;

// Numbers by the rules of the maze CSV's fields (trajlib::cli::ParseNumber), comma-separated.
StatusOr<std::vector<double>> ParseState(const std::string& text) {
  std::vector<double> state;
  size_t begin = 0;
  for (;;) {
    const size_t comma = text.find(',', begin);
    const std::string item =
        text.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin);
    StatusOr<double> v = trajlib::cli::ParseNumber(item);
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

int Fail(const Status& s) {
  std::fprintf(stderr, "trajlib: %s\n", s.ToString().c_str());
  return 1;
}

/// `trajlib render --transfer-results FILE... -o PICTURE`: figs 2.4-2.7, no server needed.
int RenderTransfer(const std::vector<std::string>& files, const std::vector<std::string>& labels,
                   const std::string& title, const std::string& out, bool as_json) {
  if (!labels.empty() && labels.size() != files.size()) {
    return Fail(Status::InvalidArgument("render: give one --label per --transfer-results file (" +
                                        std::to_string(files.size()) + " files, " +
                                        std::to_string(labels.size()) + " labels)"));
  }
  if (const Status st = trajlib::cli::CheckPictureExtension(out); !st.ok()) return Fail(st);
  std::vector<trajlib::cli::TransferCurve> curves;
  for (size_t i = 0; i < files.size(); ++i) {
    std::ifstream in(files[i]);
    std::stringstream text;
    text << in.rdbuf();
    if (!in) return Fail(Status::Io("cannot read '" + files[i] + "'"));
    auto c = trajlib::cli::TransferCurvesFromJson(text.str(), files[i], files.size() == 1,
                                                  labels.empty() ? "" : labels[i]);
    if (!c.ok()) return Fail(c.status());
    curves.insert(curves.end(), c->begin(), c->end());
  }
  if (const Status st = trajlib::cli::RenderTransferCurves(curves, title, out); !st.ok()) {
    return Fail(st);
  }
  if (as_json) {
    json j = {{"file", out}, {"curves", json::array()}};
    for (const auto& c : curves) {
      json points = json::object();
      for (const auto& [n, v] : c.relative) points[std::to_string(n)] = v;
      j["curves"].push_back({{"label", c.label}, {"relative_computation", points}});
    }
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf("wrote %s (%zu curves)\n", out.c_str(), curves.size());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "trajlib: inspect and change the libraries of a trajlib server, and query its "
      "policies.\nExit status 0 on success; otherwise 1 and one line on stderr."};
  app.require_subcommand(1);
  app.fallthrough();  // global options (--json, --domain, ...) may follow the subcommand
  trajlib::client::ClientOptions options;
  bool as_json = false;
  std::string config;
  double timeout_s = 10;
  app.add_option("--domain", options.domain, "DDS domain id of the server")->capture_default_str();
  app.add_option("--config", config, "Cyclone DDS XML configuration (default: $CYCLONEDDS_URI)");
  app.add_option("--timeout", timeout_s, "seconds to wait for the server")->capture_default_str();
  app.add_flag("--json", as_json, "print one JSON document on stdout");

  auto* status_cmd = app.add_subcommand("status", "server version, libraries, uptime");
  auto* ls_cmd = app.add_subcommand(
      "ls", "list the libraries (and, without --json, the terrains: see `terrain ls`)");
  std::string name;
  auto* show_cmd = app.add_subcommand("show", "one library in detail");
  show_cmd->add_option("NAME", name, "library")->required();
  bool list_trajectories = false;
  show_cmd->add_flag("--trajectories", list_trajectories,
                     "also list every trajectory: id, origin, pairs, when it was created, note");
  auto* rm_cmd = app.add_subcommand("rm", "delete a library");
  rm_cmd->add_option("NAME", name, "library")->required();
  std::string file, robot;
  bool replace = false;
  auto* import_cmd = app.add_subcommand(
      "import",
      "store a library file (protobuf as `export` writes it, or a maze CSV with the "
      "header trajectory,x,y,dx,dy,fx,fy)");
  import_cmd->add_option("FILE", file, "library file")->required()->check(CLI::ExistingFile);
  import_cmd->add_option("--name", name, "library name")->required();
  import_cmd->add_option("--robot", robot, "maze or dog")
      ->required()
      ->check(CLI::IsMember({"maze", "dog"}));
  import_cmd->add_flag("--replace", replace, "replace a library of that name");
  std::string import_maze;
  import_cmd
      ->add_option("--maze", import_maze,
                   "maze layout to store with a maze library (what growth plans on and render "
                   "draws; a CSV holds none)")
      ->check(CLI::ExistingFile);
  trajlib::cli::AddArgs add_args;
  auto* add_cmd = app.add_subcommand(
      "add",
      "add the trajectories of a file to a library that exists (demonstrations: a maze CSV, or "
      "protobuf as `export` writes it); the server keeps serving it and answers from them at "
      "once");
  add_cmd->add_option("NAME", add_args.name, "library")->required();
  add_cmd->add_option("FILE", add_args.file, "trajectory file")
      ->required()
      ->check(CLI::ExistingFile);
  add_cmd->add_option("--origin", add_args.origin, "what the trajectories are")
      ->capture_default_str()
      ->check(CLI::IsMember({"demonstration", "planner", "transfer", "import"}));
  add_cmd->add_option("--note", add_args.note,
                      "note stored with every trajectory, e.g. who demonstrated (default: the "
                      "file's notes, or its name)");
  std::string out;
  auto* export_cmd = app.add_subcommand("export", "write a library to a file");
  export_cmd->add_option("NAME", name, "library")->required();
  export_cmd
      ->add_option("-o,--output", out,
                   "file to write: protobuf (what import reads back whole), or with .csv the "
                   "maze CSV (states and actions only)")
      ->required();
  std::string state_text;
  auto* query_cmd = app.add_subcommand("query", "ask a library's policy for the action in a state");
  query_cmd->add_option("NAME", name, "library")->required();
  query_cmd->add_option("--state", state_text, "comma-separated state, e.g. 0.1,0.2,0,0")
      ->required()
      ->allow_extra_args(false);
  std::string maze_file;
  auto* render_cmd = app.add_subcommand(
      "render",
      "draw a maze library: the board, every trajectory and its actions; or, with "
      "--terrain-file, a dog terrain with a step library and a run (PNG or SVG)");
  auto* render_name =
      render_cmd->add_option("NAME", name, "maze library (needed without --terrain-file)");
  render_cmd->add_option("-o,--output", out, "picture to write (.png or .svg)")->required();
  auto* render_maze = render_cmd
                          ->add_option("--maze", maze_file,
                                       "layout file (default: the layout stored with the library)")
                          ->check(CLI::ExistingFile);
  std::string trace_file;
  int trace_start = -1;
  auto* render_trace =
      render_cmd
          ->add_option("--trace", trace_file,
                       "draw one trial of `trajlib-maze --trace FILE` over the library (fig 3.7)")
          ->check(CLI::ExistingFile);
  auto* render_start = render_cmd->add_option(
      "--start", trace_start, "with --trace: the start to draw (its index; default the last)");
  trajlib::cli::DogRenderArgs dog_render;
  auto* render_dog = trajlib::cli::AddDogRenderOptions(render_cmd, &dog_render);
  render_dog->excludes(render_name)
      ->excludes(render_maze)
      ->excludes(render_trace)
      ->excludes(render_start);
  std::vector<std::string> transfer_files, transfer_labels;
  std::string transfer_title = "Transfer of value-function policies (thesis fig 2.4)";
  auto* render_transfer =
      render_cmd
          ->add_option("--transfer-results", transfer_files,
                       "draw relative computation against training mazes (figs 2.4-2.7) from "
                       "these `exp-dp-transfer --json` documents; one file: each training "
                       "sequence and their mean")
          ->check(CLI::ExistingFile)
          ->excludes(render_name)
          ->excludes(render_maze)
          ->excludes(render_trace)
          ->excludes(render_start)
          ->excludes(render_dog);
  render_cmd
      ->add_option("--label", transfer_labels,
                   "with --transfer-results: one legend label per file (default: its settings)")
      ->needs(render_transfer);
  render_cmd->add_option("--title", transfer_title, "with --transfer-results: the title")
      ->needs(render_transfer);
  trajlib::cli::TerrainGenerateArgs terrain_args;
  auto* terrain_cmd = trajlib::cli::AddTerrainCommand(app, &terrain_args);
  for (CLI::App* command : app.get_subcommands({})) {
    command->footer(
        "Options of every command, before or after it: --domain N, --config FILE, --timeout S, "
        "--json (see trajlib --help).");
  }
  if (const auto exit = trajlib::client::ParseCommandLine(app, argc, argv, "trajlib")) {
    return *exit;
  }
  // Local commands: no server, no DDS.
  if (*terrain_cmd && !trajlib::cli::TerrainCommandNeedsServer(terrain_args)) {
    return trajlib::cli::RunTerrainCommand(terrain_args, as_json);
  }
  if (*render_cmd && !dog_render.terrain_file.empty()) {
    return trajlib::cli::RunDogRenderCommand(dog_render, out, as_json);
  }
  if (*render_cmd && !transfer_files.empty()) {
    return RenderTransfer(transfer_files, transfer_labels, transfer_title, out, as_json);
  }
  if (*render_cmd && name.empty()) {
    return Fail(Status::InvalidArgument(
        "render: give a maze library NAME, or --terrain-file FILE for a dog picture"));
  }

  if (!config.empty()) {
    const Status st = trajlib::dds::UseConfigFile(config);
    if (!st.ok()) return Fail(st);
  }
  if (!(timeout_s >= 0.001 && timeout_s <= 86400)) {
    return Fail(Status::InvalidArgument("--timeout must be between 0.001 and 86400 s"));
  }
  options.connect_timeout = std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000));
  options.call_timeout = options.connect_timeout * 3;

  // Parse local input before touching the network: a malformed file never reaches the server.
  trajlib::records::LibraryFile to_import;
  std::vector<double> state;
  if (*import_cmd) {
    auto f = trajlib::cli::ReadLibraryFile(file);
    if (!f.ok()) return Fail(f.status());
    to_import = std::move(f).value();
    const auto r = robot == "maze" ? trajlib::records::ROBOT_MAZE : trajlib::records::ROBOT_DOG;
    if (to_import.library().robot() != trajlib::records::ROBOT_UNSPECIFIED &&
        to_import.library().robot() != r) {
      return Fail(Status::InvalidArgument(file + " holds a library of robot " +
                                          trajlib::cli::RobotName(to_import.library().robot()) +
                                          ", not " + robot));
    }
    if (!trajlib::cli::IsValidUtf8(name)) {
      return Fail(Status::InvalidArgument("--name is not valid UTF-8"));
    }
    to_import.mutable_library()->set_robot(r);
    to_import.mutable_library()->set_name(name);
    if (!import_maze.empty()) {
      if (r != trajlib::records::ROBOT_MAZE) {
        return Fail(Status::InvalidArgument("--maze is for maze libraries, not --robot " + robot));
      }
      auto layout = trajlib::maze::LoadLayout(import_maze);
      if (!layout.ok()) return Fail(layout.status());
      to_import.mutable_library()->set_environment_id(layout->name);
      to_import.mutable_library()->set_environment(trajlib::maze::LayoutToJson(*layout));
    }
    if (to_import.library().description().empty()) {
      // The file's name, as far as it is text and fits the wire's 256 bytes.
      const std::string base = std::filesystem::path(file).filename().string();
      to_import.mutable_library()->set_description(
          trajlib::cli::SanitizedUtf8("imported from " + base, 256));
    }
  }
  std::vector<trajlib::records::Trajectory> to_add;
  if (*add_cmd) {
    auto read = trajlib::cli::ReadTrajectoriesToAdd(add_args);
    if (!read.ok()) return Fail(read.status());
    to_add = std::move(read).value();
  }
  if (*query_cmd) {
    auto s = ParseState(state_text);
    if (!s.ok()) return Fail(s.status());
    state = std::move(s).value();
  }

  auto connected = Client::Connect(options);
  if (!connected.ok()) return Fail(connected.status());
  Client& client = **connected;

  if (*terrain_cmd) return trajlib::cli::RunTerrainServerCommand(terrain_args, client, as_json);
  if (*status_cmd) {
    auto s = client.GetStatus();
    if (!s.ok()) return Fail(s.status());
    if (as_json) {
      std::cout << json{{"version", s->server_version},
                        {"libraries", s->libraries},
                        {"uptime_s", s->uptime_s},
                        {"policy_queries", s->policy_queries},
                        {"store", s->store}}
                       .dump()
                << "\n";
    } else {
      std::printf("%s on %s\n%u libraries, up %.1f s, %llu policy queries answered\n",
                  s->server_version.c_str(), s->store.c_str(), s->libraries, s->uptime_s,
                  static_cast<unsigned long long>(s->policy_queries));
    }
    return 0;
  }
  if (*ls_cmd) {
    const Status st = trajlib::cli::RunList(client, as_json);
    return st.ok() ? 0 : Fail(st);
  }
  if (*show_cmd) {
    const Status st = trajlib::cli::RunShow(client, name, list_trajectories, as_json);
    return st.ok() ? 0 : Fail(st);
  }
  if (*rm_cmd) {
    const Status st = client.DeleteLibrary(name);
    if (!st.ok()) return Fail(st);
    if (as_json) {
      std::cout << json{{"deleted", name}}.dump() << "\n";
    } else {
      std::printf("deleted %s\n", name.c_str());
    }
    return 0;
  }
  if (*import_cmd) {
    size_t pairs = 0;
    for (const auto& t : to_import.trajectories()) {
      pairs += t.state_dim() == 0 ? 0 : static_cast<size_t>(t.states_size()) / t.state_dim();
    }
    auto v = client.ImportLibrary(to_import, replace);
    if (!v.ok()) return Fail(v.status());
    if (as_json) {
      std::cout << json{{"name", name},
                        {"version", *v},
                        {"trajectories", to_import.trajectories_size()},
                        {"pairs", pairs}}
                       .dump()
                << "\n";
    } else {
      std::printf("imported %s: %d trajectories, %zu pairs, version %llu\n", name.c_str(),
                  to_import.trajectories_size(), pairs, static_cast<unsigned long long>(*v));
    }
    return 0;
  }
  if (*add_cmd) {
    const Status st = trajlib::cli::RunAdd(client, add_args, to_add, as_json);
    return st.ok() ? 0 : Fail(st);
  }
  if (*export_cmd) {
    auto f = client.ExportLibrary(name);
    if (!f.ok()) return Fail(f.status());
    const Status st = trajlib::cli::WriteLibraryFile(*f, out);
    if (!st.ok()) return Fail(st);
    if (as_json) {
      std::cout << json{{"name", name},
                        {"file", out},
                        {"version", f->library().version()},
                        {"trajectories", f->trajectories_size()}}
                       .dump()
                << "\n";
    } else {
      std::printf("exported %s (version %llu, %d trajectories) to %s\n", name.c_str(),
                  static_cast<unsigned long long>(f->library().version()), f->trajectories_size(),
                  out.c_str());
    }
    return 0;
  }
  if (*render_cmd) {
    auto f = client.ExportLibrary(name);
    if (!f.ok()) return Fail(f.status());
    StatusOr<trajlib::maze::Layout> layout =
        !maze_file.empty() ? trajlib::maze::LoadLayout(maze_file)
        : f->library().environment().empty()
            ? StatusOr<trajlib::maze::Layout>(Status::FailedPrecondition(
                  "library '" + name + "' has no layout stored; give one with --maze FILE"))
            : trajlib::maze::ParseLayout(f->library().environment(), "the library's layout");
    if (!layout.ok()) return Fail(layout.status());
    if (!trace_file.empty()) {
      auto traces = trajlib::maze::ReadTraceFile(trace_file);
      if (!traces.ok()) return Fail(traces.status());
      if (traces->empty()) return Fail(Status::InvalidArgument(trace_file + " holds no trials"));
      const trajlib::maze::TrialTrace* chosen = &traces->back();
      if (trace_start >= 0) {
        chosen = nullptr;
        for (const auto& t : *traces) {
          if (t.index == trace_start) chosen = &t;
        }
        if (chosen == nullptr) {
          return Fail(
              Status::NotFound(trace_file + " has no start " + std::to_string(trace_start)));
        }
      }
      const Status st = trajlib::cli::RenderMazeTrace(*layout, *f, *chosen, out);
      if (!st.ok()) return Fail(st);
      if (as_json) {
        std::cout << json{{"name", name},
                          {"file", out},
                          {"start", chosen->index},
                          {"end", chosen->end},
                          {"steps", chosen->steps.size()}}
                         .dump()
                  << "\n";
      } else {
        std::printf("drew start %d of %s (%s, %zu steps) over %s to %s\n", chosen->index,
                    trace_file.c_str(), chosen->end.c_str(), chosen->steps.size(), name.c_str(),
                    out.c_str());
      }
      return 0;
    }
    const Status st = trajlib::cli::RenderMazeLibrary(*layout, *f, out);
    if (!st.ok()) return Fail(st);
    if (as_json) {
      std::cout
          << json{{"name", name}, {"file", out}, {"trajectories", f->trajectories_size()}}.dump()
          << "\n";
    } else {
      std::printf("drew %s (%d trajectories) to %s\n", name.c_str(), f->trajectories_size(),
                  out.c_str());
    }
    return 0;
  }
  if (*query_cmd) {
    auto r = client.Query(name, state);
    if (!r.ok()) return Fail(r.status());
    if (as_json) {
      std::cout
          << json{{"action", r->action}, {"segment", r->segment}, {"distance", r->distance}}.dump()
          << "\n";
    } else {
      std::printf("action");
      for (double a : r->action) std::printf(" %g", a);
      std::printf("\nsegment %llu (trajectory %llu, step %llu), distance %g\n",
                  static_cast<unsigned long long>(r->segment),
                  static_cast<unsigned long long>(trajlib::SegmentTrajectory(r->segment)),
                  static_cast<unsigned long long>(trajlib::SegmentIndex(r->segment)), r->distance);
    }
    return 0;
  }
  return 0;
}
