// A step's local frame (thesis 4.4.1, fig 4.3): where a step's feature is sampled and the frame
// its states are moved with when the step is transferred to another place or terrain.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "drivers/dog/stance.h"
#include "idl/status.h"

namespace trajlib::dog::transfer {

/// A horizontal frame in the world: origin (m) and heading `yaw` (rad, about +z from +x); its x
/// axis points along the heading, its z axis up. A value type; trivially copyable.
struct LocalFrame {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  double yaw = 0;

  /// The world point of `local` (m, frame coordinates), and back.
  Eigen::Vector3d ToWorld(const Eigen::Vector3d& local) const;
  Eigen::Vector3d ToLocal(const Eigen::Vector3d& world) const;
  /// The frame as a rigid transform, frame to world.
  Eigen::Isometry3d Pose() const;
};

/// The frame of a step that starts from `start` (4.4.1): origin at the centroid of the four
/// foot centres, x axis along the horizontal direction from the XY centre of the hind feet to
/// that of the front feet, z up. kInvalidArgument for non-finite feet, or when the two centres
/// lie within 1 mm of each other horizontally (no heading). Pure.
StatusOr<LocalFrame> StepFrame(const Stance& start);

/// The rigid motion that takes frame `from` onto frame `to` (world to world):
/// to.Pose() * from.Pose()^-1. Applied to a step's states it moves the step from where it was
/// recorded to where it was matched, keeping every state's place in the step's frame.
Eigen::Isometry3d FrameMotion(const LocalFrame& from, const LocalFrame& to);

/// `stance` moved by `motion` (every foot centre).
Stance MoveStance(const Stance& stance, const Eigen::Isometry3d& motion);

}  // namespace trajlib::dog::transfer
