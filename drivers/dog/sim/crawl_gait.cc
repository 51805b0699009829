// The crawl footstep generator (see crawl_gait.h).
#include "drivers/dog/sim/crawl_gait.h"

#include <algorithm>
#include <cmath>

namespace trajlib::dog::sim {

std::vector<Footstep> CrawlSteps(const Heightmap& terrain, const Vector12d& feet, double distance,
                                 const CrawlParams& params) {
  std::vector<Footstep> steps;
  if (!(distance > 0) || !(params.stride > 0)) return steps;
  const int cycles = static_cast<int>(std::ceil(distance / params.stride - 1e-9));
  for (int c = 1; c <= cycles; ++c) {
    const double advance = std::min(distance, c * params.stride);
    for (Leg leg : params.order) {
      const double x = feet[3 * leg] + advance, y = feet[3 * leg + 1];
      steps.push_back({leg, FootholdOn(terrain, x, y)});
    }
  }
  return steps;
}

}  // namespace trajlib::dog::sim
