// A demonstration script: what an operator's joystick does to the LittleDog (thesis 4.3, "a
// joystick together with inverse kinematics"), as a list of timed commands. This file parses and
// writes the JSON form; demo_player.h executes a script.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/dog/model.h"
#include "idl/status.h"

namespace trajlib::dog::sim {

// The JSON form (every length in m, angle in rad, duration in s; unknown fields are refused):
//
//   {"name": "rocks-s1", "note": "...",                                   (optional)
//    "terrain": {"kind": "modular-rocks", "boards": 2, "seed": 1,         (optional: the course
//                "runout": 0.3, "resolution": 0.005},                      it was made for)
//    "start": {"x": 0.15, "y": 0, "yaw": 0},                              (optional)
//    "commands": [
//      {"cmd": "body", "dx": 0.01, "dy": 0, "dz": 0, "droll": 0, "dpitch": 0, "dyaw": 0.1,
//       "duration": 0.5},
//      {"cmd": "shift", "away": "FL" | "legs": ["FR", "HL", "HR"], "margin": 0.03,
//       "height": 0.1456, "orient": true, "duration": 1},
//      {"cmd": "lift", "leg": "FL", "height": 0.04, "duration": 0.3},
//      {"cmd": "foot", "leg": "FL", "frame": "terrain" | "body", "x": 0.3, "y": 0.07, "z": 0.04,
//       "dx": 0, "dy": 0, "dz": 0, "duration": 0.5},                      (dx, dy, dz optional)
//      {"cmd": "down", "leg": "FL", "z": -0.003, "duration": 0.4},
//      {"cmd": "wait", "duration": 0.2}]}
//
// Every command may also carry "dynamic": true (default false). The meaning of each command and
// field is DemoCommand's.

/// m, how far a down command presses a foot centre below its resting position unless told.
/// Without it a landed foot carries almost no load until the next shift and its contact flickers.
inline constexpr double kDownPress = 0.003;

enum class DemoCommandKind { kBody, kShift, kLift, kFoot, kDown, kWait };
/// "body", "shift", "lift", "foot", "down", "wait".
std::string_view DemoCommandName(DemoCommandKind kind);

/// Where a foot command's point is given.
enum class FootFrame {
  kBody,     ///< the trunk frame (model.h) of the commanded trunk: x, y, z of the foot centre
  kTerrain,  ///< world x, y; z is the height above the foot resting on the terrain there
};

/// One joystick command. Each takes `duration` s (> 0) and moves the commanded trunk and feet
/// from where the previous command left them to where this one puts them, along a minimum-jerk
/// profile (at rest at both ends).
struct DemoCommand {
  DemoCommandKind kind = DemoCommandKind::kWait;
  double duration = 0;  ///< s, > 0
  /// Along this command the commanded trunk may leave the support triangle of the feet on the
  /// ground (falling forward onto a leg): the player's static-stability check skips it. Every
  /// other check still applies.
  bool dynamic = false;

  /// kBody: the trunk moves by `translation` (dx, dy along the trunk's heading and to its left in
  /// the horizontal plane, dz up) and turns by `rotation` (droll, dpitch, dyaw added to its
  /// roll-pitch-yaw angles). The feet stay where they are.
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Vector3d rotation = Eigen::Vector3d::Zero();

  /// kShift: the trunk moves horizontally over the support polygon of the feet in `support`
  /// (three feet: the point where the way from the trunk to the triangle's centroid lies
  /// `margin` inside it, or its incentre when it is too small; four: the centroid of the feet).
  /// With `height`, the trunk's z becomes `height` above the terrain under it (the step
  /// executor's BodyHeight rule); with `orient`, its orientation becomes the one the feet give
  /// (BodyOrientation, appendix A.2). Every foot in `support` must be on the ground.
  std::array<bool, kNumLegs> support{};
  double margin = 0.03;                ///< m
  std::optional<double> shift_height;  ///< m, trunk above the terrain
  bool orient = false;

  /// kLift, kFoot, kDown: the leg.
  Leg leg = kFL;
  /// kLift: the foot rises `lift_height` m (> 0) straight up. The leg must be on the ground,
  /// and no other foot lifted.
  double lift_height = 0.04;
  /// kFoot: the lifted foot moves along a straight line to `point` in `frame` while the trunk
  /// moves by `translation` as in kBody (zero unless told: a lunge, the trunk following the
  /// reaching foot; a body-frame point is in the trunk frame at the command's end).
  /// kDown: the lifted foot moves straight down onto the terrain under it, its centre `point.z()`
  /// above the resting position (JSON default −kDownPress: pressed into the ground, which stops
  /// it there, so that the leg takes its share of the weight); the leg is on the ground afterwards.
  FootFrame frame = FootFrame::kTerrain;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

/// The terrain a script was made for: a generated course (GenerateTerrain with `runout` m of
/// flat ground appended), reproducible from its seed.
struct DemoTerrain {
  std::string kind = "modular-rocks";  ///< a TerrainKindName
  int boards = 2;
  uint64_t seed = 1;
  double runout = 0.3;        ///< m
  double resolution = 0.005;  ///< m
};

/// Where the trunk starts: DogWorld::Reset(x, y, yaw).
struct DemoStart {
  double x = 0, y = 0, yaw = 0;
};

struct DemoScript {
  std::string name;
  std::string note;
  std::optional<DemoTerrain> terrain;
  std::optional<DemoStart> start;
  std::vector<DemoCommand> commands;
};

/// Parses the JSON form. kInvalidArgument naming the place and the field on any error: bad JSON
/// (with the parser's byte offset), a missing or unknown field, a wrong type, a non-finite number,
/// an unknown command or leg, a duration that is not > 0, a lift height that is not > 0, a
/// support set of fewer than three legs, e.g. "commands[3].leg: unknown leg 'FX' (FL, FR, HL,
/// HR)". The order of lifts and downs is checked by the player (DemoPlayer::Create).
StatusOr<DemoScript> ParseDemoScript(std::string_view json_text);
/// Reads and parses `path`; errors are ParseDemoScript's prefixed with the path, kNotFound when
/// the file cannot be read.
StatusOr<DemoScript> LoadDemoScript(const std::string& path);
/// The JSON form of `script` (ParseDemoScript reads it back to an equal script), indented.
std::string DemoScriptToJson(const DemoScript& script);

/// The leg named "FL", "FR", "HL" or "HR"; kInvalidArgument "unknown leg '..' (FL, FR, HL, HR)".
StatusOr<Leg> ParseLegName(std::string_view name);

}  // namespace trajlib::dog::sim
