// `trajlib render --terrain-file`: a LittleDog picture from files (terrain, step or behaviour
// library, run trace), without a server.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "idl/status.h"

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace trajlib::cli {

/// The dog options of `trajlib render`.
struct DogRenderArgs {
  std::string terrain_file;           ///< PCD or PLY terrain, imported with dog::ImportPointCloud
  std::string library_file;           ///< optional: a records.LibraryFile (step, behaviour)
  std::string run_file;               ///< optional: a dog::DogRunTrace JSON file
  std::string goal;                   ///< optional: "x,y" (m); default the run's goal
  std::optional<double> goal_radius;  ///< m; default the run's, else 0.05
};

/// What a picture showed, for printing.
struct DogRenderResult {
  std::string summary;            ///< one line: what was drawn, to which file
  int nx = 0, ny = 0;             ///< terrain nodes
  int plans = 0;                  ///< library trajectories of planner steps (0 without one)
  int demonstrations = 0;         ///< library trajectories of demonstrated steps
  size_t demonstrated_steps = 0;  ///< their steps
  size_t run_steps = 0;           ///< steps of the run (0 without a run)
};

/// Adds --terrain-file, --library-file, --run, --goal and --goal-radius to `render`, filling
/// `args`; the last four need --terrain-file. Returns the --terrain-file option so that the
/// caller can make it exclude the maze options.
CLI::Option* AddDogRenderOptions(CLI::App* render, DogRenderArgs* args);

/// Reads the files and draws RenderDogPicture to `output` (title: the terrain file's stem).
/// The goal is --goal, else the run's goal; none without either. Errors: those of
/// dog::ImportPointCloud, ReadLibraryFile, dog::ReadDogRunTrace and RenderDogPicture, each
/// naming its file; kInvalidArgument for a --goal that is not two finite numbers "x,y".
StatusOr<DogRenderResult> RunDogRender(const DogRenderArgs& args, const std::string& output);

/// RunDogRender, printing the summary line (or one JSON document with `as_json`) on stdout.
/// Returns its error, printing nothing.
Status RunDogRenderCommand(const DogRenderArgs& args, const std::string& output, bool as_json);

}  // namespace trajlib::cli
