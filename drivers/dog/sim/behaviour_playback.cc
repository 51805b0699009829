// Playing back a demonstrated step (see behaviour_playback.h).
#include "drivers/dog/sim/behaviour_playback.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

#include "drivers/dog/kinematics.h"
#include "drivers/dog/recording.h"
#include "drivers/dog/sim/step_geometry.h"

namespace trajlib::dog::sim {
namespace {

double Yaw(const Eigen::Isometry3d& pose) {
  const Eigen::Matrix3d r = pose.linear();
  return std::atan2(r(1, 0), r(0, 0));
}

}  // namespace

std::optional<Leg> SingleMovingLeg(const BehaviourStep& step) {
  std::optional<Leg> moving;
  for (Leg leg : kAllLegs) {
    if (!step.moving[leg]) continue;
    if (moving) return std::nullopt;
    moving = leg;
  }
  return moving;
}

void StaticMarginMeter::Add(const Eigen::Vector2d& trunk_xy, const Vector12d& feet) {
  const double margin = SupportMargin(trunk_xy, feet, moving_);
  if (margin_.periods == 0) margin_.at_lift = margin_.least = margin;
  margin_.least = std::min(margin_.least, margin);
  ++margin_.periods;
}

std::optional<StaticMargin> StaticMarginMeter::margin() const {
  if (margin_.periods == 0) return std::nullopt;
  return margin_;
}

std::optional<StaticMargin> RecordedStaticMargin(const BehaviourStep& step) {
  const std::optional<Leg> moving = SingleMovingLeg(step);
  if (!moving) return std::nullopt;
  StaticMarginMeter meter(*moving);
  for (const RecordingRow& row : step.rows) {
    if (!row.contact[*moving]) meter.Add(row.trunk_position.head<2>(), FootCentres(row));
  }
  return meter.margin();
}

double ApproachTime(const Eigen::Isometry3d& measured_trunk,
                    const Eigen::Isometry3d& recorded_start,
                    const BehaviourPlaybackParams& params) {
  const double distance = (recorded_start.translation() - measured_trunk.translation()).norm();
  double yaw = Yaw(recorded_start) - Yaw(measured_trunk);
  yaw = std::remainder(yaw, 2 * std::numbers::pi);
  double t = params.min_approach_time;
  if (params.approach_speed > 0) t = std::max(t, distance / params.approach_speed);
  if (params.approach_turn > 0) t = std::max(t, std::abs(yaw) / params.approach_turn);
  return t;
}

Vector12d CubicJoints(const Vector12d& from, const Vector12d& to, double t, double duration) {
  if (!(duration > 0)) return to;
  const double u = std::clamp(t / duration, 0.0, 1.0);
  return from + (to - from) * (u * u * (3 - 2 * u));
}

Eigen::Isometry3d AlignFeet(const Stance& recorded, const Stance& measured) {
  Eigen::Vector2d cr = Eigen::Vector2d::Zero(), cm = Eigen::Vector2d::Zero();
  for (Leg leg : kAllLegs) {
    cr += 0.25 * recorded.foot_xy(leg);
    cm += 0.25 * measured.foot_xy(leg);
  }
  double sin_sum = 0, cos_sum = 0;
  for (Leg leg : kAllLegs) {
    const Eigen::Vector2d a = recorded.foot_xy(leg) - cr, b = measured.foot_xy(leg) - cm;
    cos_sum += a.dot(b);
    sin_sum += a.x() * b.y() - a.y() * b.x();
  }
  const double yaw = (sin_sum == 0 && cos_sum == 0) ? 0.0 : std::atan2(sin_sum, cos_sum);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector2d shift = cm - t.linear().topLeftCorner<2, 2>() * cr;
  t.translation() = Eigen::Vector3d(shift.x(), shift.y(), 0);
  return t;
}

StatusOr<BehaviourPlayer> BehaviourPlayer::Create(const BehaviourStep& step,
                                                  const Eigen::Isometry3d& measured_trunk,
                                                  const Vector12d& from_joints,
                                                  const BehaviourPlaybackParams& params,
                                                  const Vector12d& integrators,
                                                  const std::optional<Vector12d>& measured_feet) {
  if (step.rows.empty()) return Status::InvalidArgument("the behaviour has no rows");
  if (!measured_trunk.matrix().allFinite() || !from_joints.allFinite() ||
      !integrators.allFinite()) {
    return Status::InvalidArgument("the measured state is not finite");
  }
  for (std::size_t i = 1; i < step.rows.size(); ++i) {
    const double gap = step.rows[i].t - step.rows[i - 1].t;
    if (std::abs(gap - kRecordingPeriod) > 1e-3) {
      return Status::InvalidArgument("behaviour rows " + std::to_string(i - 1) + " and " +
                                     std::to_string(i) + " are " + std::to_string(gap) +
                                     " s apart, not one control period");
    }
  }
  BehaviourPlayer p;
  p.params_ = params;
  p.rows_ = step.rows;
  p.stance_ = DebouncedContacts(step.rows, kTouchdownHoldPeriods, kLiftOffHoldPeriods);
  p.from_ = from_joints;
  p.command_ = from_joints;
  p.desired_ = from_joints;
  for (Leg leg : kAllLegs) {
    const Eigen::Vector3d integ = integrators.segment<3>(3 * leg);
    if (integ.isZero(0)) continue;
    Eigen::Vector3d uncorrected;
    if (SolveInverseKinematics(leg, FootPosition(leg, from_joints.segment<3>(3 * leg)) - integ,
                               KneeBranch::kHome, &uncorrected)) {
      p.from_.segment<3>(3 * leg) = uncorrected;
      p.integrators_.segment<3>(3 * leg) = integ;
    }
  }
  if (params.align_to_feet && measured_feet.has_value()) {
    if (!measured_feet->allFinite())
      return Status::InvalidArgument("the measured feet are not finite");
    p.align_ = AlignFeet(step.start, Stance(*measured_feet));
  }
  p.approach_time_ = ApproachTime(measured_trunk, p.align_ * TrunkPose(step.rows.front()), params);
  return p;
}

double BehaviourPlayer::duration() const {
  return approach_time_ + static_cast<double>(rows_.size() - 1) * kRecordingPeriod;
}

Vector12d BehaviourPlayer::Update(const Eigen::Isometry3d& measured_trunk,
                                  const Vector12d& measured_joints, double dt) {
  clock_ = std::min(clock_ + dt, duration());
  Vector12d wanted;
  std::array<bool, kNumLegs> stance{true, true, true, true};
  if (approaching()) {
    row_ = 0;
    wanted = CubicJoints(from_, rows_.front().q, clock_, approach_time_);
  } else {
    const double into = (clock_ - approach_time_) / kRecordingPeriod;
    row_ = std::min(rows_.size() - 1, static_cast<std::size_t>(std::max(0.0, into + 1e-6)));
    // The servos lag their targets by about a period: the recorded (measured) angles of row i
    // are commanded lead_rows periods earlier.
    wanted =
        rows_[std::min(rows_.size() - 1, row_ + static_cast<std::size_t>(params_.lead_rows))].q;
    stance = stance_[row_];
  }
  // The recorded trunk moved with the feet (align_): the desired trunk keeps its recorded
  // relation to the stance feet. A flight foot's integrator decays towards the offset that puts
  // it where it was recorded in the world, so that it lands on its recorded foothold.
  const Eigen::Isometry3d recorded = TrunkPose(rows_[row_]);
  const Eigen::Isometry3d desired = align_ * recorded;
  const bool aligned = !align_.isApprox(Eigen::Isometry3d::Identity(), 0);
  Vector12d landing = Vector12d::Zero();
  if (aligned) {
    const Eigen::Isometry3d to_desired = desired.inverse() * recorded;
    for (Leg leg : kAllLegs) {
      if (stance[leg]) continue;
      const Eigen::Vector3d local = FootPosition(leg, wanted.segment<3>(3 * leg));
      landing.segment<3>(3 * leg) = to_desired * local - local;
    }
    integrators_ -= landing;
  }
  UpdateBodyIntegrators(measured_trunk, measured_joints, desired, stance, params_.body,
                        &integrators_);
  if (aligned) integrators_ += landing;
  for (Leg leg : kAllLegs) {
    const Eigen::Vector3d integ = integrators_.segment<3>(3 * leg);
    const Eigen::Vector3d q = wanted.segment<3>(3 * leg);
    if (integ.isZero(0)) {
      desired_.segment<3>(3 * leg) = q;
      continue;
    }
    Eigen::Vector3d solved;
    if (SolveInverseKinematics(leg, FootPosition(leg, q) + integ, KneeBranch::kHome, &solved)) {
      desired_.segment<3>(3 * leg) = solved;
    } else {
      ++ik_failures_;
    }
  }
  command_ = desired_;
  return command_;
}

}  // namespace trajlib::dog::sim
