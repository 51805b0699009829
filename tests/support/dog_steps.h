// Test support: a hand-built LittleDog step library and run trace over a terrain, for the
// picture tests.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/io/run_trace.h"
#include "drivers/dog/model.h"
#include "records.pb.h"

namespace trajlib::testing {

/// Appends to `lib` a footstep plan of `n` crawl steps (HR FR HL FL, repeating) along +x: the
/// body centred on (x, y) at the start with the feet 0.09 m ahead / behind and 0.075 m beside
/// it, each step moving its foot 0.08 m ahead onto `map`. Step i's state is the 12 foot
/// coordinates before it, its action (leg, target x, y, z).
inline void AddCrawlPlan(records::LibraryFile* lib, const dog::Heightmap& map, double x, double y,
                         int n) {
  std::array<Eigen::Vector3d, dog::kNumLegs> feet;
  for (dog::Leg leg : dog::kAllLegs) {
    const double fx = x + 0.09 * dog::FrontSign(leg), fy = y + 0.075 * dog::LeftSign(leg);
    feet[leg] = {fx, fy, map.Height(fx, fy)};
  }
  records::Trajectory* t = lib->add_trajectories();
  t->set_id(static_cast<uint64_t>(lib->trajectories_size()));
  t->set_state_dim(12);
  t->set_action_dim(4);
  constexpr std::array<dog::Leg, 4> kOrder = {dog::kHR, dog::kFR, dog::kHL, dog::kFL};
  for (int i = 0; i < n; ++i) {
    for (const Eigen::Vector3d& f : feet) {
      for (int k = 0; k < 3; ++k) t->add_states(f[k]);
    }
    const dog::Leg leg = kOrder[i % 4];
    Eigen::Vector3d target = feet[leg] + Eigen::Vector3d(0.08, 0, 0);
    target.z() = map.Height(target.x(), target.y());
    for (double v : {static_cast<double>(leg), target.x(), target.y(), target.z()}) {
      t->add_actions(v);
    }
    feet[leg] = target;
  }
}

/// An empty step library named `name`: robot dog, kind "step", state_dim 12, action_dim 4.
inline records::LibraryFile EmptyStepLibrary(const std::string& name) {
  records::LibraryFile lib;
  lib.mutable_library()->set_name(name);
  lib.mutable_library()->set_robot(records::ROBOT_DOG);
  lib.mutable_library()->set_kind(std::string("step"));
  lib.mutable_library()->set_state_dim(12);
  lib.mutable_library()->set_action_dim(4);
  return lib;
}

/// Two plans: 8 steps from (0.15, 0) (FL targets at (0.32, 0.075) and (0.40, 0.075)) and 4
/// steps from (0.20, 0.20) (its HR target at (0.19, 0.125)).
inline records::LibraryFile TwoPlanLibrary(const dog::Heightmap& map) {
  records::LibraryFile lib = EmptyStepLibrary("steps");
  AddCrawlPlan(&lib, map, 0.15, 0.0, 8);
  AddCrawlPlan(&lib, map, 0.20, 0.20, 4);
  return lib;
}

/// A short run along y = -0.2: the trunk every 0.1 s from (0.15, -0.2) to (0.35, -0.2), four
/// steps HR FR HL FL landing 0.09 m ahead / behind and 0.075 m beside x = 0.14 (the FR step
/// slowed, the HR step planned from; the HL foot at (0.05, -0.125)), the goal (0.5, -0.2) r 0.05.
inline dog::DogRunTrace ShortRun() {
  dog::DogRunTrace run;
  run.terrain = std::string("rocks");
  run.mode = std::string("sequential");
  run.seed = 4;
  run.start = {0.15, -0.2, 0.0};
  run.goal = {0.5, -0.2};
  run.goal_radius = 0.05;
  for (int i = 0; i <= 20; ++i) {
    run.body.push_back({0.1 * i, {0.15 + 0.01 * i, -0.2, 0.146}, 0.0});
  }
  constexpr std::array<dog::Leg, 4> kLegs = {dog::kHR, dog::kFR, dog::kHL, dog::kFL};
  for (int i = 0; i < 4; ++i) {
    const dog::Leg leg = kLegs[i];
    const Eigen::Vector3d landed(0.14 + 0.09 * dog::FrontSign(leg),
                                 -0.2 + 0.075 * dog::LeftSign(leg), 0.0);
    run.steps.push_back({0.5 * i, leg, landed, landed, 0, i == 1, i == 0, false});
  }
  run.plan_seconds = {0.2};
  run.execution_time_s = 2.0;
  return run;
}

}  // namespace trajlib::testing
