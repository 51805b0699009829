// Test support: demonstrated LittleDog steps standing on a given terrain (joint angles by inverse
// kinematics), and blocks added to terrains, for the checks of transfer algorithm 2.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/kinematics.h"
#include "drivers/dog/model.h"
#include "drivers/dog/recording.h"
#include "drivers/dog/segmentation.h"
#include "tests/support/dog_recordings.h"

namespace trajlib::testing {

/// The home pose's foot centres in the trunk frame, horizontally (x forward, y left; m).
inline Eigen::Vector2d HomeFootXy(dog::Leg leg) {
  return dog::FootPosition(leg, dog::HomeAngles(leg)).head<2>();
}

/// A demonstrated step of 61 rows (one step: 20 rows on four feet, `lifted` in the air for 25,
/// 16 on four feet again, cut by dog::Segment) of a dog standing with its trunk frame over
/// (x, y) heading `yaw` (rad) on `terrain`: every foot centre rests one foot radius above the
/// terrain at its home-pose place, the trunk stands the home height above the feet's mean height
/// and creeps forward 0.1 mm a row, and the joint angles come from inverse kinematics (so the
/// lifted foot stays where it is: only its contact flags say it lifts).
inline dog::BehaviourStep StandingStep(const dog::Heightmap& terrain, double x, double y,
                                       double yaw, dog::Leg lifted = dog::kFL) {
  std::vector<std::array<bool, dog::kNumLegs>> c;
  Append(&c, 20, kAllDown);
  Append(&c, 25, Lifted(lifted));
  Append(&c, 16, kAllDown);
  dog::Recording r = StandingRecording(c);
  const Eigen::Rotation2Dd turn(yaw);
  dog::Vector12d feet;
  double mean_z = 0;
  for (dog::Leg leg : dog::kAllLegs) {
    const Eigen::Vector2d p = Eigen::Vector2d(x, y) + turn * HomeFootXy(leg);
    const double z = terrain.Height(p) + dog::kFootRadius;
    feet.segment<3>(3 * leg) = Eigen::Vector3d(p.x(), p.y(), z);
    mean_z += 0.25 * z;
  }
  const Eigen::Vector2d heading = turn * Eigen::Vector2d::UnitX();
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    dog::RecordingRow& row = r.rows[i];
    const Eigen::Vector2d at = Eigen::Vector2d(x, y) + 1e-4 * static_cast<double>(i) * heading;
    row.trunk_position =
        Eigen::Vector3d(at.x(), at.y(), mean_z + HomeStandingHeight() - dog::kFootRadius);
    row.trunk_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
    auto q = dog::InverseKinematics(dog::TrunkPose(row), feet);
    EXPECT_TRUE(q.ok()) << q.status().ToString();
    if (q.ok()) row.q = *q;
  }
  auto cut = dog::Segment(r, "standing.csv");
  EXPECT_TRUE(cut.ok()) << cut.status().ToString();
  EXPECT_EQ(cut.ok() ? cut->steps.size() : 0u, 1u);
  return cut.ok() && !cut->steps.empty() ? cut->steps.front() : dog::BehaviourStep{};
}

/// Raises every node of `terrain` whose position lies in [x0, x1] × [y0, y1] (m) to `height`
/// (m) above what it was.
inline void AddBlock(dog::Heightmap* terrain, double x0, double y0, double x1, double y1,
                     double height) {
  for (int iy = 0; iy < terrain->ny(); ++iy) {
    for (int ix = 0; ix < terrain->nx(); ++ix) {
      const Eigen::Vector2d p = terrain->NodePosition(ix, iy);
      if (p.x() >= x0 && p.x() <= x1 && p.y() >= y0 && p.y() <= y1) terrain->at(ix, iy) += height;
    }
  }
}

/// A block of `size` × `size` m and `height` m centred on (x, y).
inline void AddSquare(dog::Heightmap* terrain, double x, double y, double size, double height) {
  AddBlock(terrain, x - 0.5 * size, y - 0.5 * size, x + 0.5 * size, y + 0.5 * size, height);
}

}  // namespace trajlib::testing
