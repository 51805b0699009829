// Test support: LittleDog behaviour libraries made from synthetic demonstrations, cut into steps
// by the server's own segmentation.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/model.h"
#include "drivers/dog/recording.h"
#include "drivers/dog/segmentation.h"
#include "records.pb.h"
#include "tests/support/dog_recordings.h"

namespace trajlib::testing {

/// A crawl of `steps` steps (legs HR FR HL FL, repeating): 30 rows standing, then per step 40
/// rows with the leg lifted and 30 standing (StandingRecording's home pose and flags), the
/// trunk at (x0, y0) + i (dx, dy) in row i (m; z StandingRecording's), the feet travelling with
/// it. So it has `steps` touchdowns (rows 70, 140, ...): Segment makes step k of rows
/// [70 k, 70 (k + 1)] and drops the last 30 rows as the tail.
inline dog::Recording CrawlRecording(double x0, double y0, double dx, double dy, int steps) {
  constexpr std::array<dog::Leg, 4> kOrder = {dog::kHR, dog::kFR, dog::kHL, dog::kFL};
  std::vector<std::array<bool, dog::kNumLegs>> c;
  Append(&c, 30, kAllDown);
  for (int k = 0; k < steps; ++k) {
    Append(&c, 40, Lifted(kOrder[static_cast<std::size_t>(k % 4)]));
    Append(&c, 30, kAllDown);
  }
  dog::Recording r = StandingRecording(c);
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const double s = static_cast<double>(i);
    r.rows[i].trunk_position.x() = x0 + s * dx;
    r.rows[i].trunk_position.y() = y0 + s * dy;
  }
  return r;
}

/// An empty behaviour library named `name` on terrain `terrain`: robot dog, kind "behaviour",
/// state_dim 12, action_dim 4, the dog metric (weights 1, groups of 3).
inline records::LibraryFile EmptyBehaviourLibrary(const std::string& name,
                                                  const std::string& terrain) {
  records::LibraryFile lib;
  records::Library* l = lib.mutable_library();
  l->set_name(name);
  l->set_robot(records::ROBOT_DOG);
  l->set_kind(std::string(dog::kBehaviourKind));
  l->set_environment_id(terrain);
  l->set_state_dim(12);
  l->set_action_dim(4);
  for (int i = 0; i < 12; ++i) l->mutable_metric()->add_weights(1);
  l->mutable_metric()->set_group_size(3);
  return lib;
}

/// Appends `recording`, segmented (dog::Segment) and named `name`, to `lib` as one
/// demonstration (dog::BehaviourTrajectory, origin demonstration, the next id). Returns its
/// steps (none, with a failed expectation, when the segmentation refuses it).
inline std::vector<dog::BehaviourStep> AddDemonstration(records::LibraryFile* lib,
                                                        const dog::Recording& recording,
                                                        const std::string& name) {
  auto cut = dog::Segment(recording, name);
  EXPECT_TRUE(cut.ok()) << cut.status().ToString();
  if (!cut.ok()) return {};
  records::Trajectory* t = lib->add_trajectories();
  *t = dog::BehaviourTrajectory(cut->steps, "synthetic", name);
  t->set_id(static_cast<uint64_t>(lib->trajectories_size()));
  return cut->steps;
}

}  // namespace trajlib::testing
