// `trajlib-dog run`: the LittleDog crossing a stored terrain through the server (thesis 3.4).
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include "drivers/dog/sim/mjcf_model.h"

namespace trajlib::dog {

struct RunCommandArgs {
  uint32_t domain = 0;
  std::string config;    ///< Cyclone XML; default $CYCLONEDDS_URI
  std::string security;  ///< security folder (empty: DDS Security off)
  std::string terrain;
  std::string terrain_file;
  std::vector<double> start;  ///< x, y, yaw; default: 0.15 m into the terrain, middle of y
  std::vector<double> goal;   ///< x, y
  double goal_radius = 0.05;
  std::string mode = "library";
  std::string library;
  uint64_t seed = 1;
  bool slip = false;
  double slip_rate = 0.5;  ///< with slip: foot slips per second
  /// Spacing of MuJoCo's heightfield (m; 0: the terrain's own), sim::MjcfOptions.
  double physics_resolution = sim::MjcfOptions{}.hfield_resolution;
  bool ideal = false;
  bool no_bumpers = false;
  double plan_time_s = 0;
  double max_slope = 0;
  double time_limit_s = 300;
  double timeout_s = 5;  ///< wait this long for the server, and for each call beyond its work
  int max_backups = 2;
  std::string trace_file;
  bool json = false;
};

/// Adds the `run` subcommand to `app`, filling `args`.
CLI::App* AddRunCommand(CLI::App& app, RunCommandArgs* args);

/// Runs it: exit status 0 when the run ran (see "reached"), 1 with one line "trajlib-dog: CODE:
/// message" on stderr on an error (no server, unknown terrain, a terrain file that differs from
/// the stored terrain, a start the planner rejects). With --json stdout holds one document: the
/// result (seed as a string), or {"error": {"code", "message"}}.
int RunRunCommand(const RunCommandArgs& args);

}  // namespace trajlib::dog
