// A joystick script over a jersey barrier (the generator's `barrier` course), and the clearance of
// the dog's links above the terrain along a script or a recording: the generator behind the
// shipped barrier demonstration (clients/dog/demos/). The footstep planner alone does not cross a
// tall barrier reliably; an operator does it with a static crawl that lifts each foot over the
// wall, raises the trunk above it, and keeps every knee off its narrow top while the leg stands.
#pragma once

#include <string>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/model.h"
#include "drivers/dog/recording.h"
#include "drivers/dog/sim/demo_player.h"
#include "drivers/dog/sim/demo_script.h"
#include "idl/status.h"

namespace trajlib::dog {

/// The barrier of a course, measured along y = 0: its top's x (the mean of the nodes within 1 mm
/// of the highest), its height above the flat ground (z = 0) and the x extent of its base.
struct BarrierShape {
  double x = 0;                   ///< m
  double height = 0;              ///< m
  double x_begin = 0, x_end = 0;  ///< m, first and last node above 1 mm
};

/// kFailedPrecondition when the terrain has no node above 1 mm along y = 0 (no barrier).
StatusOr<BarrierShape> FindBarrier(const Heightmap& terrain);

struct BarrierScriptParams {
  /// m, the longest foot advance of a step on the flat ground before and after the barrier.
  double stride = 0.065;
  /// false: each crawl advances a foot by `stride` and ends with the remainder (possibly a step of
  /// millimetres); true: by equal steps of at most `stride`. Playback picks the next stored step
  /// by the nearest start stance, and two steps whose starts differ by a few millimetres make
  /// that choice ambiguous.
  bool even_strides = false;
  /// m, the front feet's stance length behind the front feet while approaching (hind feet
  /// this far behind the front ones).
  double approach_stance = 0.10;
  /// m, the hind left foot's last approach foothold this much ahead of the hind right one's: the
  /// support triangle of FR, HL, HR (FL's crossing, the first over the wall) then reaches further
  /// forward, and the trunk stands deeper inside it while FL is carried.
  double approach_hl_ahead = 0.0;
  /// m from the barrier's top: the front feet's last footholds before it, the front feet's first
  /// ones beyond it, the hind feet's last ones before it, the front feet's second ones beyond it
  /// (the hind legs cross from there), the hind feet's first ones beyond it.
  double front_before = 0.06;
  double front_after = 0.075;
  double hind_before = 0.085;
  double front_beyond = 0.19;
  double hind_after = 0.065;
  /// The hind crossing: false, HR then HL step over the wall to `hind_after` beyond its top;
  /// true, HR first steps onto the wall's top (x of BarrierShape), HL steps over it, then HR steps
  /// down from the top to `hind_after` beyond it.
  bool hind_on_top = false;
  /// m, HR's foothold on the top this far before the top's x (the foot creeps forward while the
  /// trunk moves on over it, and must not slide off the top's far edge).
  double top_back = 0.0;
  /// m, the lifted foot's lowest point above the highest terrain along its way.
  double clearance = 0.015;
  /// m: a step whose carrying height is more than `high_step` above its foothold of departure is
  /// carried over the wall: lifted `low_lift`, moved in to `carry_y` from the trunk's centre line
  /// (the hip roll cannot hold a high foot far out) and up to the carrying height, across, then
  /// out and down to `low_lift` above its foothold before the down.
  double high_step = 0.045;
  double low_lift = 0.03;
  double carry_y = 0.06;
  /// m: over the wall the foot is at the carrying height from `top_half` before the barrier's
  /// top to `top_half` beyond it, then at `hover` above its foothold.
  double top_half = 0.025;
  double hover = 0.05;
  /// m, the trunk above the flat ground while any part of it is within `raise_within` m of the
  /// barrier's base; kHomeTrunkHeight elsewhere.
  double crossing_height = 0.165;
  double raise_within = 0.2;
  /// rad, the trunk's pitch while the front legs cross and while the hind legs cross (model.h:
  /// positive tips the nose down).
  double front_pitch = 0.0;
  double hind_pitch = 0.0;
  /// m: the forward lunges of the trunk tried, in order, for a front leg's step over the wall
  /// (after the other variants of the same margin, side shift and height). With a lunge > 0 the
  /// carried foot's last move (from its hover beyond the wall to `low_lift` above its foothold)
  /// also moves the trunk this far forward in `lunge_time` s, and that move and the down (in
  /// `lunge_down_time` s) are `"dynamic": true`: the trunk leaves the support triangle of the
  /// other three feet and falls forward onto the landing foot, bringing the hip over the foothold
  /// and the knee, which hangs behind the foot, past the wall's far face. 0: no lunge (static).
  std::vector<double> front_lunges = {0.0};
  double lunge_time = 0.4, lunge_down_time = 0.3;  ///< s
  double margin = 0.025;  ///< m, how far inside the support triangle each shift goes
  /// m: the lateral shifts of the trunk's aim tried for a step over the wall, in order, towards
  /// the side of the legs that stay on the ground (the other hind foot for a hind step: the
  /// support triangle then reaches further back, and the standing hind knees stay behind the
  /// wall); each is tried with every other variant before the next.
  std::vector<double> side_shifts = {0.0};
  /// m, the front feet's last footholds (the crawl ends with the feet square beneath the trunk).
  double end_front_x = 0.75;
  /// m, the least clearance of the trunk box, the leg links and the carried foot above the
  /// terrain along the commanded motion (CommandedClearance) that a step must keep; a step is
  /// varied (shift margin, a trunk nudge forward or back) until it does.
  double min_clearance = 0.008;
  /// m, the least clearance of the trunk box alone (on top of `min_clearance`): a step whose
  /// commanded trunk comes closer is varied as well. The measured trunk sags below the commanded
  /// one under load, and a trunk resting on the wall's top tips the dog over.
  double min_trunk_clearance = -1e9;
  /// m: each step is also checked from a trunk this much off the commanded pose along each axis
  /// (reach to spare: the measured start differs by millimetres, and the relative body moves
  /// carry that along).
  double reach_margin = 0.003;
  double shift_time = 1.0, body_time = 0.8, lift_time = 0.4, down_time = 0.5;  ///< s
  double carry_speed = 0.15;    ///< m/s, the carried foot's mean speed
  double min_carry_time = 0.5;  ///< s
};

/// The least distance (m) of each part of the dog from the terrain, over a motion; negative is
/// penetration. Where each occurred: the time (s) and, for commanded motion, the command.
struct Clearance {
  double trunk = 1e9;  ///< the trunk box's bottom face
  double legs = 1e9;   ///< the upper and lower leg capsules (MJCF sizes), knees included
  double feet =
      1e9;  ///< lifted foot balls (commanded: during foot commands; recorded: off contact)
  double trunk_t = 0, legs_t = 0, feet_t = 0;
  int trunk_command = -1, legs_command = -1, feet_command = -1;
  std::string legs_leg;  ///< the leg of the closest link
};

/// The clearance of the commanded motion of `player` from `from_s` to `to_s` s, sampled every
/// 20 ms: the commanded trunk pose and the inverse kinematics of the commanded feet (home knee
/// branch; a sample whose IK fails is skipped).
Clearance CommandedClearance(const sim::DemoPlayer& player, const Heightmap& terrain, double from_s,
                             double to_s);
/// The clearance along a recording (each row's trunk pose and measured angles). A foot counts
/// as lifted in a row whose contact flag is off.
Clearance RecordedClearance(const Recording& recording, const Heightmap& terrain);

/// One footstep of BarrierScript: `leg` to world x `x` m (its y stays the start's).
struct BarrierFootstep {
  Leg leg = kFL;
  double x = 0;
};

/// The footsteps BarrierScript takes from `start_feet`, in order: a stride-limited crawl (FL, HR,
/// FR, HL) to `front_before` (hind feet `approach_stance` behind, HL `approach_hl_ahead` less),
/// FL and FR over the wall to `front_after`, the hind feet up to `hind_before`, the front feet
/// on to `front_beyond`, the hind legs over (with `hind_on_top`: HR onto the wall's top, HL over
/// it, HR down from it) to `hind_after`, and a crawl to `end_front_x`.
std::vector<BarrierFootstep> BarrierFootsteps(const BarrierShape& barrier,
                                              const Vector12d& start_feet,
                                              const BarrierScriptParams& params = {});

/// The script from the measured start `trunk`, `feet` (flat ground before the barrier, heading +x,
/// y = 0): a crawl (FL, HR, FR, HL) to the barrier, front legs over it with the trunk raised,
/// hind feet up to it, front feet further, hind legs over, the trunk lowered and a crawl to
/// `end_front_x`; per step a shift away from the leg, a lift straight up to the carrying height,
/// a terrain-frame carry to above the foothold, a down. Each step is checked by the player and by
/// CommandedClearance, and varied until both accept it; *refused (may be null) counts the steps
/// no variant made acceptable (their first variant is kept). No name, terrain or start.
sim::DemoScript BarrierScript(const Heightmap& terrain, const BarrierShape& barrier,
                              const Eigen::Isometry3d& trunk, const Vector12d& feet,
                              const BarrierScriptParams& params = {}, int* refused = nullptr,
                              std::string* why = nullptr);

}  // namespace trajlib::dog
