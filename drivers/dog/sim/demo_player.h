// Executes a demonstration script (demo_script.h) the way an operator's joystick drives the
// LittleDog (thesis 4.3): commanded trunk and foot positions along minimum-jerk profiles, joint
// targets from inverse kinematics at 100 Hz, the appendix C body controller on the stance feet;
// and the loop that runs it in the MuJoCo world and records it (drivers/dog/recording.h).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <functional>
#include <string>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/model.h"
#include "drivers/dog/recording.h"
#include "drivers/dog/sim/demo_script.h"
#include "drivers/dog/sim/dog_world.h"
#include "idl/status.h"

namespace trajlib::dog::sim {

/// The commanded state between commands: trunk pose (trunk to world) and foot centres (12
/// numbers, leg order, world frame, m), and which feet are on the ground (not lifted).
struct DemoPose {
  Eigen::Isometry3d trunk = Eigen::Isometry3d::Identity();
  Vector12d feet = Vector12d::Zero();
  std::array<bool, kNumLegs> down = {true, true, true, true};
};

struct DemoPlayerParams {
  /// Appendix C body controller, as StepParams: each command corrects `body_gain` of the way from
  /// the measured to the commanded trunk through per-stance-foot integrators (bounded by
  /// `integrator_limit` m); a lifted foot's integrator decays by `integrator_decay` per command.
  double body_gain = 0.01;
  double integrator_decay = 0.9;
  double integrator_limit = 0.03;
  /// Static stability: while a foot is lifted the commanded trunk centre must stay at least
  /// `min_support_margin` m inside the support triangle of the other three (checked by Create on
  /// the whole script except along commands marked `dynamic`; false switches the check off
  /// everywhere).
  bool require_static_stability = true;
  double min_support_margin = 0.0;
  /// Spacing (s) of the reachability check of Create along every command.
  double check_period = 0.01;
};

/// A script bound to a start state. Create computes every command's end state and checks the
/// whole script before anything moves; Update then gives the joint targets of each command
/// period. Not thread-safe; deterministic.
class DemoPlayer {
 public:
  /// `trunk` and `feet` are the measured start (all four feet on the ground); `terrain` gives
  /// the terrain-frame foot points, the downs' resting heights and the shifts' trunk heights (it
  /// is not kept). Errors, each naming the command as "commands[i] (kind LEG)": kFailedPrecondition
  /// for a lift of a lifted foot or with another foot lifted, a foot or down command for a foot on
  /// the ground, a shift onto a lifted foot; a foot position out of the leg's reach or beyond a
  /// joint limit anywhere along a command (naming the leg, the point in the world, how far into
  /// the command, and the inverse kinematics' reason); a trunk outside the support triangle while
  /// a foot is lifted (with require_static_stability, outside dynamic commands); kInvalidArgument
  /// for non-finite inputs or a terrain point off the terrain.
  static StatusOr<DemoPlayer> Create(const DemoScript& script, const Heightmap& terrain,
                                     const Eigen::Isometry3d& trunk, const Vector12d& feet,
                                     const DemoPlayerParams& params = {});

  /// The commanded state at the start and after command i (0 <= i < commands()).
  const DemoPose& start() const { return poses_.front(); }
  const DemoPose& after(int i) const { return poses_[static_cast<size_t>(i) + 1]; }
  int commands() const { return static_cast<int>(script_.commands.size()); }
  const DemoScript& script() const { return script_; }
  /// Start time of command i since the start (s); duration() is the whole script's.
  double command_start(int i) const { return starts_[static_cast<size_t>(i)]; }
  double duration() const { return starts_.back(); }
  /// The commanded state `t` s after the start (clamped to [0, duration()]): between the states
  /// before and after the command running at t, at the minimum-jerk fraction of its duration;
  /// `down` is true only for feet that stay on the ground throughout that command.
  DemoPose At(double t) const;
  /// The index of the command running at `t` (commands() at or after the end).
  int CommandAt(double t) const;

  /// One command period of `dt` s: advances the clock, and returns the 12 joint targets (rad,
  /// JointIndex order) that put the commanded feet where At(time()) wants them in the commanded
  /// trunk frame, corrected by the body controller from the measured trunk pose and joint angles.
  /// A leg whose target is out of reach (the integrators can push it there) keeps its previous
  /// target and counts in ik_failures(). After the last command the final state is held.
  Vector12d Update(const Eigen::Isometry3d& measured_trunk, const Vector12d& measured_joints,
                   double dt);
  /// Seconds since the start, as advanced by Update.
  double time() const { return clock_; }
  /// The command of the last Update (commands() when done).
  int command_index() const { return index_; }
  bool done() const { return index_ >= commands(); }
  /// The commanded state of the last Update.
  const DemoPose& desired() const { return desired_; }
  const Vector12d& joint_targets() const { return command_; }
  int ik_failures() const { return ik_failures_; }

 private:
  DemoPlayer() = default;

  DemoScript script_;
  DemoPlayerParams params_;
  std::vector<DemoPose> poses_;  // start, then after each command
  std::vector<double> starts_;   // start time of each command, then the total
  double clock_ = 0;
  int index_ = 0;
  DemoPose desired_;
  Vector12d command_ = HomeJointAngles();
  Vector12d integrators_ = Vector12d::Zero();
  int ik_failures_ = 0;
};

/// "commands[i] (kind LEG)" or "commands[i] (kind)": how reports name a command.
std::string DescribeCommand(const DemoScript& script, int i);

struct DemoRunOptions {
  DemoPlayerParams player;
  double settle_time = 0.2;  ///< s standing before the first command (not recorded)
  /// Called with every row as it is recorded (progress, live plots); may be empty.
  std::function<void(const RecordingRow&)> on_row;
};

/// What a run did.
struct DemoRunResult {
  bool completed = false;  ///< every command executed without a fall
  bool fell = false;
  double fall_time_s = 0;  ///< s since the start, when fell
  int fall_command = -1;   ///< the command running when the dog fell
  /// One line: "completed ..." or "fell at t = 12.34 s during commands[57] (lift HR)".
  std::string report;
  /// One row per command period from the start (t = 0) to the end or the fall: the trunk as motion
  /// capture reports it, the measured joint angles, and the stance configuration (4.3) from the
  /// world's contacts: a foot is off the ground from the first period without contact after the
  /// joystick begins to lift it (before its down command) until the first period with contact
  /// once its down command has begun. A foot the joystick holds on the ground counts as on it: a
  /// stance foot that a shift unloads loses the world's contact (0.1 N) for a few periods without
  /// stepping, and a landing ball foot bounces; neither is a step.
  Recording recording;
  int steps = 0;       ///< down commands executed
  int touchdowns = 0;  ///< feet off the ground (as recorded) that came down again
  double duration_s = 0;
  /// Distance (m) from each landed foot centre (the simulator's) to its resting position (the
  /// commanded one without the down's press) at the end of its down command; largest and median.
  double max_foot_error_m = 0;
  double median_foot_error_m = 0;
  int ik_failures = 0;
  double cpu_s = 0;  ///< processor time of the run
};

/// Settles `world` (which should just have been Reset) for settle_time, binds `script` to the
/// measured state (DemoPlayer::Create: its errors are returned before anything moves), then
/// runs it to the end or the fall, recording every command period. A fall is a result, not an
/// error: `fell` and `report` say when and in which command.
StatusOr<DemoRunResult> RunDemo(DogWorld& world, const DemoScript& script,
                                const DemoRunOptions& options = {});

}  // namespace trajlib::dog::sim
