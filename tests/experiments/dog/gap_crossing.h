// A joystick script that crosses the generator's gap (a trench across the board, 12–16 cm wide,
// 0.2 m deep): the generator behind the shipped gap demonstrations (clients/dog/demos/). The
// front legs cannot step across statically, so FL falls forward onto its foot (thesis 4.5.2):
// one foot command with a lunge of the trunk, marked dynamic, and its down; FR then steps across
// statically, the trunk is lowered, and the hind legs cross statically once the front feet are
// across. Every foothold is placed relative to the trench's edges.
#pragma once

#include <cstdint>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/sim/demo_script.h"
#include "idl/status.h"

namespace trajlib::dog {

/// The trench of a gap course along y = 0 (m, world x).
struct Trench {
  double near = 0;  ///< where the ground before it ends (half way down the first cliff cell)
  double far = 0;   ///< where the ground after it begins
  double width() const { return far - near; }
};

/// The first stretch along y = 0, from x = 0, where the terrain lies more than 0.1 m below 0.
/// kNotFound when there is none.
StatusOr<Trench> FindTrench(const Heightmap& terrain);

/// Every length in m, duration in s. The defaults cross seeds 1 and 2 of the one-board course.
struct GapCrossingParams {
  double foot_y = 0.0736;  ///< |y| of every foothold (the home stance's)
  /// The crawl to the trench: the front feet end `front_before` before the near edge.
  double front_before = 0.0175;
  double start_lower = 0.02;  ///< the trunk is lowered this much first
  /// FL's fall forward: it lands `front_beyond` past the far edge while the trunk moves
  /// forward and `lunge_dz` up in `lunge_time`; FR lands as far. The lunge forward is
  /// `lunge_dx_narrow` for a trench up to `narrow_width` wide, `lunge_dx` from `wide_width` on,
  /// linear between (a narrow trench's shorter lunge leaves the trunk less far out).
  double front_beyond = 0.045;
  double lunge_dx = 0.08;
  double lunge_dx_narrow = 0.07;
  double narrow_width = 0.14;
  double wide_width = 0.155;
  double lunge_dz = -0.015;
  double lunge_time = 0.4;
  double lunge_down_time = 0.2;
  /// The hind crossing: the trunk is lowered `hind_lower` more; the hind feet walk up to
  /// `front_before` (HR `hr_before_extra` more) before the near edge; HL lands `hind_beyond`
  /// past the far edge, HR `hr_beyond_extra` further, with the trunk `hr_margin` inside HR's
  /// support triangle (the foot still behind the trench must stay in reach).
  double hind_lower = 0.025;
  double hr_before_extra = 0.006;
  double hind_beyond = 0.0175;
  double hr_beyond_extra = 0.015;
  double hr_margin = 0.015;
  /// Ordinary steps: shift margin, lift and carry height, durations.
  double margin = 0.03;
  double lift = 0.025;
  double shift_time = 0.8;
  double lift_time = 0.3;
  double carry_time = 0.5;
  double down_time = 0.4;
};

/// The script for the one-board gap course of `course_seed` (0.3 m run-out) from the course start
/// (0.15, 0): the crawl to the trench, the crossing, two more steps of each leg on flat ground, a
/// shift onto four feet and the trunk raised again. Its terrain and start are set, its name is
/// "gap-1b-s<seed>-cross". Errors: GenerateTerrain's; kNotFound without a trench.
StatusOr<sim::DemoScript> GapCrossingScript(uint64_t course_seed,
                                            const GapCrossingParams& params = {});

/// The course GapCrossingScript is made for: GenerateTerrain(kGap, seed, one board) with the
/// 0.3 m run-out appended.
StatusOr<Heightmap> GapCourse(uint64_t course_seed);

}  // namespace trajlib::dog
