// The checks of a demonstration recording (see recording_check.h).
#include "drivers/dog/recording_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

namespace trajlib::dog {
namespace {

std::string Fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

std::string Where(const Recording& recording, std::size_t i) {
  return "row " + std::to_string(i) + " (t " + Fmt(recording.rows[i].t) + " s)";
}

}  // namespace

std::string RecordingColumnName(int column) {
  static constexpr const char* kPose[] = {"t", "x", "y", "z", "qw", "qx", "qy", "qz"};
  static constexpr const char* kJoint[] = {"roll", "pitch", "knee"};
  if (column < 8) return kPose[column];
  column -= 8;
  if (column < kNumJoints) {
    return std::string(LegName(LegOfJoint(column))) + "_" + kJoint[JointOfIndex(column)];
  }
  column -= kNumJoints;
  return std::string(LegName(static_cast<Leg>(column))) + "_contact";
}

Status CheckRecordingRow(const RecordingRow& row, const RecordingRow* previous) {
  const double numbers[8] = {row.t,
                             row.trunk_position.x(),
                             row.trunk_position.y(),
                             row.trunk_position.z(),
                             row.trunk_orientation.w(),
                             row.trunk_orientation.x(),
                             row.trunk_orientation.y(),
                             row.trunk_orientation.z()};
  for (int c = 0; c < 8; ++c) {
    if (!std::isfinite(numbers[c])) {
      return Status::InvalidArgument(RecordingColumnName(c) + ": " + Fmt(numbers[c]) +
                                     " is not finite");
    }
  }
  for (int j = 0; j < kNumJoints; ++j) {
    if (!std::isfinite(row.q[j])) {
      return Status::InvalidArgument(RecordingColumnName(8 + j) + ": " + Fmt(row.q[j]) +
                                     " is not finite");
    }
  }
  if (previous != nullptr) {
    const double dt = row.t - previous->t;
    if (!(dt > 0)) {
      return Status::InvalidArgument("t: " + Fmt(row.t) +
                                     " s does not increase (the row before is at " +
                                     Fmt(previous->t) + " s)");
    }
    if (std::abs(dt - kRecordingPeriod) > kRecordingPeriodTolerance) {
      return Status::InvalidArgument("t: " + Fmt(row.t) + " s is " + Fmt(dt) +
                                     " s after the row before; rows are one " + "control period (" +
                                     Fmt(kRecordingPeriod) + " s +- " +
                                     Fmt(kRecordingPeriodTolerance) + " s) apart");
    }
  }
  const double norm = row.trunk_orientation.norm();
  if (std::abs(norm - 1.0) > kQuaternionNormTolerance) {
    return Status::InvalidArgument("qw..qz: the trunk quaternion has norm " + Fmt(norm) +
                                   ", not 1 (+- " + Fmt(kQuaternionNormTolerance) + ")");
  }
  for (Leg leg : kAllLegs) {
    const Eigen::Vector3d q = row.q.segment<3>(JointIndex(leg, kHipRoll));
    const Status s = CheckJointLimits(leg, q, kRecordingJointTolerance);
    if (s.ok()) continue;
    // The column: the first joint of the leg outside its widened limits.
    int column = 8 + JointIndex(leg, kHipRoll);
    for (int j = 0; j < kJointsPerLeg; ++j) {
      const JointLimit lim = Limit(leg, static_cast<Joint>(j));
      if (q[j] < lim.lower - kRecordingJointTolerance ||
          q[j] > lim.upper + kRecordingJointTolerance) {
        column = 8 + JointIndex(leg, static_cast<Joint>(j));
        break;
      }
    }
    return Status::InvalidArgument(RecordingColumnName(column) + ": " + s.message() + " (+- " +
                                   Fmt(kRecordingJointTolerance) + ")");
  }
  return Status::Ok();
}

Status CheckRecording(const Recording& recording) {
  if (recording.rows.empty()) return Status::InvalidArgument("the recording has no rows");
  for (std::size_t i = 0; i < recording.rows.size(); ++i) {
    const Status s =
        CheckRecordingRow(recording.rows[i], i == 0 ? nullptr : &recording.rows[i - 1]);
    if (!s.ok()) return s.WithContext(Where(recording, i));
  }
  return Status::Ok();
}

double FootGap(const Heightmap& terrain, const Eigen::Vector3d& centre) {
  double gap = centre.z() - kFootRadius - terrain.Height(centre.x(), centre.y());
  for (double f : {0.5, 0.85, 1.0}) {
    const double d = f * kFootRadius;
    const double lift = std::sqrt(kFootRadius * kFootRadius - d * d);  // the ball's underside there
    for (int k = 0; k < 8; ++k) {
      const double a = k * (std::numbers::pi / 4);
      const double x = centre.x() + d * std::cos(a), y = centre.y() + d * std::sin(a);
      gap = std::min(gap, centre.z() - lift - terrain.Height(x, y));
    }
  }
  return gap;
}

Status CheckOnTerrain(const Recording& recording, const Heightmap& terrain, double tolerance,
                      double rms_tolerance) {
  if (terrain.empty()) return Status::InvalidArgument("the terrain is empty");
  double sum_squares = 0;
  std::size_t feet_in_contact = 0;
  double worst_gap = 0;
  std::size_t worst_row = 0;
  Leg worst_leg = kFL;
  const auto gap_text = [&](std::size_t i, Leg leg, double gap) {
    return Where(recording, i) + ": " + std::string(LegName(leg)) + " is in contact " +
           Fmt(std::abs(gap)) + " m " + (gap > 0 ? "above" : "below") + " the terrain";
  };
  for (std::size_t i = 0; i < recording.rows.size(); ++i) {
    const RecordingRow& row = recording.rows[i];
    const Vector12d feet = FootCentres(row);
    for (Leg leg : kAllLegs) {
      if (!row.contact[leg]) continue;
      const Eigen::Vector3d foot = feet.segment<3>(3 * leg);
      if (!foot.allFinite() || !terrain.Contains(foot.x(), foot.y())) {
        return Status::InvalidArgument(Where(recording, i) + ": " + std::string(LegName(leg)) +
                                       " is in contact at (" + Fmt(foot.x()) + ", " +
                                       Fmt(foot.y()) + ") m, outside the terrain");
      }
      const double gap = FootGap(terrain, foot);
      if (std::abs(gap) > tolerance) {
        return Status::InvalidArgument(gap_text(i, leg, gap) + " (tolerance " + Fmt(tolerance) +
                                       " m)");
      }
      sum_squares += gap * gap;
      ++feet_in_contact;
      if (std::abs(gap) > std::abs(worst_gap)) {
        worst_gap = gap;
        worst_row = i;
        worst_leg = leg;
      }
    }
  }
  if (feet_in_contact == 0) return Status::Ok();
  const double rms = std::sqrt(sum_squares / static_cast<double>(feet_in_contact));
  if (rms > rms_tolerance) {
    return Status::InvalidArgument("the feet in contact are " + Fmt(rms) +
                                   " m (RMS) off the terrain, more than " + Fmt(rms_tolerance) +
                                   " m; the most at " + gap_text(worst_row, worst_leg, worst_gap));
  }
  return Status::Ok();
}

}  // namespace trajlib::dog
