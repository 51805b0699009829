// `trajlib-dog walk`: a footstep sequence executed on a terrain in the MuJoCo LittleDog world
// (appendix A step execution); no server needed.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include "drivers/dog/sim/mjcf_model.h"

namespace trajlib::dog {

struct WalkCommandArgs {
  std::string terrain;     ///< point cloud (.pcd/.ply), or "flat"
  std::string steps_file;  ///< JSON footsteps; or, empty, the crawl over `distance`
  double distance = 0;     ///< m along +x
  uint64_t seed = 1;
  /// Spacing of MuJoCo's heightfield (m; 0: the terrain's own), sim::MjcfOptions.
  double physics_resolution = sim::MjcfOptions{}.hfield_resolution;
  bool slip = false;
  bool ideal = false;
  bool bumpers = false;
  std::vector<double> start;  ///< x, y; default: 0.15 m into the terrain, middle of y
  double time_limit_s = 120;
  std::string record_file;  ///< CSV time series (empty: none)
  bool json = false;
};

/// Adds the `walk` subcommand to `app`, filling `args`.
CLI::App* AddWalkCommand(CLI::App& app, WalkCommandArgs* args);

/// Runs it: exit status 0 when the walk ran (whether or not it arrived: see "reached"), 1 with
/// one line "trajlib-dog: CODE: message" on stderr on an error (kInvalidArgument for neither
/// --steps nor --distance; a terrain or steps file that cannot be read; kIo for a record file
/// that cannot be written). With --json stdout holds one document: the result (seed as a
/// string), or {"error": {"code", "message"}}.
int RunWalkCommand(const WalkCommandArgs& args);

}  // namespace trajlib::dog
