// The MuJoCo LittleDog world: servos at 500 Hz, commands at 100 Hz, motion capture, contacts
// and seeded disturbances (thesis 1.2.2).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/model.h"
#include "drivers/dog/sim/mjcf_model.h"
#include "idl/status.h"

namespace trajlib::dog::sim {

/// Seeded disturbances; each switch is off by default. Rates are per second of simulated time.
struct Disturbances {
  /// Foot slip: events arrive as a Poisson process of `slip_rate` per second; each picks a
  /// random foot that is in contact and, for `slip_duration` s, either (with probability
  /// `slip_push_probability`) pushes it sideways with `slip_push_force` N in a random horizontal
  /// direction, or scales its friction coefficient by a factor drawn in [slip_friction_min,
  /// slip_friction_max].
  bool foot_slip = false;
  double slip_rate = 0.5;
  double slip_duration = 0.2;
  double slip_push_probability = 0.5;
  double slip_push_force = 3.0;
  double slip_friction_min = 0.1;
  double slip_friction_max = 0.4;
  /// Servo noise: Gaussian noise of `servo_noise_stddev` rad added to every desired joint
  /// angle at every command (100 Hz).
  bool servo_noise = false;
  double servo_noise_stddev = 0.005;
  /// Motion-capture noise: Gaussian noise on the reported trunk position (m, per axis) and
  /// orientation (rad, a random small rotation per axis). Vicon's is about a millimetre.
  bool mocap_noise = false;
  double mocap_position_stddev = 0.0005;
  double mocap_angle_stddev = 0.002;
};

struct WorldOptions {
  MjcfOptions model;
  Disturbances disturbances;
  std::uint64_t seed = 1;             ///< seeds every random draw of the world
  int physics_steps_per_command = 5;  ///< 5 × 2 ms = the 10 ms command period (100 Hz)
};

/// Trunk pose and velocity in the world frame. `pose` maps trunk-frame points into the world.
struct TrunkState {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Vector3d linear_velocity = Eigen::Vector3d::Zero();   ///< m/s, world frame
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  ///< rad/s, world frame
};

/// One simulated LittleDog on one terrain. It owns its MuJoCo model and data; no MuJoCo type
/// appears here. Not thread-safe: one thread drives a world; different worlds are independent.
/// Deterministic: the same terrain, options and command sequence give the same run.
///
/// The control interface is the robot's: SetDesiredJoints() (12 angles, JointIndex order,
/// clamped into the joint limits) then Step(), which holds them for one command period (10 ms =
/// 5 physics steps, the servos acting every 2 ms). Sensing: joint angles (exact, like the
/// encoders), the trunk as the motion-capture system reports it (sampled at 100 Hz, velocities by
/// differencing consecutive samples, optional noise), foot contact flags and foot positions.
class DogWorld {
 public:
  DogWorld(const DogWorld&) = delete;
  DogWorld& operator=(const DogWorld&) = delete;
  DogWorld(DogWorld&&) noexcept;
  DogWorld& operator=(DogWorld&&) noexcept;
  ~DogWorld();

  /// Builds the world for `terrain` and resets it to the home pose over the terrain's centre,
  /// heading +x. Errors: kInvalidArgument for a bad terrain or options (see BuildMjcf),
  /// kInternal when MuJoCo rejects the model (its message included).
  static StatusOr<DogWorld> Create(const Heightmap& terrain, const WorldOptions& options = {});

  /// Puts the dog in the home pose, at rest, trunk at (x, y) with heading `yaw` (rad, about z),
  /// its height kHomeTrunkHeight above the terrain: the trunk is raised until the highest foot
  /// touches (the others may hang a little over uneven ground and land in the first steps).
  /// Desired angles become the home angles; time, disturbances and the random stream restart.
  void Reset(double x, double y, double yaw = 0.0);

  /// Desired joint angles for the following Step()s, clamped into the joint limits.
  /// Non-finite entries keep the previous desired angle of that joint.
  void SetDesiredJoints(const Vector12d& q);
  const Vector12d& desired_joints() const;

  /// Advances one command period (10 ms by default).
  void Step();
  /// Simulated time since Reset (s); command period (s).
  double time() const;
  double command_period() const;

  /// The trunk as the motion-capture system reports it (with noise when switched on).
  const TrunkState& Trunk() const;
  /// The true trunk state (tests, scoring).
  TrunkState TrueTrunk() const;
  /// Measured joint angles (rad, JointIndex order) and rates (rad/s).
  Vector12d JointAngles() const;
  Vector12d JointVelocities() const;
  /// Per leg: true when the foot touches the terrain with a normal force above 0.1 N.
  std::array<bool, kNumLegs> FootContacts() const;
  /// Foot-centre positions in the world frame (12 numbers, leg order), from the simulator.
  Vector12d FootPositions() const;
  /// True once the trunk box touched the terrain or the floor, or the trunk
  /// tilted more than 60 degrees from upright; stays true until Reset.
  bool fallen() const;
  /// Number of slip events started since Reset.
  int slip_events() const;

  const Heightmap& terrain() const;
  const WorldOptions& options() const;
  /// The MJCF text the world was built from (for debugging and viewers).
  const std::string& mjcf() const;

 private:
  struct Impl;
  explicit DogWorld(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace trajlib::dog::sim
