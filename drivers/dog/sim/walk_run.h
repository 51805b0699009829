// Runs a footstep sequence in the MuJoCo world with the step executor: the loop behind
// `trajlib-dog walk` and the walk tests.
#pragma once

#include <array>
#include <functional>
#include <vector>

#include "drivers/dog/model.h"
#include "drivers/dog/sim/dog_world.h"
#include "drivers/dog/sim/step_execution.h"

namespace trajlib::dog::sim {

/// One sample of a run, every command period: the demonstration time series.
struct WalkSample {
  double time = 0;                                           ///< s since the walk started
  Eigen::Vector3d trunk_position = Eigen::Vector3d::Zero();  ///< world, true (not mocap)
  Eigen::Quaterniond trunk_orientation = Eigen::Quaterniond::Identity();
  Vector12d joints = Vector12d::Zero();  ///< measured angles, JointIndex order
  std::array<bool, kNumLegs> stance{};   ///< foot in contact, leg order
};

struct WalkOptions {
  StepParams step;
  double settle_time = 0.2;  ///< s standing before the first step
  double time_limit = 120;   ///< s of simulated time after which the walk is abandoned
  /// Appendix E virtual bumpers against the world's terrain (costs a mesh build and 14 distance
  /// queries per command).
  bool bumpers = false;
  /// Called with every sample when set (recording).
  std::function<void(const WalkSample&)> on_sample;
};

struct WalkResult {
  bool reached = false;  ///< every step executed and not fallen
  bool fell = false;
  double time_s = 0;  ///< simulated time of the walk (settling excluded)
  int steps = 0;      ///< steps completed
  /// Largest distance between a landed foot centre and its target, measured when its step ends.
  double max_foot_error_m = 0;
  double median_foot_error_m = 0;
  /// Per completed step, in step order: the distance (m) between the landed foot centre and its
  /// target when the step ended (the numbers behind the max and the median).
  std::vector<double> foot_errors_m;
  int ik_failures = 0;
  /// Processor time of the run: settling, the bumpers' terrain mesh (built once per run) and
  /// every step of the simulation and the executor.
  double cpu_s = 0;
  /// Of cpu_s, the one-time part: building the virtual bumpers' terrain mesh. cpu_s − setup_cpu_s
  /// is the simulation's own speed (the stepping loop).
  double setup_cpu_s = 0;
};

/// Simulated seconds per processor second; 0 when no processor time was measured.
inline double RealtimeFactor(double sim_s, double cpu_s) { return cpu_s > 0 ? sim_s / cpu_s : 0.0; }

/// Settles `world` (which should just have been Reset), then executes `steps` until they are
/// done, the dog falls, or the time limit passes. `world` is advanced, not reset.
WalkResult RunWalk(DogWorld& world, const std::vector<Footstep>& steps,
                   const WalkOptions& options = {});

}  // namespace trajlib::dog::sim
