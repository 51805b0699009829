// `trajlib render` (see render_command.h).
#include "clients/cli/render_command.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "clients/cli/dog_render_command.h"
#include "clients/cli/picture.h"
#include "clients/cli/render.h"
#include "clients/cli/transfer_plot.h"
#include "clients/common/client.h"
#include "clients/common/json_output.h"
#include "drivers/dog/behaviour_record.h"
#include "drivers/maze/layout.h"
#include "drivers/maze/trace.h"
#include "idl/plural.h"

namespace trajlib::cli {
namespace {

using json = nlohmann::json;

struct RenderArgs {
  std::string name;  ///< maze library (needed without --terrain-file or --transfer-results)
  std::string out;   ///< picture to write
  std::string maze_file;
  std::string trace_file;
  int trace_start = -1;  ///< with --trace: the start to draw (-1: the last)
  DogRenderArgs dog;
  std::vector<std::string> transfer_files;
  std::vector<std::string> transfer_labels;
  std::string transfer_title = "Transfer of value-function policies (thesis fig 2.4)";
};

/// `trajlib render --transfer-results FILE... -o PICTURE`: figs 2.4-2.7, no server needed.
Status RenderTransfer(const RenderArgs& a, bool as_json) {
  const std::vector<std::string>& files = a.transfer_files;
  const std::vector<std::string>& labels = a.transfer_labels;
  if (!labels.empty() && labels.size() != files.size()) {
    return Status::InvalidArgument("render: give one --label per --transfer-results file (" +
                                   std::to_string(files.size()) + " files, " +
                                   std::to_string(labels.size()) + " labels)");
  }
  TRAJLIB_RETURN_IF_ERROR(CheckPictureExtension(a.out));
  std::vector<TransferCurve> curves;
  for (size_t i = 0; i < files.size(); ++i) {
    std::ifstream in(files[i]);
    std::stringstream text;
    text << in.rdbuf();
    if (!in) return Status::Io("cannot read '" + files[i] + "'");
    TRAJLIB_ASSIGN_OR_RETURN(const std::vector<TransferCurve> c,
                             TransferCurvesFromJson(text.str(), files[i], files.size() == 1,
                                                    labels.empty() ? "" : labels[i]));
    curves.insert(curves.end(), c.begin(), c.end());
  }
  TRAJLIB_RETURN_IF_ERROR(RenderTransferCurves(curves, a.transfer_title, a.out));
  if (as_json) {
    json j = {{"file", a.out}, {"curves", json::array()}};
    for (const auto& c : curves) {
      json points = json::object();
      for (const auto& [n, v] : c.relative) points[std::to_string(n)] = v;
      j["curves"].push_back({{"label", c.label}, {"relative_computation", points}});
    }
    client::PrintJson(j);
  } else {
    std::printf("wrote %s (%s)\n", a.out.c_str(), Plural(curves.size(), "curve").c_str());
  }
  return Status::Ok();
}

/// The pictures drawn without the server; std::nullopt for a maze library's.
std::optional<Status> RenderLocal(const RenderArgs& a, bool as_json) {
  if (!a.dog.terrain_file.empty()) return RunDogRenderCommand(a.dog, a.out, as_json);
  if (!a.transfer_files.empty()) return RenderTransfer(a, as_json);
  if (a.name.empty()) {
    return Status::InvalidArgument(
        "render: give a maze library NAME, or --terrain-file FILE for a dog picture");
  }
  return std::nullopt;
}

/// The trial of --trace to draw: --start's, else the last.
StatusOr<maze::TrialTrace> ChosenTrial(const RenderArgs& a) {
  TRAJLIB_ASSIGN_OR_RETURN(std::vector<maze::TrialTrace> traces, maze::ReadTraceFile(a.trace_file));
  if (traces.empty()) return Status::InvalidArgument(a.trace_file + " holds no trials");
  if (a.trace_start < 0) return std::move(traces.back());
  // The last trial of that start, should the file hold it more than once (traces appended).
  for (auto t = traces.rbegin(); t != traces.rend(); ++t) {
    if (t->index == a.trace_start) return std::move(*t);
  }
  return Status::NotFound(a.trace_file + " has no start " + std::to_string(a.trace_start));
}

/// One trial of --trace over the library (fig 3.7).
Status RenderTrace(const RenderArgs& a, const maze::Layout& layout,
                   const records::LibraryFile& library, bool as_json) {
  TRAJLIB_ASSIGN_OR_RETURN(const maze::TrialTrace chosen, ChosenTrial(a));
  TRAJLIB_RETURN_IF_ERROR(RenderMazeTrace(layout, library, chosen, a.out));
  if (as_json) {
    client::PrintJson(json{{"name", a.name},
                           {"file", a.out},
                           {"start", chosen.index},
                           {"end", chosen.end},
                           {"steps", chosen.steps.size()}});
  } else {
    std::printf("drew start %d of %s (%s, %s) over %s to %s\n", chosen.index, a.trace_file.c_str(),
                chosen.end.c_str(), Plural(chosen.steps.size(), "step").c_str(), a.name.c_str(),
                a.out.c_str());
  }
  return Status::Ok();
}

/// Why `library` cannot be drawn as a maze library from the server, with the flags that draw
/// it; empty when it can (a maze library with a layout stored, or --maze given).
std::string NotDrawableAsMaze(const records::Library& library, const RenderArgs& a) {
  const std::string named = "library '" + a.name + "'";
  if (library.robot() == records::ROBOT_DOG) {
    // Dog pictures are drawn from files: the terrain and the exported step or behaviour library.
    const char* what = library.kind() == dog::kBehaviourKind ? "behaviour" : "step";
    return named + " is a dog " + what + " library (terrain '" + library.environment_id() +
           "'): draw it from files, `trajlib export " + a.name + " -o " + a.name +
           ".pb` and `trajlib render --terrain-file TERRAIN.pcd --library-file " + a.name +
           ".pb -o " + a.out + "`";
  }
  if (library.robot() != records::ROBOT_MAZE) {
    return named + " is not a maze library; render draws maze libraries by NAME";
  }
  if (a.maze_file.empty() && library.environment().empty()) {
    return named + " has no layout stored; give one with --maze FILE";
  }
  return {};
}

/// A maze library from the server (fig 3.5), or with --trace one trial over it.
Status RenderMaze(client::Client& client, const RenderArgs& a, bool as_json) {
  TRAJLIB_ASSIGN_OR_RETURN(const records::LibraryFile f, client.ExportLibrary(a.name));
  if (const std::string why = NotDrawableAsMaze(f.library(), a); !why.empty()) {
    return Status::FailedPrecondition(why);
  }
  StatusOr<maze::Layout> layout =
      !a.maze_file.empty() ? maze::LoadLayout(a.maze_file)
                           : maze::ParseLayout(f.library().environment(), "the library's layout");
  if (!layout.ok()) return layout.status();
  if (!a.trace_file.empty()) return RenderTrace(a, *layout, f, as_json);
  TRAJLIB_RETURN_IF_ERROR(RenderMazeLibrary(*layout, f, a.out));
  if (as_json) {
    client::PrintJson(
        json{{"name", a.name}, {"file", a.out}, {"trajectories", f.trajectories_size()}});
  } else {
    std::printf("drew %s (%s) to %s\n", a.name.c_str(),
                Plural(f.trajectories_size(), "trajectory", "trajectories").c_str(), a.out.c_str());
  }
  return Status::Ok();
}

/// The options of `render`; the dog and transfer options exclude the maze ones.
void AddRenderOptions(CLI::App* render, RenderArgs* a) {
  auto* name = render->add_option("NAME", a->name, "maze library (needed without --terrain-file)");
  render->add_option("-o,--output", a->out, "picture to write (.png or .svg)")->required();
  auto* maze = render
                   ->add_option("--maze", a->maze_file,
                                "layout file (default: the layout stored with the library)")
                   ->check(CLI::ExistingFile);
  auto* trace =
      render
          ->add_option("--trace", a->trace_file,
                       "draw one trial of `trajlib-maze --trace FILE` over the library (fig 3.7)")
          ->check(CLI::ExistingFile);
  auto* start = render->add_option("--start", a->trace_start,
                                   "with --trace: the start to draw (its index; default the last)");
  auto* dog = AddDogRenderOptions(render, &a->dog);
  dog->excludes(name)->excludes(maze)->excludes(trace)->excludes(start);
  auto* transfer =
      render
          ->add_option("--transfer-results", a->transfer_files,
                       "draw relative computation against training mazes (figs 2.4-2.7) from "
                       "these `exp-dp-transfer --json` documents; one file: each training "
                       "sequence and their mean")
          ->check(CLI::ExistingFile)
          ->excludes(name)
          ->excludes(maze)
          ->excludes(trace)
          ->excludes(start)
          ->excludes(dog);
  render
      ->add_option("--label", a->transfer_labels,
                   "with --transfer-results: one legend label per file (default: its settings)")
      ->needs(transfer);
  render->add_option("--title", a->transfer_title, "with --transfer-results: the title")
      ->needs(transfer);
}

}  // namespace

Command RenderCommand(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  Command c;
  c.app = app.add_subcommand(
      "render",
      "draw a maze library: the board, every trajectory and its actions; or, with "
      "--terrain-file, a dog terrain with a step or behaviour library and a run (PNG or SVG)");
  AddRenderOptions(c.app, args.get());
  c.run_local = [args](bool as_json) { return RenderLocal(*args, as_json); };
  c.run = [args](client::Client& client, bool as_json) {
    return RenderMaze(client, *args, as_json);
  };
  return c;
}

}  // namespace trajlib::cli
