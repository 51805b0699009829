// A fixed-gait footstep generator: the crawl FL, HR, FR, HL over a terrain along +x.
#pragma once

#include <vector>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/model.h"
#include "drivers/dog/sim/step_execution.h"

namespace trajlib::dog::sim {

struct CrawlParams {
  double stride = 0.1;  ///< m each foot advances per cycle (the body advances as much)
  /// Leg order of one cycle: front-left, hind-right, front-right, hind-left (each front step is
  /// followed by the diagonal hind one, which keeps the support triangles large).
  std::array<Leg, kNumLegs> order = {kFL, kHR, kFR, kHL};
};

/// Footsteps that carry the dog `distance` m along +x from the foot centres `feet` (12 numbers,
/// leg order, world frame): every foot keeps its y and advances `stride` per cycle (the last
/// cycle less, so every foot ends exactly `distance` ahead of where it began); each target is
/// a foot centre resting on the terrain (FootholdOn). Empty for distance <= 0.
std::vector<Footstep> CrawlSteps(const Heightmap& terrain, const Vector12d& feet, double distance,
                                 const CrawlParams& params = {});

}  // namespace trajlib::dog::sim
