// A joystick script from a footstep sequence: the generator behind the shipped crawl
// demonstrations (clients/dog/demos/). Each footstep becomes what an operator would do for it:
// shift the weight off the leg, lift the foot over the terrain, carry it above its target, put
// it down.
#pragma once

#include <vector>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/model.h"
#include "drivers/dog/sim/demo_script.h"
#include "drivers/dog/sim/step_execution.h"

namespace trajlib::dog {

struct CrawlScriptParams {
  double margin = 0.03;  ///< m, how far inside the support triangle each shift goes
  double body_height = kHomeTrunkHeight;  ///< m, trunk above the terrain under it after a shift
  /// m, the carried foot centre above the highest terrain point within a foot radius of the
  /// straight line from where it lifts to its target.
  double clearance = 0.025;
  double min_lift = 0.02;       ///< m, the least a foot rises
  double shift_time = 1.0;      ///< s
  double lift_time = 0.3;       ///< s
  double carry_speed = 0.25;    ///< m/s, the carried foot's mean speed
  double min_carry_time = 0.4;  ///< s
  double down_time = 0.4;       ///< s
};

/// The script for `steps` (each target a foot centre, world frame) from the trunk pose `trunk`
/// and the foot centres `start_feet` (12 numbers, leg order): per step a shift away from its leg
/// (margin, body height, orientation from the feet), a lift to the carrying height, a
/// terrain-frame foot command to above the target, a down; at the end a shift onto all four feet
/// and a 0.5 s wait. Each step is checked as the player checks it (DemoPlayer::Create, from
/// `trunk`); when it is refused, the step is tried with the shift's margin 0.012–0.05 m, the body
/// 2 cm higher to 2.6 cm lower, a body move of 20–50 % of the foot's way towards its target after
/// the shift (in the heading frame of the trunk the shift leaves, so any start yaw), and without
/// reorienting the trunk, and the first variant accepted is kept; a step
/// no variant makes acceptable keeps the first and counts in *refused (may be null). The result
/// has no name, terrain or start: the caller sets them.
sim::DemoScript CrawlScript(const Heightmap& terrain, const Eigen::Isometry3d& trunk,
                            const Vector12d& start_feet, const std::vector<sim::Footstep>& steps,
                            const CrawlScriptParams& params = {}, int* refused = nullptr);

}  // namespace trajlib::dog
