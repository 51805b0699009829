// `trajlib-dog demo`: a demonstration script (drivers/dog/sim/demo_script.h) driven through the
// MuJoCo LittleDog world by the scripted joystick, recorded at 100 Hz; no server needed.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace trajlib::dog {

struct DemoCommandArgs {
  std::string script_file;   ///< the JSON script
  std::string terrain_file;  ///< point cloud (.pcd/.ply); or
  std::string terrain_kind;  ///< a generated course (TerrainKindName); or, neither, the script's
  int boards = 2;
  std::optional<uint64_t> terrain_seed;
  double runout = 0.3;        ///< m of flat ground after a generated course
  uint64_t seed = 1;          ///< the world's disturbances
  std::vector<double> start;  ///< x, y[, yaw]; default: the script's, else the course start
  bool ideal = false;
  bool dynamic = false;  ///< no static-stability check (DemoPlayerParams::require_static_stability)
  bool slip = false;
  std::string output;  ///< the recording, CSV
  bool keep_failed = false;
  bool json = false;
};

/// Adds the `demo` subcommand to `app`, filling `args`.
CLI::App* AddDemoCommand(CLI::App& app, DemoCommandArgs* args);

/// Runs it. Exit status 0 when every command ran without a fall and the recording was written;
/// 1 with one line on stderr otherwise: a script, terrain or output that cannot be used, a script
/// the player refuses before anything moves (an unreachable foot position, naming the command),
/// or a fall (naming the time and the command; the summary is printed, the recording written only
/// with --keep-failed). With --json every failure is the error document {"error": {"code",
/// "message"}} alone on stdout (clients/common/json_output.h); a fall's summary is text only.
int RunDemoCommand(const DemoCommandArgs& args);

}  // namespace trajlib::dog
