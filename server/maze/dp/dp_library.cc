// Grid policies of the marble-maze DP as value-policy libraries.
#include "server/maze/dp/dp_library.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include "drivers/maze/cspace_grid.h"
#include "server/core/metric.h"
#include "server/maze/dp/value_iteration.h"

namespace trajlib::maze::dp {
namespace {

std::string DefaultDescription(const MazeMdp& mdp) {
  const DpParams& p = mdp.params();
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "DP grid policy of maze '%s': %g mm, %g mm/s up to %g mm/s, %d actions of up to "
                "%g mN per axis, period %g s, friction %g",
                mdp.layout().name.c_str(), p.grid.position * 1e3, p.grid.velocity * 1e3,
                p.grid.max_speed * 1e3, mdp.num_actions(), p.max_force * 1e3, p.period, p.friction);
  return std::string(buf);
}

records::Trajectory* NewTrajectory(records::LibraryFile* file, int row) {
  records::Trajectory* t = file->add_trajectories();
  t->set_id(static_cast<uint64_t>(file->trajectories_size()));
  t->set_origin(records::ORIGIN_PLANNER);
  t->set_state_dim(4);
  t->set_action_dim(2);
  std::string note("value iteration, grid row y ");
  note.append(std::to_string(row));
  t->set_note(std::move(note));
  return t;
}

}  // namespace

bool IsFreeNode(const Layout& layout, const MazeState& node) {
  const Eigen::Vector2d& p = node.position;
  for (const Wall& w : layout.AllWalls()) {
    if (DistanceToSegment(p, w.a, w.b) <= layout.ContactDistance(w)) return false;
  }
  for (const Hole& h : layout.holes) {
    if ((p - h.center).norm() <= h.radius) return false;
  }
  return (p - layout.goal_center).norm() > layout.goal_radius;
}

StatusOr<records::LibraryFile> MakeDpLibrary(const MazeMdp& mdp,
                                             const std::vector<uint8_t>& actions,
                                             const DpLibraryOptions& options) {
  const ValueGrid& grid = mdp.grid();
  if (actions.size() != grid.size()) {
    return Status::InvalidArgument("the policy holds " + std::to_string(actions.size()) +
                                   " actions; the grid has " + std::to_string(grid.size()) +
                                   " nodes");
  }
  if (options.max_segments == 0) return Status::InvalidArgument("max_segments must be positive");
  const Layout& layout = mdp.layout();
  records::LibraryFile file;
  records::Library* lib = file.mutable_library();
  lib->set_name(options.name);
  lib->set_robot(records::ROBOT_MAZE);
  lib->set_kind(kValuePolicyKind);
  lib->set_environment_id(layout.name);
  lib->set_environment(LayoutToJson(layout));
  lib->set_description(options.description.empty() ? DefaultDescription(mdp) : options.description);
  lib->set_state_dim(core::StateDim(records::ROBOT_MAZE));
  lib->set_action_dim(core::ActionDim(records::ROBOT_MAZE));
  *lib->mutable_metric() = core::DefaultMetric(records::ROBOT_MAZE);

  // Free and reachable positions are the same for every velocity node: decided once per (x, y).
  TRAJLIB_ASSIGN_OR_RETURN(const CSpaceGrid cspace, CSpaceGrid::Create(layout));
  std::vector<char> keep_position(static_cast<size_t>(grid.nx()) * grid.ny());
  for (int iy = 0; iy < grid.ny(); ++iy) {
    for (int ix = 0; ix < grid.nx(); ++ix) {
      const MazeState s = grid.StateOf(grid.Index(ix, iy, 0, 0));
      bool keep = IsFreeNode(layout, s);
      if (keep && options.skip_unreachable && cspace.FreeAt(s.position)) {
        keep = std::isfinite(cspace.DistanceToGoal(s.position));
      }
      keep_position[static_cast<size_t>(iy) * grid.nx() + ix] = keep ? 1 : 0;
    }
  }

  records::Trajectory* t = nullptr;
  int row = -1;
  for (uint32_t i = 0; i < grid.size(); ++i) {
    const std::array<int, 4> c = grid.Coordinates(i);
    if (keep_position[static_cast<size_t>(c[1]) * grid.nx() + c[0]] == 0) continue;
    const int a = actions[i];
    if (a >= mdp.num_actions()) {
      return Status::InvalidArgument("actions[" + std::to_string(i) + "] is " + std::to_string(a) +
                                     "; the MDP has " + std::to_string(mdp.num_actions()));
    }
    if (t == nullptr || c[1] != row ||
        static_cast<size_t>(t->states_size()) >= 4 * options.max_segments) {
      row = c[1];
      t = NewTrajectory(&file, row);
    }
    const MazeState s = grid.StateOf(i);
    t->add_states(s.position.x());
    t->add_states(s.position.y());
    t->add_states(s.velocity.x());
    t->add_states(s.velocity.y());
    const Eigen::Vector2d& f = mdp.actions()[static_cast<size_t>(a)];
    t->add_actions(f.x());
    t->add_actions(f.y());
  }
  if (file.trajectories_size() == 0) {
    return Status::InvalidArgument("no grid node of maze '" + layout.name + "' is free");
  }
  return file;
}

StatusOr<records::LibraryFile> MakeDpLibraryFromValues(const MazeMdp& mdp,
                                                       const std::vector<float>& values,
                                                       const DpLibraryOptions& options) {
  if (values.size() != mdp.num_states()) {
    return Status::InvalidArgument("the value function holds " + std::to_string(values.size()) +
                                   " values; the grid has " + std::to_string(mdp.num_states()) +
                                   " nodes");
  }
  std::vector<uint8_t> actions(values.size());
  for (uint32_t i = 0; i < actions.size(); ++i) {
    actions[i] = static_cast<uint8_t>(GreedyNodeAction(mdp, values, i));
  }
  return MakeDpLibrary(mdp, actions, options);
}

}  // namespace trajlib::maze::dp
