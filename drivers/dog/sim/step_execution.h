// Appendix A step execution with the appendix C body controller: footsteps in, desired joint
// angles at 100 Hz out.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <limits>
#include <memory>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/model.h"
#include "drivers/dog/sim/step_geometry.h"
#include "drivers/dog/sim/virtual_bumpers.h"
#include "idl/status.h"

namespace trajlib::dog::sim {

/// One footstep: `leg` moves its foot centre to `target` (world frame, m).
struct Footstep {
  Leg leg = kFL;
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  /// Fraction (0, 1] of the maximum body and foot speeds this step runs at; its phases take
  /// 1 / speed as long (thesis 3.4.2 slows down a step that was chosen again).
  double speed = 1.0;
};

/// The foot-centre target for a foot resting on the terrain at (x, y): one foot radius above it.
Eigen::Vector3d FootholdOn(const Heightmap& terrain, double x, double y);

/// Parameters of the step execution. Speeds are the maxima from which phase durations follow.
struct StepParams {
  BodyTargetWeights weights;
  double margin = 0.02;  ///< m, how far inside the support triangle B1' and B2' lie
  double nominal_height = kHomeTrunkHeight;  ///< trunk above the terrain under it, m
  double clearance = 0.025;                  ///< m, flight foot above the terrain's convex hull
  double max_body_speed = 0.1;               ///< m/s
  double max_body_rotation = 0.6;            ///< rad/s
  double max_foot_speed = 0.5;    ///< m/s (mean speed along the flight path is 2/3 of it)
  double min_stance_time = 0.1;   ///< s
  double min_flight_time = 0.25;  ///< s
  /// The flight foot lifts only once the MEASURED trunk centre is `lift_margin` (m) inside the
  /// support triangle (servo lag leaves the body behind its desired path); the stance phase is
  /// held for at most `max_stance_wait` s beyond its planned end waiting for that.
  double lift_margin = 0.012;
  double max_stance_wait = 1.0;
  /// Slowing the flight (A.2): while the measured flight foot is more than `low_tolerance` (m)
  /// below its desired height, or, once descending, more than `target_tolerance` (m) away
  /// horizontally from its target, the step clock runs at `slow_rate` (a fraction of real
  /// time); at most `max_slowdown` s of slowed time per step.
  double low_tolerance = 0.01;
  double target_tolerance = 0.01;
  double slow_rate = 0.3;
  double max_slowdown = 1.0;
  /// Appendix C body controller: the fraction k of the way from the measured to the desired
  /// trunk pose that each command corrects (0 switches it off). Without it the rolling ball
  /// feet (A.1) let the body creep ahead of its plan, and the feet land that far off; a much
  /// stronger gain destabilises the body (the servo lag of several commands makes the
  /// integrator overshoot). 0.01 per 10 ms command is the value chosen in simulation (see
  /// tests/experiments/RESULTS.md). Flight-foot integrators decay by `integrator_decay`
  /// per command.
  double body_gain = 0.01;
  double integrator_decay = 0.9;
  /// Bound on each foot integrator (m), against wind-up while a foot cannot follow.
  double integrator_limit = 0.03;
  /// Appendix D global flight-foot controller: per command, the flight foot's integrator moves
  /// by `flight_foot_gain` times the error between where the commanded body-frame foot lands
  /// with the MEASURED body pose and its global target (0 switches it off). Anti-wind-up: an
  /// update that would lower the foot (negative world z) has its z dropped, unless keeping it
  /// shrinks the integrator. Reset at every lift-off.
  double flight_foot_gain = 0.1;
  /// Reachability (a simple form of appendix E's reachability forces, restricted to z like its
  /// bumper forces): when a foot target is out of the leg's reach, the commanded body is lowered
  /// in 5 mm steps up to `max_reach_drop` m; the drop recovers at `reach_recovery` m/s and
  /// grows at most at `reach_drop_rate` m/s. Unbounded by default: the blind crawl needs the
  /// whole drop at once to keep every command reachable. A bound (0.1 m/s) keeps a flight foot
  /// that leaves its reach from dropping the body by 4 cm within one command, which unloads
  /// every stance foot at once (the trunk falls into the lowered pose); the failing leg keeps
  /// its previous command meanwhile.
  double max_reach_drop = 0.04;
  double reach_drop_rate = std::numeric_limits<double>::infinity();
  double reach_recovery = 0.02;
  /// Appendix E virtual bumpers (only with SetBumpers): per command the body's z offset becomes
  /// `bumper_decay` × itself + `bumper_lift_gain` × the summed bumper force's z, and its
  /// rotation offset (a rotation vector) `bumper_decay` × itself + `bumper_turn_gain` × the
  /// summed torque (bumper stiffness 1: force = penetration depth in m). Position changes are
  /// along z only, so static stability is kept. Bounded by `bumper_max_lift` m and
  /// `bumper_max_turn` rad.
  double bumper_lift_gain = 1.0;
  double bumper_turn_gain = 2.0;
  double bumper_decay = 0.9;
  double bumper_max_lift = 0.06;
  double bumper_max_turn = 0.3;
};

enum class StepPhase { kStance, kFlight, kDone };

/// Executes a footstep sequence (appendix A). Each step has a stance phase, in which the body
/// moves from B0 towards B1 (the weighted support point) until it is `margin` inside the support
/// triangle (B1'), and a flight phase, in which the flight foot follows a FlightTrajectory while
/// the body moves on towards B2 (the next step's B1) as far as the current triangle allows (B2').
/// The body path is a cubic through B0, B1', B2'; its orientation comes from the feet (A.2),
/// slerped; its height from the terrain under it. Joint angles come from inverse kinematics of
/// the held stance footholds and the flight foot in the desired body frame (A.1), corrected by
/// the appendix C body controller (stance feet) and the appendix D global flight-foot controller
/// (flight foot); the body is lowered when a foot is out of reach and, with SetBumpers, lifted
/// and turned away from the terrain by the appendix E virtual bumpers.
///
/// Not thread-safe; one executor drives one robot. Deterministic.
class StepExecutor {
 public:
  StepExecutor(const StepExecutor&) = default;
  StepExecutor& operator=(const StepExecutor&) = default;
  StepExecutor(StepExecutor&&) noexcept = default;
  StepExecutor& operator=(StepExecutor&&) noexcept = default;

  /// `terrain` is copied.
  StepExecutor(const Heightmap& terrain, const StepParams& params = {});

  /// Switches on the appendix E collision avoidance against `bumpers` (the same terrain);
  /// nullptr switches it off.
  void SetBumpers(std::shared_ptr<const VirtualBumpers> bumpers) { bumpers_ = std::move(bumpers); }

  /// Starts executing `steps` from the measured state: `trunk` (trunk to world) and the foot
  /// centres `feet` (12 numbers, leg order, world frame), which become the held footholds.
  void Start(const Eigen::Isometry3d& trunk, const Vector12d& feet, std::vector<Footstep> steps);

  /// Replaces the steps not yet completed with `steps`, keeping what the executor holds: the
  /// footholds, the body pose it is at, the body controller's integrators, the reach drop and
  /// the bumper offsets. Meant for a robot-side client that decides after every step what comes
  /// next (thesis 3.4.2): call it when step_index() has just advanced (or when done); the first
  /// of `steps` is then planned from the current desired body pose, so the body does not jump.
  /// Steps with a speed outside (0, 1] run at full speed.
  void Continue(std::vector<Footstep> steps);

  /// One command period of `dt` s: reads the measured trunk pose and joint angles, advances the
  /// step clock (slowed as documented) and returns the 12 desired joint angles. The body is
  /// lowered (reach drop) as far as needed for every foot to be within reach; when not even
  /// max_reach_drop brings the flight foot's path point within reach (a hip-roll limit, which
  /// lowering makes worse), the drop serves only the stance feet and the flight foot is sent to
  /// the furthest point towards its path point the leg reaches. A stance leg out of reach keeps
  /// its previous command. Both count in ik_failures(). After the last step the final pose is
  /// held.
  Vector12d Update(const Eigen::Isometry3d& measured_trunk, const Vector12d& measured_joints,
                   double dt);

  bool done() const { return phase_ == StepPhase::kDone; }
  StepPhase phase() const { return phase_; }
  /// Index of the step being executed (== steps().size() when done).
  int step_index() const { return index_; }
  const std::vector<Footstep>& steps() const { return steps_; }
  /// Held footholds (commanded foot centres; the flight foot's entry is its start position).
  const Vector12d& footholds() const { return footholds_; }
  /// The commanded trunk pose of the last Update: the planned pose, lowered by reach_drop().
  const Eigen::Isometry3d& desired_trunk() const { return commanded_; }
  /// How far the body is currently lowered for reachability (m).
  double reach_drop() const { return reach_drop_; }
  /// The current bumper offsets: body lift (m) and rotation vector (rad, world).
  double bumper_lift() const { return bumper_lift_; }
  const Eigen::Vector3d& bumper_turn() const { return bumper_turn_; }
  /// The desired flight-foot position of the last Update (its foothold in stance).
  Eigen::Vector3d desired_foot(Leg leg) const { return desired_feet_.segment<3>(3 * leg); }
  /// Body targets of the current step (x, y, z), for inspection and tests.
  const Eigen::Vector3d& b1_prime() const { return b1p_; }
  const Eigen::Vector3d& b2_prime() const { return b2p_; }
  const FlightTrajectory& flight() const { return flight_; }
  double stance_time() const { return stance_time_; }
  double flight_time() const { return flight_time_; }
  int ik_failures() const { return ik_failures_; }
  /// Total simulated time the step clock was slowed.
  double slowed_time() const { return slowed_total_; }

 private:
  // Per leg, the body-frame target of the last solve and its inverse kinematics.
  struct LegSolutions {
    std::array<Eigen::Vector3d, kNumLegs> targets;
    std::array<StatusOr<Eigen::Vector3d>, kNumLegs> solutions = {
        Status::Internal("unset"), Status::Internal("unset"), Status::Internal("unset"),
        Status::Internal("unset")};
  };

  void PlanStep();
  // The pieces of Update, in its order. The step clock: its rate this command (slow_rate while
  // the flight foot lags, counting slowed time), the stance hold, the phase change, and at the
  // step's end FinishStep (footholds, next step's plan).
  double ClockRate(const Eigen::Isometry3d& measured_trunk, const Vector12d& measured_joints,
                   double dt);
  void AdvanceClock(const Eigen::Isometry3d& measured_trunk, const Vector12d& measured_joints,
                    double dt);
  void FinishStep();
  // Sets desired_ and desired_feet_ at the clock; the flight leg, or -1 outside the flight.
  int DesiredAtClock();
  // Appendix E: bumper_lift_ and bumper_turn_ from the last command.
  void UpdateBumpers();
  // How far the flight foot has blended back from the modified body to the planned one (0 until
  // it descends, 1 on its target); 0 without a flight leg.
  double FlightBlend(int flight_leg) const;
  // Sets commanded_ for a reach drop of `drop` m and solves every leg into *out; true when the
  // legs that count (all, or all but the flight leg) are within reach.
  bool SolveAt(double drop, bool with_flight, int flight_leg, double flight_blend,
               LegSolutions* out);
  // The reach drop search (see Update); sets reach_drop_ and leaves the last solve in *out.
  void SolveReachable(int flight_leg, double flight_blend, double dt, LegSolutions* out);
  // Sends the flight foot `leg` as far from its held position towards its target as it reaches.
  void ReachTowards(Leg leg, LegSolutions* out);
  // Appendix C and D integrators.
  void UpdateBodyIntegrators(const Eigen::Isometry3d& measured_trunk,
                             const Vector12d& measured_joints, int flight_leg);
  void UpdateFlightIntegrator(const Eigen::Isometry3d& measured_trunk, Leg leg,
                              const Eigen::Vector3d& local_target);

  Heightmap terrain_;
  StepParams params_;
  std::vector<Footstep> steps_;
  int index_ = 0;
  StepPhase phase_ = StepPhase::kDone;
  Vector12d footholds_ = Vector12d::Zero();
  Vector12d desired_feet_ = Vector12d::Zero();
  Vector12d command_ = HomeJointAngles();
  Vector12d integrators_ = Vector12d::Zero();
  Eigen::Vector3d flight_integrator_ = Eigen::Vector3d::Zero();
  Eigen::Isometry3d desired_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d commanded_ = Eigen::Isometry3d::Identity();
  double reach_drop_ = 0;
  std::shared_ptr<const VirtualBumpers> bumpers_;
  double bumper_lift_ = 0;
  Eigen::Vector3d bumper_turn_ = Eigen::Vector3d::Zero();

  // The current step's plan.
  Eigen::Vector3d b0_ = Eigen::Vector3d::Zero(), b1p_ = Eigen::Vector3d::Zero(),
                  b2p_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q0_ = Eigen::Quaterniond::Identity(), q1p_ = Eigen::Quaterniond::Identity(),
                     q2p_ = Eigen::Quaterniond::Identity();
  FlightTrajectory flight_;
  double stance_time_ = 0, flight_time_ = 0, clock_ = 0, slowed_ = 0, slowed_total_ = 0;
  double waited_ = 0;
  int ik_failures_ = 0;
};

}  // namespace trajlib::dog::sim
