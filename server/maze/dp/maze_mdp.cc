// The marble maze MDP: actions, rewards and the precomputed transition table.
#include "server/maze/dp/maze_mdp.h"

#include <cmath>
#include <utility>

namespace trajlib::maze::dp {
namespace {

SimParams ModelParams(const DpParams& p) {
  SimParams s;
  s.period = p.period;
  s.substeps = p.substeps;
  s.friction = p.friction;
  s.noise = 0.0;
  return s;
}

uint16_t Quantize(float f) {
  const float q = std::round(f * 65535.0f);
  return static_cast<uint16_t>(q < 0 ? 0 : (q > 65535.0f ? 65535.0f : q));
}

}  // namespace

StatusOr<std::vector<Eigen::Vector2d>> MakeActions(double max_force, int levels) {
  // levels^2 actions, indexed by a byte in the stored policies: at most 15 levels (225).
  if (levels < 3 || levels % 2 == 0 || levels > 15) {
    return Status::InvalidArgument("MakeActions: levels must be odd and within 3..15");
  }
  if (!std::isfinite(max_force) || max_force <= 0) {
    return Status::InvalidArgument("MakeActions: max_force must be positive");
  }
  std::vector<Eigen::Vector2d> out;
  out.emplace_back(0.0, 0.0);
  const int half = levels / 2;
  for (int i = -half; i <= half; ++i) {
    for (int j = -half; j <= half; ++j) {
      if (i == 0 && j == 0) continue;
      out.emplace_back(max_force * i / half, max_force * j / half);
    }
  }
  return out;
}

StatusOr<MazeMdp> MazeMdp::Create(const Layout& layout, const DpParams& params) {
  TRAJLIB_ASSIGN_OR_RETURN(ValueGrid grid,
                           ValueGrid::Create(layout.width, layout.height, params.grid));
  if (!std::isfinite(params.period) || params.period <= 0 || params.substeps < 1) {
    return Status::InvalidArgument("MazeMdp: period and substeps must be positive");
  }
  TRAJLIB_ASSIGN_OR_RETURN(std::vector<Eigen::Vector2d> actions,
                           MakeActions(params.max_force, params.action_levels));
  return MazeMdp(layout, params, std::move(grid), std::move(actions));
}

MazeMdp::MazeMdp(const Layout& layout, const DpParams& params, ValueGrid grid,
                 std::vector<Eigen::Vector2d> actions)
    : params_(params),
      grid_(std::move(grid)),
      sim_(layout, ModelParams(params)),
      actions_(std::move(actions)) {
  const size_t n = grid_.size();
  const int na = num_actions();
  transitions_.resize(n * static_cast<size_t>(na));
  for (uint32_t s = 0; s < n; ++s) {
    const MazeState state = grid_.StateOf(s);
    for (int a = 0; a < na; ++a) {
      transitions_[static_cast<size_t>(s) * na + a] = Simulate(state, a);
    }
  }
}

Transition MazeMdp::Simulate(const MazeState& s, int a) const {
  const StepResult r = sim_.Step(s, actions_[static_cast<size_t>(a)]);
  Transition t;
  if (r.event == MazeEvent::kGoal) {
    t.base = Transition::kGoal;
  } else if (r.event == MazeEvent::kHole) {
    t.base = Transition::kHole;
  } else {
    const Interpolant w = grid_.Locate(r.state);
    t.base = w.base;
    for (int d = 0; d < 4; ++d) t.frac[d] = Quantize(w.frac[static_cast<size_t>(d)]);
  }
  return t;
}

}  // namespace trajlib::maze::dp
