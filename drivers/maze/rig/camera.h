// The rig's overhead camera: 30 Hz frames of the ball's position with noise and latency, and
// velocity from frame differences (thesis 1.2.1).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <random>

#include "drivers/maze/simulator.h"
#include "idl/status.h"

namespace trajlib::maze::rig {

/// What the camera is like. Defaults are the thesis's rig where it says (30 fps, velocity from
/// the last two frames, no filtering) and documented choices where it does not.
struct CameraOptions {
  double period = 1.0 / 30.0;  ///< s between frames (30 fps Firewire camera)
  /// s from the moment a frame shows to the moment its position is reported (exposure,
  /// transfer, colour segmentation): one frame.
  double latency = 0.033;
  /// Standard deviation of the position error per axis, m. VGA over the 0.276 m board is
  /// 0.43 mm per pixel; the centroid of a red blob of ~30 pixels across is good to about half a
  /// pixel: 0.25 mm. The velocity's noise is then sqrt(2) * 0.25 mm * 30 Hz = 11 mm/s,
  /// "quite small compared to the observed velocities" (1.2.1).
  double noise = 0.00025;
  uint64_t seed = 1;  ///< of the position noise
};

/// kInvalidArgument naming the field when a value is not finite, period is not positive, or
/// latency or noise is negative.
Status ValidateCameraOptions(const CameraOptions& options);

/// Turns the ball's true path, recorded at the physics rate, into camera frames. Plain data,
/// no MuJoCo; not thread-safe. Times are s and must not decrease between calls.
class Camera {
 public:
  /// The camera; ValidateCameraOptions's error when it fails.
  static StatusOr<Camera> Create(const CameraOptions& options);
  Camera(const Camera&) = default;
  Camera& operator=(const Camera&) = default;

  /// Forgets the past: the ball has been at `position` (m) since long before `time`. Returns
  /// the frame taken at `time` (its velocity the difference from a frame one period earlier,
  /// both noisy, so not exactly zero).
  MazeState Reset(double time, const Eigen::Vector2d& position);
  /// The ball was at `position` at `time`.
  void Record(double time, const Eigen::Vector2d& position);
  /// The frame reported at `time`: the position recorded at time - latency (interpolated
  /// linearly between records) plus noise; velocity the difference from the previous frame
  /// divided by the period.
  MazeState Frame(double time);

  const CameraOptions& options() const { return options_; }

 private:
  // Checks nothing: Create does.
  explicit Camera(const CameraOptions& options);

  struct Sample {
    double time;
    Eigen::Vector2d position;
  };
  Eigen::Vector2d TrueAt(double time) const;
  Eigen::Vector2d Noisy(const Eigen::Vector2d& p);

  CameraOptions options_;
  std::mt19937_64 rng_;
  std::deque<Sample> history_;
  Eigen::Vector2d last_frame_ = Eigen::Vector2d::Zero();
};

}  // namespace trajlib::maze::rig
