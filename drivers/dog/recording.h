// A demonstration recording (thesis 4.3): what the robot did, one row per control period, as
// motion capture and the joint encoders report it. Demonstrations are recorded in the
// simulator by a scripted joystick (`trajlib-dog demo`), uploaded to the server, and cut there
// into steps that each begin with four feet down.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

#include "drivers/dog/kinematics.h"
#include "drivers/dog/model.h"

namespace trajlib::dog {

/// The control period of a recording, s (100 Hz, the LittleDog's control rate).
inline constexpr double kRecordingPeriod = 0.01;

/// One control period of a recording. Units are SI; the world frame is the terrain's (z up).
struct RecordingRow {
  double t = 0;                             ///< s since the recording began; increases row by row
  Eigen::Vector3d trunk_position{0, 0, 0};  ///< m, the trunk's origin (model.h), world frame
  Eigen::Quaterniond trunk_orientation = Eigen::Quaterniond::Identity();  ///< unit, w x y z
  Vector12d q = Vector12d::Zero();       ///< rad, joint angles in leg order FL, FR, HL, HR
                                         ///< (roll, pitch, knee each: model.h's Joint order)
  std::array<bool, kNumLegs> contact{};  ///< foot on the ground, in leg order
};

/// A whole recording: its rows in time order, and where it was made.
struct Recording {
  std::string terrain;  ///< name of the terrain it was recorded on (the store's), may be empty
  std::vector<RecordingRow> rows;
  std::string note;  ///< free text (who demonstrated, the script), one line, may be empty
};

/// The trunk pose of `row` (trunk frame to world), its orientation normalised (a recording's
/// quaternions are unit to within kQuaternionNormTolerance, recording_check.h).
inline Eigen::Isometry3d TrunkPose(const RecordingRow& row) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = row.trunk_orientation.normalized().toRotationMatrix();
  pose.translation() = row.trunk_position;
  return pose;
}

/// The four foot centres of `row` in the world frame (12 numbers, leg order), by forward
/// kinematics from its trunk pose and joint angles (kinematics.h FootPositions).
inline Vector12d FootCentres(const RecordingRow& row) {
  return FootPositions(TrunkPose(row), row.q);
}

}  // namespace trajlib::dog
