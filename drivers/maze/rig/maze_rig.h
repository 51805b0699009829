// The marble-maze hardware stand-in (thesis 1.2.1, 3.3.2): a MuJoCo board tilted by two
// speed-limited servos, a rolling marble, and a 30 Hz camera with noise and latency.
#pragma once

#include <Eigen/Core>
#include <memory>

#include "drivers/maze/layout.h"
#include "drivers/maze/rig/camera.h"
#include "drivers/maze/rig/rig_model.h"
#include "drivers/maze/rig/tilt.h"
#include "drivers/maze/simulator.h"
#include "idl/status.h"

namespace trajlib::maze::rig {

/// Everything that makes the stand-in differ from the simulator. Defaults are the thesis's
/// rig where it describes it and documented choices where it does not.
struct RigOptions {
  RigPhysics physics;
  CameraOptions camera;
  /// How the planned force becomes a tilt. kSlidingBlock (default) is the thesis's conversion
  /// "using the known weight of the ball": every planned acceleration then arrives at 5/7 of its
  /// size on the rolling marble. kRollingBall inverts (5/7) m g sin(theta) and reproduces the
  /// plan's accelerations, but does worse with a library grown on the simulator: with a frame
  /// of latency and the servos' lag the gentler marble strays less from the plan than the exact
  /// one (measured on brio-8-holes; see tests/experiments/RESULTS.md).
  TiltConversion conversion = TiltConversion::kSlidingBlock;
  /// The ball's mass as the conversion knows it (kg): its known weight / g.
  double known_mass = 0.0084;
  /// Largest tilt per axis, rad (10 deg; the planner's 7 mN per axis needs 4.9 deg, 6.8 deg with
  /// kRollingBall).
  double max_tilt = 0.1745;
  /// Largest tilt speed of each axis, rad/s: a hobby servo's 60 deg per 0.15 s turning the
  /// board's knob through a 4:1 reduction, 100 deg/s at the board.
  double servo_speed = 1.75;
  /// Largest tilt acceleration of each axis, rad/s^2: the servo's torque on the board's
  /// inertia. 40 rad/s^2 keeps the marble on the board everywhere (a corner, 0.18 m from the
  /// axes, then accelerates vertically at 0.73 g); a board swung faster throws it, which the
  /// rig must not do. A step of one planner resolution (3.5 mN, 3.4 deg) takes 2.3 frames, the
  /// full swing between the extreme actions (13.6 deg) about 5.
  double servo_acceleration = 40;
  /// Report the camera's position extrapolated by velocity * latency (a constant-velocity
  /// estimate of where the marble is now) instead of where it was seen. Off by default: the
  /// thesis's rig reported the camera's positions unfiltered.
  bool compensate_latency = false;
};

/// kInvalidArgument naming the field for options out of range (see the fields).
Status ValidateRigOptions(const RigOptions& options);

/// The stand-in for the physical marble maze: MuJoCo integrates the board, its servos and the
/// rolling marble at RigPhysics::steps_per_frame steps per camera frame; the state it reports
/// is the camera's, the position seen latency earlier plus noise, the velocity the difference
/// of the last two frames. Holes and the goal are positions only: the marble is taken when its
/// centre (in the board's frame, measured every physics step) enters a hole's circle or the
/// goal zone. Units SI, board coordinates as the Layout's (origin at the lower-left inner
/// corner). Not thread-safe; one client loop drives one rig. Owns its MuJoCo model and data.
class MazeRig final : public MazeDriver {
 public:
  /// kInvalidArgument for invalid options or a layout the model cannot be built from;
  /// kInternal when MuJoCo rejects the model (its message included).
  static StatusOr<std::unique_ptr<MazeRig>> Create(const Layout& layout, const RigOptions& options);
  MazeRig(const MazeRig&) = delete;
  MazeRig& operator=(const MazeRig&) = delete;
  ~MazeRig() override;

  /// Levels the board, sets the servos to level, and puts the marble at state.position with
  /// state.velocity rolling without slip (normally zero: at rest); the camera starts afresh
  /// there. Returns the camera's first frame.
  MazeState Reset(const MazeState& state) override;
  /// Converts `force` (N, as planned on the simulator) to tilt targets, lets the servos move
  /// toward them (time-optimally within servo_speed and servo_acceleration) for one camera
  /// period, and returns the frame taken at its end.
  /// On a hole or goal the step ends at the physics step where it happened, with the marble's
  /// true state there (the camera is not asked); after that, until Reset, every Step returns
  /// the same event without simulating: the marble is gone.
  StepResult Step(const Eigen::Vector2d& force) override;
  /// The camera period, s.
  double period() const override;

  /// The marble's true state in board coordinates now (no noise, no latency).
  MazeState true_state() const;
  /// The board's tilt now (the joint angles) and the servos' current targets (the converted
  /// action).
  Tilt tilt() const;
  Tilt tilt_target() const;
  /// Simulated time since Reset, s.
  double time() const;
  const RigOptions& options() const;
  const Layout& layout() const;

 private:
  struct Impl;
  explicit MazeRig(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace trajlib::maze::rig
