// The MuJoCo model of the marble-maze rig, as MJCF text built from a Layout.
#pragma once

#include <string>

#include "drivers/maze/layout.h"
#include "idl/status.h"

namespace trajlib::maze::rig {

/// The rig's mechanics. Defaults are the thesis's where it gives them (ball mass 0.0084 kg,
/// 1.2.1; restitution 0.7 as its simulator) and documented choices where it does not.
struct RigPhysics {
  double ball_mass = 0.0084;  ///< kg; a solid sphere of Layout::ball_radius, inertia 2/5 m r^2
  double gravity = 9.81;      ///< m/s^2
  /// Coefficient of rolling resistance (resisting force / normal force) of the marble on the
  /// board: the same 0.02 as the simulator's friction, which is meant as rolling resistance. On
  /// the rolling ball it decelerates by (5/7) 0.02 g, and a tilt below about 1.1 deg cannot
  /// start it. Enters MuJoCo as rolling friction 0.02 * ball_radius (m).
  double rolling_resistance = 0.02;
  /// Sliding (Coulomb) friction of ball on board. Rolling without slip on a tilt theta needs
  /// only (2/7) tan(theta), 0.03 at the largest tilt; 0.4 is glass on lacquered wood.
  double sliding_friction = 0.4;
  double wall_friction = 0.2;  ///< ball on wall (steel or glass on painted wood)
  /// MuJoCo solref time constant of every contact, s. 10 ms is ten physics steps: a stiffer
  /// contact at ~1 ms steps overshoots (rebounds faster than the impact).
  double contact_timeconst = 0.01;
  /// MuJoCo solref damping ratio of ball–wall contacts: 0.14 gives a normal restitution of
  /// about 0.7 (measured by maze-rig-check; see tests/experiments/RESULTS.md). MuJoCo's
  /// impedance makes it differ from the spring–damper formula exp(-pi z / sqrt(1 - z^2)) = 0.7,
  /// z = 0.11.
  double wall_damping_ratio = 0.14;
  /// Physics steps per camera frame: 32 at 30 Hz is 1.04 ms.
  int steps_per_frame = 32;
  /// Tilt servo loop (the servo's position controller on the board's inertia): natural
  /// frequency, Hz, and damping ratio. Its slew rate is RigOptions::servo_speed.
  double servo_frequency = 25;
  double servo_damping_ratio = 0.8;
  double board_mass = 0.3;  ///< kg, board and frame moved by the inner servo
};

/// kInvalidArgument naming the field when a value is not finite or out of range (masses,
/// time constant and servo frequency positive; frictions and rolling resistance not negative;
/// steps_per_frame at least 1).
Status ValidateRigPhysics(const RigPhysics& physics);

/// The MJCF of `layout` on the rig: a gimbal hinged about the world x axis at the board's
/// centre ("tilt_x") carrying the board hinged about its own y axis ("tilt_y"), each driven by
/// a position actuator ("servo_x", "servo_y"); the board's surface (geom "surface", top at
/// z = 0 in the board's frame), inner walls as capsules of wall_radius whose axes lie at the
/// marble's centre height (geoms "wall<i>", the layout's order), so that the marble touches one
/// when its centre is ball_radius + wall_radius from the segment, and the four board edges as
/// boxes whose inner faces are the board's border (geoms "edge<i>"); the marble (body and geom
/// "ball", free joint) at the layout's start. The board frame's origin is the board's centre:
/// board coordinates are (x - width / 2, y - height / 2). Contacts are explicit pairs (ball–
/// surface with condim 6 for rolling resistance, or 3 without it; ball–wall condim 3); holes and
/// the goal are not geometry, the rig detects them. `timestep` is the physics step, s.
/// kInvalidArgument when the physics are invalid or the layout has no ball radius.
StatusOr<std::string> RigMjcf(const Layout& layout, const RigPhysics& physics, double timestep);

}  // namespace trajlib::maze::rig
