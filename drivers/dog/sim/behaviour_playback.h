// Playing back a demonstrated step (thesis 4.3, appendix B): every joint along a cubic spline
// from where it is to the step's first recorded angles, then the recorded joint angles row by
// row at the recording's 100 Hz while the appendix B body controller corrects the trunk towards
// its recorded pose.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <optional>
#include <vector>

#include "drivers/dog/model.h"
#include "drivers/dog/segmentation.h"
#include "drivers/dog/sim/body_controller.h"
#include "idl/status.h"

namespace trajlib::dog::sim {

struct BehaviourPlaybackParams {
  /// The approach (the spline to the first recorded angles) lasts as long as moving the trunk
  /// from its measured pose to the step's recorded start pose takes at `approach_speed` (m/s,
  /// horizontal and vertical distance) or turning it by the yaw difference at `approach_turn`
  /// (rad/s), whichever is longer, and at least `min_approach_time` (s). Conservative, so that
  /// the feet do not slip (4.3): a third of the step executor's body speed (0.1 m/s) and turn
  /// rate (0.6 rad/s); 2 cm away takes 0.67 s, a step that starts where the last one ended the
  /// minimum 0.3 s.
  double approach_speed = 0.03;
  double approach_turn = 0.2;
  double min_approach_time = 0.3;
  /// The body controller: appendix B by default, at the gain, decay and bound of the step
  /// executor's appendix C one (0.01 per 10 ms, 0.9, 0.03 m). It runs during the approach too
  /// (all four feet down, towards the recorded start pose) and keeps its integrators into the
  /// playback.
  BodyControllerParams body{.form = BodyControllerForm::kAppendixB};
  /// Row i's recorded angles are commanded with row i + lead_rows's (the last row's at the end):
  /// the recording holds measured angles, which lag the servos' targets by about one command
  /// period (kd / kp ≈ 12 ms), so playing them as targets at their own time would lag twice.
  /// The body controller's desired trunk and the stance stay row i's. 0: no lead; >= 0.
  int lead_rows = 1;
  /// With the measured feet given to Create: the step is played relative to where the robot
  /// stands. AlignFeet(step start, measured feet) moves every recorded trunk pose the body
  /// controller tracks (and the approach's end), so the trunk keeps its recorded place over
  /// the stance feet (its static margin) after a slip or an offset start; each flight foot still
  /// lands on its recorded foothold in the world (its integrator decays towards that offset
  /// instead of zero). The default; false: the recorded world poses (exp-demos
  /// --no-playback-align).
  bool align_to_feet = true;
  double press_ramp = 0.1;
};

/// The approach time (s) from `measured_trunk` to `recorded_start` (both trunk to world):
/// max(min_approach_time, distance / approach_speed, |yaw difference| / approach_turn), the yaw
/// difference wrapped into [−π, π]. Pure.
double ApproachTime(const Eigen::Isometry3d& measured_trunk,
                    const Eigen::Isometry3d& recorded_start, const BehaviourPlaybackParams& params);

/// The planar rigid motion (rotation about world z, then a horizontal shift; z unchanged) that
/// best maps the four `recorded` foot centres onto the `measured` ones in the least-squares sense
/// (2-D Kabsch on x, y). Identity when they coincide. Pure.
Eigen::Isometry3d AlignFeet(const Stance& recorded, const Stance& measured);

/// The cubic spline with zero velocity at both ends from `from` (at t = 0) to `to` (at
/// t = duration), per joint: from + (to − from)(3u² − 2u³), u = t / duration clamped into
/// [0, 1]; `to` for duration <= 0. Pure.
Vector12d CubicJoints(const Vector12d& from, const Vector12d& to, double t, double duration);

/// Plays one BehaviourStep. Create takes the step and the state the robot is in; Update then
/// gives the joint targets of each 10 ms command period: first the approach (CubicJoints from
/// `from_joints` to the first row's angles over approach_time()), then row i of the step
/// (i = 1 .. rows − 1, one per period; row 0 is the approach's end). Each target is corrected by
/// the body controller: its desired trunk is the current row's recorded pose (row 0's during the
/// approach); a foot is in stance where the step's debounced contacts (segmentation.h
/// DebouncedContacts with the segmentation's holds, over the step's rows) say it is down, so the
/// recorded flight foot's integrator decays to zero and it lands where it was recorded relative
/// to the trunk. A leg whose corrected foot is out of reach keeps its previous target
/// (ik_failures()); a leg with a zero integrator gets the recorded (or spline) angles exactly.
/// After the last row the last targets are held. Not thread-safe; deterministic.
class BehaviourPlayer {
 public:
  /// `measured_trunk` (trunk to world, e.g. motion capture) sets the approach time;
  /// `from_joints` are where the approach begins (the angles commanded now, or the measured ones).
  /// `integrators` (m, trunk frame, leg order; as integrators() returns them) are the body
  /// controller's state to continue from: the previous step's at its end when it, too, was
  /// played back, so that the correction it had built up (the trunk's sag under load on the
  /// servos) is kept instead of being rebuilt from zero at every step. `from_joints` then
  /// include that correction: the approach splines from the uncorrected angles (inverse
  /// kinematics of each foot moved back by its integrator; `from_joints` for a leg where that
  /// fails, whose integrator then starts at zero), so its first target is `from_joints`.
  /// kInvalidArgument for a step without rows or non-finite inputs; kInvalidArgument for a step
  /// whose rows are not one control period (kRecordingPeriod, to 1 ms) apart.
  static StatusOr<BehaviourPlayer> Create(const BehaviourStep& step,
                                          const Eigen::Isometry3d& measured_trunk,
                                          const Vector12d& from_joints,
                                          const BehaviourPlaybackParams& params = {},
                                          const Vector12d& integrators = Vector12d::Zero(),
                                          const std::optional<Vector12d>& measured_feet = {});

  /// One command period of `dt` s (the recording's period): advances the clock and returns the
  /// 12 joint targets (rad, JointIndex order) from the measured trunk pose and joint angles.
  Vector12d Update(const Eigen::Isometry3d& measured_trunk, const Vector12d& measured_joints,
                   double dt);

  double approach_time() const { return approach_time_; }
  /// approach_time() + (rows − 1) × kRecordingPeriod: when the last row is commanded (s).
  double duration() const;
  /// Seconds since the start, as advanced by Update.
  double time() const { return clock_; }
  bool approaching() const { return clock_ < approach_time_ - 1e-9; }
  /// The row of the last Update (0 during the approach).
  std::size_t row() const { return row_; }
  std::size_t rows() const { return rows_.size(); }
  bool done() const { return clock_ >= duration() - 1e-9; }
  /// Which feet the body controller treats as on the ground at row i (debounced).
  const std::array<bool, kNumLegs>& stance(std::size_t i) const { return stance_[i]; }
  const Vector12d& integrators() const { return integrators_; }
  const Vector12d& joint_targets() const { return command_; }
  int ik_failures() const { return ik_failures_; }

 private:
  BehaviourPlayer() = default;

  BehaviourPlaybackParams params_;
  std::vector<RecordingRow> rows_;
  std::vector<std::array<bool, kNumLegs>> stance_;
  Vector12d from_ = Vector12d::Zero();
  double approach_time_ = 0;
  double clock_ = 0;
  std::size_t row_ = 0;
  Eigen::Isometry3d align_ = Eigen::Isometry3d::Identity();  ///< recorded -> played world poses
  Vector12d command_ = Vector12d::Zero();
  Vector12d desired_ = Vector12d::Zero();  ///< the body-corrected targets, before joint tracking
  Vector12d integrators_ = Vector12d::Zero();
  int ik_failures_ = 0;
};

}  // namespace trajlib::dog::sim
