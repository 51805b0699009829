// Appendix A step execution and the appendix C body controller (see step_execution.h).
#include "drivers/dog/sim/step_execution.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "drivers/dog/kinematics.h"
#include "drivers/dog/sim/body_controller.h"

namespace trajlib::dog::sim {
namespace {

double Smooth(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

double Fraction(const Eigen::Vector2d& from, const Eigen::Vector2d& reached,
                const Eigen::Vector2d& to) {
  const double full = (to - from).norm();
  return full < 1e-9 ? 1.0 : std::clamp((reached - from).norm() / full, 0.0, 1.0);
}

}  // namespace

Eigen::Vector3d FootholdOn(const Heightmap& terrain, double x, double y) {
  return {x, y, terrain.Height(x, y) + kFootRadius};
}

StepExecutor::StepExecutor(const Heightmap& terrain, const StepParams& params)
    : terrain_(terrain), params_(params) {}

void StepExecutor::Start(const Eigen::Isometry3d& trunk, const Vector12d& feet,
                         std::vector<Footstep> steps) {
  steps_ = std::move(steps);
  index_ = 0;
  footholds_ = feet;
  desired_feet_ = feet;
  desired_ = trunk;
  commanded_ = trunk;
  reach_drop_ = 0;
  bumper_lift_ = 0;
  bumper_turn_.setZero();
  integrators_.setZero();
  ik_failures_ = 0;
  slowed_total_ = 0;
  for (Leg leg : kAllLegs) {
    StatusOr<Eigen::Vector3d> q =
        InverseKinematics(leg, trunk.inverse() * Eigen::Vector3d(feet.segment<3>(3 * leg)));
    command_.segment<3>(3 * leg) = q.ok() ? *q : HomeAngles(leg);
  }
  if (steps_.empty()) {
    phase_ = StepPhase::kDone;
    return;
  }
  PlanStep();
}

void StepExecutor::Continue(std::vector<Footstep> steps) {
  steps_.resize(static_cast<size_t>(index_));
  steps_.insert(steps_.end(), steps.begin(), steps.end());
  if (index_ >= static_cast<int>(steps_.size())) {
    phase_ = StepPhase::kDone;
    return;
  }
  PlanStep();
}

void StepExecutor::PlanStep() {
  const Footstep& step = steps_[index_];
  const Leg leg = step.leg;
  const double speed = step.speed > 0 && step.speed <= 1 ? step.speed : 1.0;
  b0_ = desired_.translation();
  q0_ = Eigen::Quaterniond(desired_.linear()).normalized();
  const std::array<Eigen::Vector2d, 3> tri = SupportTriangle(footholds_, leg);

  // B1 and B1': into the support triangle by the margin.
  const Eigen::Vector2d b1 = WeightedSupportPoint(footholds_, leg, params_.weights);
  const Eigen::Vector2d b1p = EnterTriangle(b0_.head<2>(), b1, tri, params_.margin);
  q1p_ = q0_.slerp(Fraction(b0_.head<2>(), b1p, b1), BodyOrientation(footholds_));

  // B2 (the next step's B1, or the middle of the four feet after the last step) and B2'.
  Vector12d after = footholds_;
  after.segment<3>(3 * leg) = step.target;
  Eigen::Vector2d b2;
  const Eigen::Quaterniond q2 = BodyOrientation(after);
  if (index_ + 1 < static_cast<int>(steps_.size())) {
    const Leg next = steps_[index_ + 1].leg;
    b2 = WeightedSupportPoint(after, next, params_.weights);
  } else {
    b2 = Eigen::Vector2d::Zero();
    for (Leg l : kAllLegs) b2 += 0.25 * after.segment<2>(3 * l);
  }
  const Eigen::Vector2d b2p = StayInTriangle(b1p, b2, tri, params_.margin);
  q2p_ = q1p_.slerp(Fraction(b1p, b2p, b2), q2);

  b1p_ << b1p, BodyHeight(terrain_, b1p, q1p_, params_.nominal_height);
  b2p_ << b2p, BodyHeight(terrain_, b2p, q2p_, params_.nominal_height);

  flight_ =
      FlightTrajectory(terrain_, footholds_.segment<3>(3 * leg), step.target, params_.clearance);
  stance_time_ = std::max({params_.min_stance_time, (b1p_ - b0_).norm() / params_.max_body_speed,
                           q0_.angularDistance(q1p_) / params_.max_body_rotation}) /
                 speed;
  flight_time_ = std::max({params_.min_flight_time, 1.5 * flight_.length() / params_.max_foot_speed,
                           (b2p_ - b1p_).norm() / params_.max_body_speed,
                           q1p_.angularDistance(q2p_) / params_.max_body_rotation}) /
                 speed;
  clock_ = 0;
  slowed_ = 0;
  waited_ = 0;
  flight_integrator_.setZero();
  phase_ = StepPhase::kStance;
}

double StepExecutor::ClockRate(const Eigen::Isometry3d& measured_trunk,
                               const Vector12d& measured_joints, double dt) {
  if (phase_ != StepPhase::kFlight || slowed_ >= params_.max_slowdown) return 1.0;
  const Footstep& step = steps_[index_];
  const double u = Smooth((clock_ - stance_time_) / flight_time_);
  const Eigen::Vector3d actual =
      FootPosition(measured_trunk, step.leg, measured_joints.segment<3>(3 * step.leg));
  const Eigen::Vector3d wanted = flight_.Position(u);
  const bool low = actual.z() < wanted.z() - params_.low_tolerance;
  const bool off = u >= flight_.descent_start() &&
                   (actual.head<2>() - step.target.head<2>()).norm() > params_.target_tolerance;
  if (!low && !off) return 1.0;
  slowed_ += dt;
  slowed_total_ += dt;
  return params_.slow_rate;
}

void StepExecutor::AdvanceClock(const Eigen::Isometry3d& measured_trunk,
                                const Vector12d& measured_joints, double dt) {
  const Footstep& step = steps_[index_];
  const double total = stance_time_ + flight_time_;
  const double rate = ClockRate(measured_trunk, measured_joints, dt);
  const bool may_lift = SupportMargin(measured_trunk.translation().head<2>(), footholds_,
                                      step.leg) >= params_.lift_margin ||
                        waited_ >= params_.max_stance_wait;
  if (phase_ == StepPhase::kStance && clock_ + dt >= stance_time_ && !may_lift) {
    // Hold at the end of the stance phase until the body has arrived.
    clock_ = std::max(clock_, stance_time_ - 1e-9);
    waited_ += dt;
    slowed_total_ += dt;
  } else {
    clock_ += rate * dt;
  }
  if (phase_ == StepPhase::kStance && clock_ >= stance_time_) phase_ = StepPhase::kFlight;
  if (clock_ >= total) FinishStep();
}

void StepExecutor::FinishStep() {
  const Footstep& step = steps_[index_];
  footholds_.segment<3>(3 * step.leg) = step.target;
  ++index_;
  desired_.translation() = b2p_;
  desired_.linear() = q2p_.toRotationMatrix();
  if (index_ >= static_cast<int>(steps_.size())) {
    phase_ = StepPhase::kDone;
  } else {
    PlanStep();
  }
}

int StepExecutor::DesiredAtClock() {
  desired_feet_ = footholds_;
  if (phase_ == StepPhase::kDone) return -1;
  const double t1 = stance_time_, t2 = stance_time_ + flight_time_;
  desired_.translation() = BodyPath(b0_, b1p_, b2p_, t1, t2, clock_);
  const Eigen::Quaterniond q = clock_ <= t1
                                   ? q0_.slerp(Smooth(t1 > 0 ? clock_ / t1 : 1.0), q1p_)
                                   : q1p_.slerp(Smooth((clock_ - t1) / flight_time_), q2p_);
  desired_.linear() = q.normalized().toRotationMatrix();
  if (phase_ != StepPhase::kFlight) return -1;
  const int flight_leg = steps_[index_].leg;
  desired_feet_.segment<3>(3 * flight_leg) = flight_.Position(Smooth((clock_ - t1) / flight_time_));
  return flight_leg;
}

void StepExecutor::UpdateBumpers() {
  if (bumpers_ == nullptr) return;
  const BumperForce f =
      bumpers_->Evaluate(BumperSpheres(commanded_, command_), commanded_.translation());
  bumper_lift_ =
      std::clamp(params_.bumper_decay * bumper_lift_ + params_.bumper_lift_gain * f.force.z(), 0.0,
                 params_.bumper_max_lift);
  bumper_turn_ = params_.bumper_decay * bumper_turn_ + params_.bumper_turn_gain * f.torque;
  if (bumper_turn_.norm() > params_.bumper_max_turn) {
    bumper_turn_ *= params_.bumper_max_turn / bumper_turn_.norm();
  }
}

double StepExecutor::FlightBlend(int flight_leg) const {
  if (flight_leg < 0) return 0;
  const double u = Smooth((clock_ - stance_time_) / flight_time_);
  const double d = flight_.descent_start();
  return d < 1 ? std::clamp((u - d) / (1 - d), 0.0, 1.0) : 1.0;
}

bool StepExecutor::SolveAt(double drop, bool with_flight, int flight_leg, double flight_blend,
                           LegSolutions* out) {
  Eigen::Isometry3d base = desired_;
  base.translation().z() -= drop;
  commanded_ = base;
  commanded_.translation().z() += bumper_lift_;
  if (bumper_turn_.norm() > 1e-12) {
    commanded_.linear() =
        Eigen::AngleAxisd(bumper_turn_.norm(), bumper_turn_.normalized()).toRotationMatrix() *
        commanded_.linear();
  }
  // The flight foot's target is taken in a body frame that moves from `base` towards the
  // modified body as flight_blend grows (FlightBlend); the stance feet follow the modified body.
  const Eigen::Isometry3d inv = commanded_.inverse();
  for (Leg leg : kAllLegs) {
    const Eigen::Vector3d x = desired_feet_.segment<3>(3 * leg);
    if (leg == flight_leg) {
      out->targets[leg] =
          InterpolatePose(base, commanded_, flight_blend).inverse() * x + flight_integrator_;
    } else {
      out->targets[leg] = inv * x;
    }
    out->targets[leg] += integrators_.segment<3>(3 * leg);
  }
  bool all = true;
  for (Leg leg : kAllLegs) {
    out->solutions[leg] = InverseKinematics(leg, out->targets[leg]);
    if (with_flight || leg != flight_leg) all = all && out->solutions[leg].ok();
  }
  return all;
}

void StepExecutor::SolveReachable(int flight_leg, double flight_blend, double dt,
                                  LegSolutions* out) {
  double drop = std::max(0.0, reach_drop_ - params_.reach_recovery * dt);
  const double deepest =
      std::min(params_.max_reach_drop, reach_drop_ + params_.reach_drop_rate * dt);
  const double first = drop;
  while (!SolveAt(drop, true, flight_leg, flight_blend, out) && drop < deepest) {
    drop = std::min(deepest, drop + 0.005);
  }
  if (flight_leg >= 0 && !out->solutions[flight_leg].ok()) {
    // Not even the deepest drop brings the flight foot's path point within reach (a hip-roll
    // limit, or a point too close to the hip, which lowering makes worse): the drop is then
    // only for the stance feet, and the flight foot goes as far towards the point as it can.
    drop = first;
    while (!SolveAt(drop, false, flight_leg, flight_blend, out) && drop < deepest) {
      drop = std::min(deepest, drop + 0.005);
    }
    const Leg leg = static_cast<Leg>(flight_leg);
    if (!out->solutions[leg].ok()) ReachTowards(leg, out);
  }
  reach_drop_ = drop;
}

void StepExecutor::ReachTowards(Leg leg, LegSolutions* out) {
  const Eigen::Vector3d held = FootPosition(leg, command_.segment<3>(3 * leg));
  StatusOr<Eigen::Vector3d> best = Status::FailedPrecondition("unreachable");
  double lo = 0, hi = 1;
  for (int i = 0; i < 12; ++i) {
    const double mid = 0.5 * (lo + hi);
    StatusOr<Eigen::Vector3d> q = InverseKinematics(leg, held + mid * (out->targets[leg] - held));
    if (q.ok()) {
      lo = mid;
      best = std::move(q);
    } else {
      hi = mid;
    }
  }
  if (best.ok()) {
    out->solutions[leg] = std::move(best);
    ++ik_failures_;  // short of the path, counted as a failure of it
  }
}

void StepExecutor::UpdateBodyIntegrators(const Eigen::Isometry3d& measured_trunk,
                                         const Vector12d& measured_joints, int flight_leg) {
  std::array<bool, kNumLegs> stance{true, true, true, true};
  if (flight_leg >= 0) stance[static_cast<size_t>(flight_leg)] = false;
  sim::UpdateBodyIntegrators(measured_trunk, measured_joints, commanded_, stance,
                             {.form = BodyControllerForm::kAppendixC,
                              .gain = params_.body_gain,
                              .decay = params_.integrator_decay,
                              .limit = params_.integrator_limit},
                             &integrators_);
}

void StepExecutor::UpdateFlightIntegrator(const Eigen::Isometry3d& measured_trunk, Leg leg,
                                          const Eigen::Vector3d& local_target) {
  const Eigen::Vector3d target = desired_feet_.segment<3>(3 * leg);
  const Eigen::Vector3d x_new = measured_trunk.inverse() * target;
  const Eigen::Vector3d e = local_target - x_new;
  const Eigen::Matrix3d r = measured_trunk.linear();
  Eigen::Vector3d step_world = r * (-params_.flight_foot_gain * e);
  if (step_world.z() < 0) {
    const Eigen::Vector3d i_world = r * flight_integrator_;
    const bool shrinks = std::abs(i_world.z() + step_world.z()) < std::abs(i_world.z());
    if (!shrinks) step_world.z() = 0;
  }
  flight_integrator_ += r.transpose() * step_world;
  const double n = flight_integrator_.norm();
  if (n > params_.integrator_limit) flight_integrator_ *= params_.integrator_limit / n;
}

Vector12d StepExecutor::Update(const Eigen::Isometry3d& measured_trunk,
                               const Vector12d& measured_joints, double dt) {
  if (phase_ != StepPhase::kDone) AdvanceClock(measured_trunk, measured_joints, dt);

  // Desired body pose and feet at the clock.
  const int flight_leg = DesiredAtClock();

  // Appendix E: bumper spheres at the last commanded pose and joint angles push the body up and
  // turn it.
  UpdateBumpers();
  // The flight foot follows the body's modifications (so the bumpers can lift it out of
  // collision) except while it descends onto its target, where it blends back to them.
  const double flight_blend = FlightBlend(flight_leg);

  // Reachability: the smallest drop (from the recovering previous one) at which every foot
  // is within reach; if none is, the deepest this command may go to (rate-bounded).
  LegSolutions legs;
  SolveReachable(flight_leg, flight_blend, dt, &legs);

  // Appendix C: integrate, per stance foot, the difference between where the foot is in an
  // intermediate pose k of the way to the desired one and where it is in the measured pose.
  UpdateBodyIntegrators(measured_trunk, measured_joints, flight_leg);

  // Appendix D: the flight foot's global error under the measured body pose.
  if (flight_leg >= 0 && params_.flight_foot_gain > 0) {
    const Leg leg = static_cast<Leg>(flight_leg);
    UpdateFlightIntegrator(measured_trunk, leg, legs.targets[leg]);
  }

  for (Leg leg : kAllLegs) {
    if (legs.solutions[leg].ok()) {
      command_.segment<3>(3 * leg) = *legs.solutions[leg];
    } else {
      ++ik_failures_;
    }
  }
  return command_;
}

}  // namespace trajlib::dog::sim
