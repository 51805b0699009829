// Playing back a demonstrated step (see behaviour_playback.h).
#include "drivers/dog/sim/behaviour_playback.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "drivers/dog/kinematics.h"
#include "drivers/dog/recording.h"

namespace trajlib::dog::sim {
namespace {

double Yaw(const Eigen::Isometry3d& pose) {
  const Eigen::Matrix3d r = pose.linear();
  return std::atan2(r(1, 0), r(0, 0));
}

}  // namespace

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

StatusOr<BehaviourPlayer> BehaviourPlayer::Create(const BehaviourStep& step,
                                                  const Eigen::Isometry3d& measured_trunk,
                                                  const Vector12d& from_joints,
                                                  const BehaviourPlaybackParams& params) {
  if (step.rows.empty()) return Status::InvalidArgument("the behaviour has no rows");
  if (!measured_trunk.matrix().allFinite() || !from_joints.allFinite()) {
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
  p.approach_time_ = ApproachTime(measured_trunk, TrunkPose(step.rows.front()), params);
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
    wanted = rows_[row_].q;
    stance = stance_[row_];
  }
  UpdateBodyIntegrators(measured_trunk, measured_joints, TrunkPose(rows_[row_]), stance,
                        params_.body, &integrators_);
  for (Leg leg : kAllLegs) {
    const Eigen::Vector3d integ = integrators_.segment<3>(3 * leg);
    const Eigen::Vector3d q = wanted.segment<3>(3 * leg);
    if (integ.isZero(0)) {
      command_.segment<3>(3 * leg) = q;
      continue;
    }
    Eigen::Vector3d solved;
    if (SolveInverseKinematics(leg, FootPosition(leg, q) + integ, KneeBranch::kHome, &solved)) {
      command_.segment<3>(3 * leg) = solved;
    } else {
      ++ik_failures_;
    }
  }
  return command_;
}

}  // namespace trajlib::dog::sim
